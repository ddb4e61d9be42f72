"""Deprecated alias of :mod:`viability.lab.bench`, kept for one release.

The benchmarks moved into the lab wing. Every name this package had, and each of its modules
(``from viability.bench import runner``), is forwarded to :mod:`viability.lab.bench` with a
:class:`DeprecationWarning` naming the new path.
"""

import importlib
from typing import Any

from viability._deprecated import forwarder

__all__ = ["FULL", "PARTS", "QUICK", "SMOKE", "Sizes", "available_parts", "format_report",
           "machine_info", "machine_line", "run_benchmarks", "script_main"]

#: The modules of the package (``viability.lab.bench.NAME`` now).
_MODULES = ("baselines", "blas", "closed_loop", "cvxpy_mpc", "exact_qp", "instrument", "jerk",
            "machine", "markdown", "nmpc", "onestep", "polygon", "profile", "quality", "report",
            "results", "runner", "scaling", "scenario", "solver", "stress", "timing", "vs_cvxpy")

_forward = forwarder(__name__, dict.fromkeys((*__all__, *_MODULES), "viability.lab.bench"))


def __getattr__(name: str) -> Any:
    if name in _MODULES:  # a module is an attribute of its package once imported
        importlib.import_module(f"viability.lab.bench.{name}")
    return _forward(name)
