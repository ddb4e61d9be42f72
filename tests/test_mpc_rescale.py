"""Far targets: the MPC's QPs are solved with the linear term scaled down and certified.

The oracle is independent of the certificate: a plan ``z`` of a convex QP is optimal iff it is
feasible and minimises the linear function ``∇(z)ᵀ y`` over the feasible set (first-order
condition), checked by HiGHS' LP solver (scipy's ``linprog``).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog

import viability.mpc.daqp_ as daqp_backend
from viability.limits import JointLimits, RobotLimits
from viability.mpc import JointSpaceMPC, MPCConfig
from viability.mpc.backend import BatchSolution
from viability.mpc.kkt import face_optimum
from viability.mpc.qp import QPVectors
from viability.mpc.rescale import far_ratio

#: A joint of a random closed loop whose target lay 10⁷ rad beyond a 0.06 rad reach: every
#: step's QP had its unconstrained minimiser 1.6e10 input boxes away and DAQP stopped with exit
#: flag 4 on each (500 of 500 steps fell back), so the joint never moved.
FAR = JointLimits(q_min=-7181138.759358356, q_max=9674492.075510552,
                  v_min=-0.00024592759735035305, v_max=8.37703392079606e-06,
                  a_min=-1.603055343874428e-05, a_max=3.603582743814199e-05)
FAR_T = 4.268150383884253


def _gap(H: np.ndarray, A: np.ndarray, lower: np.ndarray, upper: np.ndarray, f: np.ndarray,
         z: np.ndarray) -> float:
    """``∇ᵀz − min ∇ᵀy`` over the feasible set, ∇ normalised to a largest entry of one."""
    g = H @ z + f
    g = g / np.abs(g).max()
    # Rows that cannot bind inside the input box |z| ≤ 1 (unit rows) are left to HiGHS' bounds.
    reach = np.sqrt(len(z)) * 10.0 + 10.0
    up, lo = np.abs(upper) < reach, np.abs(lower) < reach
    lp = linprog(g, A_ub=np.vstack([A[up], -A[lo]]), b_ub=np.concatenate([upper[up], -lower[lo]]),
                 bounds=[(None, None)] * len(z), method="highs")
    assert lp.status == 0, lp.message
    return float(g @ z - lp.fun)


def _closed_loop(steps: int) -> tuple[JointSpaceMPC, list[str], list[tuple[np.ndarray, ...]]]:
    mpc = JointSpaceMPC(RobotLimits.from_joints([FAR]),
                        MPCConfig(period=FAR_T, sides=9, horizon=10))
    captured: list[tuple[np.ndarray, ...]] = []
    solve = mpc.backend.solve

    def recording(joints: np.ndarray, vec: QPVectors) -> BatchSolution:
        sol = solve(joints, vec)
        for k, i in enumerate(joints.tolist()):
            if sol.status[k] == "solved":
                r = int(mpc.qp.rows[i]) + mpc.qp.horizon
                captured.append((mpc.qp.H[i], vec.f[i], vec.lower[i, :r], vec.upper[i, :r],
                                 sol.z[k], np.vstack([np.eye(mpc.qp.horizon),
                                                      mpc.qp.G[i, :int(mpc.qp.rows[i])]])))
        return sol

    mpc.backend.solve = recording  # type: ignore[method-assign]
    mpc.backend.rescaled[:] = 0  # type: ignore[attr-defined]  # the construction's warm-up
    x, ref = np.zeros(2), np.full((10, 1), FAR.q_max)
    statuses = []
    for _ in range(steps):
        r = mpc.step(x, ref)
        statuses.append(r.joint_status[0])
        u = float(r.u[0])
        x = np.array([x[0] + FAR_T * x[1] + 0.5 * FAR_T**2 * u, x[1] + FAR_T * u])
    return mpc, statuses, captured


def test_a_far_target_joint_is_solved_exactly_every_step_not_fallen_back() -> None:
    mpc, statuses, captured = _closed_loop(40)
    assert statuses == ["solved"] * 40
    assert int(mpc.backend.rescaled[0]) == 40  # type: ignore[attr-defined]
    rho = far_ratio(np.linalg.inv(mpc.qp.H[:1]), captured[0][1][None], np.array([1.0]))
    assert rho[0] > 1e9
    for H, f, lower, upper, z, A in captured:
        Az = A @ z
        assert (Az <= upper + 1e-9).all() and (Az >= lower - 1e-9).all()
        assert _gap(H, A, lower, upper, f, z) <= 1e-8


def test_without_the_scaled_solve_the_far_target_joint_falls_back(
        monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(daqp_backend, "LADDER", ())
    _, statuses, _ = _closed_loop(10)
    assert "solved" not in statuses


def _box_qp(n: int, row: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``|z| ≤ 1`` and one row ``sum(z)/√n ≤ row``: A, H, lower, upper."""
    A = np.vstack([np.eye(n), np.ones((1, n)) / np.sqrt(n)])
    return A, np.eye(n), np.concatenate([-np.ones(n), [-1e30]]), np.concatenate([np.ones(n),
                                                                              [row]])


def test_face_optimum_gives_the_vertex_a_far_linear_term_points_to_whatever_its_size() -> None:
    A, H, lo, up = _box_qp(3)
    for size in (1.0, 1e6, 1e12, 1e15):
        f = size * np.array([-1.0, -2.0, 3.0])  # the first two up, the third down
        lam = np.array([1.0, 1.0, -1.0, 0.0])
        z = face_optimum(A, H, f, lo, up, lam)
        assert z is not None and np.array_equal(z, [1.0, 1.0, -1.0])


def test_face_optimum_solves_along_a_face_and_matches_a_dense_kkt_solve() -> None:
    A, H, lo, up = _box_qp(3, row=0.1)
    f = np.array([-0.2, -0.3, 0.1])  # the row sum(z)/√3 ≤ 0.1 binds, no box bound does
    z = face_optimum(A, H, f, lo, up, np.array([0, 0, 0, 1.0]))
    a = A[3]
    K = np.block([[H, a[:, None]], [a[None, :], np.zeros((1, 1))]])
    expect = np.linalg.solve(K, np.concatenate([-f, [0.1]]))[:3]
    assert z is not None and np.allclose(z, expect, rtol=0, atol=1e-14)


def test_face_optimum_refuses_a_wrong_side_a_wrong_set_and_an_infeasible_face() -> None:
    A, H, lo, up = _box_qp(3)
    f = 1e12 * np.array([-1.0, -2.0, 3.0])
    # The third bound on the wrong side: its multiplier has the wrong sign.
    assert face_optimum(A, H, f, lo, up, np.array([1.0, 1.0, 1.0, 0.0])) is None
    # Too few active constraints: the face's minimiser runs out of the box.
    assert face_optimum(A, H, f, lo, up, np.array([1.0, 1.0, 0.0, 0.0])) is None
    # The row active with the box's upper corner: inconsistent, no such point.
    f2 = -np.ones(3)
    assert face_optimum(A, H, f2, lo, up, np.array([1.0, 1.0, 1.0, 1.0])) is None
    # No constraint active although the unconstrained minimiser is outside: infeasible.
    assert face_optimum(A, H, f2, lo, up, np.zeros(4)) is None
