"""The compiled numpy path of BatchStepBounds against its array-API numpy path, bit for bit.

On the random robots of :mod:`tests.batch_cases` (both schemes, several periods, 2 to 50
sides), 10⁵ states in all — inside the sets, on their boundary, outside, far outside, with
NaN and infinite entries — and actions with NaN and infinite entries: every box end, every
``inside`` verdict, every braking input and every projection (``safe``, ``moved``,
``braked``) has the raw bits of the array-API path (``VIABILITY_CORE=python``), NaN included;
for one table and for per-environment tables, with the shapes that broadcast.
"""

from __future__ import annotations

import numpy as np
import pytest

import viability._compiled as core
from tests.batch_cases import CASES, draw_states, robots, same_bits
from viability.certify import StepBounds, sampled_polygon
from viability.certify.batch import BatchStepBounds
from viability.limits import JointLimits, RobotLimits
from viability.paper import ur10_limits

pytest.importorskip("numba")

STATES = 25_000  # per robot: 10⁵ in all
SLOW = 1_500  # per robot, for the braking law and the projections (some search outside)


def _pair(monkeypatch: pytest.MonkeyPatch, bounds: StepBounds | list[StepBounds]
          ) -> tuple[BatchStepBounds, BatchStepBounds]:
    """The compiled filter and the array-API one of the same bounds."""
    monkeypatch.setenv(core.ENV, "compiled")
    fast = BatchStepBounds.from_bounds(bounds)
    monkeypatch.setenv(core.ENV, "python")
    ref = BatchStepBounds.from_bounds(bounds)
    assert fast.compiled and not ref.compiled
    return fast, ref


def _spoil(rng: np.random.Generator, X: np.ndarray, share: float = 0.02) -> np.ndarray:
    """``X`` with a share of its entries NaN, +inf or -inf."""
    X = X.copy()
    hit = rng.random(X.shape) < share
    X[hit] = rng.choice([np.nan, np.inf, -np.inf, -np.nan], size=int(hit.sum()))
    return X


def _same(a: object, b: object) -> bool:
    if isinstance(a, tuple):
        assert isinstance(b, tuple)
        return all(same_bits(x, y) for x, y in zip(a, b, strict=True))
    return same_bits(a, b)


@pytest.mark.parametrize("k", range(len(CASES)))
def test_boxes_inside_and_braking_have_the_array_api_bits(k: int,
                                                         monkeypatch: pytest.MonkeyPatch
                                                         ) -> None:
    robot = robots()[k]
    fast, ref = _pair(monkeypatch, robot.bounds)
    rng = np.random.default_rng(300 + k)
    X = _spoil(rng, draw_states(rng, robot, STATES))
    methods = ["acceleration_box", "velocity_box", "inside"]
    if robot.bounds.integration == "velocity":
        methods.append("position_delta_box")
    for name in methods:
        assert _same(getattr(fast, name)(X), getattr(ref, name)(X)), name
    lo, hi = fast.acceleration_box(X)
    assert (lo > hi).any() and np.isnan(lo).any() and fast.inside(X).any()
    few = X[:SLOW]
    assert _same(fast.braking(few), ref.braking(few))
    # a batch of other shapes: one state, a grid of states, none
    for shape in ((), (5, 7), (0,)):
        Y = X[:int(np.prod(shape))].reshape(*shape, X.shape[-1])
        assert _same(fast.acceleration_box(Y), ref.acceleration_box(Y))
        assert _same(fast.inside(Y), ref.inside(Y))


@pytest.mark.parametrize("k", range(len(CASES)))
def test_projections_have_the_array_api_bits(k: int, monkeypatch: pytest.MonkeyPatch) -> None:
    robot = robots()[k]
    sb = robot.bounds
    fast, ref = _pair(monkeypatch, sb)
    rng = np.random.default_rng(400 + k)
    X = _spoil(rng, draw_states(rng, robot, SLOW), 0.01)
    a = sb.limits.a_max - sb.limits.a_min
    U = _spoil(rng, rng.uniform(-1.5, 1.5, size=(SLOW, 3)) * a, 0.03)
    methods = [("project_acceleration", U)]
    if sb.integration == "velocity":
        W = X[:, 3:] + sb.period * U
        methods += [("project_velocity", W), ("project_position_delta", sb.period * W)]
    for name, A in methods:
        got, want = getattr(fast, name)(X, A), getattr(ref, name)(X, A)
        assert _same(got, want), name
        assert got[2].any() and not got[2].all() and np.isinf(got[1]).any()
        # one action for every robot, and a single robot
        assert _same(getattr(fast, name)(X, A[0]), getattr(ref, name)(X, A[0]))
        assert _same(getattr(fast, name)(X[3], A[3]), getattr(ref, name)(X[3], A[3]))


def _environments(rng: np.random.Generator, scheme: str) -> list[StepBounds]:
    T, base, envs = 0.008, ur10_limits(), []
    for _ in range(4):  # domain randomisation: scaled limits, other sides
        sv, sa = rng.uniform(0.3, 1.0, size=2)
        lim = RobotLimits.from_joints([JointLimits(
            q_min=j.q_min, q_max=j.q_max, v_min=sv * j.v_min, v_max=sv * j.v_max,
            a_min=sa * j.a_min, a_max=sa * j.a_max) for j in base])
        h = int(rng.integers(2, 9))
        envs.append(StepBounds([sampled_polygon(j, h, T, integration=scheme) for j in lim],
                               lim, T, integration=scheme))
    return envs


@pytest.mark.parametrize("scheme", ["acceleration", "velocity"])
def test_per_environment_tables_have_the_array_api_bits(scheme: str,
                                                        monkeypatch: pytest.MonkeyPatch
                                                        ) -> None:
    rng = np.random.default_rng(500 if scheme == "acceleration" else 501)
    envs = _environments(rng, scheme)
    fast, ref = _pair(monkeypatch, envs)
    lim = envs[0].limits
    span_q, span_v = lim.q_max - lim.q_min, lim.v_max - lim.v_min
    X = np.c_[rng.uniform(lim.q_min - 0.2 * span_q, lim.q_max + 0.2 * span_q, (2000, 4, 6)),
              rng.uniform(-0.7, 0.7, (2000, 4, 6)) * span_v]
    X[::50, :, 6] *= 1e9  # far
    X = _spoil(rng, X, 0.005)
    U = _spoil(rng, rng.uniform(-1.5, 1.5, (2000, 4, 6)) * lim.a_max, 0.01)
    for Y in (X, X[:, :1], X[0, 0], X[:40, 2:3]):  # (..., E, 2n) and shapes broadcasting to it
        for name in ("acceleration_box", "velocity_box", "inside"):
            assert _same(getattr(fast, name)(Y), getattr(ref, name)(Y)), (name, Y.shape)
    few, Uf = X[:300], U[:300]
    assert _same(fast.braking(few), ref.braking(few))
    assert _same(fast.project_acceleration(few, Uf), ref.project_acceleration(few, Uf))
    assert _same(fast.project_acceleration(few, Uf[0, 0]), ref.project_acceleration(few, Uf[0, 0]))
    assert _same(fast.project_velocity(few[:, :1], Uf), ref.project_velocity(few[:, :1], Uf))
    assert fast.inside(X).any() and not fast.inside(X).all()
    if scheme == "velocity":
        assert _same(fast.position_delta_box(X), ref.position_delta_box(X))
        assert _same(fast.project_position_delta(few, 0.008 * Uf),
                     ref.project_position_delta(few, 0.008 * Uf))


def test_an_action_broadcasting_beyond_the_states_takes_the_array_api_path(
        monkeypatch: pytest.MonkeyPatch) -> None:
    robot = robots()[0]
    fast, ref = _pair(monkeypatch, robot.bounds)
    rng = np.random.default_rng(9)
    X = draw_states(rng, robot, 20)
    U = rng.uniform(-3.0, 3.0, (5, 20, 3))
    got = fast.project_acceleration(X, U)
    assert got[0].shape == (5, 20, 3) and _same(got, ref.project_acceleration(X, U))


def test_the_switch_chooses_the_path(monkeypatch: pytest.MonkeyPatch) -> None:
    sb = robots()[0].bounds
    monkeypatch.setenv(core.ENV, "auto")
    assert BatchStepBounds.from_bounds(sb).compiled
    monkeypatch.setenv(core.ENV, "python")
    assert not BatchStepBounds.from_bounds(sb).compiled
