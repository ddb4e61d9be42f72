"""The optimal-polygon section: the closed form against SLSQP on Eq. 23."""

from __future__ import annotations

from typing import Any

from ._format import _t, _table, _x, _yes


def _polygon(p: dict[str, Any]) -> list[str]:
    base, fair = p["baseline"], p.get("fair_baseline", {})
    starts = base["starts"]
    head, body = _polygon_rows(p["rows"], starts)
    return ["## Optimal polygon: closed form vs SLSQP on Eq. 23", "",
            f"{p['case']}. Ours: the closed-form braking chain of one bound "
            "(`optimal_chain`, its shape cache cleared before every call). Baselines: "
            f"{base['method']} ({starts} starts, the paper's method; median of "
            f"{base.get('repeats', 1)} timed runs), and "
            f"{fair.get('method', 'SLSQP from one start')} (median of "
            f"{fair.get('repeats', 1)}). Area ratio: the polygon's area over the "
            "maximal set's (`quarter_area_ratio`).", "",
            *_table(head, body, right=tuple(range(2, len(head)))), "",
            f"Median ratio over the rows: {_x(p['speedup'])} against {starts} starts, "
            f"{_x(p['speedup_fair'])} against one good start; the whole polygon (both bounds "
            f"and the half-planes) against {starts}-start SLSQP of one bound: "
            f"{_x(p.get('speedup_polygon'))}. Ours has at least SLSQP's area on every row: "
            f"{_yes(p['area_ok'])}; the one-start baseline reaches our area on every row: "
            f"{_yes(p['fair_optimal'])}.", "",
            *_polygon_large(p.get("large_h") or []), *_polygon_batch(p.get("batch"))]


def _polygon_rows(rows: list[dict[str, Any]], starts: Any) -> tuple[list[str], list[list[Any]]]:
    """(head, body) of the main table; the optional columns only where some row has them."""
    hits = any("slsqp_hits" in r for r in rows)
    printed = any("slsqp_paper_ratio" in r for r in rows)
    head = ["q̈ max [rad/s²]", "h", "ours, one bound", f"SLSQP, {starts} starts", "ratio",
            "SLSQP, one good start", "ratio", "area ratio: ours", f"{starts} starts",
            "one start", "ours ≥ SLSQP"]
    if printed:
        head.append("area, Eq. 23 as printed")
    if hits:
        head.append(f"single starts reaching ours (of {starts})")
    body = []
    for r in rows:
        row = [f"{r['a_max']:g}", r["h"], _t(r["chain_s"]), _t(r["slsqp_s"]), _x(r["speedup"]),
               _t(r["fair_s"]), _x(r["speedup_fair"]), f"{r['ours_ratio']:.4f}",
               f"{r['slsqp_ratio']:.4f}", f"{r['fair_ratio']:.4f}", _yes(r["area_ok"])]
        if printed:
            row.append(f"{r['slsqp_paper_ratio']:.4f}" if "slsqp_paper_ratio" in r else "–")
        if hits:
            row.append(r.get("slsqp_hits", "–"))
        body.append(row)
    return head, body


def _polygon_large(large: list[dict[str, Any]]) -> list[str]:
    if not large:
        return []
    return ["Large h (ours only; no baseline was run):", "", *_table(
        ["h", "one bound", "whole polygon", "area ratio"],
        [[r["h"], _t(r["chain_s"]), _t(r["polygon_s"]), f"{r['ours_ratio']:.4f}"]
         for r in large], right=(0, 1, 2, 3)), ""]


def _polygon_batch(b: dict[str, Any] | None) -> list[str]:
    if not b:
        return []
    return [f"Batch of {b['joints']:,} random joints, h = {b['sides']} (total time of one "
            "run, median of 3, per joint):", "", *_table(
                ["ours: `polygon_arrays`, one call", "a loop of `optimal_polygon`",
                 "loop ÷ ours", "a loop of `optimal_chain`, per bound"],
                [[_t(b["per_joint_s"]), _t(b["loop_per_joint_s"]),
                  _x(b["loop_over_arrays"]), _t(b["chain_per_bound_s"])]],
                right=(0, 1, 2, 3)), ""]
