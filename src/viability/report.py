"""Deprecated alias of :mod:`viability.lab.paper.report`, kept for one release.

The reproduction report moved into the lab wing (``report/data.py``, ``figures.py``,
``captions.py``, ``prose.py``, ``markdown.py``, ``build.py``); every name this module
exported is forwarded there with a :class:`DeprecationWarning` naming the new path.
"""

# ruff: noqa: F822 - the names of __all__ are forwarded by __getattr__, not defined here
from viability._deprecation import moved_names

__all__ = ["FIGURES", "SENSITIVITY_F", "SENSITIVITY_LAG", "build_report", "report_steps"]

__getattr__ = moved_names(__name__, dict.fromkeys(__all__, "viability.lab.paper.report"))
