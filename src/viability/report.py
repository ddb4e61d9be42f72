"""Deprecated alias of :mod:`viability.lab.paper.report`, kept for one release.

The reproduction report moved into the lab wing (``report/data.py``, ``figures.py``,
``captions.py``, ``prose.py``, ``markdown.py``); ``viability.report.build_report`` and the
other public names still work, with a :class:`DeprecationWarning` naming the new path.
"""

from viability._deprecated import forwarder

__getattr__ = forwarder(__name__, "viability.lab.paper.report")
