"""Deprecated alias of :mod:`viability.jerk` (the jerk certificate, construction and runtime).

Kept for one release. Every name this module had is forwarded to its new home with a
:class:`DeprecationWarning` naming the new path: import from :mod:`viability.jerk` (the user
API) or its modules (:mod:`~viability.jerk.tolerance`, :mod:`~viability.jerk.intervals`,
:mod:`~viability.jerk.certificate`, :mod:`~viability.jerk.construction`,
:mod:`~viability.jerk.step`) instead. Two functions were renamed, as their names meant other
functions in the second-order stack (:mod:`viability.certify.kernels`): ``offset_vertices`` is
:func:`viability.jerk.certificate.expanded_vertices` and ``rows_interval`` is
:func:`viability.jerk.intervals.landing_interval`.
"""

# ruff: noqa: F822 - the names of __all__ are forwarded by __getattr__, not defined here

from viability._deprecation import moved_names

__all__ = [
    "FAMILY",
    "MIN_FACETS",
    "JerkCertificate",
    "JerkStepBounds",
    "JerkTolerance",
    "JerkWitness",
    "braking_jerk",
    "certify_polytope",
    "inside_polytope",
    "jerk_interval",
    "jerk_tolerance",
    "limit_intervals",
    "offset_vertices",
    "polytope_for_facets",
    "rows_interval",
    "sampled_polytope",
    "step_maps",
]

_JERK = "viability.jerk"
_TOL = "viability.certify.tolerance"

__getattr__ = moved_names(__name__, {
    **dict.fromkeys(("FAMILY", "MIN_FACETS", "JerkCertificate", "JerkStepBounds",
                     "JerkTolerance", "JerkWitness", "braking_jerk", "certify_polytope",
                     "inside_polytope", "jerk_interval", "jerk_tolerance",
                     "polytope_for_facets", "sampled_polytope", "JerkLimits", "JerkPolytope",
                     "dip_gain", "peak_gain"), _JERK),
    **dict.fromkeys(("limit_intervals", "step_maps", "Interval"), "viability.jerk.intervals"),
    "offset_vertices": ("viability.jerk.certificate", "expanded_vertices"),
    "rows_interval": ("viability.jerk.intervals", "landing_interval"),
    **dict.fromkeys(("CERT_LAND", "CERT_LIMIT", "CERT_STATES", "INSIDE", "REL_TOL", "RUN_LAND",
                     "RUN_LIMIT", "SHRINK", "ULPS", "check_period", "check_tol"), _TOL),
    "SetError": "viability.errors",
    "check_int": "viability._validate",
    "sampled_polygon": "viability.certify.sampled",
})

