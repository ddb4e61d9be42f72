"""Closed loop: the braking law and random admissible accelerations never leave the set.

Each run starts from seeded random states inside the set and steps the exact sampled joint
``x⁺ = (q + T q̇ + T²/2 u, q̇ + T u)``; the position between samples is checked with the exact
peak of each period (tests/test_certify_reference.py), not with the library's closed form.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from tests.test_certify_reference import max_position, min_position
from viability.certify import admissible_interval, braking_acceleration
from viability.certify import sampled_polygon as sp
from viability.certify.maximal import sampled_peak
from viability.errors import SetError
from viability.limits import JointLimits
from viability.paper import ur10_joint1
from viability.sets import ConvexPolygon, MaximalSet

STEPS = 10_000
N_STATES = 16

CASES: dict[str, tuple[JointLimits, int, float]] = {
    "reduced_speed_8ms": (JointLimits.symmetric(1.0, 0.05, 20.0), 6, 0.008),
    "ur10_joint1_8ms": (ur10_joint1(), 4, 0.008),
    "asymmetric_50ms": (JointLimits(q_min=-0.5, q_max=1.2, v_min=-0.3, v_max=1.5,
                                    a_min=-8.0, a_max=3.0), 8, 0.05),
    "short_range_200ms": (JointLimits(q_min=0.0, q_max=0.05, v_min=-2.0, v_max=1.0,
                                      a_min=-5.0, a_max=6.0), 5, 0.2),
}

Law = Callable[[np.ndarray, np.random.Generator], np.ndarray]


def run(lim: JointLimits, T: float, x: np.ndarray, law: Law, inside: Callable[[np.ndarray],
        np.ndarray], steps: int, seed: int) -> dict[str, float]:
    """Step the joint; return the worst violations seen (all must be <= 0)."""
    rng = np.random.default_rng(seed)
    worst = {"set": -np.inf, "q_max": -np.inf, "q_min": -np.inf, "u": -np.inf, "v": -np.inf}
    for _ in range(steps):
        u = law(x, rng)
        q, v = x[:, 0], x[:, 1]
        worst["q_max"] = max(worst["q_max"], float(np.max(max_position(q, v, u, T) - lim.q_max)))
        worst["q_min"] = max(worst["q_min"], float(np.max(lim.q_min - min_position(q, v, u, T))))
        worst["u"] = max(worst["u"], float(np.max(np.maximum(u - lim.a_max, lim.a_min - u))))
        x = np.stack([q + T * v + 0.5 * T**2 * u, v + T * u], axis=1)
        worst["v"] = max(worst["v"], float(np.max(np.maximum(x[:, 1] - lim.v_max,
                                                             lim.v_min - x[:, 1]))))
        worst["set"] = max(worst["set"], float(np.max(inside(x))))
    return worst


def interior_states(poly: ConvexPolygon, seed: int) -> np.ndarray:
    w = np.random.default_rng(seed).dirichlet(np.full(len(poly.vertices), 0.3), size=N_STATES)
    return np.asarray(w @ poly.vertices)


def random_admissible(set_: ConvexPolygon | MaximalSet, lim: JointLimits, T: float) -> Law:
    def law(x: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        lo, hi = admissible_interval(set_, lim, x, T)
        assert np.all(lo <= hi + 1e-9 * (lim.a_max - lim.a_min)), "empty interval in the set"
        r = rng.uniform(0, 1, size=lo.shape) ** rng.choice([0.2, 1.0, 5.0])  # favour the ends
        return np.asarray(np.where(lo <= hi, lo + r * (hi - lo), 0.5 * (lo + hi)))
    return law


def braking(set_: ConvexPolygon | MaximalSet, lim: JointLimits, T: float) -> Law:
    return lambda x, rng: braking_acceleration(set_, lim, x, T)


def tolerance(lim: JointLimits) -> float:
    return 1e-9 * (1 + lim.q_range + lim.v_max - lim.v_min)


@pytest.mark.parametrize("case", [pytest.param(c, marks=pytest.mark.slow)  # the long ones
                                  if c == "reduced_speed_8ms" else c for c in CASES])
@pytest.mark.parametrize("law", ["braking", "random"])
def test_sampled_polygon_closed_loop_never_leaves_the_set_nor_the_limits(case: str,
                                                                         law: str) -> None:
    lim, h, T = CASES[case]
    poly = sp(lim, h, T)
    make = braking if law == "braking" else random_admissible
    # The 10^4-step runs on the hardest case, shorter ones elsewhere (test budget).
    steps = STEPS if case == "reduced_speed_8ms" else 1_500
    seed = sum(map(ord, case + law))
    worst = run(lim, T, interior_states(poly, seed), make(poly, lim, T), poly.margin, steps,
                seed)
    tol = tolerance(lim)
    assert all(val <= tol for val in worst.values()), worst


def test_braking_law_brings_the_joint_to_rest() -> None:
    lim, h, T = CASES["asymmetric_50ms"]
    poly = sp(lim, h, T)
    x = poly.vertices.copy()
    for _ in range(200):
        u = braking_acceleration(poly, lim, x, T)
        x = np.stack([x[:, 0] + T * x[:, 1] + 0.5 * T**2 * u, x[:, 1] + T * u], axis=1)
    assert np.all(np.abs(x[:, 1]) < 1e-12)


@pytest.mark.parametrize("law", ["braking", "random"])
def test_discrete_maximal_set_closed_loop_never_leaves_it(law: str) -> None:
    lim = JointLimits(q_min=-1.0, q_max=2.0, v_min=-0.1, v_max=0.3, a_min=-30.0, a_max=5.0)
    T = 0.008  # a T = 0.24 > |v_min| = 0.1: V_T is strictly smaller than Eq. 7
    m = MaximalSet(lim)

    def outside(x: np.ndarray) -> np.ndarray:
        up = sampled_peak(x[:, 0], x[:, 1], 30.0, 0.1, T) - lim.q_max
        down = lim.q_min + sampled_peak(-x[:, 0], -x[:, 1], 5.0, 0.3, T)
        return np.asarray(np.maximum(up, down))

    rng = np.random.default_rng(7)
    box = np.stack([rng.uniform(lim.q_min, lim.q_max, 4000),
                    rng.uniform(lim.v_min, lim.v_max, 4000)], axis=1)
    near = box[:, 0] > 1.99  # half the states start next to q_max, where V_T matters
    x0 = np.vstack([box[outside(box) <= 0][:8], box[near & (outside(box) <= 0)][:8]])
    assert len(x0) == 16
    make = braking if law == "braking" else random_admissible
    worst = run(lim, T, x0, make(m, lim, T), outside, 800, 11)
    assert all(val <= tolerance(lim) for val in worst.values()), worst


def test_braking_law_outside_the_set_recovers_within_the_acceleration_limits() -> None:
    lim = JointLimits.symmetric(1.0, 0.5, 2.0)
    poly = sp(lim, 4, 0.01)
    far = np.array([[0.99, 0.5], [2.0, 3.0], [-5.0, -9.0]])
    u = braking_acceleration(poly, lim, far, 0.01)
    assert u.shape == (3,)
    assert np.all((u >= lim.a_min) & (u <= lim.a_max))
    with pytest.raises(SetError, match=r"^x must hold finite numbers \(q, qd\), got nan at "
                                       r"index \(1, 1\)$"):  # a NaN state is a caller's error
        braking_acceleration(poly, lim, np.vstack([far[:1], [0.0, np.nan]]), 0.01)
    assert u[0] == lim.a_min and u[1] == lim.a_min and u[2] == lim.a_max  # brake hardest
