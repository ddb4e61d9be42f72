"""Deprecated alias of :mod:`viability.lab.bench`, kept for one release.

The benchmarks moved into the lab wing. Every name this package exported, and its modules
``runner`` and ``machine`` (``from viability.bench import runner``), are forwarded to
:mod:`viability.lab.bench` with a :class:`DeprecationWarning` naming the new path.
"""

from viability._deprecation import moved_names

__all__ = ["FULL", "PARTS", "QUICK", "SMOKE", "Sizes", "available_parts", "format_report",
           "machine_info", "machine_line", "run_benchmarks", "script_main"]

__getattr__ = moved_names(__name__, dict.fromkeys((*__all__, "machine", "runner"),
                                                  "viability.lab.bench"))
