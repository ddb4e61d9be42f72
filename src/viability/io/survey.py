"""Deprecated alias of :mod:`viability.lab.survey`, kept for one release.

The robot survey moved into the lab wing; :func:`viability.io.example_robots` and
:func:`viability.io.example_robot_urdfs`, which it held, are part of :mod:`viability.io`. Every
name this module had is forwarded to its new home with a :class:`DeprecationWarning` naming
the new path.
"""

# ruff: noqa: F822 - the names of __all__ are forwarded by __getattr__, not defined here
from viability._deprecation import moved_names

__all__ = ["COMMAND", "Runner", "SurveyRow", "example_robot_urdfs", "example_robots",
           "format_table", "run_one", "survey"]

__getattr__ = moved_names(__name__, {
    **dict.fromkeys(("COMMAND", "Runner", "SurveyRow", "format_table", "run_one", "survey"),
                    "viability.lab.survey"),
    **dict.fromkeys(("example_robot_urdfs", "example_robots"), "viability.io"),
})
