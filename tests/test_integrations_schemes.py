"""Both integration schemes in closed loop: random admissible inputs never leave set nor limits.

Robots of 1-4 adversarial joints (tests/strategies.py ``wild_joint_limits``: ranges 1e-4…10,
offsets up to 1e3, speeds 1e-3…10, accelerations 1e-1…1e3, periods 1 ms…200 ms), each joint
with the sampled polygon of its scheme, stepped by inputs drawn from the robot's one-step box
(:class:`StepBounds`, the ends favoured). The acceleration scheme takes ``u`` from
``acceleration_box`` and checks the position *between* samples with the exact peak
(tests/test_certify_reference.py); the velocity scheme takes ``v⁺`` from ``velocity_box`` and
integrates ``q⁺ = q + T v⁺`` as pink and mink do (affine between samples: the samples decide).
Every state must stay in the certified set (``StepBounds.inside``, the one predicate).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from tests.strategies import wild_joint_limits, wild_periods
from tests.test_certify_reference import max_position, min_position
from viability.certify import StepBounds, sampled_polygon
from viability.errors import SetError
from viability.io import robot_constraints
from viability.limits import RobotLimits

STEPS = 300


def _start(sets: list, rng: np.random.Generator) -> np.ndarray:
    """A stacked state inside every polygon: random convex weights of its vertices."""
    pts = [rng.dirichlet(np.full(len(s.vertices), 0.5)) @ s.vertices for s in sets]
    return np.r_[[p[0] for p in pts], [p[1] for p in pts]]


def _robot(joints: list, h: int, T: float, scheme: str) -> tuple[RobotLimits, StepBounds, list]:
    lim = RobotLimits.from_joints(joints)
    try:
        sets = [sampled_polygon(j, h, T, integration=scheme) for j in joints]
    except SetError:  # no polygon of the family fits (e.g. a T far too long for the range)
        assume(False)
    return lim, StepBounds(sets, lim, T, integration=scheme), sets


def _draw(lo: np.ndarray, hi: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    r = rng.uniform(0, 1, lo.shape) ** rng.choice([0.2, 1.0, 5.0], lo.shape)
    r = np.where(rng.uniform(size=lo.shape) < 0.5, r, 1.0 - r)
    return np.asarray(np.clip(lo + r * (hi - lo), lo, hi))


def robots(test: Callable[..., None]) -> Callable[..., None]:
    """Hypothesis over random robots: 1-4 wild joints, a period, h, a seed for the inputs."""
    drawn = given(joints=st.lists(wild_joint_limits(), min_size=1, max_size=4),
                  T=wild_periods, h=st.integers(2, 8), seed=st.integers(0, 2**32 - 1))(test)
    return settings(max_examples=30, deadline=None,
                    suppress_health_check=[HealthCheck.filter_too_much])(drawn)


def _loop_start(joints: list, T: float, h: int, scheme: str, seed: int
                ) -> tuple[RobotLimits, StepBounds, np.random.Generator, np.ndarray]:
    lim, sb, sets = _robot(joints, h, T, scheme)
    rng = np.random.default_rng(seed)
    x = _start(sets, rng)
    assert sb.inside(x).all()
    return lim, sb, rng, x


def _ulps(x: np.ndarray) -> np.ndarray:
    return 8.0 * np.spacing(np.abs(x))


@pytest.mark.slow  # 30 robots x 300 steps; the velocity scheme's loop stays fast
@robots
def test_acceleration_scheme_closed_loop_stays_in_the_set_and_between_samples_in_limits(
        joints: list, T: float, h: int, seed: int) -> None:
    lim, sb, rng, x = _loop_start(joints, T, h, "acceleration", seed)
    n = lim.n
    q_tol = _ulps(np.maximum(np.abs(lim.q_min), np.abs(lim.q_max)))
    for _ in range(STEPS):
        lo, hi = sb.acceleration_box(x)
        assert np.all(lo <= hi), "empty box inside the set"
        u = _draw(lo, hi, rng)
        q, v = x[:n], x[n:]
        assert np.all((u >= lim.a_min) & (u <= lim.a_max))
        assert np.all(max_position(q, v, u, T) <= lim.q_max + q_tol)
        assert np.all(min_position(q, v, u, T) >= lim.q_min - q_tol)
        x = np.r_[q + T * v + 0.5 * T**2 * u, v + T * u]
        assert np.all((x[n:] >= lim.v_min) & (x[n:] <= lim.v_max))
        assert sb.inside(x).all()


@robots
def test_velocity_scheme_closed_loop_of_next_velocities_stays_in_the_set_and_the_limits(
        joints: list, T: float, h: int, seed: int) -> None:
    lim, sb, rng, x = _loop_start(joints, T, h, "velocity", seed)
    n = lim.n
    a_tol = _ulps(np.maximum(-lim.v_min, lim.v_max)) / T + 1e-12 * np.abs(lim.a_min)
    for _ in range(STEPS):
        lo, hi = sb.velocity_box(x)
        assert np.all(lo <= hi), "empty box inside the set"
        v_next = _draw(lo, hi, rng)  # the QP's step variable, Δq = T v⁺
        q, v = x[:n], x[n:]
        u = (v_next - v) / T  # the acceleration the step implies
        assert np.all((u >= lim.a_min - a_tol) & (u <= lim.a_max + a_tol))
        x = np.r_[q + T * v_next, v_next]
        assert np.all((x[:n] >= lim.q_min) & (x[:n] <= lim.q_max))  # affine between samples
        assert np.all((x[n:] >= lim.v_min) & (x[n:] <= lim.v_max))
        assert sb.inside(x).all()


def test_a_set_certified_for_one_scheme_is_not_always_viable_for_the_other() -> None:
    """The schemes differ: the witness of each certificate is its own (reduced-speed joint)."""
    from viability.certify import certify_polygon
    from viability.limits import JointLimits

    lim = JointLimits.symmetric(1.0, 0.05, 20.0)
    vel = sampled_polygon(lim, 4, 0.008, integration="velocity")
    acc = certify_polygon(vel, lim, 0.008, integration="acceleration")
    assert certify_polygon(vel, lim, 0.008, integration="velocity").viable
    assert not acc.viable and acc.witness is not None and acc.integration == "acceleration"


@pytest.mark.parametrize("scheme", ["acceleration", "velocity"])
def test_robot_constraints_certify_every_joint_for_the_scheme_asked(scheme: str) -> None:
    from viability.io import example_path

    rc = robot_constraints(example_path("ur10"), example_path("ur10", "limits"), sides=4,
                           period=0.008, integration=scheme)
    assert rc.certified and rc.integration == scheme
    assert {j.certificate.integration for j in rc.joints} == {scheme}
    assert rc.select(["elbow_joint"]).integration == scheme
    assert robot_constraints(example_path("ur10"), example_path("ur10", "limits"),
                             period=None).integration is None


def test_robot_constraints_name_a_bad_integration() -> None:
    from viability.io import example_path

    with pytest.raises(SetError) as e:
        robot_constraints(example_path("ur10"), example_path("ur10", "limits"),
                          integration="euler")
    assert str(e.value) == "integration must be one of acceleration, velocity, got 'euler'"
