"""Matplotlib drawings of viable sets and closed-loop runs (the paper's Figs. 3–4 and 7–10).

matplotlib is an optional extra: it is imported only inside the functions that need it, and
every function draws on an ``Axes`` the caller owns, so it fits any figure layout.

Examples:
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import matplotlib.pyplot as plt
    >>> from viability.paper import ur10_joint1
    >>> fig, ax = plt.subplots()
    >>> plot_joint_sets(ax, ur10_joint1(), sides=(3, 4))
    >>> len(ax.lines) >= 4
    True
    >>> plt.close(fig)
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability.limits import JointLimits
from viability.sets import MaximalSet, linear_set, optimal_polygon
from viability.sets.geometry import ConvexPolygon

__all__ = [
    "COVER_TOL",
    "MODE_STYLES",
    "SET_STYLES",
    "covered",
    "phase_window",
    "plot_joint_sets",
    "plot_phase",
    "plot_polygon",
    "plot_positions",
    "quarter_window",
]

#: Line styles of the sets, after the paper's Figs. 7 and 9.
SET_STYLES: dict[str, dict[str, Any]] = {
    "maximal": dict(color="black", ls=":", lw=1.6, label="maximal set (Eq. 7)"),
    "eq8": dict(color="tab:blue", ls=":", lw=1.6, label="linear set (Eq. 8)"),
}
_POLY_COLORS = ("tab:cyan", "tab:gray", "tab:olive", "tab:pink", "tab:brown", "tab:purple",
                "tab:orange", "tab:green", "tab:red")
#: Line styles of the runs per position mode, after the paper's Figs. 7–10.
MODE_STYLES: dict[str, dict[str, Any]] = {
    "reference": dict(color="0.55", ls="-", lw=2.2, label="reference"),
    "none": dict(color="tab:green", ls="--", lw=1.5, label="MPC, no position bound"),
    "box": dict(color="tab:purple", ls="-.", lw=1.5, label="MPC, box (Eq. 35)"),
    "eq8": dict(color="tab:red", ls="--", lw=1.5, label="MPC, Eq. 8"),
    "h3": dict(color="tab:purple", ls="-.", lw=1.5, label="MPC, polygon h = 3"),
    "h4": dict(color="tab:green", ls="--", lw=1.5, label="MPC, polygon h = 4"),
}


def _style(mode: str) -> dict[str, Any]:
    return dict(MODE_STYLES.get(mode, dict(ls="-", lw=1.2, label=f"MPC, {mode}")))


def plot_polygon(ax: Any, polygon: ConvexPolygon, **style: Any) -> None:
    """Draw a polygon's closed boundary in the ``(q, q̇)`` plane."""
    v = np.vstack([polygon.vertices, polygon.vertices[:1]])
    ax.plot(v[:, 0], v[:, 1], **style)


def quarter_window(limits: JointLimits, pad: float = 0.08) -> tuple[tuple[float, float], ...]:
    """The first-quarter detail of Figs. 3–4: the strip where Eq. 8 and the chains live.

    Returns:
        ``((q_lo, q_hi), (v_lo, v_hi))`` [rad, rad/s].
    """
    reach = min(limits.q_range, limits.v_max**2 / -limits.a_min)  # Eq. 8's width at v_max
    q_lo = max(limits.q_mean, limits.q_max - 1.05 * reach)
    return ((q_lo, limits.q_max + 0.5 * pad * reach), (0.0, limits.v_max * (1 + pad)))


def plot_joint_sets(ax: Any, limits: JointLimits, sides: Sequence[int] = (3, 4),
                    maximal: bool = True, eq8: bool = True, quarter: bool = False,
                    polygons: Mapping[str, ConvexPolygon] | None = None,
                    legend: bool = True) -> None:
    """The viable sets of one joint: maximal (Eq. 7), linear (Eq. 8) and optimal polygons.

    Args:
        ax: Matplotlib axes.
        limits: The joint's limits.
        sides: ``h`` of each optimal polygon to draw.
        maximal: Draw the maximal set.
        eq8: Draw the Eq. 8 set.
        quarter: Zoom on the first-quarter detail (:func:`quarter_window`), as Figs. 3–4.
        polygons: Extra polygons to draw, by label.
        legend: Add a legend (outside the axes, right, off the data).
    """
    if maximal:
        b = MaximalSet(limits).boundary(400)
        b = np.vstack([b, b[:1]])
        ax.plot(b[:, 0], b[:, 1], **SET_STYLES["maximal"])
    if eq8:
        plot_polygon(ax, linear_set(limits), **SET_STYLES["eq8"])
    for k, h in enumerate(sides):
        plot_polygon(ax, optimal_polygon(limits, h), color=_POLY_COLORS[k % len(_POLY_COLORS)],
                     ls="--" if k % 2 else "-.", lw=1.3, label=f"polygon h = {h}")
    for k, (label, poly) in enumerate((polygons or {}).items()):
        plot_polygon(ax, poly, color=_POLY_COLORS[-1 - k % len(_POLY_COLORS)], lw=1.3,
                     label=label)
    if quarter:
        (q0, q1), (v0, v1) = quarter_window(limits)
        ax.set_xlim(q0, q1)
        ax.set_ylim(v0, v1)
    ax.set_xlabel("q [rad]")
    ax.set_ylabel("q̇ [rad/s]")
    ax.grid(True, alpha=0.3)
    if legend:
        ax.legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0))


#: Two drawn curves closer than this everywhere, as a fraction of the axes' width and height,
#: look like one (about 2 px on a 500 px panel).
COVER_TOL = 0.004

Window = tuple[tuple[float, float], tuple[float, float]]


def phase_window(limits: JointLimits, states: NDArray[np.float64], direction: float,
                 pad: float = 0.05) -> Window:
    """The part of the ``(q, q̇)`` plane a joint moving in ``direction`` uses.

    The quadrant(s) of its motion: towards ``q_max`` with ``q̇ ≥ 0`` when ``direction > 0``,
    towards ``q_min`` with ``q̇ ≤ 0`` otherwise, reaching that position limit and the velocity
    cap on that side, and widened to every state drawn (an overshoot shows).

    Args:
        limits: The joint's limits.
        states: Every state drawn, shape (K, 2) [rad, rad/s].
        direction: Sign of the joint's motion (``q_end - q_start``).
        pad: Margin around the window, as a fraction of its span.

    Returns:
        ``((q_lo, q_hi), (v_lo, v_hi))`` [rad, rad/s].
    """
    qa, va = (float(x) for x in states.min(axis=0))
    qb, vb = (float(x) for x in states.max(axis=0))
    if direction > 0:
        q0, q1, v0, v1 = qa, max(qb, limits.q_max), min(va, 0.0), max(vb, limits.v_max)
    else:
        q0, q1, v0, v1 = min(qa, limits.q_min), qb, min(va, limits.v_min), max(vb, 0.0)
    dq, dv = max(q1 - q0, 1e-3), max(v1 - v0, 1e-3)
    return ((q0 - pad * dq, q1 + pad * dq), (v0 - pad * dv, v1 + pad * dv))


def _in_axes(xy: NDArray[np.float64], window: Window) -> NDArray[np.float64]:
    """States as fractions of the window (0..1 inside it)."""
    (q0, q1), (v0, v1) = window
    return np.asarray((xy - [q0, v0]) / [q1 - q0, v1 - v0], dtype=np.float64)


def covered(under: NDArray[np.float64], over: NDArray[np.float64], window: Window,
            tol: float = COVER_TOL) -> bool:
    """Whether the visible part of curve ``under`` lies within ``tol`` of curve ``over``.

    Distances are measured in fractions of the window (what the eye sees), from each visible
    point of ``under`` to the polyline ``over``.

    Args:
        under: Curve drawn first, shape (K, 2).
        over: Curve drawn on top, shape (L, 2).
        window: The axes' limits.
        tol: Largest distance that still looks like one curve.
    """
    from scipy.spatial import cKDTree

    a, b = _in_axes(under, window), _in_axes(over, window)
    a = a[np.all((a >= 0) & (a <= 1), axis=1)]
    if len(a) == 0:
        return True
    seg = np.linalg.norm(np.diff(b, axis=0), axis=1)
    pieces = np.maximum(1, np.ceil(seg / (0.5 * tol))).astype(int)
    dense = np.concatenate([b[-1:]] + [
        p + np.outer(np.linspace(0.0, 1.0, n, endpoint=False), d)
        for p, d, n in zip(b[:-1], np.diff(b, axis=0), pieces, strict=True)])
    dist, _ = cKDTree(dense).query(a)
    return bool(dist.max() <= tol)


def plot_phase(ax: Any, limits: JointLimits, runs: Mapping[str, tuple[ArrayLike, ArrayLike]],
               reference: tuple[ArrayLike, ArrayLike] | None = None,
               sides: Sequence[int] = (), eq8: bool = True, maximal: bool = True,
               zoom: bool = True, legend: bool = True,
               window: Window | None = None) -> dict[str, str]:
    """Phase-plane trajectories of one joint over its viable sets (Figs. 7 and 9).

    Draws the sets, the position limits ``q_min``/``q_max`` (solid black), the reference and
    the runs (in this order, later on top). A run whose curve lies under a later one, no
    thicker, over the whole view is hidden from the legend (its name is returned instead).

    Args:
        ax: Matplotlib axes.
        limits: The joint's limits.
        runs: Mode label -> ``(q, q̇)`` arrays (shape (K,) each) of the MPC's states.
        reference: The desired ``(q, q̇)``.
        sides: Optimal polygons to draw.
        eq8: Draw the Eq. 8 set.
        maximal: Draw the maximal set.
        zoom: Limit the view to the quadrant of the motion (:func:`phase_window`), else the
            whole set.
        legend: Add a legend (outside the axes, right).
        window: Explicit view ``((q_lo, q_hi), (v_lo, v_hi))``, overriding ``zoom``.

    Returns:
        Hidden run -> the run it lies under (both mode labels).
    """
    plot_joint_sets(ax, limits, sides=sides, maximal=maximal, eq8=eq8, legend=False)
    for q_lim, label in ((limits.q_min, "q_min, q_max"), (limits.q_max, "_q_max")):
        ax.axvline(q_lim, color="black", lw=1.0, ls="-", label=label)
    curves: dict[str, NDArray[np.float64]] = {}
    if reference is not None:
        curves["reference"] = np.stack([np.asarray(a, dtype=float) for a in reference], 1)
    for mode, (q, v) in runs.items():
        curves[mode] = np.stack([np.asarray(q, dtype=float), np.asarray(v, dtype=float)], 1)
    pts = np.vstack(list(curves.values())) if curves else np.zeros((0, 2))
    if window is None and zoom and len(pts):
        ref = curves.get("reference", pts)
        window = phase_window(limits, pts, float(ref[-1, 0] - ref[0, 0]))
    lines = {m: ax.plot(c[:, 0], c[:, 1], **_style(m))[0] for m, c in curves.items()}
    hidden = {} if window is None else _hidden(curves, lines, window)
    for mode in hidden:
        lines[mode].set_label(f"_{lines[mode].get_label()}")
    if window is not None:
        ax.set_xlim(*window[0])
        ax.set_ylim(*window[1])
    if legend:
        ax.legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return hidden


def _hidden(curves: Mapping[str, NDArray[np.float64]], lines: Mapping[str, Any],
            window: Window) -> dict[str, str]:
    """Curves (not the reference) lying under a later curve at least as thick."""
    names = list(curves)
    out = {}
    for i, m in enumerate(names):
        if m == "reference":
            continue
        for top in reversed(names[i + 1:]):
            if (lines[top].get_linewidth() >= lines[m].get_linewidth()
                    and covered(curves[m], curves[top], window)):
                out[m] = top
                break
    return out


def plot_positions(ax: Any, t: ArrayLike, runs: Mapping[str, tuple[ArrayLike, ArrayLike]],
                   reference: ArrayLike | None = None, limits: JointLimits | None = None,
                   legend: bool = True) -> None:
    """Positions over time, MPC output (dotted) and measured (the mode's style) (Figs. 8, 10).

    Where the measured positions lie on the MPC's (within :data:`COVER_TOL` of the plot's
    span, as with ideal joints) one curve is drawn, labelled "measured = MPC output".

    Args:
        ax: Matplotlib axes.
        t: Times [s], shape (K,).
        runs: Mode label -> ``(q_mpc, q_measured)`` [rad], shape (K,) each.
        reference: Desired positions [rad], shape (K,).
        limits: Draw the position limits of this joint.
        legend: Add a legend.
    """
    t = np.asarray(t, dtype=float)
    if reference is not None:
        ax.plot(t, np.asarray(reference, dtype=float), **_style("reference"))
    pairs = {m: (np.asarray(a, dtype=float), np.asarray(b, dtype=float))
             for m, (a, b) in runs.items()}
    every = (np.concatenate([np.ravel(x) for pair in pairs.values() for x in pair]) if pairs
             else np.zeros(1))
    span = max(float(np.ptp(every)), 1e-9)
    for mode, (q_mpc, q_meas) in pairs.items():
        st = _style(mode)
        if np.abs(q_meas - q_mpc).max(initial=0.0) <= COVER_TOL * span:
            ax.plot(t, q_meas, **{**st, "label": st["label"].replace("MPC", "measured = MPC "
                                                                            "output")})
            continue
        ax.plot(t, q_meas, **{**st, "label": st["label"].replace("MPC", "measured")})
        ax.plot(t, q_mpc, color=st.get("color"), ls=":", lw=2.0,
                label=st["label"].replace("MPC", "MPC output"))
    if limits is not None:
        for q in (limits.q_max, limits.q_min):
            ax.axhline(q, color="black", lw=0.9, ls="-")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("q [rad]")
    ax.grid(True, alpha=0.3)
    if legend:
        ax.legend(fontsize="small", loc="best")
