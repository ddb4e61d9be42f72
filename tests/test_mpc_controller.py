"""The receding-horizon controller: statuses, faults, fallbacks, recovery, long runs."""

from __future__ import annotations

import pickle
from collections.abc import Mapping
from typing import Any

import numpy as np
import pytest

from viability.certify import StepBounds, braking_acceleration, inside, sampled_polygon
from viability.errors import LimitsError, SetError, SolverError
from viability.lab.campaign import FaultyBackend, excursion
from viability.lab.paper import LineReference
from viability.limits import RobotLimits
from viability.mpc import (
    BatchSolution,
    JointSpaceMPC,
    MPCConfig,
    QPBackend,
    load_backend,
)
from viability.mpc.build import CondensedQP, QPVectors
from viability.mpc.controller import stop_braking
from viability.paper import Q_END, Q_START, ur10_limits

LIM = ur10_limits()
T, N = 0.008, 20


def advance(x: np.ndarray, u: np.ndarray, T: float = T) -> np.ndarray:
    n = len(u)
    return np.concatenate([x[:n] + T * x[n:] + 0.5 * T * T * u, x[n:] + T * u])


def back_and_forth(K: int) -> np.ndarray:
    """The paper's exp. 1 line, driven forwards and backwards: shape (K + N + 1, 6)."""
    fw = LineReference(Q_START, Q_END, 2.07, 0.3)
    bw = LineReference(Q_END, -Q_START, 2.07, 0.3)
    t = T * np.arange(K + N + 1)
    c = np.floor(t / 2.2).astype(int)
    tau = t - 2.2 * c
    return np.where((c % 2 == 0)[:, None], fw(tau)[0], bw(tau)[0])


class Scripted:
    """A backend that answers what the test says (a factory of it is passed to the MPC)."""

    name = "scripted"

    def __init__(self, qp: CondensedQP, answer: Any) -> None:
        self.qp, self.answer = qp, answer

    def reset(self, joints: Any = None) -> None:
        pass

    def solve(self, joints: np.ndarray, vec: QPVectors) -> BatchSolution:
        return self.answer(joints, vec)  # type: ignore[no-any-return]


def scripted(answer: Any) -> Any:
    return lambda qp, settings: Scripted(qp, answer)


def test_step_returns_the_documented_fields() -> None:
    mpc = JointSpaceMPC(LIM, MPCConfig(position_mode="eq8"))
    res = mpc.step(np.zeros(12), np.full((N, 6), 0.05))
    assert res.status == "solved" and not res.fallback and not res.infeasible
    assert res.u.shape == (6,) and res.predicted_q.shape == (N, 6)
    assert res.step_time_s > 0 and res.iterations >= 0 and len(res.joint_status) == 6
    assert res.plan_violation.shape == (6,) and res.error is None
    np.testing.assert_array_less(np.abs(res.u), 3.0 + 1e-12)


@pytest.mark.parametrize("solver", ["daqp", "osqp"])
def test_screened_and_solved_steps_agree_on_both_backends(solver: str) -> None:
    x = np.concatenate([Q_START, np.zeros(6)])
    ref = LineReference(Q_START, Q_END, 2.65, 0.3)(T * np.arange(1, N + 1))[0]
    fast = JointSpaceMPC(LIM, MPCConfig(sides=4, solver=solver, screen=True)).step(x, ref)
    slow = JointSpaceMPC(LIM, MPCConfig(sides=4, solver=solver)).step(x, ref)
    assert fast.n_solved == 0 and set(fast.joint_status) == {"screened"}
    assert slow.n_solved == 6 and set(slow.joint_status) == {"solved"}
    np.testing.assert_allclose(fast.u, slow.u, atol=1e-6)
    np.testing.assert_allclose(fast.predicted_q, slow.predicted_q, atol=1e-9)


def test_active_constraint_is_met_and_the_plan_stays_in_the_set() -> None:
    mpc = JointSpaceMPC(LIM, MPCConfig(position_mode="eq8"))
    x = np.concatenate([np.full(6, 2.0), np.full(6, 0.9)])
    res = mpc.step(x, np.full((N, 6), 3.5))
    assert res.status == "solved" and res.n_solved == 6
    assert np.all(res.plan_violation <= 1e-9)
    for i, poly in enumerate(mpc.sets):
        assert poly is not None
        pred = np.stack([res.predicted_q[:, i], res.predicted_qd[:, i]], axis=1)
        assert inside(poly, LIM.joint(i), pred, T).all()


def test_box_mode_reports_infeasibility_then_brakes_at_full_deceleration() -> None:
    mpc = JointSpaceMPC(LIM, MPCConfig(position_mode="box"))
    x = np.concatenate([[2.9], np.zeros(5), [2.0], np.zeros(5)])
    first = mpc.step(x, np.full((N, 6), 3.0))
    assert first.infeasible and first.status == "braking" and first.joint_infeasible[0]
    np.testing.assert_allclose(first.u, stop_braking(LIM, x[6:], T))
    assert first.u[0] == -3.0
    later = mpc.step(advance(x, first.u), np.zeros((N, 6)))
    assert later.status == "braking" and later.fallback


@pytest.mark.parametrize("fault", ["nan", "iteration_limit", "infeasible", "garbage", "raise"])
def test_every_solver_fault_is_a_status_and_the_state_never_leaves_its_set(fault: str) -> None:
    base = load_backend("daqp")

    def factory(qp: CondensedQP, settings: Mapping[str, Any]) -> QPBackend:
        return FaultyBackend(base(qp, settings), fault, 1.0, np.random.default_rng(0))

    mpc = JointSpaceMPC(LIM, MPCConfig(sides=4), backend=factory)
    assert mpc.bounds is not None
    refs = back_and_forth(300)
    x = np.concatenate([Q_START, np.zeros(6)])
    statuses = set()
    for k in range(300):
        res = mpc.step(x, refs[k + 1:k + N + 1])
        statuses.update(res.joint_status)
        lo, hi = mpc.bounds.acceleration_box(x)
        assert np.all((lo <= res.u) & (res.u <= hi))  # the first input is always admissible
        x = advance(x, res.u)
        assert mpc.bounds.inside(x).all()
    expected = {"nan": "plan_check", "iteration_limit": "iteration_limit",
                "infeasible": "infeasible", "raise": "error"}
    if fault in expected:
        assert expected[fault] in statuses
    else:  # garbage inside the bounds: rejected by the plan check, or harmlessly feasible
        assert statuses <= {"plan_check", "solved", "screened"}


def test_a_solved_first_input_that_would_peak_past_q_max_is_never_applied() -> None:
    """Issue reproducer: u = -10 marked solved from (0.49946982, 0.12647983), T = 20 ms."""
    robot = RobotLimits.symmetric(q=0.5, v=0.2, a=50.0)
    cfg = MPCConfig(period=0.02, horizon=10, sides=6)

    def answer(joints: np.ndarray, vec: QPVectors) -> BatchSolution:
        z = np.full((len(joints), 10), -10.0 / 50.0)
        return BatchSolution(z=z, status=("solved",) * len(joints),
                             iterations=np.zeros(len(joints), int), solve_time_s=0.0)

    mpc = JointSpaceMPC(robot, cfg, backend=scripted(answer))
    x = np.array([0.49946982, 0.12647983])
    assert mpc.bounds is not None and mpc.bounds.inside(x).all()
    res = mpc.step(x, np.full((10, 1), 0.6))
    peak, _ = excursion(float(x[0]), float(x[1]), float(res.u[0]), 0.02, "acceleration")
    assert peak <= 0.5
    assert float(excursion(float(x[0]), float(x[1]), -10.0, 0.02, "acceleration")[0]) > 0.5
    assert res.u[0] < -10.0 and res.joint_status[0] == "plan_check"


def test_an_exception_in_the_backend_is_a_status_with_the_certified_fallback() -> None:
    def answer(joints: np.ndarray, vec: QPVectors) -> BatchSolution:
        raise MemoryError("out of workspace")

    mpc = JointSpaceMPC(LIM, MPCConfig(sides=4, screen=False), backend=scripted(answer))
    x = np.concatenate([np.full(6, 2.0), np.full(6, 0.9)])
    res = mpc.step(x, np.full((N, 6), 3.5))
    assert res.status == "fallback" and set(res.joint_status) == {"error"}
    assert res.error == "MemoryError: out of workspace"
    np.testing.assert_allclose(res.u, mpc.braking_law(x))


def test_the_prediction_is_the_plan_rolled_out_from_the_state_the_step_saw() -> None:
    mpc = JointSpaceMPC(LIM, MPCConfig(sides=4))
    x = np.concatenate([np.full(6, 2.0), np.full(6, 0.9)])
    res = mpc.step(x, np.full((N, 6), 3.5))
    seen = x.copy()
    x[:] = 0.0  # a caller that reuses its state buffer must not change the result
    assert res.plan.shape == (N, 6)
    np.testing.assert_array_equal(res.plan[0], res.u)
    q, qd = seen[:6].copy(), seen[6:].copy()
    for k in range(N):
        q, qd = q + T * qd + 0.5 * T * T * res.plan[k], qd + T * res.plan[k]
        np.testing.assert_allclose(res.predicted_q[k], q, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(res.predicted_qd[k], qd, rtol=1e-12, atol=1e-12)
    assert res.predicted_q is res.predicted_q  # computed once
    fresh = mpc.step(seen, np.full((N, 6), 3.5))
    again = pickle.loads(pickle.dumps(fresh))  # pickled before its prediction was read
    assert again.status == fresh.status and again.u.tolist() == fresh.u.tolist()
    np.testing.assert_array_equal(again.predicted_q, fresh.predicted_q)
    np.testing.assert_array_equal(again.plan, fresh.plan)


def test_a_fallback_joints_plan_is_its_input_then_the_braking_law() -> None:
    def answer(joints: np.ndarray, vec: QPVectors) -> BatchSolution:
        k = len(joints)
        return BatchSolution(z=np.full((k, N), np.nan), status=("failed",) * k,
                             iterations=np.zeros(k, dtype=int), solve_time_s=0.0)

    mpc = JointSpaceMPC(LIM, MPCConfig(sides=4), backend=scripted(answer))
    x = np.concatenate([np.full(6, 2.0), np.full(6, 0.9)])
    res = mpc.step(x, np.full((N, 6), 3.5))
    assert res.status == "fallback" and res.joint_fallback.all()
    np.testing.assert_array_equal(res.plan[0], res.u)
    state = x.copy()
    for k in range(N):
        np.testing.assert_allclose(res.plan[k], mpc.braking_law(state) if k else res.u)
        state = advance(state, res.plan[k])
        np.testing.assert_allclose(res.predicted_q[k], state[:6], rtol=1e-12, atol=1e-12)


def test_start_outside_the_set_is_reported_and_recovered() -> None:
    mpc = JointSpaceMPC(LIM, MPCConfig(position_mode="eq8"))
    assert mpc.bounds is not None
    x = np.concatenate([[2.95], np.zeros(5), [1.5], np.zeros(5)])
    assert not mpc.bounds.inside(x)[0]
    ref = np.zeros((N, 6))
    ref[:, 0] = 2.9
    res = mpc.step(x, ref)
    assert res.outside and res.status == "outside" and res.joint_fallback[0]
    s0 = mpc.sets[0]
    assert s0 is not None
    np.testing.assert_allclose(res.u[0], braking_acceleration(s0, LIM.joint(0), x[[0, 6]], T))
    statuses = []
    for _ in range(200):
        x = advance(x, res.u)
        res = mpc.step(x, ref)
        statuses.append(res.status)
    assert statuses[-1] == "solved" and mpc.bounds.inside(x).all()


def test_bad_inputs_raise_with_the_expected_shape_and_unknown_solvers_by_name() -> None:
    mpc = JointSpaceMPC(LIM, MPCConfig(position_mode="none"))
    with pytest.raises(LimitsError, match=r"x0 must have shape \(12,\), got \(6,\)"):
        mpc.step(np.zeros(6), np.zeros((N, 6)))
    with pytest.raises(LimitsError, match=r"q_ref must have shape \(20, 6\), got \(20,\)"):
        mpc.step(np.zeros(12), np.zeros(N))
    with pytest.raises(LimitsError, match=r"^x0 must be finite, got x0\[0\] = nan$"):
        mpc.step(np.full(12, np.nan), np.zeros((N, 6)))
    with pytest.raises(LimitsError, match="limits must be a RobotLimits, got JointLimits"):
        JointSpaceMPC(LIM.joint(0))  # type: ignore[arg-type]
    with pytest.raises(SolverError, match=r"^solver must name a registered backend \(daqp, "
                                          r"(\w+, )*osqp(, \w+)*; add one with "
                                          r"viability.mpc.register_backend\), got 'gurobi'$"):
        JointSpaceMPC(LIM, MPCConfig(solver="gurobi"))
    with pytest.raises(SetError, match=r"^solver must be a backend name"):
        MPCConfig(solver="not a name")


def test_user_polygons_and_terminal_only_runs_keep_the_limits() -> None:
    polys = [sampled_polygon(j, 6, T) for j in LIM]
    for cfg in (MPCConfig(polygons=polys), MPCConfig(sides=4, terminal_only=True)):
        mpc = JointSpaceMPC(LIM, cfg)
        assert mpc.bounds is not None
        refs = back_and_forth(300)
        x = np.concatenate([Q_START, np.zeros(6)])
        for k in range(300):
            res = mpc.step(x, refs[k + 1:k + N + 1])
            assert not res.infeasible and not res.fallback
            x = advance(x, res.u)
            assert mpc.bounds.inside(x).all()


def test_the_shifted_hot_start_cuts_the_iterations_of_a_binding_run() -> None:
    iters = {}
    for shift in (True, False):
        mpc = JointSpaceMPC(LIM, MPCConfig(position_mode="eq8", screen=False,
                                           solver_settings={"shift": shift}))
        refs = back_and_forth(200)
        x = np.concatenate([Q_START, np.zeros(6)])
        total = 0
        for k in range(200):
            res = mpc.step(x, refs[k + 1:k + N + 1])
            total += int(res.joint_iterations.sum())
            x = advance(x, res.u)
        iters[shift] = total
    assert iters[True] < iters[False]


def test_a_short_joint_with_a_long_period_gets_margins_that_fit_it() -> None:
    """Issue reproducer: a tightening larger than the joint made every QP infeasible."""
    robot = RobotLimits(q_min=[0.0], q_max=[1e-4], v_min=[-8.75], v_max=[8.75],
                        a_min=[-36.0], a_max=[2.19])
    mpc = JointSpaceMPC(robot, MPCConfig(period=0.2, horizon=10, sides=4))
    assert mpc.bounds is not None
    x = np.array([5e-5, 0.0])
    for k in range(100):
        res = mpc.step(x, np.full((10, 1), 1.0 if (k // 20) % 2 else -1.0))
        assert not res.infeasible and not res.fallback, res.joint_status
        x = advance(x, res.u, 0.2)
        assert mpc.bounds.inside(x).all() and 0.0 <= x[0] <= 1e-4


LONG_RUNS = {"eq8": MPCConfig(position_mode="eq8"), "h4": MPCConfig(sides=4),
             "h4-osqp": MPCConfig(sides=4, solver="osqp")}


def long_run(cfg: MPCConfig) -> dict[str, float]:
    """800 steps (6.4 s) of the back-and-forth line."""
    K = 800
    refs = back_and_forth(K)
    mpc = JointSpaceMPC(LIM, cfg)
    assert mpc.bounds is not None
    x = np.concatenate([Q_START, np.zeros(6)])
    outside, inf, fb, q_max = 0, 0, 0, 0.0
    for k in range(K):
        res = mpc.step(x, refs[k + 1:k + N + 1])
        inf += res.infeasible
        fb += res.fallback
        x = advance(x, res.u)
        outside += int(not mpc.bounds.inside(x).all())
        q_max = max(q_max, float(np.abs(x[:6]).max()))
    return {"outside": outside, "infeasible": inf, "fallback": fb, "q_max": q_max}


class LongRuns(dict[str, dict[str, float]]):
    """The long run of each configuration, made on first use (a run not selected costs nothing)."""

    def __missing__(self, name: str) -> dict[str, float]:
        self[name] = out = long_run(LONG_RUNS[name])
        return out


@pytest.fixture(scope="module")
def long_runs() -> dict[str, dict[str, float]]:
    """:func:`long_run` of each configuration of ``LONG_RUNS``."""
    return LongRuns()


# OSQP's run is the slow one (about a minute: it falls back on hundreds of steps); DAQP's take
# well under a second each and stay in the fast loop.
@pytest.mark.parametrize("case", ["eq8", "h4", pytest.param("h4-osqp", marks=pytest.mark.slow)])
def test_long_runs_are_never_infeasible_and_never_leave_the_set(
        long_runs: dict[str, dict[str, float]], case: str) -> None:
    r = long_runs[case]
    assert r["infeasible"] == 0 and r["outside"] == 0 and r["q_max"] <= 3.0
    # OSQP meets the plan check's 1e-9 only when its polishing succeeds: where it does not
    # (or it stops at its iteration cap) the joint falls back, safely — hundreds of steps
    # here, which is why it is the comparison backend; DAQP never needs to.
    if case != "h4-osqp":
        assert r["fallback"] == 0


def test_step_bounds_of_the_mpc_are_the_certified_sets_intervals() -> None:
    mpc = JointSpaceMPC(LIM, MPCConfig(sides=4))
    sets = [s for s in mpc.sets if s is not None]
    sb = StepBounds(sets, LIM, T)
    x = np.concatenate([np.full(6, 2.5), np.full(6, 0.5)])
    assert mpc.bounds is not None
    for a, b in zip(mpc.bounds.acceleration_box(x), sb.acceleration_box(x), strict=True):
        np.testing.assert_array_equal(a, b)
