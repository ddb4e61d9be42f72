"""The figures' captions: what each draws (:data:`FIGURES`) and what the run measured.

:func:`figure_captions` appends to each caption the sentences read from the report's data
(:func:`_figure_notes`): the areas of Figs. 3–4 from Tables 1–2, how joint 1's reference
leaves the maximal set, the tracking errors, how many steps called the QP solver.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from viability.lab.paper.experiments import EXPERIMENTS
from viability.lab.paper.report.figures import FIG3_A, FIG4_A, FIG9_DETAIL, FIG_SIDES, JOINTS
from viability.paper import ur10_joint1, ur10_limits

__all__ = ["FIGURES", "figure_captions"]


def _and(items: Sequence[object]) -> str:
    """``"1, 3 and 6"``."""
    words = [str(x) for x in items]
    return words[0] if len(words) == 1 else ", ".join(words[:-1]) + " and " + words[-1]


def _captions() -> dict[str, str]:
    """What each figure draws (the measured sentences are appended by :func:`_figure_notes`)."""
    j1, n = ur10_joint1(FIG3_A), ur10_limits().n
    drawn = _and([j + 1 for j in JOINTS])
    (q0, q1), (v0, v1) = FIG9_DETAIL
    return {
        "fig3_polygons_a6.png": f"Figure 3: UR10 joint 1 of Section 4 (q ±{j1.q_max:g} rad, "
        f"q̇ ±{j1.v_max:g} rad/s, q̈ ±{FIG3_A:g} rad/s²). Left: the whole viable sets; right: "
        "the first-quarter detail, with the optimal polygons for h = "
        f"{_and(FIG_SIDES)} beside Eq. 8 and the maximal set.",
        "fig4_polygons_a3.png": f"Figure 4: the same joint with q̈ ±{FIG4_A:g} rad/s².",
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
#: report appends the sentences measured on the run, :func:`figure_captions`).
FIGURES: dict[str, str] = _captions()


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
    found = _table(tables, FIG3_A)
    if found is None:
        return ""
    num, ours = found
    cells = [f"Eq. 8 {ours['eq8']:.4f}"] + [f"h = {h} {ours[str(h)]:.4f}" for h in FIG_SIDES
                                            if str(h) in ours]
    return f" First-quarter area over the maximal set's (Table {num}): {', '.join(cells)}."


def _fig4_note(tables: list[dict[str, Any]]) -> str:
    """How Figure 4's sets compare with Figure 3's, read from our Tables 1–2."""
    hi, lo = _table(tables, FIG3_A), _table(tables, FIG4_A)
    if hi is None or lo is None:
        return ""
    t6, t3 = hi[1], lo[1]
    out = (f" Eq. 8 covers {t3['eq8']:.4f} of the maximal set's first-quarter area here, against "
           f"{t6['eq8']:.4f} with q̈ ±{FIG3_A:g} rad/s²")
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


def figure_captions(data: dict[str, Any]) -> dict[str, str]:
    """Every figure's caption: :data:`FIGURES` with the sentences measured in ``data``."""
    notes = _figure_notes(data)
    return {k: v + notes.get(k, "") for k, v in FIGURES.items()}
