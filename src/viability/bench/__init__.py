"""Deprecated alias of :mod:`viability.lab.bench`, kept for one release.

The benchmarks moved into the lab wing. ``viability.bench.NAME`` and its submodules
(``viability.bench.runner`` …) still work, with a :class:`DeprecationWarning` naming the new
path.
"""

from viability._deprecated import alias_modules, forwarder, submodules

globals().update(alias_modules(__name__, {m: f"viability.lab.bench.{m}"
                                          for m in submodules("viability.lab.bench")}))
__getattr__ = forwarder(__name__, "viability.lab.bench")
