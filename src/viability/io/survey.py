"""Deprecated alias of :mod:`viability.lab.survey`, kept for one release.

The robot survey moved into the lab wing; :func:`viability.io.example_robots` and
:func:`viability.io.example_robot_urdfs`, which it held, are part of :mod:`viability.io`. Each
old name still works, with a :class:`DeprecationWarning` naming its new path.
"""

from viability._deprecated import forwarder

__getattr__ = forwarder(__name__, "viability.lab.survey",
                        moved={"example_robots": "viability.io",
                               "example_robot_urdfs": "viability.io"})
