"""BatchStepBounds on numpy: bit for bit StepBounds on every robot, one env or many.

10⁵ random states in all (4 robots of 3 random joints, ``h`` 2…50, periods 1 ms…1 s, both
schemes; a third of the joints inside, a third on the boundary, a third outside) for the
boxes and ``inside``; fewer for the braking law and the projections (whose
least-violation search, run per state by the reference, is the slow part): 400 of them.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.batch_cases import CASES, draw_states, robots, same_bits
from viability.certify import StepBounds, sampled_polygon
from viability.certify.batch import BatchStepBounds
from viability.errors import SetError
from viability.limits import JointLimits, RobotLimits
from viability.paper import ur10_limits

STATES = 25_000  # per robot
SLOW = 100  # per robot, for the braking law and the projections


def _stack(rows: list) -> list[np.ndarray]:
    return [np.stack(col) for col in zip(*rows, strict=True)]


@pytest.mark.parametrize("k", range(len(CASES)))
def test_boxes_and_inside_are_bit_for_bit_those_of_step_bounds(k: int) -> None:
    robot = robots()[k]
    sb = robot.bounds
    X = draw_states(np.random.default_rng(k), robot, STATES)
    bb = BatchStepBounds.from_bounds(sb)
    lo, hi = bb.acceleration_box(X)
    vlo, vhi = bb.velocity_box(X)
    ins = bb.inside(X)
    ref_lo, ref_hi = _stack([sb.acceleration_box(x) for x in X])
    ref_vlo, ref_vhi = _stack([sb.velocity_box(x) for x in X])
    ref_in = np.stack([sb.inside(x) for x in X])
    assert same_bits(lo, ref_lo) and same_bits(hi, ref_hi)
    assert same_bits(vlo, ref_vlo) and same_bits(vhi, ref_vhi)
    assert same_bits(ins, ref_in)
    # the draw covers all three kinds: inside, and outside with an empty box
    assert 0.2 < ins.mean() < 0.8 and (lo > hi).any() and ins.shape == (STATES, 3)


@pytest.mark.parametrize("k", range(len(CASES)))
def test_braking_and_projections_are_bit_for_bit_those_of_step_bounds(k: int) -> None:
    robot = robots()[k]
    sb = robot.bounds
    rng = np.random.default_rng(100 + k)
    X = draw_states(rng, robot, SLOW)
    a = sb.limits.a_max - sb.limits.a_min
    U = rng.uniform(-1.5, 1.5, size=(SLOW, 3)) * a
    bb = BatchStepBounds.from_bounds(sb)
    brake = bb.braking(X)
    assert same_bits(brake, np.stack([sb.braking(x) for x in X]))
    methods = [("project_acceleration", U)]
    if sb.integration == "velocity":
        methods.append(("project_velocity", X[:, 3:] + sb.period * U))
    for name, W in methods:
        out, moved, braked = getattr(bb, name)(X, W)
        ref = [getattr(sb, name)(x, w) for x, w in zip(X, W, strict=True)]
        assert same_bits(out, np.stack([r[0] for r in ref]))
        assert same_bits(moved, np.array([r[1] for r in ref]))
        assert same_bits(braked, np.stack([r[2] for r in ref]))
        assert braked.any() and not braked.all()


def test_per_environment_limits_give_each_environment_its_own_robot() -> None:
    rng = np.random.default_rng(7)
    T = 0.008
    base = ur10_limits()
    envs = []
    for _ in range(5):  # domain randomisation: scaled limits, other sides
        sv, sa = rng.uniform(0.3, 1.0, size=2)
        lim = RobotLimits.from_joints([JointLimits(
            q_min=j.q_min, q_max=j.q_max, v_min=sv * j.v_min, v_max=sv * j.v_max,
            a_min=sa * j.a_min, a_max=sa * j.a_max) for j in base])
        h = int(rng.integers(2, 9))
        envs.append(StepBounds([sampled_polygon(j, h, T, integration="velocity") for j in lim],
                               lim, T, integration="velocity"))
    bb = BatchStepBounds.from_bounds(envs)
    assert bb.envs == 5
    X = np.stack([np.r_[rng.uniform(e.limits.q_min, e.limits.q_max),
                        rng.uniform(e.limits.v_min, e.limits.v_max) * 1.2]
                  for e in envs for _ in range(40)]).reshape(40, 5, 12, order="F")
    X = X.reshape(5, 40, 12).transpose(1, 0, 2)  # (40, 5, 12): 40 steps of 5 environments
    lo, hi = bb.acceleration_box(X)
    d_lo, d_hi = bb.position_delta_box(X)
    ins = bb.inside(X)
    assert lo.shape == (40, 5, 6)
    for e, sb in enumerate(envs):
        for s in range(40):
            rlo, rhi = sb.acceleration_box(X[s, e])
            assert same_bits(lo[s, e], rlo) and same_bits(hi[s, e], rhi)
            vlo, vhi = sb.velocity_box(X[s, e])
            assert same_bits(d_lo[s, e], T * vlo) and same_bits(d_hi[s, e], T * vhi)
            assert same_bits(ins[s, e], sb.inside(X[s, e]))
    assert not ins.all() and ins.any()


def test_position_delta_projection_is_the_velocity_one_times_the_period() -> None:
    lim, T = ur10_limits(), 0.008
    bb = BatchStepBounds([sampled_polygon(j, 4, T, integration="velocity") for j in lim], lim,
                         T, integration="velocity")
    rng = np.random.default_rng(3)
    X = np.c_[rng.uniform(lim.q_min, lim.q_max, (200, 6)),
              rng.uniform(lim.v_min, lim.v_max, (200, 6)) * 1.3]
    dq = rng.uniform(-0.05, 0.05, (200, 6))
    out, moved, braked = bb.project_position_delta(X, dq)
    lo, hi = bb.position_delta_box(X)
    ok = ~braked
    assert ok.any() and braked.any()
    assert same_bits(out[ok], np.minimum(np.maximum(dq, lo), hi)[ok])
    stop = T * (X[:, 6:] + T * bb.braking(X))
    assert same_bits(out[braked], stop[braked])
    assert same_bits(moved, np.max(np.abs(out - dq), axis=-1))


def test_a_non_finite_action_gets_the_braking_input_and_moved_is_inf() -> None:
    lim, T = ur10_limits(), 0.008
    bb = BatchStepBounds([sampled_polygon(j, 4, T) for j in lim], lim, T)
    X = np.zeros((3, 12))
    X[:, 6] = 0.5
    U = np.zeros((3, 6))
    U[1, 0], U[2, 3] = np.nan, np.inf
    out, moved, braked = bb.project_acceleration(X, U)
    brake = bb.braking(X)
    assert out[1, 0] == brake[1, 0] < 0 and out[2, 3] == brake[2, 3] == 0.0
    assert moved.tolist() == [0.0, np.inf, np.inf]
    assert same_bits(out[0], bb.bounds[0].project_acceleration(X[0], U[0])[0])
    assert not braked.any()


def test_a_non_finite_state_gives_an_empty_box_and_is_not_inside() -> None:
    lim, T = ur10_limits(), 0.008
    bb = BatchStepBounds([sampled_polygon(j, 4, T) for j in lim], lim, T)
    X = np.zeros((2, 12))
    X[1, 2] = np.nan
    lo, hi = bb.acceleration_box(X)
    assert not (lo[1, 2] <= hi[1, 2]) and (lo[0] <= hi[0]).all()
    assert bb.inside(X).tolist() == [[True] * 6, [True, True, False, True, True, True]]
    with pytest.raises(SetError, match="must hold finite numbers"):
        StepBounds(bb.bounds[0].sets, lim, T).acceleration_box(X[1])  # the single robot checks
