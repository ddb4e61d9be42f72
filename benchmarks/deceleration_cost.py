"""What the convex inner approximation of a deceleration limit costs: area, and tracking.

Run: ``python benchmarks/deceleration_cost.py [--json FILE]``.

ros2_control bounds ``|q̈|`` by ``a`` while speeding up and by ``d`` while slowing down; the sets
use ``min(a, d)`` both ways (:func:`viability.limits.with_deceleration`).

* **Area** (``d > a``: braking lost). The maximal viable set (paper Eq. 7) with braking
  ``min(a, d)`` against the one the limits allow, braking ``d``: the exact areas of
  :class:`viability.sets.MaximalSet`, checked against the closed form
  ``A(b) = 2 (L v* − v*³ / (6 b))``, ``v* = min(v, sqrt(2 b L))``, and the continuous
  braking-chain polygons (:func:`viability.certify.chain_polygon`, ``h = 10``) with the same
  decelerations. Whole sets, and the quarter ``[q_mean, q_max] × [0, v_max]`` (the paper's
  Tables 1–2) where the braking room lies. For ``d < a`` both sets brake with ``d``: ratio 1.
* **Tracking** (``d < a``: speeding up lost). From rest ``Δ = 0.5 rad`` below ``q_max``, the
  one-step recipe (:func:`viability.certify.safe_input`, a wish of ``+10 a``, the sampled
  polygon of ``h = 10`` at ``T = 2 ms`` built on the conservative limits) drives the joint to
  its limit; the time to come within 1 mrad of it, against the analytic time-optimal profile
  allowed ``a`` up and ``d`` down that stops at ``q_max``, and the one allowed ``d`` both ways;
  for scale, the recipe and the optimum of the joint without a deceleration limit (``±a``).

Joints: the packaged UR10 (accelerations of ``ur10_joint_limits.yaml``) and, when
``example-robot-data`` is installed, the Franka Panda (datasheet accelerations).
"""

from __future__ import annotations

import argparse
import json
import math
from typing import Any

import numpy as np

from viability.certify import safe_input, sampled_polygon
from viability.certify.sampled import chain_polygon
from viability.io import example_path, robot_constraints
from viability.lab.bench.machine import machine_info
from viability.limits import JointLimits, with_deceleration
from viability.sets import MaximalSet

RATIOS = (0.5, 2.0, 4.0)
TRACK_RATIOS = (0.5, 0.25)
SIDES, PERIOD, DELTA, REACHED = 10, 0.002, 0.5, 1e-3


def closed_form_area(L: float, v: float, b: float) -> float:
    """Area of Eq. 7's set of a symmetric joint braking at ``b`` [rad²/s]."""
    vt = min(v, math.sqrt(2 * b * L))
    return 2 * (L * vt - vt**3 / (6 * b))


def with_accel(lim: JointLimits, b: float) -> JointLimits:
    """``lim`` with ``±b`` as its acceleration limits."""
    return JointLimits(lim.q_min, lim.q_max, lim.v_min, lim.v_max, -b, b, name=lim.name)


def area_row(lim: JointLimits, ratio: float) -> dict[str, float]:
    """Area ratios of the set the library builds to the one the limits allow."""
    a = lim.a_max
    d = ratio * a
    kept = with_deceleration(lim, d)  # brakes with min(a, d)
    full = with_accel(lim, d)  # brakes with d (the limits' maximal set)
    m_kept, m_full = MaximalSet(kept), MaximalSet(full)
    closed = closed_form_area(lim.q_range, lim.v_max, kept.a_max) / closed_form_area(
        lim.q_range, lim.v_max, d)
    b = kept.a_max
    p_kept = chain_polygon(full, SIDES, b, b).area
    p_full = chain_polygon(full, SIDES, d, d).area
    return {"ratio": ratio, "maximal": m_kept.area / m_full.area, "closed_form": closed,
            "quarter": m_kept.quarter_area / m_full.quarter_area, "polygon": p_kept / p_full}


def bang_bang_time(delta: float, v: float, up: float, down: float, short: float) -> float:
    """Time [s] to come within ``short`` of a stop ``delta`` away, time-optimally from rest."""
    vp = min(v, math.sqrt(2 * delta * up * down / (up + down)))
    d_up, d_down = vp**2 / (2 * up), vp**2 / (2 * down)
    cruise = delta - d_up - d_down
    t_stop = vp / up + cruise / vp + vp / down
    # the last `short` of the braking arc: v(s) = sqrt(2 down s) from the stop
    return t_stop - math.sqrt(2 * short / down)


def recipe_time(lim: JointLimits, steps: int = 20_000) -> float:
    """Time [s] the one-step recipe takes from rest to within REACHED of q_max."""
    poly = sampled_polygon(lim, SIDES, PERIOD)
    q, v = lim.q_max - DELTA, 0.0
    wish = 10 * lim.a_max
    for k in range(steps):
        if q >= lim.q_max - REACHED:
            return k * PERIOD
        u = float(safe_input(poly, lim, np.array([q, v]), PERIOD, wish))
        q, v = q + PERIOD * v + 0.5 * PERIOD**2 * u, v + PERIOD * u
    return math.inf


def track_row(lim: JointLimits, ratio: float) -> dict[str, float]:
    """Recipe time with the conservative bounds against the two analytic optima."""
    a = lim.a_max
    d = ratio * a
    t_ad = bang_bang_time(DELTA, lim.v_max, a, d, REACHED)
    t_dd = bang_bang_time(DELTA, lim.v_max, d, d, REACHED)
    t_rec = recipe_time(with_deceleration(lim, d))
    return {"ratio": ratio, "reference_a_up_d_down_s": t_ad, "optimum_d_both_s": t_dd,
            "recipe_s": t_rec, "recipe_over_reference": t_rec / t_ad,
            "recipe_a_both_s": recipe_time(lim),
            "optimum_a_both_s": bang_bang_time(DELTA, lim.v_max, a, a, REACHED)}


def _joints(robot: Any) -> list[JointLimits]:
    """The joints of a :class:`~viability.limits.RobotLimits`."""
    return [robot.joint(i) for i in range(robot.n)]


def joints() -> dict[str, list[JointLimits]]:
    """The arms: UR10 (packaged) and the Panda when example-robot-data is installed."""
    ur10 = robot_constraints(example_path(), example_path("ur10", "limits"), sides=SIDES)
    out = {"ur10": _joints(ur10.limits)}
    try:
        from viability.lab.demos.ik import panda_constraints

        out["panda"] = _joints(panda_constraints("acceleration", SIDES).limits)
    except (ModuleNotFoundError, FileNotFoundError):
        pass
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the UR10 only")
    ap.add_argument("--json", type=str, default="", help="write the figures to this file")
    args = ap.parse_args()
    res: dict[str, Any] = {"machine": machine_info(), "sides": SIDES, "period": PERIOD,
                           "arms": {}}
    arms = joints()
    if args.quick:
        arms = {"ur10": arms["ur10"]}
    for arm, lims in arms.items():
        rows = res["arms"][arm] = []
        for lim in lims:
            print(f"{arm} {lim.name}: range {lim.q_range:.4g} rad, v {lim.v_max:.4g} rad/s, "
                  f"a {lim.a_max:.4g} rad/s^2")
            rows.append({"joint": lim.name, "q_range": lim.q_range, "v_max": lim.v_max,
                         "a": lim.a_max, "area": [area_row(lim, r) for r in RATIOS],
                         "tracking": [track_row(lim, r) for r in TRACK_RATIOS]})
            for r in rows[-1]["area"]:
                print(f"{arm} {lim.name} d={r['ratio']:g}a: maximal {r['maximal']:.4f} "
                      f"(closed form {r['closed_form']:.4f}), quarter {r['quarter']:.4f}, "
                      f"polygon h={SIDES} {r['polygon']:.4f}")
            for t in rows[-1]["tracking"]:
                print(f"{arm} {lim.name} d={t['ratio']:g}a: recipe {t['recipe_s']:.3f} s, "
                      f"a-up/d-down {t['reference_a_up_d_down_s']:.3f} s, d both ways "
                      f"{t['optimum_d_both_s']:.3f} s (without d: recipe "
                      f"{t['recipe_a_both_s']:.3f} s, optimum {t['optimum_a_both_s']:.3f} s)")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(res, f, indent=1)


if __name__ == "__main__":
    main()
