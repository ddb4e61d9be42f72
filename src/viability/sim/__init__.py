"""Deprecated alias of :mod:`viability.lab.paper` and the other modules of the lab.

``viability.sim`` moved into the lab wing: the experiments to :mod:`viability.lab.paper`
(``experiments``, ``trajectory``, ``loop``, ``tables``), the campaign to
:mod:`viability.lab.campaign`, the demos to :mod:`viability.lab.demos` (``ik_demo`` is
:mod:`~viability.lab.demos.ik`, ``jerk_demo`` :mod:`~viability.lab.demos.jerk`). Every old name
still works for one release, with a :class:`DeprecationWarning` naming its new path.
"""

from viability._deprecated import alias_modules, forwarder

#: Old submodule -> the module it moved to.
MOVED = {**{m: f"viability.lab.paper.{m}" for m in ("experiments", "trajectory", "loop",
                                                     "tables")},
         "campaign": "viability.lab.campaign", "ik_demo": "viability.lab.demos.ik",
         "jerk_demo": "viability.lab.demos.jerk"}

globals().update(alias_modules(__name__, MOVED))
__getattr__ = forwarder(__name__, "viability.lab.paper")
