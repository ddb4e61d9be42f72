"""Jerk-limited viability, measured: volume vs facets, Ruckig agreement, klimits, demo, times.

Run: ``python benchmarks/bench_jerk.py [--quick] [--json out.json]``. Prints markdown tables
with the machine and the date. Needs the ``jerk`` extra (ruckig, klimits) and ``mpc``.
"""

from __future__ import annotations

import argparse
import datetime
import json
import platform
import time

import numpy as np

from viability.certify.jerk import FAMILY, JerkStepBounds, certify_polytope, sampled_polytope
from viability.limits import JerkLimits
from viability.sets.jerk import JerkMaximalSet, peak_gain, rest_profile
from viability.sim.jerk_demo import _extremes, panda_jerk_limits, run_variant

CASES = {
    "Panda joint 1 (T=1 ms)": (panda_jerk_limits()[0], 0.001),
    "Panda joint 2 (T=1 ms)": (panda_jerk_limits()[1], 0.001),
    "short asymmetric (T=10 ms)": (JerkLimits(q_min=-0.3, q_max=0.5, v_min=-1.5, v_max=2.0,
                                              a_min=-4.0, a_max=6.0, j_min=-60.0, j_max=40.0),
                                   0.01),
}


def machine() -> str:
    return (f"{platform.processor() or platform.machine()}, {platform.system()} "
            f"{platform.release()}, Python {platform.python_version()}, numpy {np.__version__}")


def volume_table(members: tuple[tuple[int, int], ...]) -> list[dict]:
    rows = []
    for name, (lim, T) in CASES.items():
        vmax = JerkMaximalSet(lim).volume
        for h, m in members:
            t0 = time.perf_counter()
            P = sampled_polytope(lim, h, m, T)
            build = time.perf_counter() - t0
            t0 = time.perf_counter()
            cert = certify_polytope(P)
            t_cert = time.perf_counter() - t0
            fc = P.facet_counts
            rows.append({"case": name, "sides": h, "rings": m,
                         "facets_per_bound": max(fc["upper"], fc["lower"]),
                         "rows": int(P.A.shape[0]), "vertices": len(P.vertices),
                         "volume_ratio": P.volume / vmax, "certified": cert.viable,
                         "build_s": build, "certify_s": t_cert})
            print(f"| {name} | {h} | {m} | {rows[-1]['facets_per_bound']} | {rows[-1]['rows']} "
                  f"| {rows[-1]['volume_ratio']:.4f} | {cert.viable} | {build:.2f} | "
                  f"{t_cert * 1e3:.1f} |", flush=True)
    return rows


def _ruckig(lim: JerkLimits, v: float, a: float) -> tuple[float, float, float]:
    import ruckig

    inp = ruckig.InputParameter(1)
    inp.control_interface = ruckig.ControlInterface.Velocity
    inp.current_position, inp.current_velocity, inp.current_acceleration = [0.0], [v], [a]
    inp.target_velocity, inp.target_acceleration = [0.0], [0.0]
    inp.max_velocity = [1e3]
    inp.max_acceleration, inp.min_acceleration = [lim.a_max], [lim.a_min]
    inp.max_jerk = [lim.j_max]
    traj = ruckig.Trajectory(1)
    ruckig.Ruckig(1).calculate(inp, traj)
    return traj.duration, traj.at_time(traj.duration)[0][0], traj.position_extrema[0].max


def ruckig_table(n: int) -> list[dict]:
    rng = np.random.default_rng(0)
    out = []
    for name, (lim0, _) in CASES.items():
        lim = JerkLimits(**{**lim0.to_dict(), "j_min": -lim0.j_max})  # Ruckig: symmetric jerk
        a = rng.uniform(lim.a_min, lim.a_max, n)
        v_hi = np.where(a > 0, lim.v_max + a * a / (2 * lim.j_min), lim.v_max)
        v_lo = np.where(a < 0, lim.v_min + a * a / (2 * lim.j_max), lim.v_min)
        v = v_lo + (v_hi - v_lo) * rng.random(n)
        t_me, d_me = rest_profile(lim, v, a)
        dp = peak_gain(lim, v, a)
        t0 = time.perf_counter()
        rk = np.array([_ruckig(lim, float(vi), float(ai)) for vi, ai in zip(v, a, strict=True)])
        t_rk = (time.perf_counter() - t0) / n
        t0 = time.perf_counter()
        peak_gain(lim, v, a)
        t_dp = (time.perf_counter() - t0) / n
        gap = np.maximum(rk[:, 2], 0.0) - dp
        row = {"case": name, "states": n, "max_dt_s": float(np.max(np.abs(t_me - rk[:, 0]))),
               "max_dq_rad": float(np.max(np.abs(d_me - rk[:, 1]))),
               "peak_gap_max_rad": float(gap.max()), "peak_gap_min_rad": float(gap.min()),
               "ruckig_us": t_rk * 1e6, "peak_gain_us": t_dp * 1e6}
        out.append(row)
        print(f"| {name} | {n} | {row['max_dt_s']:.1e} | {row['max_dq_rad']:.1e} | "
              f"{row['peak_gap_min_rad']:.1e} .. {row['peak_gap_max_rad']:.1e} | "
              f"{row['ruckig_us']:.1f} | {row['peak_gain_us']:.2f} |", flush=True)
    return out


def _step(x: np.ndarray, j: np.ndarray, T: float) -> np.ndarray:
    q, v, a = x.T
    return np.stack([q + T * v + T * T / 2 * a + T**3 / 6 * j, v + T * a + T * T / 2 * j,
                     a + T * j], axis=1)


def _klimits(lim: JerkLimits, T: float, n: int):
    """klimits for ``n`` copies of one joint (one call ranges ``n`` states at once)."""
    import klimits

    return klimits.PosVelJerkLimitation(
        time_step=T, pos_limits=[[lim.q_min, lim.q_max]] * n,
        vel_limits=[[lim.v_min, lim.v_max]] * n, acc_limits=[[lim.a_min, lim.a_max]] * n,
        jerk_limits=[[lim.j_min, lim.j_max]] * n,
        acceleration_after_max_vel_limit_factor=0.0001, normalize_acc_range=False,
        num_threads=1)


def _k_range(kl, x: np.ndarray, T: float) -> tuple[np.ndarray, np.ndarray]:
    r, _ = kl.calculate_valid_acceleration_range(x[:, 0].copy(), x[:, 1].copy(),
                                                 x[:, 2].copy())
    return (r[:, 0] - x[:, 2]) / T, (r[:, 1] - x[:, 2]) / T


def klimits_table(episodes: int, seconds: float) -> list[dict]:
    """One-step ranges on the same states; then many steps of an adversarial policy.

    The policy takes the end of the range that pushes along the motion for 40 steps in 50
    and the other end for 10 (so that it also reverses near the limits). Starts are random
    states of the maximal set; klimits accepts a start when its range is not empty, ours when
    the start lies in the certified set.
    """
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
        wider = float(np.mean((khi - klo) > (hi - lo) + 1e-9))
        contains = float(np.mean((klo <= lo + 1e-6) & (khi >= hi - 1e-6)))
        t0 = time.perf_counter()
        for _ in range(50):
            _k_range(kl, on_ours, T)
        t_kl = (time.perf_counter() - t0) / 50
        t0 = time.perf_counter()
        for _ in range(50):
            bounds.interval(on_ours)
        t_me = (time.perf_counter() - t0) / 50
        lo_lim = np.array([lim.q_min, lim.v_min, lim.a_min])
        hi_lim = np.array([lim.q_max, lim.v_max, lim.a_max])
        M = JerkMaximalSet(lim)
        X = lo_lim + (hi_lim - lo_lim) * rng.random((200 * episodes, 3))
        X = X[M.contains(X, tol=0.0)][:episodes]
        result = {}
        for who in ("klimits", "ours"):
            x = X.copy()
            if who == "ours":
                ok = bounds.inside(x)
            else:
                a_, b_ = _k_range(kl, x, T)
                ok = a_ <= b_
            worst = np.zeros(len(x))
            empty = 0
            for k in range(round(seconds / T)):
                lo_, hi_ = bounds.interval(x) if who == "ours" else _k_range(kl, x, T)
                empty += int(np.sum((lo_ > hi_) & ok))
                push = np.where(x[:, 1] >= 0, hi_, lo_)
                back = np.where(x[:, 1] >= 0, lo_, hi_)
                j = np.clip(push if k % 50 < 40 else back, lim.j_min, lim.j_max)
                mx, mn = _extremes(x, j, T, 3)
                over = np.maximum(mx.T - hi_lim, lo_lim - mn.T).max(axis=1)
                worst = np.maximum(worst, np.where(ok, over, 0.0))
                x = _step(x, j, T)
            bad = worst > 1e-9
            result[who] = {"accepted": int(ok.sum()), "violating": int(bad.sum()),
                           "worst_violation": float(worst.max()), "empty_ranges": empty}
        row = {"case": name, "states": episodes, "klimits_wider_frac": wider,
               "klimits_contains_ours_frac": contains,
               "klimits_width_mean": float(np.mean(khi - klo)),
               "ours_width_mean": float(np.mean(hi - lo)), "seconds": seconds,
               "klimits_us_per_call": t_kl * 1e6, "ours_us_per_call": t_me * 1e6,
               **{f"{k}_{m}": v for k, d in result.items() for m, v in d.items()}}
        out.append(row)
        rk, ro = result["klimits"], result["ours"]
        print(f"| {name} | {episodes} | {row['klimits_width_mean']:.0f} | "
              f"{row['ours_width_mean']:.0f} | {wider:.3f} | {contains:.3f} | "
              f"{rk['accepted']} / {rk['violating']} / {rk['worst_violation']:.1e} | "
              f"{ro['accepted']} / {ro['violating']} / {ro['worst_violation']:.1e} | "
              f"{t_kl * 1e6:.0f} | {t_me * 1e6:.0f} |", flush=True)
    return out


def demo_table() -> list[dict]:
    rows = []
    for scenario in ("ramp", "step"):
        for variant in ("jerk-viable", "second-order viable", "box"):
            r = run_variant(variant, scenario=scenario)
            d = {"scenario": scenario, **r.to_dict()}
            rows.append(d)
            v = r.violations
            print(f"| {scenario} | {variant} | {v['q']} | {v['qd']} | {v['qdd']} | {v['jerk']} | "
                  f"{r.max_jerk_ratio:.2f} | {r.infeasible_steps} | {r.fallback_steps} | "
                  f"{r.rms_error:.4f} | {r.setup_s:.2f} | {r.step_mean_s * 1e3:.3f} | "
                  f"{r.step_max_s * 1e3:.2f} |", flush=True)
    return rows


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    print(f"machine: {machine()}  \ndate: {datetime.datetime.now(datetime.UTC):%Y-%m-%d %H:%M} "
          "UTC\n")
    out: dict = {"machine": machine(), "date": datetime.datetime.now(datetime.UTC).isoformat()}
    print("| case | sides | rings | facets/bound | rows | volume ratio | certified | build [s] "
          "| certify [ms] |\n|---|---|---|---|---|---|---|---|---|")
    out["volume"] = volume_table(FAMILY[:3] if args.quick else FAMILY[:6])
    print("\n| case | states | max Δduration [s] | max Δdistance [rad] | Ruckig peak − D+ [rad] "
          "| Ruckig [µs/state] | D+ [µs/state] |\n|---|---|---|---|---|---|---|")
    out["ruckig"] = ruckig_table(500 if args.quick else 5000)
    print("\n| case | states | klimits width [rad/s³] | ours | klimits wider | klimits ⊇ ours "
          "| klimits: accepted / violating / worst [rad] | ours | klimits [µs/call] "
          "| ours [µs/call] |\n|---|---|---|---|---|---|---|---|---|---|")
    out["klimits"] = klimits_table(50 if args.quick else 200, 0.5 if args.quick else 2.0)
    print("\n| scenario | variant | q | q̇ | q̈ | jerk | max jerk/limit | infeasible steps "
          "| fallback steps | RMS error [rad] | setup [s] | step mean [ms] | step max [ms] |"
          "\n|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    out["demo"] = demo_table()
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=2)


if __name__ == "__main__":
    main()
