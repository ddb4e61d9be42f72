"""The reproduction report: ``report.md``, ``results.json`` and the PNG figures.

:func:`build_report` is what ``viability reproduce`` calls.
"""

from viability.lab.paper.report.prose import (
    FIGURES,
    SENSITIVITY_F,
    SENSITIVITY_LAG,
    build_report,
    report_steps,
)

__all__ = ["FIGURES", "SENSITIVITY_F", "SENSITIVITY_LAG", "build_report", "report_steps"]
