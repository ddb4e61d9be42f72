"""Benchmark 1: our closed-form polygon against the paper's multistart NLP on Eq. 23.

Per bound, :func:`~viability.sets.chain.optimal_chain` (one braking chain, the object Eq. 23
optimises) is timed against two baselines of :func:`~viability.lab.bench.baselines.slsqp_polygon`:
the paper's method (20 random SLSQP starts, the best kept) and the *fair* one a competent user
would write (SLSQP from one good start: the vertices on the braking parabola at evenly spaced
speeds), whose area is checked against ours; :func:`~viability.sets.optimal_polygon` (both
chains plus the half-plane form) is timed too. The batch row times the vectorised
:func:`~viability.sets.polygon.polygon_arrays` on many joints in one call, beside a loop of
:func:`~viability.sets.optimal_polygon`. Our times are medians over batches of many calls,
with the shape cache of :mod:`viability.sets.chain` cleared before every call (``cold``) and
kept (``warm``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from viability.lab.bench.baselines import SLSQP_OPTIONS, slsqp_polygon
from viability.lab.bench.timing import per_call_time
from viability.limits import JointLimits
from viability.paper import ur10_joint1
from viability.sets import optimal_chain, optimal_polygon, quarter_area_ratio
from viability.sets.polygon import polygon_arrays

__all__ = ["bench_batch", "bench_large_h", "bench_polygon", "random_limits", "time_ours"]

#: Tolerance on the quarter-area ratio when comparing ours with the baseline's.
AREA_TOL = 1e-9


def _clear_shape_cache() -> None:
    from viability.sets import chain

    clear = getattr(getattr(chain, "_unit_shape", None), "cache_clear", None)
    if clear is not None:
        clear()


def time_ours(limits: JointLimits, sides: int, number: int = 200,
              repeat: int = 15) -> dict[str, float]:
    """Per-call times [s] of our solver for one joint and ``sides``.

    Args:
        limits: The joint's limits.
        sides: ``h``.
        number: Calls per timed batch.
        repeat: Batches (the median is kept).

    Returns:
        ``chain_s`` (one bound, shape cache cleared each call), ``chain_warm_s`` (cache kept),
        ``polygon_s`` (both bounds + half-planes, cache cleared), ``polygon_warm_s``.
    """
    args = (limits.q_range, limits.v_max, -limits.a_min, sides - 1)

    def chain_cold() -> None:
        _clear_shape_cache()
        optimal_chain(*args)

    def poly_cold() -> None:
        _clear_shape_cache()
        optimal_polygon(limits, sides)

    return {
        "chain_s": per_call_time(chain_cold, number, repeat),
        "chain_warm_s": per_call_time(lambda: optimal_chain(*args), number, repeat),
        "polygon_s": per_call_time(poly_cold, max(1, number // 4), repeat),
        "polygon_warm_s": per_call_time(lambda: optimal_polygon(limits, sides),
                                        max(1, number // 4), repeat),
    }


def _slsqp_row(lim: JointLimits, h: int, starts: int, repeats: int,
               paper_variant: bool = False, parabola: bool = False) -> dict[str, Any]:
    runs = [slsqp_polygon(lim, h, starts=starts, seed=0, paper_variant=paper_variant,
                          parabola=parabola) for _ in range(max(1, repeats))]
    best = runs[0]
    return {"s": float(np.median([r.wall_s for r in runs])), "ratio": best.quarter_ratio,
            "violation": best.violation, "feasible_starts": best.feasible_starts,
            "nfev": best.nfev, "px": best.px, "py": best.py}


def _hits(lim: JointLimits, h: int, starts: int, target: float) -> int:
    """How many single starts reach ``target`` (our optimum) to 1e-6 relative."""
    n = 0
    for s in range(starts):
        r = slsqp_polygon(lim, h, starts=1, seed=10_000 + s)
        n += int(r.quarter_ratio >= target * (1 - 1e-6))
    return n


def _polygon_row(lim: JointLimits, a: float, h: int, starts: int, repeats: int, *,
                 paper_variant: bool, count_hits: bool, number: int) -> dict[str, Any]:
    """One row of :func:`bench_polygon`: ours, multistart and one-start SLSQP, their ratios."""
    ours = time_ours(lim, h, number=number)
    ratio = quarter_area_ratio(optimal_polygon(lim, h))
    base = _slsqp_row(lim, h, starts, repeats, paper_variant=False)
    fair = _slsqp_row(lim, h, 1, max(3, repeats), parabola=True)
    row: dict[str, Any] = {"a_max": a, "h": h, **ours, "ours_ratio": ratio,
                           "slsqp_s": base["s"], "slsqp_ratio": base["ratio"],
                           "slsqp_violation": base["violation"],
                           "slsqp_feasible_starts": base["feasible_starts"],
                           "slsqp_nfev": base["nfev"], "fair_s": fair["s"],
                           "fair_ratio": fair["ratio"], "fair_nfev": fair["nfev"],
                           "fair_optimal": bool(fair["ratio"] >= ratio - 1e-6)}
    if paper_variant:
        pv = _slsqp_row(lim, h, starts, 1, paper_variant=True)
        row.update(slsqp_paper_s=pv["s"], slsqp_paper_ratio=pv["ratio"])
    if count_hits:
        row["slsqp_hits"] = _hits(lim, h, starts, ratio)
    row["speedup"] = base["s"] / ours["chain_s"]
    row["speedup_fair"] = fair["s"] / ours["chain_s"]
    row["speedup_polygon"] = base["s"] / ours["polygon_s"]
    row["area_ok"] = bool(ratio >= base["ratio"] - AREA_TOL)
    return row


def bench_polygon(sides: Sequence[int] = tuple(range(3, 12)),
                  accels: Sequence[float] = (6.0, 3.0), starts: int = 20, repeats: int = 3,
                  paper_variant: bool = True, count_hits: bool = True,
                  number: int = 200) -> dict[str, Any]:
    """Ours against multistart SLSQP on Eq. 23 for UR10 joint 1 (Tables 1–2).

    Args:
        sides: The ``h`` values.
        accels: The ``q̈_max = -q̈_min`` cases [rad/s²].
        starts: SLSQP random starts per polygon.
        repeats: Timed repetitions of each multistart (the median is kept).
        paper_variant: Also run Eq. 23 as printed (condition (22) on ``j = 1…h-1`` only),
            once per ``h``.
        count_hits: Also count how many of ``starts`` single starts reach our optimum.
        number: Calls per timed batch of ours.

    Returns:
        JSON-ready dict: ``rows`` (one per case and ``h``), ``speedup`` (median over rows of
        20-start SLSQP time / our per-bound time), ``speedup_fair`` (the same against SLSQP
        from the parabola start), ``fair_optimal`` (the fair baseline reached our area, to
        1e-6, on every row), ``speedup_polygon`` (20-start SLSQP one bound / our whole
        polygon), ``area_ok`` (ours ≥ SLSQP's for every row) and the baselines' settings.
    """
    rows = []
    for a in accels:
        lim = ur10_joint1(a)
        for h in sides:
            rows.append(_polygon_row(lim, a, h, starts, repeats, paper_variant=paper_variant,
                                     count_hits=count_hits, number=number))
    return {
        "case": "UR10 joint 1: q ±3.14 rad, q̇ ±2.16 rad/s, q̈ ±a_max",
        "baseline": {"method": "scipy SLSQP, exact gradients, best of random starts",
                     "starts": starts, "options": dict(SLSQP_OPTIONS), "repeats": repeats,
                     "start_distribution": "vertices uniform in [q_mean,q_max]x[0,qd_max], "
                                           "sorted"},
        "fair_baseline": {"method": "scipy SLSQP, exact gradients, one start: free vertices "
                                    "on the braking parabola at evenly spaced speeds",
                          "repeats": max(3, repeats)},
        "rows": rows,
        "speedup": float(np.median([r["speedup"] for r in rows])),
        "speedup_fair": float(np.median([r["speedup_fair"] for r in rows])),
        "fair_s_range": [float(min(r["fair_s"] for r in rows)),
                         float(max(r["fair_s"] for r in rows))],
        "fair_optimal": all(r["fair_optimal"] for r in rows),
        "speedup_polygon": float(np.median([r["speedup_polygon"] for r in rows])),
        "area_ok": all(r["area_ok"] for r in rows),
        "area_gain_max": float(max(r["ours_ratio"] - r["slsqp_ratio"] for r in rows)),
    }


def bench_large_h(sides: Sequence[int] = (12, 16, 20, 30, 40, 50), a_max: float = 6.0,
                  number: int = 200) -> list[dict[str, Any]]:
    """Our time and quarter-area ratio for large ``h`` (UR10 joint 1, ``q̈ ±a_max``)."""
    lim = ur10_joint1(a_max)
    out = []
    for h in sides:
        t = time_ours(lim, h, number=number, repeat=5)
        out.append({"h": h, **t, "ours_ratio": quarter_area_ratio(optimal_polygon(lim, h))})
    return out


def random_limits(count: int, seed: int = 0) -> list[JointLimits]:
    """``count`` random asymmetric joints (q in ±[0.2, 4] rad, q̇ ±[0.2, 4], q̈ ±[0.5, 20])."""
    rng = np.random.default_rng(seed)
    qmin, qmax = -rng.uniform(0.2, 4, count), rng.uniform(0.2, 4, count)
    vmin, vmax = -rng.uniform(0.2, 4, count), rng.uniform(0.2, 4, count)
    amin, amax = -rng.uniform(0.5, 20, count), rng.uniform(0.5, 20, count)
    return [JointLimits(float(qmin[i]), float(qmax[i]), float(vmin[i]), float(vmax[i]),
                        float(amin[i]), float(amax[i])) for i in range(count)]


def bench_batch(count: int = 10_000, sides: int = 4, seed: int = 0) -> dict[str, Any]:
    """Per-joint time [s] of :func:`polygon_arrays` (one vectorised call) on ``count`` joints.

    Beside it: a Python loop of :func:`optimal_polygon` and of
    :func:`~viability.sets.chain.optimal_chain` over the same joints. Each is the median of 3
    timed runs.
    """
    import time

    from viability.limits import RobotLimits

    joints = random_limits(count, seed)
    robot = RobotLimits.from_joints(joints)

    def timed(fn: Any) -> float:
        runs = []
        for _ in range(3):
            t0 = time.perf_counter()
            fn()
            runs.append(time.perf_counter() - t0)
        return float(np.median(runs))

    arrays_s = timed(lambda: polygon_arrays(robot, sides))
    loop_s = timed(lambda: [optimal_polygon(j, sides) for j in joints])
    chain_s = timed(lambda: [optimal_chain(j.q_range, j.v_max, -j.a_min, sides - 1)
                             for j in joints])
    polys = [optimal_polygon(j, sides) for j in joints]
    short = sum(not (p.upper.reaches_cap and p.lower.reaches_cap) for p in polys)
    return {"joints": count, "sides": sides, "per_joint_s": arrays_s / count,
            "arrays_total_s": arrays_s, "loop_per_joint_s": loop_s / count,
            "chain_per_bound_s": chain_s / count, "loop_over_arrays": loop_s / arrays_s,
            "short_range_joints": int(short)}
