"""The paper's Tables 1–2 (Section 4) recomputed, beside the published values.

Shared by ``viability tables`` and the reproduction report (:mod:`viability.lab.paper.report`).
"""

from __future__ import annotations

from typing import Any

from viability.paper import TABLE_COLUMNS, TABLES, ur10_joint1
from viability.sets import linear_set, optimal_polygon, quarter_area_ratio

__all__ = ["compute_tables"]


def compute_tables() -> list[dict[str, Any]]:
    """Tables 1 and 2: ours, the paper's and ours minus the paper's, per column.

    Returns:
        One dict per table: ``a_max`` [rad/s²] and ``ours``, ``paper``, ``diff``, each a
        mapping column (``eq8``, ``"3"`` … ``"11"``, ``eq7``) -> area of P1 over the maximal
        set's, first quarter (dimensionless).
    """
    out = []
    for a_max, paper in TABLES.items():
        lim = ur10_joint1(a_max)
        ours: dict[str, float] = {"eq8": quarter_area_ratio(linear_set(lim), lim)}
        for h in range(3, 12):
            ours[str(h)] = quarter_area_ratio(optimal_polygon(lim, h))
        ours["eq7"] = 1.0
        diff = {k: round(ours[k] - paper[k], 12) + 0.0 for k in TABLE_COLUMNS}
        out.append({"a_max": a_max, "ours": ours, "paper": dict(paper), "diff": diff})
    return out
