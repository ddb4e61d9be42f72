"""Deprecated alias of :mod:`viability.jerk` (the jerk braking profiles, maximal set, polytopes).

Kept for one release. Every name this module had is forwarded to its new home with a
:class:`DeprecationWarning` naming the new path: import from :mod:`viability.jerk` (or its
modules :mod:`~viability.jerk.profile`, :mod:`~viability.jerk.maximal`,
:mod:`~viability.jerk.polytope`) instead.
"""

# ruff: noqa: F822 - the names of __all__ are forwarded by __getattr__, not defined here

from viability._deprecation import moved_names

__all__ = ["JerkMaximalSet", "JerkPolytope", "dip_gain", "peak_gain", "profile_segments",
           "rest_profile", "stack_polytopes", "va_boundary"]

__getattr__ = moved_names(__name__, {
    **dict.fromkeys((*__all__, "JerkLimits"), "viability.jerk"),
    "SetError": "viability.errors",
})

