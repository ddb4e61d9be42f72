"""The jerk-limited benchmark part: volume vs facets, Ruckig, klimits, the Panda demo, times.

:func:`bench_jerk` returns one JSON-ready dict (the ``jerk`` part of ``viability bench``, a
full run's or ``--only jerk``); :func:`format_jerk` renders it as markdown tables (the text
report prints them). Ruckig and klimits are the ``jerk`` extra; without them their parts hold
``{"error": ...}``.

* ``volume``: per case and family member ``(sides, rings)``, the rows per position bound,
  the volume ratio to the maximal set, whether certified, build and certificate times;
* ``ruckig``: on random states of ``W``, the largest difference of our closed-form stop to
  rest from Ruckig's (duration, distance), the gap between Ruckig's peak and ``D_+``, and
  the time per state of each;
* ``klimits``: one-step ranges on the same states of our polytope (mean widths, how often
  klimits' is wider, how often it contains ours), then an adversarial closed loop from random
  states of the maximal set (the end of the range that pushes along the motion, reversing for
  10 steps in 50): starts accepted, episodes that violate ``q``, ``q̇`` or ``q̈`` at or between
  samples, the worst violation;
* ``demo``: :func:`~viability.lab.demos.jerk.run_variant` for both scenarios and variants.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

from viability.errors import SolverError
from viability.jerk import (
    FAMILY,
    JerkLimits,
    JerkMaximalSet,
    JerkStepBounds,
    certify_polytope,
    peak_gain,
    rest_profile,
    sampled_polytope,
)
from viability.lab.demos.jerk import VARIANTS, _extremes, panda_jerk_limits, run_variant

__all__ = ["CASES", "bench_jerk", "format_jerk", "ruckig_stop"]

Array = NDArray[np.float64]

#: The benchmarked joints and their periods.
CASES: dict[str, tuple[JerkLimits, float]] = {
    "Panda joint 1 (T=1 ms)": (panda_jerk_limits()[0], 0.001),
    "Panda joint 2 (T=1 ms)": (panda_jerk_limits()[1], 0.001),
    "short asymmetric (T=10 ms)": (JerkLimits(q_min=-0.3, q_max=0.5, v_min=-1.5, v_max=2.0,
                                              a_min=-4.0, a_max=6.0, j_min=-60.0, j_max=40.0),
                                   0.01),
}


def bench_volume(members: tuple[tuple[int, int], ...]) -> list[dict[str, Any]]:
    """Volume ratio, rows and times per case and family member."""
    rows = []
    for name, (lim, T) in CASES.items():
        vmax = JerkMaximalSet(lim).volume
        for h, m in members:
            t0 = time.perf_counter()
            P = sampled_polytope(lim, h, m, T)
            build = time.perf_counter() - t0
            t0 = time.perf_counter()
            cert = certify_polytope(P)
            fc = P.facet_counts
            rows.append({"case": name, "sides": h, "rings": m,
                         "facets_per_bound": max(fc["upper"], fc["lower"]),
                         "rows": int(P.A.shape[0]), "vertices": len(P.vertices),
                         "volume_ratio": P.volume / vmax, "certified": cert.viable,
                         "build_s": build, "certify_s": time.perf_counter() - t0})
    return rows


def ruckig_stop(lim: JerkLimits, v: float, a: float) -> tuple[float, float, float]:
    """Ruckig's time-optimal stop to rest from ``(q̇, q̈)``: duration [s], distance, peak [rad].

    Ruckig's velocity interface (no velocity limits), ``lim``'s acceleration limits and
    ``j_max`` (Ruckig's jerk limit is symmetric).

    Raises:
        SolverError: Ruckig does not answer ``Working``.
    """
    import ruckig

    inp = ruckig.InputParameter(1)
    inp.control_interface = ruckig.ControlInterface.Velocity
    inp.current_position, inp.current_velocity, inp.current_acceleration = [0.0], [v], [a]
    inp.target_velocity, inp.target_acceleration = [0.0], [0.0]
    inp.max_velocity = [1e3]
    inp.max_acceleration, inp.min_acceleration = [lim.a_max], [lim.a_min]
    inp.max_jerk = [lim.j_max]
    traj = ruckig.Trajectory(1)
    if ruckig.Ruckig(1).calculate(inp, traj) != ruckig.Result.Working:
        raise SolverError(f"Ruckig found no stop from qd={v!r}, qdd={a!r} for {lim}")
    return (float(traj.duration), float(traj.at_time(traj.duration)[0][0]),
            float(traj.position_extrema[0].max))


def bench_ruckig(n: int) -> list[dict[str, Any]]:
    """Our closed-form stop against Ruckig's on ``n`` random states of ``W`` per case."""
    rng = np.random.default_rng(0)
    out = []
    for name, (lim0, _) in CASES.items():
        lim = JerkLimits(**{**lim0.to_dict(), "j_min": -lim0.j_max})  # Ruckig: symmetric jerk
        a = rng.uniform(lim.a_min, lim.a_max, n)
        v_hi = np.where(a > 0, lim.v_max + a * a / (2 * lim.j_min), lim.v_max)
        v_lo = np.where(a < 0, lim.v_min + a * a / (2 * lim.j_max), lim.v_min)
        v = v_lo + (v_hi - v_lo) * rng.random(n)
        t_me, d_me = rest_profile(lim, v, a)
        t0 = time.perf_counter()
        dp = peak_gain(lim, v, a)
        t_dp = (time.perf_counter() - t0) / n
        t0 = time.perf_counter()
        rk = np.array([ruckig_stop(lim, float(vi), float(ai)) for vi, ai in zip(v, a, strict=True)])
        t_rk = (time.perf_counter() - t0) / n
        gap = np.maximum(rk[:, 2], 0.0) - dp
        out.append({"case": name, "states": n,
                    "max_dt_s": float(np.max(np.abs(t_me - rk[:, 0]))),
                    "max_dq_rad": float(np.max(np.abs(d_me - rk[:, 1]))),
                    "peak_gap_min_rad": float(gap.min()), "peak_gap_max_rad": float(gap.max()),
                    "ruckig_us": t_rk * 1e6, "peak_gain_us": t_dp * 1e6})
    return out


def _step(x: Array, j: Array, T: float) -> Array:
    q, v, a = x.T
    return np.stack([q + T * v + T * T / 2 * a + T**3 / 6 * j, v + T * a + T * T / 2 * j,
                     a + T * j], axis=1)


def _klimits(lim: JerkLimits, T: float, n: int) -> Any:
    """The klimits limiter for ``n`` copies of one joint (one call ranges ``n`` states at once)."""
    import klimits

    return klimits.PosVelJerkLimitation(
        time_step=T, pos_limits=[[lim.q_min, lim.q_max]] * n,
        vel_limits=[[lim.v_min, lim.v_max]] * n, acc_limits=[[lim.a_min, lim.a_max]] * n,
        jerk_limits=[[lim.j_min, lim.j_max]] * n,
        acceleration_after_max_vel_limit_factor=0.0001, normalize_acc_range=False,
        num_threads=1)


def _k_range(kl: Any, x: Array, T: float) -> tuple[Array, Array]:
    """The next-acceleration range of klimits as a jerk interval [rad/s³]."""
    r, _ = kl.calculate_valid_acceleration_range(x[:, 0].copy(), x[:, 1].copy(),
                                                 x[:, 2].copy())
    return (r[:, 0] - x[:, 2]) / T, (r[:, 1] - x[:, 2]) / T


def _adversarial(lim: JerkLimits, T: float, x0: Array, ok: NDArray[np.bool_], seconds: float,
                 interval: Any) -> dict[str, Any]:
    """Run the adversarial policy (module docstring) from ``x0``.

    Only the starts in ``ok`` (accepted) count for the violations.
    """
    lo_lim = np.array([lim.q_min, lim.v_min, lim.a_min])
    hi_lim = np.array([lim.q_max, lim.v_max, lim.a_max])
    x = x0.copy()
    worst = np.zeros(len(x))
    empty = 0
    for k in range(round(seconds / T)):
        lo, hi = interval(x)
        empty += int(np.sum((lo > hi) & ok))
        push = np.where(x[:, 1] >= 0, hi, lo)
        back = np.where(x[:, 1] >= 0, lo, hi)
        j = np.clip(push if k % 50 < 40 else back, lim.j_min, lim.j_max)
        mx, mn = _extremes(x, j, T, 3)
        over = np.maximum(mx.T - hi_lim, lo_lim - mn.T).max(axis=1)
        worst = np.maximum(worst, np.where(ok, over, 0.0))
        x = _step(x, j, T)
    return {"accepted": int(ok.sum()), "violating": int(np.sum(worst > 1e-9)),
            "worst_violation": float(worst.max()), "empty_ranges": empty}


def bench_klimits(episodes: int, seconds: float) -> list[dict[str, Any]]:
    """One-step ranges of klimits against ours, then the adversarial closed loop."""
    out = []
    for name, (lim, T) in CASES.items():
        P = sampled_polytope(lim, 3, 1, T)
        rng = np.random.default_rng(1)
        w = rng.dirichlet(np.ones(len(P.vertices)) * 0.2, size=episodes)
        on_ours = w @ P.vertices
        kl = _klimits(lim, T, episodes)
        bounds = JerkStepBounds([P] * episodes, T)
        lo, hi = bounds.interval(on_ours)
        klo, khi = _k_range(kl, on_ours, T)
        t0 = time.perf_counter()
        for _ in range(50):
            _k_range(kl, on_ours, T)
        t_kl = (time.perf_counter() - t0) / 50
        t0 = time.perf_counter()
        for _ in range(50):
            bounds.interval(on_ours)
        t_me = (time.perf_counter() - t0) / 50
        M = JerkMaximalSet(lim)
        lo_lim = np.array([lim.q_min, lim.v_min, lim.a_min])
        hi_lim = np.array([lim.q_max, lim.v_max, lim.a_max])
        X = lo_lim + (hi_lim - lo_lim) * rng.random((200 * episodes, 3))
        X = X[M.contains(X, tol=0.0)][:episodes]
        ka, kb = _k_range(kl, X, T)
        row: dict[str, Any] = {
            "case": name, "states": episodes, "seconds": seconds,
            "klimits_width_mean": float(np.mean(khi - klo)),
            "ours_width_mean": float(np.mean(hi - lo)),
            "klimits_wider_frac": float(np.mean((khi - klo) > (hi - lo) + 1e-9)),
            "klimits_contains_ours_frac": float(np.mean((klo <= lo + 1e-6) & (khi >= hi - 1e-6))),
            "klimits_us_per_call": t_kl * 1e6, "ours_us_per_call": t_me * 1e6,
            "klimits": _adversarial(lim, T, X, ka <= kb, seconds,
                                    lambda x, kl=kl, T=T: _k_range(kl, x, T)),
            "ours": _adversarial(lim, T, X, bounds.inside(X), seconds, bounds.interval)}
        out.append(row)
    return out


def bench_demo(duration: float = 2.6) -> list[dict[str, Any]]:
    """The Panda demo, both scenarios, every variant."""
    return [{"scenario": sc, **run_variant(v, scenario=sc, duration=duration).to_dict()}
            for sc in ("ramp", "step") for v in VARIANTS]


def _part(fn: Any, *args: Any) -> Any:
    try:
        return fn(*args)
    except ImportError as e:
        return {"error": f"needs the 'jerk' extra (ruckig, klimits): {e}"}


def bench_jerk(quick: bool = False) -> dict[str, Any]:
    """Every table of the module docstring, as one JSON-ready dict."""
    return {"volume": bench_volume(FAMILY[:3] if quick else FAMILY[:6]),
            "ruckig": _part(bench_ruckig, 500 if quick else 5000),
            "klimits": _part(bench_klimits, 50 if quick else 200, 0.5 if quick else 2.0),
            "demo": bench_demo(0.6 if quick else 2.6)}


def _table(head: list[str], rows: list[list[str]]) -> list[str]:
    return ["| " + " | ".join(head) + " |", "|" + "---|" * len(head),
            *["| " + " | ".join(r) + " |" for r in rows]]


def format_jerk(d: dict[str, Any]) -> list[str]:
    """Markdown tables of :func:`bench_jerk`'s result."""
    lines = _table(["case", "sides", "rings", "facets/bound", "rows", "volume ratio",
                    "certified", "build [s]", "certify [ms]"],
                   [[r["case"], str(r["sides"]), str(r["rings"]), str(r["facets_per_bound"]),
                     str(r["rows"]), f"{r['volume_ratio']:.4f}", str(r["certified"]),
                     f"{r['build_s']:.2f}", f"{r['certify_s'] * 1e3:.1f}"] for r in d["volume"]])
    if isinstance(d["ruckig"], list):
        lines += ["", *_table(
            ["case", "states", "max Δduration [s]", "max Δdistance [rad]",
             "Ruckig peak − D+ [rad]", "Ruckig [µs/state]", "D+ [µs/state]"],
            [[r["case"], str(r["states"]), f"{r['max_dt_s']:.1e}", f"{r['max_dq_rad']:.1e}",
              f"{r['peak_gap_min_rad']:.1e} … {r['peak_gap_max_rad']:.1e}",
              f"{r['ruckig_us']:.1f}", f"{r['peak_gain_us']:.2f}"] for r in d["ruckig"]])]
    if isinstance(d["klimits"], list):
        def adv(a: dict[str, Any]) -> str:
            return f"{a['accepted']} / {a['violating']} / {a['worst_violation']:.1e}"

        lines += ["", *_table(
            ["case", "states", "klimits width [rad/s³]", "ours", "klimits wider",
             "klimits ⊇ ours", "klimits: accepted / violating / worst [rad]", "ours",
             "klimits [µs/call]", "ours [µs/call]"],
            [[r["case"], str(r["states"]), f"{r['klimits_width_mean']:.0f}",
              f"{r['ours_width_mean']:.0f}", f"{r['klimits_wider_frac']:.3f}",
              f"{r['klimits_contains_ours_frac']:.3f}", adv(r["klimits"]), adv(r["ours"]),
              f"{r['klimits_us_per_call']:.0f}", f"{r['ours_us_per_call']:.0f}"]
             for r in d["klimits"]])]
    lines += ["", *_table(
        ["scenario", "variant", "q", "q̇", "q̈", "jerk", "max jerk/limit", "infeasible steps",
         "fallback steps", "RMS error [rad]", "setup [s]", "step mean [ms]", "step max [ms]"],
        [[r["scenario"], r["variant"], *(str(r["violations"][k]) for k in ("q", "qd", "qdd",
                                                                            "jerk")),
          f"{r['max_jerk_ratio']:.2f}", str(r["infeasible_steps"]), str(r["fallback_steps"]),
          f"{r['rms_error']:.4f}", f"{r['setup_s']:.2f}", f"{r['step_mean_s'] * 1e3:.3f}",
          f"{r['step_max_s'] * 1e3:.2f}"] for r in d["demo"]])]
    return lines
