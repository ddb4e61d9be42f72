"""The reproduction report: ``report.md``, ``results.json`` and the PNG figures.

:func:`build_report` runs everything the paper's Sections 4–5 show (Tables 1–2, Figs. 3–4,
the two UR10 experiments of Figs. 7–10), checks the paper's claims, and writes the files.
It is what ``viability reproduce`` calls; matplotlib is imported only here and in
:mod:`viability.plots`.
"""

from __future__ import annotations

import json
import os
import platform
import time
from collections.abc import Callable, Sequence
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from viability.certify import tolerance
from viability.lab.bench.machine import cpu_model
from viability.lab.paper import (
    EXCEED_TOL,
    EXPERIMENTS,
    NEVER_TOL,
    RunResult,
    accel_fraction_scan,
    run_all,
)
from viability.lab.paper.experiments import (
    LOOP_GAIN,
    SETTLE,
    accel_fraction_windows,
    evaluate_claims,
    reference_exit,
)
from viability.lab.paper.tables import compute_tables
from viability.lab.paper.trajectory import DEFAULT_ACCEL_FRACTION
from viability.limits import RobotLimits
from viability.mpc.controller import PLAN_TOL
from viability.paper import MPC_PERIOD, Q_END, Q_START, ur10_joint1, ur10_limits
from viability.sets import linear_set, optimal_polygon

__all__ = ["FIGURES", "SENSITIVITY_F", "SENSITIVITY_LAG", "build_report", "report_steps"]

#: Joints drawn in Figs. 7–10 (0-based).
_JOINTS = (0, 2, 5)
#: Acceleration limits of Figs. 3 and 4 [rad/s²] and the polygons they draw.
_FIG3_A, _FIG4_A, _FIG_SIDES = 6.0, 3.0, (3, 4, 6, 11)
#: The detail panel of Fig. 9: ((q_lo, q_hi) [rad], (v_lo, v_hi) [rad/s]).
_FIG9_DETAIL = ((2.2, 3.02), (0.0, 1.7))


def _and(items: Sequence[object]) -> str:
    """``"1, 3 and 6"``."""
    words = [str(x) for x in items]
    return words[0] if len(words) == 1 else ", ".join(words[:-1]) + " and " + words[-1]


def _captions() -> dict[str, str]:
    """What each figure draws (the measured sentences are appended by :func:`_figure_notes`)."""
    j1, n = ur10_joint1(_FIG3_A), ur10_limits().n
    drawn = _and([j + 1 for j in _JOINTS])
    (q0, q1), (v0, v1) = _FIG9_DETAIL
    return {
        "fig3_polygons_a6.png": f"Figure 3: UR10 joint 1 of Section 4 (q ±{j1.q_max:g} rad, "
        f"q̇ ±{j1.v_max:g} rad/s, q̈ ±{_FIG3_A:g} rad/s²). Left: the whole viable sets; right: "
        "the first-quarter detail, with the optimal polygons for h = "
        f"{_and(_FIG_SIDES)} beside Eq. 8 and the maximal set.",
        "fig4_polygons_a3.png": f"Figure 4: the same joint with q̈ ±{_FIG4_A:g} rad/s².",
        "fig7_exp1_phase.png": f"Figure 7: experiment 1 (t_end = {EXPERIMENTS['exp1'][0]:g} s), "
        f"MPC states of joints {drawn} in the phase plane, each in the quadrant where it moves, "
        "over the maximal (black dotted) and Eq. 8 (blue dotted) sets and the position limits "
        "(black solid); bottom right: joint 1 around its reference's peak velocity. A panel's "
        "title names the runs whose curve lies under another one.",
        "fig8_exp1_positions.png": "Figure 8: experiment 1, positions over time (top: measured "
        "in the mode's style, the MPC output dotted where it differs, limits in black) and the "
        "measured tracking error on a log scale (bottom, same styles).",
        "fig9_exp2_phase.png": f"Figure 9: experiment 2 (t_end = {EXPERIMENTS['exp2'][0]:g} s), "
        f"MPC states of joints {drawn} over the maximal, Eq. 8, h = 3 and h = 4 sets and the "
        "position limits, each in the quadrant where it moves; bottom right: joint 1 for "
        f"{q0:g} ≤ q ≤ {q1:g} rad and {v0:g} ≤ q̇ ≤ {v1:g} rad/s, where the sets differ.",
        "fig10_exp2_positions.png": "Figure 10: experiment 2, positions over time (top) and the "
        "measured tracking error on a log scale (bottom), styles as in Figure 8.",
        "fig_solve_times.png": f"Solve time of every MPC step ({n} joints, wall time of the "
        "whole step), per run: the orange line is the median, the box spans the 25th to 75th "
        "percentiles, the whiskers the 1st and 99th, dots lie beyond.",
    }


#: Figure file names and what each draws (the start of its caption in the report; the
#: report appends the sentences measured on the run, :func:`build_report`).
FIGURES: dict[str, str] = _captions()
#: Two RMS errors within this fraction of the larger one "track alike".
_ALIKE = 0.25
#: A joint "settles" when it ends within EXCEED_TOL [rad] of its target and slower than this
#: [rad/s].
_SETTLED_V = 1e-2
#: The QP solvers the report can describe, by backend name.
_SOLVERS = {"daqp": "DAQP (dual active set, hot-started, vectors updated each step)",
            "osqp": "OSQP (ADMM)"}
#: Acceleration fractions of the f-sensitivity section.
SENSITIVITY_F: tuple[float, ...] = (0.2, 0.225, 0.25, 0.35)
#: Joint lags [s] of the low-level-loop sensitivity section.
SENSITIVITY_LAG: tuple[float, ...] = (0.02,)


def report_steps(quick: bool) -> int:
    """Number of progress ticks :func:`build_report` emits."""
    return 12 + (0 if quick else len(SENSITIVITY_F) + len(SENSITIVITY_LAG))


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _fig_polygons(path: Path, a_max: float) -> None:
    from viability.plots import plot_joint_sets

    plt = _plt()
    lim = ur10_joint1(a_max)
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8))
    sides = _FIG_SIDES
    plot_joint_sets(axes[0], lim, sides=sides, legend=False)
    axes[0].set_title(f"whole sets, q̈ = ±{a_max:g} rad/s²")
    plot_joint_sets(axes[1], lim, sides=sides, quarter=True)
    axes[1].set_title("first-quarter detail")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


_SHORT = {"reference": "reference", "none": "no bound", "box": "box", "eq8": "Eq. 8",
          "h3": "h = 3", "h4": "h = 4"}


def _hidden_note(hidden: dict[str, str]) -> str:
    """``"MPC box, no bound hidden under Eq. 8"`` for the curves a panel hides."""
    by_top: dict[str, list[str]] = {}
    for m, top in hidden.items():
        by_top.setdefault(top, []).append(_SHORT.get(m, m))
    return "; ".join(f"MPC {', '.join(ms)} hidden under {_SHORT.get(t, t)}"
                     for t, ms in by_top.items())


def _peak_detail(run: RunResult, j: int) -> tuple[tuple[float, float], tuple[float, float]]:
    """A window on the stretch where joint ``j``'s reference exceeds its velocity cap."""
    v_max = float(run.limits.v_max[j])
    over = run.qd_ref[:, j] > v_max
    q = run.q_ref[over, j] if over.any() else run.q_ref[:, j]
    excess = max(float(run.qd_ref[:, j].max()) - v_max, 1e-4)
    dq = max(float(q.max() - q.min()), 1e-3)
    return ((float(q.min()) - 0.15 * dq, float(q.max()) + 0.15 * dq),
            (v_max - 4 * excess, v_max + 2 * excess))


def _fig_phase(path: Path, runs: dict[str, RunResult], sides: tuple[int, ...],
               detail: tuple[tuple[float, float], tuple[float, float]] | None = None
               ) -> dict[str, list[str]]:
    """Joints 1, 3 and 6 in the phase plane, plus a detail of joint 1, one legend below.

    Each panel shows the quadrant where its joint moves; ``detail`` (default: where joint 1's
    reference exceeds its velocity cap, annotated) is the fourth panel.

    Returns:
        The figure's words (:func:`_texts`).
    """
    from viability.plots import MODE_STYLES, plot_phase

    plt = _plt()
    lim = ur10_limits()
    first = next(iter(runs.values()))
    fig, grid = plt.subplots(2, 2, figsize=(11, 9.6))
    axes = grid.ravel()
    win = detail if detail is not None else _peak_detail(first, 0)
    for ax, (j, w) in zip(axes, [(j, None) for j in _JOINTS] + [(0, win)], strict=True):
        hidden = plot_phase(ax, lim.joint(j),
                            {m: (r.q_mpc[:, j], r.qd_mpc[:, j]) for m, r in runs.items()},
                            reference=(first.q_ref[:, j], first.qd_ref[:, j]), sides=sides,
                            legend=False, window=w)
        note = _hidden_note(hidden)
        ax.set_title(f"joint {j + 1}" + ("" if w is None else ", detail")
                     + (f"\n({note})" if note else ""), fontsize="medium")
    if detail is None:
        _annotate_peak(axes[-1], first, 0)
    _figure_legend(fig, axes, [MODE_STYLES[m]["label"] for m in ("reference", *runs)])
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return _texts(fig, axes)


def _texts(fig: Any, axes: Any) -> dict[str, list[str]]:
    """What a figure says in words: panel titles, annotations and legend entries."""
    return {"titles": [ax.get_title() for ax in axes],
            "notes": [t.get_text() for ax in axes for t in ax.texts],
            "legend": [t.get_text() for lg in fig.legends for t in lg.get_texts()]}


def _figure_legend(fig: Any, axes: Any, last: list[str]) -> None:
    """One legend below the panels: every curve visible in some panel, ``last`` at the end."""
    handles: dict[str, Any] = {}
    for ax in axes:
        for h, label in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(label, h)
    order = sorted(handles, key=lambda lab: last.index(lab) + 1 if lab in last else 0)
    fig.legend([handles[lab] for lab in order], order, loc="lower center", ncol=4,
               fontsize="small", frameon=False)


def _annotate_peak(ax: Any, run: RunResult, j: int) -> None:
    """Mark where joint ``j``'s reference peaks above its velocity cap."""
    k = int(np.argmax(run.qd_ref[:, j]))
    q, v, v_max = float(run.q_ref[k, j]), float(run.qd_ref[k, j]), float(run.limits.v_max[j])
    ax.axhline(v_max, color="black", lw=0.8, ls=":")
    ax.annotate(f"reference peaks at\n{v:.4f} rad/s > q̇_max = {v_max:g}:\nits only exit "
                "from\nthe maximal set", xy=(q, v), xytext=(0.2, 0.3),
                textcoords="axes fraction", fontsize="small",
                arrowprops={"arrowstyle": "->", "lw": 0.8})


def _fig_positions(path: Path, runs: dict[str, RunResult]) -> None:
    from viability.plots import MODE_STYLES, plot_positions

    plt = _plt()
    lim = ur10_limits()
    fig, axes = plt.subplots(2, len(_JOINTS), figsize=(13, 7.5), sharex=True,
                             gridspec_kw={"height_ratios": [3, 2]})
    first = next(iter(runs.values()))
    for col, j in enumerate(_JOINTS):
        ax = axes[0, col]
        plot_positions(ax, first.t, {m: (r.q_mpc[:, j], r.q_meas[:, j])
                                     for m, r in runs.items()},
                       reference=first.q_ref[:, j], limits=lim.joint(j), legend=False)
        data = np.concatenate([first.q_ref[:, j]] + [r.q_meas[:, j] for r in runs.values()])
        lo, hi = float(data.min()), float(data.max())
        pad = 0.05 * (hi - lo)
        for q in (float(lim.q_min[j]), float(lim.q_max[j])):
            if lo - 0.2 * (hi - lo) <= q <= hi + 0.2 * (hi - lo):
                lo, hi = min(lo, q), max(hi, q)
        ax.set_ylim(lo - pad, hi + pad)
        ax.set_title(f"joint {j + 1}")
        ax.set_xlabel("")
        err = axes[1, col]
        for m, r in runs.items():
            st = MODE_STYLES.get(m, {})
            e = np.maximum(1e3 * np.abs(r.q_meas[:, j] - r.q_ref[:, j]), 1e-4)
            err.semilogy(r.t, e, color=st.get("color"), ls=st.get("ls", "-"), lw=1.3)
        err.set_ylim(1e-3, None)
        err.set_ylabel("|q_meas - q_des| [mrad]")
        err.set_xlabel("t [s]")
        err.grid(True, alpha=0.3)
    _figure_legend(fig, axes[0], [])
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fig_times(path: Path, results: dict[str, dict[str, RunResult]]) -> dict[str, list[str]]:
    plt = _plt()
    fig, ax = plt.subplots(figsize=(10, 4.4))
    labels, data = [], []
    for name, runs in results.items():
        for m, r in runs.items():
            labels.append(f"{name}/{m}")
            data.append(1e6 * r.solve_time_s)
    ax.boxplot(data, whis=(1, 99), showfliers=True, flierprops={"markersize": 2},
               medianprops={"color": "tab:orange", "lw": 1.6})
    ax.set_xticks(range(1, len(labels) + 1), labels)
    ax.set_yscale("log")
    ax.set_ylabel("MPC step wall time [µs]")
    ax.grid(True, axis="y", alpha=0.3)
    ax.set_title("orange line: median; box: 25th–75th percentiles; whiskers: 1st and 99th "
                 "percentiles; dots: beyond", fontsize="medium")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return _texts(fig, [ax])


def _certification() -> list[dict[str, Any]]:
    """Continuous-time polygons certified for the sampled system at T, and vs sampled_polygon."""
    from viability.certify import certify_polygon, sampled_polygon

    rows = []
    for i, j in enumerate(ur10_limits()):
        for label, poly in (("eq8", linear_set(j)), ("h3", optimal_polygon(j, 3)),
                            ("h4", optimal_polygon(j, 4))):
            cert = certify_polygon(poly, j, MPC_PERIOD, tol=0.0)  # the paper's, exactly
            row: dict[str, Any] = {"joint": i + 1, "set": label, "viable_at_T": bool(cert.viable),
                                   "worst_margin": _finite(cert.worst_margin),
                                   "area": poly.area}
            if label != "eq8":
                s = sampled_polygon(j, int(label[1:]), MPC_PERIOD)
                row["sampled_area"] = s.area
                row["area_loss_sampled"] = (poly.area - s.area) / poly.area
            rows.append(row)
    return rows


def _finite(x: Any) -> float | None:
    """A JSON-safe float (None for inf/NaN)."""
    v = float(x)
    return v if np.isfinite(v) else None


def _claims_summary(results: dict[str, dict[str, RunResult]]) -> dict[str, bool]:
    return {c["id"]: c["holds"] for c in evaluate_claims(results)}


def _sensitivity_row(results: dict[str, dict[str, RunResult]]) -> dict[str, Any]:
    m = {f"{e}/{k}": r.metrics() for e, runs in results.items() for k, r in runs.items()}
    return {
        "claims": _claims_summary(results),
        "exp1_violation_j1": {k: m[f"exp1/{k}"]["max_violation_per_joint"][0]
                              for k in ("none", "box", "eq8")},
        "exp1_box_infeasible_steps": m["exp1/box"]["infeasible_steps"],
        "exp2_rms_j1": {k: m[f"exp2/{k}"]["rms_tracking_error"][0] for k in ("eq8", "h3", "h4")},
        "max_violation_viable_modes": max(m[k]["max_violation"] for k in
                                          ("exp1/eq8", "exp2/eq8", "exp2/h3", "exp2/h4")),
        "exp1_none_peak_q_j1": float(results["exp1"]["none"].q_meas[:, 0].max()),
        "exp2_ref_inside_h3_j1": m["exp2/h3"]["reference_inside_set"][0],
        "max_measured_minus_mpc": max(x["max_measured_minus_mpc"] for x in m.values()),
    }


def _fmt_m(x: float) -> str:
    return "0" if x == 0 else f"{1e3 * x:.3f}"


def _range(w: tuple[float, float]) -> str:
    return f"{w[0]:g} ≤ f ≤ {w[1]:g}" if w[0] != w[1] else f"f = {w[0]:g}"


def _window_of(f: float, windows: list[tuple[float, float]]) -> str:
    for lo, hi in windows:
        if lo - 1e-9 <= f <= hi + 1e-9:
            return f"in the window {lo:g}–{hi:g}"
    return "outside the windows"


def _exit_sentence(ex: dict[str, Any], where: str = " (Figure 7, bottom right)") -> str:
    """How experiment 1's reference of joint 1 leaves the maximal set (``reference_exit``)."""
    v, cap = ex["peak_velocity"], ex["velocity_cap"]
    if not ex["outside_maximal"]:
        return (f"Experiment 1's reference of joint 1 stays inside the maximal set (peak "
                f"{v:.4f} rad/s).")
    if ex["only_through_cap"]:
        return (f"Experiment 1's reference of joint 1 leaves the maximal set only by peaking at "
                f"{v:.4f} rad/s against q̇_max = {cap:g} rad/s: with the velocity cap lifted it "
                f"stays inside Eq. 7{where}.")
    return (f"Experiment 1's reference of joint 1 leaves the maximal set through its braking "
            f"curve (Eq. 7), peaking at {v:.4f} rad/s against q̇_max = {cap:g} rad/s.")


def _figure_notes(data: dict[str, Any]) -> dict[str, str]:
    """Measured sentences appended to the figures' captions (each starts with a space)."""
    m2 = data["experiments"]["exp2"]["runs"]
    inside = {k: "yes" if m2[k]["reference_inside_set"][0] else "no" for k in ("h3", "h4")}
    err = {k: 1e3 * m2[k]["max_tracking_error"][0] for k in ("eq8", "h3", "h4")}
    return {
        "fig3_polygons_a6.png": _fig3_note(data["tables"]),
        "fig4_polygons_a3.png": _fig4_note(data["tables"]),
        "fig7_exp1_phase.png": " " + _exit_sentence(data["reference_exit"], where=""),
        "fig9_exp2_phase.png": f" Joint 1's reference inside h = 4: {inside['h4']}; inside "
                               f"h = 3: {inside['h3']}.",
        "fig10_exp2_positions.png": f" Largest measured tracking error of joint 1: h = 4 "
                                    f"{err['h4']:.3f} mrad, h = 3 {err['h3']:.3f} mrad, Eq. 8 "
                                    f"{err['eq8']:.1f} mrad.",
        "fig_solve_times.png": _solver_note(data),
    }


def _table(tables: list[dict[str, Any]], a_max: float) -> tuple[int, dict[str, float]] | None:
    """The number and our areas of the table computed for ``a_max`` [rad/s²]."""
    for num, tab in enumerate(tables, start=1):
        if tab["a_max"] == a_max:
            return num, tab["ours"]
    return None


def _fig3_note(tables: list[dict[str, Any]]) -> str:
    """Figure 3's areas, read from our Table 1."""
    found = _table(tables, _FIG3_A)
    if found is None:
        return ""
    num, ours = found
    cells = [f"Eq. 8 {ours['eq8']:.4f}"] + [f"h = {h} {ours[str(h)]:.4f}" for h in _FIG_SIDES
                                            if str(h) in ours]
    return f" First-quarter area over the maximal set's (Table {num}): {', '.join(cells)}."


def _fig4_note(tables: list[dict[str, Any]]) -> str:
    """How Figure 4's sets compare with Figure 3's, read from our Tables 1–2."""
    hi, lo = _table(tables, _FIG3_A), _table(tables, _FIG4_A)
    if hi is None or lo is None:
        return ""
    t6, t3 = hi[1], lo[1]
    out = (f" Eq. 8 covers {t3['eq8']:.4f} of the maximal set's first-quarter area here, against "
           f"{t6['eq8']:.4f} with q̈ ±{_FIG3_A:g} rad/s²")
    hs = sorted(int(c) for c in t3 if c.isdigit() and c in t6)
    steps = [h for h in hs if h + 1 in hs]
    if not steps:
        return out + "."
    more = [h + 1 for h in steps if t3[str(h + 1)] - t3[str(h)] > t6[str(h + 1)] - t6[str(h)]]
    if len(more) == len(steps):
        edge = (f"every edge added from h = {steps[0]} to h = {steps[-1] + 1} wins back more "
                "area than there")
    elif more:
        edge = f"an added edge wins back more area than there only at h = {_and(more)}"
    else:
        edge = "no added edge wins back more area than there"
    return f"{out}; {edge}."


def _solver_note(data: dict[str, Any]) -> str:
    """How many of the runs' MPC steps called the QP solver, and how many screening answered."""
    runs = [m for block in data["experiments"].values() for m in block["runs"].values()]
    total = sum(m["steps"] for m in runs)
    solver = sum(m["solver_steps"] for m in runs)
    screened = sum(m["screened_steps"] for m in runs)
    these = "this run" if len(runs) == 1 else f"these {len(runs)} runs"
    head = (f" Every one of the {total} MPC steps of {these} called the QP solver"
            if solver == total else
            f" {solver} of the {total} MPC steps of {these} called the QP solver and "
            f"{total - solver} did not")
    on = "on" if data["settings"].get("screen") else "off"
    tail = (f"; screening ({on}) answered no joint without it." if screened == 0 else
            f"; in {screened} steps screening answered at least one joint without it.")
    return head + tail


def _tables_paragraph(tables: list[dict[str, Any]]) -> str:
    """Where our Tables 1–2 differ from the paper's (by more than 5e-5), and why."""
    parts, larger = [], True
    for num, tab in enumerate(tables, start=1):
        cols = [c for c in tab["diff"] if abs(tab["diff"][c]) > 5e-5]
        larger = larger and all(tab["diff"][c] > 0 for c in cols)
        if cols:
            parts.append(f"Table {num} at h = {', '.join(cols)}")
    if not parts:
        return "Ours match the paper to ±5e-5 everywhere."
    repeats = [f"the h = {a} value at h = {b}" for tab in tables
               for a, b in zip(list(tab["paper"])[1:-2], list(tab["paper"])[2:-1], strict=True)
               if tab["paper"][a] == tab["paper"][b]]
    why = (" Our polygons are the global optimum of Eq. 23 in closed form, so the paper's "
           "multi-start search stopped at local optima there"
           + (f" (its tables repeat {' and '.join(repeats)})" if repeats else "") + ".")
    return (f"Ours match the paper to ±5e-5 except {' and '.join(parts)}, where ours are "
            + ("larger." + why if larger else "different."))


def _polygons_paragraph(rows: list[dict[str, Any]], period: float, kind: str = "sampled"
                        ) -> str:
    """Which polygons the runs used, and what the certifier says of the paper's.

    Args:
        rows: :func:`_certification` rows (the paper's continuous-time sets).
        period: Sampling period [s].
        kind: ``polygon_kind`` of the polygon runs (``sampled`` or ``continuous``).
    """
    ok = sum(r["viable_at_T"] for r in rows)
    loss = max((r["area_loss_sampled"] for r in rows if "area_loss_sampled" in r), default=0.0)
    cost = ("returns the same polygons" if loss == 0 else
            f"loses at most {100 * loss:.3g} % of their area")
    used = {"sampled": "`sampled_polygon`, the largest polygon certified for the sampled "
                       f"system at T = {period * 1e3:g} ms",
            "continuous": "the paper's continuous-time optimal polygons"}.get(kind, kind)
    return (f"The h = 3 and h = 4 runs use {used}. Of the paper's continuous-time sets (Eq. 8 "
            f"and the optimal polygons, below), the certifier finds {ok} of the {len(rows)} "
            f"viable for the sampled system at T = {period * 1e3:g} ms, and `sampled_polygon` "
            f"{cost}.")


def _f_paragraph(data: dict[str, Any]) -> str:
    scan, f = data["accel_fraction_scan"], data["settings"]["f"]
    windows = [(float(a), float(b)) for a, b in data["f_windows"]]
    step = round(scan[1]["f"] - scan[0]["f"], 6) if len(scan) > 1 else 0.0
    j6 = accel_fraction_windows(scan, "exp1_j6_outside_maximal")
    j3 = accel_fraction_windows(scan, "exp2_j3_between_eq7_eq8")
    both = accel_fraction_windows([{"f": r["f"], "j": r["all"] and r["exp1_j6_outside_maximal"]}
                                   for r in scan], "j")
    with_rest = ("never together with joint 1's statements" if not both else
                 "together with joint 1's statements for " + " and ".join(_range(w)
                                                                         for w in both))
    return ("The paper does not give the trapezoid's acceleration fraction f. We fixed it from "
            "the paper's statements about the reference itself (not from closed-loop results): "
            "in experiment 2 joint 1's reference lies between Eq. 7 and Eq. 8 and inside h = 4 "
            "but not h = 3; in experiment 1 it leaves the maximal set. On the scan below (f from "
            f"{scan[0]['f']:g} to {scan[-1]['f']:g}, step {step:g}) both hold only for "
            + (" and ".join(_range(w) for w in windows) or "no f")
            + f". We use f = {f:g} ({_window_of(f, windows)}). Joint 6 leaves the maximal set in "
            "experiment 1 only for " + (" and ".join(_range(w) for w in j6) or "no f")
            + f", {with_rest}; joint 3 lies between Eq. 7 and Eq. 8 for "
            + (" and ".join(_range(w) for w in j3) or "no f") + ".")


def _sensitivity_paragraph(data: dict[str, Any]) -> str:
    """What the closed-loop claims give at each f, with the numbers behind the failures."""
    windows = [(float(a), float(b)) for a, b in data["f_windows"]]
    ids = [c["id"] for c in data["claims"] if c["kind"] == "claim"]
    rows = {}
    for f, row in [(data["settings"]["f"], data["main_run"]), *data["sensitivity"]["f"].items()]:
        rows[float(f)] = ([i for i in ids if not row["claims"][i]], row["exp1_none_peak_q_j1"])
    q_max = float(ur10_limits().q_max[0])
    out = []
    for f in sorted(rows):
        fails, peak_q = rows[f]
        ex = reference_exit(f)
        verdict = ("every closed-loop claim holds" if not fails else
                   f"{', '.join(fails)} fail{'s' if len(fails) == 1 else ''}")
        gap = 1e3 * abs(peak_q - q_max)
        out.append(f"- f = {f:g} ({_window_of(f, windows)}): {verdict}; experiment 1's reference "
                   f"peaks at {ex['peak_velocity']:.4f} rad/s (cap {ex['velocity_cap']:g}) and "
                   f"the unbounded MPC reaches {peak_q:.4f} rad, {gap:.1f} mrad "
                   f"{'past' if peak_q > q_max else 'short of'} q_max.")
    for f, row in data["sensitivity"]["f"].items():
        if row["exp2_ref_inside_h3_j1"]:
            rms = row["exp2_rms_j1"]
            h3, h4 = 1e3 * rms["h3"], 1e3 * rms["h4"]
            alike = abs(h3 - h4) <= _ALIKE * max(h3, h4)
            out.append(f"- At f = {f} the h = 3 polygon already contains experiment 2's reference "
                       "of joint 1" + (", so h = 3 and h = 4 track alike" if alike else "")
                       + f" (RMS {h3:.3f} mrad with h = 3, {h4:.3f} mrad with h = 4).")
    return "\n".join(out)


def _lag_gap(lags: dict[str, dict[str, Any]]) -> str:
    """How far the measured position strays from the MPC's with each joint lag."""
    gaps = [f"{1e3 * row['max_measured_minus_mpc']:.3f} mrad with τ = {lag} s"
            for lag, row in lags.items() if "max_measured_minus_mpc" in row]
    return ("the measured position then differs from the MPC's by up to " + _and(gaps)
            if gaps else "the measured position then differs from the MPC's")


def _lag_paragraph(lags: dict[str, dict[str, Any]]) -> str:
    out = []
    for lag, row in lags.items():
        h3, h4 = (1e3 * row["exp2_rms_j1"][k] for k in ("h3", "h4"))
        viol = row["max_violation_viable_modes"]
        out.append(f"With τ = {lag} s the measured RMS error of joint 1 in experiment 2 is "
                   f"{h3:.3f} mrad with h = 3 and {h4:.3f} mrad with h = 4"
                   + (": with the lag, h = 4 no longer tracks better than h = 3"
                      if h4 >= h3 else "") + "; the measured position "
                   + ("never exceeds a limit" if viol <= NEVER_TOL else
                      f"exceeds a limit by up to {1e3 * viol:.3f} mrad")
                   + " in the viable modes (Eq. 8, h = 3, h = 4).")
    return " ".join(out)


def _sci(x: float) -> str:
    """``x`` to two significant digits, exponents unpadded (``1e-9``, not ``1e-09``)."""
    return f"{x:.2g}".replace("e-0", "e-").replace("e+0", "e+")


def _pm(lo: Sequence[float], hi: Sequence[float], unit: str) -> str:
    """``"±3 rad"``, ``"±(2, 2, 3) rad/s"`` or ``"[-1, 2] rad"`` per joint, from the limits."""
    if all(a == -b for a, b in zip(lo, hi, strict=True)):
        if len(set(hi)) == 1:
            return f"±{hi[0]:g} {unit}"
        return f"±({', '.join(f'{x:g}' for x in hi)}) {unit}"
    return ", ".join(f"[{a:g}, {b:g}]" for a, b in zip(lo, hi, strict=True)) + f" {unit}"


def _limits_dict(lim: RobotLimits) -> dict[str, list[float]]:
    """The runs' limits, JSON-ready: ``q_min`` … ``a_max`` per joint [rad, rad/s, rad/s²]."""
    return {k: [float(x) for x in getattr(lim, k)]
            for k in ("q_min", "q_max", "v_min", "v_max", "a_min", "a_max")}


def _setting_lines(data: dict[str, Any]) -> list[str]:
    """The 'Setting' section's bullets, from the settings and the runs' data."""
    s, runs = data["settings"], [m for b in data["experiments"].values()
                                 for m in b["runs"].values()]
    lim = s["limits"]
    n = len(lim["q_max"])
    steps, solves = sum(m["steps"] for m in runs), sum(m["joint_solves"] for m in runs)
    solved = (f"every joint's QP went to the solver at every step ({steps} steps × {n} joints)"
              if solves == n * steps else
              f"{solves} of the {n * steps} joint QPs of the {steps} steps went to the solver")
    screen = "on" if s["screen"] else "off"
    diff = data["main_run"]["max_measured_minus_mpc"]
    lag = s["lag"]
    track = ("ideal velocity tracking (joint lag 0"
             + ("" if data["quick"] else "; other lags in 'Sensitivity'") + ")" if lag == 0 else
             f"a first-order lag τ = {lag:g} s in the velocity tracking")
    meas = (f"the measured positions equal the MPC's (largest difference {_sci(diff)} rad), so the "
            "measured curves lie on the MPC ones" if diff <= NEVER_TOL else
            f"the measured positions differ from the MPC's by up to {1e3 * diff:.3f} mrad")
    return [
        f"- MPC of Eq. 34: double integrator per joint, T = {s['period'] * 1e3:g} ms, "
        f"N = {s['horizon']}, λ = {_sci(s['lam'])}, velocity and acceleration bounds; condensed "
        f"QP per joint (the {s['horizon']} accelerations) built once, solved by "
        f"{_SOLVERS.get(s['solver'], s['solver'])}; the first input bounded by its exact "
        "admissible interval (position between samples included), every plan checked at "
        f"{_sci(s['plan_tol'])}, the set rows and limits given the round-off allowance of the "
        f"certificate (ε_q = {s['allowance_q'] * 1e9:.2g} nrad for joint 1). Screening (no "
        "solver call for a joint whose unconstrained minimiser meets every row) was "
        f"{screen}: {solved}.",
        f"- UR10 limits of Eqs. 31–32: Q {_pm(lim['q_min'], lim['q_max'], 'rad')}, "
        f"Q̇ {_pm(lim['v_min'], lim['v_max'], 'rad/s')}, "
        f"Q̈ {_pm(lim['a_min'], lim['a_max'], 'rad/s²')}.",
        f"- Reference of Eq. 33 from Q_start = ({', '.join(f'{x:g}' for x in s['q_start'])}) "
        f"to Q_end = ({', '.join(f'{x:g}' for x in s['q_end'])}) rad, trapezoidal timing law "
        f"with acceleration phase f = {s['f']} · t_end (see 'Choice of f').",
        f"- Low-level loop: q̇_cmd = q̇_mpc + {s['kp']:g} (q_mpc − q_meas), continuous time, "
        f"{track}. The MPC predicts from its own state, as in the paper; {meas}.",
        f"- Each run lasts t_end + {s['settle']:g} s. 'Exceeds' means by more than "
        f"{EXCEED_TOL:g} rad, 'never exceeds' by at most {_sci(NEVER_TOL)} rad (measured).",
    ]


def _end_phrase(joint: int, m: dict[str, Any], start: float, target: float) -> str:
    """Where joint ``joint`` (0-based) of the run with metrics ``m`` ends, against ``target``."""
    q, v = m["final_position_per_joint"][joint], m["final_velocity_per_joint"][joint]
    t, gap = m["duration_s"], q - target
    if abs(gap) <= EXCEED_TOL and abs(v) <= _SETTLED_V:
        return (f"joint {joint + 1} settles on Q_end = {target:g} rad ({q:.4f} rad at "
                f"t = {t:.3f} s)")
    side = "short of" if (gap < 0) == (target >= start) else "past"
    moving = f", still moving at {v:.3f} rad/s" if abs(v) > _SETTLED_V else ""
    return (f"joint {joint + 1} ends the run (t = {t:.3f} s) at {q:.4f} rad, "
            f"{1e3 * abs(gap):.1f} mrad {side} Q_end = {target:g} rad{moving}")


def _beyond(v: float, q_max: float) -> str:
    """``"within q_max = 3 rad"`` or ``"88.000 mrad past q_max = 3 rad"`` for violation ``v``."""
    return (f"within q_max = {q_max:g} rad" if v <= NEVER_TOL else
            f"{1e3 * v:.3f} mrad past q_max = {q_max:g} rad")


def _runs_paragraph(data: dict[str, Any]) -> str:
    """What the runs of joint 1 (and joint 6 with Eq. 8) did, from ``results.json``'s data."""
    s = data["settings"]
    e1, e2 = data["experiments"]["exp1"]["runs"], data["experiments"]["exp2"]["runs"]
    q_max, target = s["limits"]["q_max"][0], s["q_end"][0]
    none, box, eq8 = e1["none"], e1["box"], e1["eq8"]
    peak = none["max_position_per_joint"][0]
    out = [f"In experiment 1 joint 1's reference ends at Q_end = {target:g} rad; the unbounded "
           f"MPC {'overshoots it to' if peak > target + EXCEED_TOL else 'reaches'} "
           f"{peak:.4f} rad, {_beyond(none['max_violation_per_joint'][0], q_max)}"]
    vb = box["max_violation_per_joint"][0]
    if box["infeasible_steps"]:
        out.append(f"the box MPC's QP becomes infeasible at t = "
                   f"{box['first_infeasible_time_s']:.3f} s and it falls back to braking for "
                   f"{box['fallback_steps']} steps, reaching "
                   f"{box['max_position_per_joint'][0]:.4f} rad, {_beyond(vb, q_max)}")
    else:
        out.append(f"the box MPC's QP stays feasible, reaching "
                   f"{box['max_position_per_joint'][0]:.4f} rad, {_beyond(vb, q_max)}")
    v8 = eq8["max_violation"]
    safe = ("never exceeds a limit" if v8 <= NEVER_TOL else
            f"exceeds a limit by up to {1e3 * v8:.3f} mrad")
    ends = [_end_phrase(j, eq8, s["q_start"][j], s["q_end"][j]) for j in (0, 5)]
    out.append(f"the Eq. 8 MPC {safe} ({eq8['infeasible_steps']} infeasible steps): "
               + " and ".join(ends))
    exp1 = "; ".join(out) + "."
    labels = {"eq8": "the Eq. 8 set", "h3": "the h = 3 polygon", "h4": "the h = 4 polygon"}
    parts = []
    for k, label in labels.items():
        x = e2[k]["reference_exit_position_per_joint"][0]
        parts.append(f"stays inside {label}" if x is None else
                     f"leaves {label} at q = {x:.3f} rad ({q_max - x:.3f} rad before q_max)")
    rms = {k: 1e3 * e2[k]["rms_tracking_error"][0] for k in labels}
    exp2 = (f"In experiment 2 joint 1's reference {_and(parts)}; the measured RMS tracking "
            f"error of joint 1 is {rms['eq8']:.3f} mrad with Eq. 8, {rms['h3']:.3f} mrad with "
            f"h = 3 and {rms['h4']:.3f} mrad with h = 4.")
    return f"{exp1} {exp2}"


def _joint6_paragraph(data: dict[str, Any]) -> str:
    """Joint 6 without position bounds, joint 3's reference and the joints drawn."""
    s, j = data["settings"], 5
    m = data["experiments"]["exp1"]["runs"]["none"]
    v, q_end = m["max_violation_per_joint"][j], s["q_end"][j]
    verdict = ("does not exceed its limit" if v <= NEVER_TOL else
               f"exceeds its limit by {1e3 * v:.3f} mrad")
    ref = ("stays inside the maximal set, so the MPC can brake in time"
           if m["reference_inside_maximal"][j] else "leaves the maximal set")
    j3_any = any(r["exp2_j3_between_eq7_eq8"] for r in data["accel_fraction_scan"])
    return (f"Joint 6 {verdict} without position bounds: its reference ends at {q_end:g} rad and "
            f"{ref}; the unbounded MPC peaks at {m['max_position_per_joint'][j]:.4f} rad "
            f"(q_max = {s['limits']['q_max'][j]:g} rad) and ends at "
            f"{m['final_position_per_joint'][j]:.4f} rad. The paper's Figs. 7b–10b show joint 3 "
            "in their captions but the text speaks of joint 6; joint 3's reference "
            f"({s['q_start'][2]:g} → {s['q_end'][2]:g} rad) "
            + ("lies between Eq. 7 and Eq. 8 for some f of the scan" if j3_any else
               "never comes between Eq. 7 and Eq. 8 for any f of the scan")
            + f". We draw joints {_and([i + 1 for i in _JOINTS])}. "
            + _exit_sentence(data["reference_exit"]))


def _markdown(data: dict[str, Any]) -> str:
    """``report.md``: every sentence read from ``data`` (what ``results.json`` holds)."""
    L: list[str] = []
    s = data["settings"]
    L += ["# Reproduction of Faroni et al., Robotics 2018 (Sections 4–5)", "",
          f"Generated by `viability reproduce{' --quick' if data['quick'] else ''}`, started "
          f"{data['generated_utc']}, in {data['wall_time_s']:.1f} s ({data['machine']})."
          + (" **Quick run**: the sensitivity re-runs (other f, joint lag) are skipped; run "
             "`viability reproduce` without `--quick` for them." if data["quick"] else ""), "",
          "## Setting", "", *_setting_lines(data), ""]
    L += ["## The paper's claims", "",
          "The paper's claims about the closed loop (Section 5), checked on our runs:",
          "", "| claim | holds | what we measured |", "|---|---|---|"]
    for c in data["claims"]:
        if c["kind"] == "claim":
            L.append(f"| {c['claim']} | {'yes' if c['holds'] else '**no**'} | {c['detail']} |")
    L += ["", "Other statements of the paper, about the setting rather than the controller:", "",
          "| statement | holds | what we measured |", "|---|---|---|"]
    for c in data["claims"]:
        if c["kind"] == "remark":
            L.append(f"| {c['claim']} | {'yes' if c['holds'] else '**no**'} | {c['detail']} |")
    L += ["", _joint6_paragraph(data), ""]
    L += ["## Runs", "",
          "| run | infeasible steps | fallback steps | max violation [mrad] | RMS error j1 "
          "[mrad] | max error j1 [mrad] | reference j1 inside set | solve median [µs] | "
          "p99 [µs] | steps using the solver |", "|---|---|---|---|---|---|---|---|---|---|"]
    for name, block in data["experiments"].items():
        for mode, m in block["runs"].items():
            L.append(f"| {name}/{mode} | {m['infeasible_steps']} | {m['fallback_steps']} | "
                     f"{_fmt_m(m['max_violation'])} | {1e3 * m['rms_tracking_error'][0]:.3f} | "
                     f"{1e3 * m['max_tracking_error'][0]:.3f} | "
                     f"{m['reference_inside_set'][0]} | {1e6 * m['solve_time_median_s']:.0f} | "
                     f"{1e6 * m['solve_time_p99_s']:.0f} | "
                     f"{100 * m['solver_step_fraction']:.0f} % |")
    L += ["", "Per joint (joints 1–6): infeasible steps / measured position-limit violation "
          "[mrad] / RMS tracking error [mrad].", "",
          "| run | " + " | ".join(f"joint {i}" for i in range(1, 7)) + " |",
          "|---|" + "---|" * 6]
    for name, block in data["experiments"].items():
        for mode, m in block["runs"].items():
            cells = [f"{m['infeasible_steps_per_joint'][i]} / "
                     f"{_fmt_m(m['max_violation_per_joint'][i])} / "
                     f"{1e3 * m['rms_tracking_error'][i]:.3f}" for i in range(6)]
            L.append(f"| {name}/{mode} | " + " | ".join(cells) + " |")
    L += ["", "Whether each joint's reference state stays inside the run's set at every sample "
          "(box for `box`, the velocity band for `none`):", "",
          "| run | " + " | ".join(f"joint {i}" for i in range(1, 7)) + " |",
          "|---|" + "---|" * 6]
    for name, block in data["experiments"].items():
        for mode, m in block["runs"].items():
            L.append(f"| {name}/{mode} | " + " | ".join(str(b) for b in
                                                      m["reference_inside_set"]) + " |")
    L += [""]
    for fig in ("fig7_exp1_phase.png", "fig8_exp1_positions.png", "fig9_exp2_phase.png",
                "fig10_exp2_positions.png"):
        L += [f"![{fig}]({fig})", "", data["figure_captions"][fig], ""]
    L += [_runs_paragraph(data), ""]
    L += ["## Tables 1–2 (area of P1 over the maximal set's, first quarter)", "",
          "Our recomputation of the paper's Tables 1–2 beside the published values "
          "(`viability tables`).", ""]
    for num, tab in enumerate(data["tables"], start=1):
        cols = list(tab["ours"])
        L += [f"Table {num}, q̈ = ±{tab['a_max']:g} rad/s²:", "",
              "| | " + " | ".join(cols) + " |", "|---|" + "---|" * len(cols)]
        for row in ("ours", "paper", "diff"):
            fmt = "{:+.4f}" if row == "diff" else "{:.4f}"
            L.append(f"| {row} | " + " | ".join(fmt.format(tab[row][c]) for c in cols) + " |")
        L.append("")
    L += [_tables_paragraph(data["tables"]), ""]
    for fig in ("fig3_polygons_a6.png", "fig4_polygons_a3.png"):
        L += [f"![{fig}]({fig})", "", data["figure_captions"][fig], ""]
    L += ["## Polygons used by the MPC", "",
          _polygons_paragraph(data["polygons"], s["period"], s["polygon_kind"]),
          "",
          "| joint | set | viable at T | worst margin | area | sampled_polygon area loss |",
          "|---|---|---|---|---|---|"]
    for r in data["polygons"]:
        loss = f"{100 * r['area_loss_sampled']:.3g} %" if "area_loss_sampled" in r else "–"
        wm = "–" if r["worst_margin"] is None else f"{r['worst_margin']:.3g}"
        L.append(f"| {r['joint']} | {r['set']} | {r['viable_at_T']} | {wm} "
                 f"| {r['area']:.4f} | {loss} |")
    L += ["", "## Choice of f", "", _f_paragraph(data), "",
          "| f | " + " | ".join(k for k in data["accel_fraction_scan"][0] if k != "f") + " |",
          "|---|" + "---|" * (len(data["accel_fraction_scan"][0]) - 1)]
    for r in data["accel_fraction_scan"]:
        if abs(20 * r["f"] - round(20 * r["f"])) < 1e-9 or r["all"]:
            L.append(f"| {r['f']:.3f} | " + " | ".join("yes" if r[k] else "no" for k in r
                                                       if k != "f") + " |")
    if data.get("sensitivity"):
        sens = data["sensitivity"]
        ids = list(next(iter(sens["f"].values()))["claims"])
        L += ["", "## Sensitivity", "",
              "Every claim, re-run for other f (closed loop; yes = holds):", "",
              "| f | " + " | ".join(ids) + " | exp2 RMS j1 eq8 / h3 / h4 [mrad] |",
              "|---|" + "---|" * (len(ids) + 1)]
        for f, row in sens["f"].items():
            rms = row["exp2_rms_j1"]
            L.append(f"| {f} | " + " | ".join("yes" if row["claims"][i] else "no" for i in ids)
                     + f" | {1e3 * rms['eq8']:.2f} / {1e3 * rms['h3']:.3f} / "
                     f"{1e3 * rms['h4']:.3f} |")
        L += ["", _sensitivity_paragraph(data), "",
              "And for a first-order lag τ of the joints' velocity tracking (f = "
              f"{s['f']}): {_lag_gap(sens['lag'])}.", "",
              "| τ [s] | " + " | ".join(ids) + " | max violation, viable modes [mrad] | "
              "exp2 RMS j1 eq8 / h3 / h4 [mrad] |", "|---|" + "---|" * (len(ids) + 2)]
        for lag, row in sens["lag"].items():
            rms = row["exp2_rms_j1"]
            L.append(f"| {lag} | " + " | ".join("yes" if row["claims"][i] else "no"
                                                for i in ids)
                     + f" | {_fmt_m(row['max_violation_viable_modes'])} | "
                     f"{1e3 * rms['eq8']:.2f} / {1e3 * rms['h3']:.3f} / {1e3 * rms['h4']:.3f} |")
        L += ["", _lag_paragraph(sens["lag"]), ""]
    L += ["", "## Solve times", "", "![fig_solve_times.png](fig_solve_times.png)", "",
          data["figure_captions"]["fig_solve_times.png"], "",
          f"Times are wall-clock, measured inside the experiments of this run (started "
          f"{data['generated_utc']}, on {data['machine']}); `viability bench` is the timing "
          "benchmark.", ""]
    return "\n".join(L)


def _run_settings(results: dict[str, dict[str, RunResult]], f: float, lag: float
                  ) -> dict[str, Any]:
    """The settings the runs used, read from their configurations and limits.

    Args:
        results: The runs of :func:`~viability.lab.paper.run_all`.
        f: Acceleration fraction of the trapezoid.
        lag: Joint velocity-tracking lag [s].

    Returns:
        ``period`` [s], ``horizon``, ``lam``, ``f``, ``lag`` [s], ``kp`` [1/s], ``settle`` [s],
        ``solver``, ``screen``, ``polygon_kind``, ``tol``, ``plan_tol``, ``allowance_q`` [rad],
        ``exceed_tol`` and ``never_tol`` [rad], ``limits`` (:func:`_limits_dict`), ``q_start``
        and ``q_end`` [rad].
    """
    runs = [r for block in results.values() for r in block.values()]
    cfg, lim = runs[0].config, runs[0].limits
    kinds = sorted({r.config.polygon_kind for r in runs
                    if r.config.position_mode == "polygon" and r.config.polygons is None})
    return {"period": cfg.period, "horizon": cfg.horizon, "lam": cfg.lam, "f": f, "lag": lag,
            "kp": LOOP_GAIN, "settle": SETTLE,
            "solver": ", ".join(sorted({r.config.solver for r in runs})),
            "screen": any(r.config.screen for r in runs), "polygon_kind": ", ".join(kinds),
            "tol": cfg.tol, "plan_tol": PLAN_TOL,
            "allowance_q": tolerance(lim.joint(0), cfg.period, cfg.tol).q,
            "exceed_tol": EXCEED_TOL, "never_tol": NEVER_TOL, "limits": _limits_dict(lim),
            "q_start": [float(x) for x in Q_START], "q_end": [float(x) for x in Q_END]}


def build_report(out_dir: str | Path, quick: bool = False,
                 progress: Callable[[str], None] | None = None,
                 f: float = DEFAULT_ACCEL_FRACTION, lag: float = 0.0) -> dict[str, Any]:
    """Run the experiments and write ``report.md``, ``results.json`` and the figures.

    Args:
        out_dir: Output directory (created if missing).
        quick: Skip the sensitivity sections (f and joint-lag re-runs).
        progress: Called with a short label after each piece of work
            (:func:`report_steps` calls in all).
        f: Acceleration fraction of the trapezoid.
        lag: Joint velocity-tracking lag [s] of the main runs.

    Returns:
        The data written to ``results.json``.
    """
    t0 = time.perf_counter()
    started = datetime.now(UTC).strftime("%Y-%m-%d %H:%M:%S UTC")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    tick = progress or (lambda _label: None)
    tables = compute_tables()
    tick("tables")
    _fig_polygons(out / "fig3_polygons_a6.png", _FIG3_A)
    _fig_polygons(out / "fig4_polygons_a3.png", _FIG4_A)
    tick("figs 3-4")
    polygons = _certification()
    tick("certificates")
    results = run_all(f=f, lag=lag, progress=tick)
    claims = evaluate_claims(results)
    scan = accel_fraction_scan([round(0.05 + 0.005 * k, 4) for k in range(91)])
    tick("claims")
    sens: dict[str, Any] = {}
    if not quick:
        sens = {"f": {}, "lag": {}}
        for fv in SENSITIVITY_F:
            sens["f"][str(fv)] = _sensitivity_row(run_all(f=fv, lag=lag))
            tick(f"f = {fv}")
        for lv in SENSITIVITY_LAG:
            sens["lag"][str(lv)] = _sensitivity_row(run_all(f=f, lag=lv))
            tick(f"lag = {lv}")
    words = {"fig7_exp1_phase.png": _fig_phase(out / "fig7_exp1_phase.png", results["exp1"], ()),
             "fig9_exp2_phase.png": _fig_phase(out / "fig9_exp2_phase.png", results["exp2"],
                                               (3, 4), detail=_FIG9_DETAIL),
             "fig_solve_times.png": _fig_times(out / "fig_solve_times.png", results)}
    _fig_positions(out / "fig8_exp1_positions.png", results["exp1"])
    _fig_positions(out / "fig10_exp2_positions.png", results["exp2"])
    tick("figures")
    data: dict[str, Any] = {
        "paper": "Faroni et al., Viability and Feasibility of Constrained Kinematic Control of "
                 "Manipulators, Robotics 2018",
        "generated_utc": started,
        "settings": _run_settings(results, f, lag),
        "experiments": {name: {"t_end": EXPERIMENTS[name][0],
                               "runs": {m: r.metrics() for m, r in runs.items()}}
                        for name, runs in results.items()},
        "claims": claims,
        "tables": tables,
        "accel_fraction_scan": scan,
        "polygons": polygons,
        "sensitivity": sens,
        "figures": {k: v for k, v in FIGURES.items()},
        "figure_text": words,
        "machine": (f"{cpu_model()}, {os.cpu_count()} logical cores, Python "
                    f"{platform.python_version()}, load average {_load()}"),
        "quick": quick,
        "main_run": _sensitivity_row(results),
        "f_windows": accel_fraction_windows(scan),
        "reference_exit": reference_exit(f),
    }
    notes = _figure_notes(data)
    data["figure_captions"] = {k: v + notes.get(k, "") for k, v in FIGURES.items()}
    data["wall_time_s"] = time.perf_counter() - t0
    (out / "report.md").write_text(_markdown(data), encoding="utf-8")
    (out / "results.json").write_text(json.dumps(data, indent=2, allow_nan=False),
                                      encoding="utf-8")
    tick("written")
    return data


def _load() -> str:
    """The 1-minute load average (other work on a shared machine inflates every time)."""
    try:
        return f"{os.getloadavg()[0]:.2f}"
    except (AttributeError, OSError):
        return "unknown"
