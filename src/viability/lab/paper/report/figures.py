"""The report's figures: Figs. 3–4 (the sets), 7–10 (the runs) and the solve times, as PNGs.

matplotlib (the ``plot`` extra) is imported only when a figure is drawn; the phase-plane
drawing itself is the library's :mod:`viability.plots`. Each figure of the runs returns its
words (:func:`_texts`: panel titles, annotations, legend entries), which the report records.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from viability.lab.paper.experiments import RunResult
from viability.paper import ur10_joint1, ur10_limits

__all__ = ["FIG3_A", "FIG4_A", "FIG9_DETAIL", "FIG_SIDES", "JOINTS", "polygon_figures",
           "run_figures"]

#: Joints drawn in Figs. 7–10 (0-based).
JOINTS = (0, 2, 5)
#: Acceleration limits of Figs. 3 and 4 [rad/s²] and the polygons they draw.
FIG3_A, FIG4_A, FIG_SIDES = 6.0, 3.0, (3, 4, 6, 11)
#: The detail panel of Fig. 9: ((q_lo, q_hi) [rad], (v_lo, v_hi) [rad/s]).
FIG9_DETAIL = ((2.2, 3.02), (0.0, 1.7))


def polygon_figures(out: Path) -> None:
    """Figs. 3 and 4 (UR10 joint 1 with q̈ ±6 and ±3 rad/s²) into ``out``."""
    _fig_polygons(out / "fig3_polygons_a6.png", FIG3_A)
    _fig_polygons(out / "fig4_polygons_a3.png", FIG4_A)


def run_figures(out: Path, results: dict[str, dict[str, RunResult]]) -> dict[str, Any]:
    """Figs. 7–10 and the solve times of ``results`` (:func:`~viability.lab.paper.run_all`).

    Returns:
        The words of the phase-plane and solve-time figures, by file name (:func:`_texts`).
    """
    words = {"fig7_exp1_phase.png": _fig_phase(out / "fig7_exp1_phase.png", results["exp1"], ()),
             "fig9_exp2_phase.png": _fig_phase(out / "fig9_exp2_phase.png", results["exp2"],
                                               (3, 4), detail=FIG9_DETAIL),
             "fig_solve_times.png": _fig_times(out / "fig_solve_times.png", results)}
    _fig_positions(out / "fig8_exp1_positions.png", results["exp1"])
    _fig_positions(out / "fig10_exp2_positions.png", results["exp2"])
    return words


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
    sides = FIG_SIDES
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
    for ax, (j, w) in zip(axes, [(j, None) for j in JOINTS] + [(0, win)], strict=True):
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
    fig, axes = plt.subplots(2, len(JOINTS), figsize=(13, 7.5), sharex=True,
                             gridspec_kw={"height_ratios": [3, 2]})
    first = next(iter(runs.values()))
    for col, j in enumerate(JOINTS):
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
