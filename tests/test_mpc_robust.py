"""Whatever a backend answers, and whatever a caller passes, the MPCs stay safe and say why.

A backend registered by name answers in every malformed way (wrong shape, dtype, type,
magnitude, status; an exception): each is a status in the step result and the certified
fallback, inside the exact admissible box, with no warning. Then the fallbacks of real
solvers without faults: the causes found in random closed loops, each pinned by its case.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import pytest

from viability.errors import LimitsError, ViabilityError
from viability.limits import JerkLimits, JointLimits, RobotLimits
from viability.mpc import (
    STATUSES,
    BatchSolution,
    JerkMPC,
    JerkMPCConfig,
    JointSpaceMPC,
    MPCConfig,
    load_backend,
    register_backend,
)
from viability.mpc.backend import checked_solution
from viability.mpc.build import build_qp
from viability.mpc.qp import BatchQP, QPVectors
from viability.paper import ur10_limits

LIM = ur10_limits()
N = 20


def _batch(z: Any, k: int, status: Any = None) -> BatchSolution:
    return BatchSolution(z=z, status=("solved",) * k if status is None else status,
                         iterations=np.zeros(k, dtype=int), solve_time_s=0.0)


#: Each kind of malformed answer for ``k`` joints over ``n`` stages, and the status it must
#: give every joint.
ANSWERS: dict[str, tuple[Callable[[int, int], Any], str]] = {
    "short plan": (lambda k, n: _batch(np.zeros((k, n - 1)), k), "invalid"),
    "transposed plan": (lambda k, n: _batch(np.zeros((n, k)), k), "invalid"),
    "flat plan": (lambda k, n: _batch(np.zeros(k * n), k), "invalid"),
    "complex plan": (lambda k, n: _batch(np.zeros((k, n), complex), k), "invalid"),
    "object plan": (lambda k, n: _batch(np.zeros((k, n)).astype(object), k), "invalid"),
    "int plan": (lambda k, n: _batch(np.zeros((k, n), int), k), "invalid"),
    "bool plan": (lambda k, n: _batch(np.zeros((k, n), bool), k), "invalid"),
    "list plan": (lambda k, n: _batch([[0.0] * n] * k, k), "invalid"),
    "None": (lambda k, n: None, "invalid"),
    "a list": (lambda k, n: [np.zeros(n)] * k, "invalid"),
    "NaN plan": (lambda k, n: _batch(np.full((k, n), np.nan), k), "plan_check"),
    "inf plan": (lambda k, n: _batch(np.full((k, n), -np.inf), k), "plan_check"),
    "1e308 plan": (lambda k, n: _batch(np.full((k, n), 1e308), k), "plan_check"),
    "-1e308 plan": (lambda k, n: _batch(np.full((k, n), -1e308), k), "plan_check"),
    "unknown status": (lambda k, n: _batch(np.zeros((k, n)), k, ("optimal",) * k), "invalid"),
    "garbage status": (lambda k, n: _batch(np.zeros((k, n)), k, (None,) * k), "invalid"),
    "short status": (lambda k, n: _batch(np.zeros((k, n)), k, ("solved",)), "invalid"),
    "status a string": (lambda k, n: _batch(np.zeros((k, n)), k, "solved"), "invalid"),
    "raises": (lambda k, n: 1 // 0, "error"),
}


class Fake:
    """A registered backend that answers ``ANSWERS[kind]`` for the joints it is asked."""

    def __init__(self, qp: BatchQP, settings: Mapping[str, Any], kind: str) -> None:
        self.qp, self.kind = qp, kind
        self.name = f"fake {kind}"
        self.resets = 0

    def reset(self, joints: Any = None) -> None:
        self.resets += 1

    def solve(self, joints: np.ndarray, vec: QPVectors) -> Any:
        return ANSWERS[self.kind][0](len(joints), self.qp.horizon)


def _register(kind: str) -> str:
    name = "fake_" + "".join(c if c.isalnum() else "_" for c in kind)
    register_backend(name, lambda qp, settings: Fake(qp, settings, kind))
    return name


@pytest.mark.parametrize("kind", sorted(ANSWERS))
def test_every_malformed_answer_is_a_status_and_the_certified_fallback(kind: str) -> None:
    mpc = JointSpaceMPC(LIM, MPCConfig(sides=4, solver=_register(kind)))
    assert mpc.bounds is not None
    x = np.concatenate([np.full(6, 2.5), np.full(6, 1.0)])  # near q_max, moving towards it
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        for _ in range(3):
            res = mpc.step(x, np.full((N, 6), 3.5))
            lo, hi = mpc.bounds.acceleration_box(x)
            assert res.joint_status == (ANSWERS[kind][1],) * 6
            assert res.status == "fallback" and res.joint_fallback.all()
            np.testing.assert_array_equal(res.u, mpc.braking_law(x))
            assert np.all((lo <= res.u) & (res.u <= hi))
            assert np.isfinite(res.plan).all() and np.isfinite(res.predicted_q).all()
            assert (res.error is None) == (ANSWERS[kind][1] == "plan_check")
            x = np.concatenate([x[:6] + 0.008 * x[6:] + 0.5 * 0.008**2 * res.u,
                                x[6:] + 0.008 * res.u])
            assert mpc.bounds.inside(x).all()
    assert not seen, [str(w.message) for w in seen]
    if ANSWERS[kind][1] != "plan_check":  # a failed call forgets the hot starts
        assert mpc.backend.resets >= 3  # type: ignore[attr-defined]


@pytest.mark.parametrize("kind", ["1e308 plan", "complex plan", "None", "raises",
                                  "unknown status", "short plan"])
def test_the_jerk_mpc_takes_the_same_answers_the_same_way(kind: str) -> None:
    lim = [JerkLimits.symmetric(q=1.0, v=1.0, a=5.0, j=500.0)] * 2
    mpc = JerkMPC(lim, JerkMPCConfig(period=0.01, horizon=10, sides=2, solver=_register(kind)))
    assert mpc.bounds is not None
    x = np.array([[0.9, 0.3, 0.0], [-0.5, -0.2, 1.0]])
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        res = mpc.step(x, np.full((10, 2), 2.0))
    assert not seen, [str(w.message) for w in seen]
    assert res.joint_status == (ANSWERS[kind][1],) * 2 and res.status == "fallback"
    np.testing.assert_array_equal(res.j, mpc.braking_law(x))
    lo, hi = mpc.bounds.interval(x)
    assert np.all((lo <= res.j) & (res.j <= hi)) and np.isfinite(res.predicted).all()


def test_a_well_formed_plan_with_odd_optional_fields_is_still_used() -> None:
    x = np.concatenate([np.full(6, 2.0), np.full(6, 0.5)])
    ref = np.full((N, 6), 3.5)
    want = JointSpaceMPC(LIM, MPCConfig(sides=4)).step(x, ref)
    base = load_backend("daqp")

    class Odd:
        """DAQP's plans in float32, with iterations, time and flags of the wrong form."""

        name = "odd"

        def __init__(self, qp: BatchQP, settings: Mapping[str, Any]) -> None:
            self.inner = base(qp, settings)

        def reset(self, joints: Any = None) -> None:
            self.inner.reset(joints)

        def solve(self, joints: np.ndarray, vec: QPVectors) -> BatchSolution:
            sol = self.inner.solve(joints, vec)
            return BatchSolution(z=sol.z.astype(np.float32), status=sol.status,
                                 iterations=None,  # type: ignore[arg-type]
                                 solve_time_s="fast",  # type: ignore[arg-type]
                                 active=np.array(["yes"] * len(joints)))  # type: ignore[arg-type]

    register_backend("odd_fields", Odd)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = JointSpaceMPC(LIM, MPCConfig(sides=4, solver="odd_fields")).step(x, ref)
    assert res.status == want.status == "solved" and res.error is None
    np.testing.assert_allclose(res.u, want.u, rtol=1e-6)  # float32 plans, clipped exactly
    assert res.iterations == 0 and np.isnan(res.solver_time_s)


def test_an_unknown_status_spoils_its_joint_only() -> None:
    sol, why = checked_solution(BatchSolution(
        z=np.zeros((2, 3), np.float32), status=("solved", "lost"),
        iterations=np.array([1.0, 2.0]), solve_time_s=np.float32(1e-3)), 2, 3)
    assert sol.status == ("solved", "invalid") and why is not None and "'lost'" in why
    assert sol.z.dtype == np.float64 and np.isnan(sol.z[1]).all() and not sol.z[0].any()
    assert sol.iterations.tolist() == [1, 2] and isinstance(sol.solve_time_s, float)
    listed, why = checked_solution(BatchSolution(
        z=np.zeros((2, 3)), status=["solved", "solved"],  # type: ignore[arg-type]
        iterations=np.zeros(2, int), solve_time_s=0.0), 2, 3)
    assert listed.status == ("invalid", "invalid") and why is not None and "tuple" in why


def test_statuses_name_every_verdict_of_an_answer() -> None:
    assert {"error", "invalid"} <= set(STATUSES)
    assert {status for _, status in ANSWERS.values()} <= set(STATUSES) | {"plan_check"}


@pytest.mark.parametrize(("x0", "q_ref", "name", "says"), [
    (np.r_[np.nan, np.zeros(11)], np.zeros((N, 6)), "x0", "x0[0] = nan"),
    (np.zeros(12), np.full((N, 6), np.inf), "q_ref", "q_ref[0, 0] = inf"),
    (np.zeros(11), np.zeros((N, 6)), "x0", "got (11,)"),
    (np.zeros(12), np.zeros((N - 1, 6)), "q_ref", "got (19, 6)"),
    (np.zeros(12, complex), np.zeros((N, 6)), "x0", "complex128"),
    (np.zeros(12), np.full((N, 6), "a"), "q_ref", "<U1"),
    (None, np.zeros((N, 6)), "x0", "None"),
    ([0.0] * 11 + [None], np.zeros((N, 6)), "x0", "None"),
    ([[0.0], [0.0, 1.0]], np.zeros((N, 6)), "x0", "[[0.0], [0.0, 1.0]]"),
])
def test_a_bad_state_or_reference_is_one_error_naming_it(x0: Any, q_ref: Any, name: str,
                                                         says: str) -> None:
    mpc = JointSpaceMPC(LIM, MPCConfig(sides=4))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(LimitsError, match=name) as info:
            mpc.step(x0, q_ref)
    assert isinstance(info.value, ViabilityError) and says in str(info.value)


@pytest.mark.parametrize(("x0", "name", "says"), [
    (np.array([[0.0, np.nan, 0.0]]), "x0", "x0[0, 1] = nan"),
    (np.zeros(3), "x0", "got (3,)"),
    (np.zeros((1, 3), complex), "x0", "complex128"),
])
def test_the_jerk_mpc_names_a_bad_state_too(x0: Any, name: str, says: str) -> None:
    mpc = JerkMPC([JerkLimits.symmetric(q=1.0, v=1.0, a=5.0, j=500.0)],
                  JerkMPCConfig(period=0.01, horizon=10, sides=2))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(LimitsError, match=name) as info:
            mpc.step(x0, np.zeros((10, 1)))
    assert says in str(info.value)


def test_the_cost_is_scaled_to_a_unit_hessian_whatever_the_period_and_weight() -> None:
    for T, lam in ((0.001, 1e-3), (0.2, 1e-8), (0.008, 1e-6)):
        qp = build_qp(LIM, MPCConfig(period=T, lam=lam, sides=4))
        np.testing.assert_allclose(np.diagonal(qp.H, axis1=1, axis2=2).max(axis=1), 1.0)
        x = np.concatenate([np.full(6, 1.0), np.zeros(6)])
        ref = np.full((N, 6), 2.0)
        z = qp.unconstrained(x, ref)
        u = z * qp.a_scale[:, None]  # the minimiser of Eq. 34 itself, unscaled
        Gq, t = qp.Gq, qp.t
        for i in range(6):
            e = x[i] + t * x[6 + i] - ref[:, i]
            want = np.linalg.solve(Gq.T @ Gq + lam * np.eye(N), -Gq.T @ e)
            np.testing.assert_allclose(u[i], want, rtol=1e-6, atol=1e-9 * np.abs(want).max())


def _loop(mpc: JointSpaceMPC, x: np.ndarray, refs: np.ndarray, steps: int) -> list[str]:
    T, n, h = mpc.config.period, mpc.n, mpc.config.horizon
    seen = []
    for k in range(steps):
        res = mpc.step(x, refs[k:k + h])
        seen.extend(res.joint_status)
        x = np.concatenate([x[:n] + T * x[n:] + 0.5 * T * T * res.u, x[n:] + T * res.u])
    return seen


def test_a_short_period_with_a_heavy_weight_is_solved_not_rejected() -> None:
    """Found in random closed loops: a_s² λ / T⁴ ≈ 1e15 made DAQP answer z = 0, rows broken."""
    robot = RobotLimits.from_joints([
        JointLimits(q_min=0.1527029581704235, q_max=0.216087128235176,
                    v_min=-0.14277291261526706, v_max=0.005698606992046536,
                    a_min=-205.09135319302257, a_max=810.7640882920625),
        JointLimits(q_min=-0.01701481655044361, q_max=0.01701481655044361,
                    v_min=-0.10560209906554614, v_max=0.016395584407451223,
                    a_min=-180.71221091374505, a_max=577.6296034991527)])
    cfg = MPCConfig(period=0.0011965870081293304, horizon=6, lam=9.793246024549151e-07,
                    sides=4)
    x = np.array([0.1527851000965153, -0.016960126284269253, -0.14277291202138098,
                  -0.10560209857755541])
    refs = np.tile([0.25, -0.03], (206, 1))
    seen = _loop(JointSpaceMPC(robot, cfg), x, refs, 200)
    assert set(seen) <= {"solved"}, sorted(set(seen))


def test_an_ill_conditioned_qp_gets_the_iterations_its_horizon_needs() -> None:
    """Found in random closed loops: cond H ≈ 2e7 (T = 165 ms, λ = 7e-8) needs 112 iterations."""
    robot = RobotLimits.from_joints([
        JointLimits(q_min=-3.131506319727353, q_max=-2.265603670788704,
                    v_min=-0.14593908964948776, v_max=6.68419344346196,
                    a_min=-0.05221204756547116, a_max=0.24155382454158605),
        JointLimits(q_min=-2.7152642245941028, q_max=2.7152642245941028,
                    v_min=-0.7721878574257409, v_max=0.16099013282097874,
                    a_min=-10.452713348784226, a_max=329.42578382839855)])
    cfg = MPCConfig(period=0.16505725399031426, horizon=16, lam=6.577779048139818e-08,
                    sides=8, terminal_only=True)
    x = np.array([-3.125062926989247, -2.1316230550804, -0.048302573016077786,
                  0.04262476040979546])
    up = np.array([1] * 12 + [0] * 4), np.array([1] * 7 + [0] * 8 + [1])  # the run's targets
    ref = np.stack([np.where(up[0], 5.960471494128459, -11.357581484644516),
                    np.where(up[1], 54.305284491882055, -54.305284491882055)], axis=1)
    res = JointSpaceMPC(robot, cfg).step(x, ref)
    assert res.joint_status[0] == "solved" and res.joint_iterations[0] > 100


@pytest.mark.parametrize("bad", [np.nan, 1e300, -1e300])
def test_a_first_input_corrupted_after_the_clip_is_never_applied(bad: float) -> None:
    mpc = JointSpaceMPC(LIM, MPCConfig(sides=4, core="python"))  # the Python path's guard
    stage = mpc._check_plans

    def corrupted(*args: Any) -> Any:
        u, status, viol = stage(*args)
        u = np.array(u, dtype=float)
        u[2] = bad
        return u, status, viol

    mpc._check_plans = corrupted  # type: ignore[method-assign]
    x = np.zeros(2 * LIM.n)
    x[LIM.n + 2] = 0.5 * LIM.v_max[2]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = mpc.step(x, np.full((N, LIM.n), 1.0))
    assert res.joint_status[2] == "guard" and res.joint_fallback[2] and res.fallback
    assert res.u[2] == mpc.braking_law(x)[2]
    lo, hi = mpc.bounds.acceleration_box(x)  # type: ignore[union-attr]
    assert np.all((res.u >= lo) & (res.u <= hi))
    assert all(s in ("solved", "screened") for i, s in enumerate(res.joint_status) if i != 2)
