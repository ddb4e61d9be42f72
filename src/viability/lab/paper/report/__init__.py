"""The reproduction report: ``report.md``, ``results.json`` and the PNG figures.

:func:`build_report` runs everything the paper's Sections 4–5 show (Tables 1–2, Figs. 3–4,
the two UR10 experiments of Figs. 7–10), checks the paper's claims, and writes the files; it
is what ``viability reproduce`` calls. Its parts:

* :mod:`~viability.lab.paper.report.data` — the JSON-ready results (``results.json``);
* :mod:`~viability.lab.paper.report.figures` — the PNG figures (matplotlib, imported only
  there and in :mod:`viability.plots`);
* :mod:`~viability.lab.paper.report.captions` — what each figure draws and what was measured;
* :mod:`~viability.lab.paper.report.prose` — the paragraphs, every number read from the data;
* :mod:`~viability.lab.paper.report.markdown` — ``report.md``, section by section;
* :mod:`~viability.lab.paper.report.build` — :func:`build_report`, which runs them in turn.
"""

from viability.lab.paper.report.build import build_report, report_steps
from viability.lab.paper.report.captions import FIGURES
from viability.lab.paper.report.data import SENSITIVITY_F, SENSITIVITY_LAG

__all__ = ["FIGURES", "SENSITIVITY_F", "SENSITIVITY_LAG", "build_report", "report_steps"]
