"""The condensed QP of Eq. 34 as built, checked without any solver."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.strategies import wild_joint_limits, wild_periods
from viability.certify import StepBounds, braking_acceleration, joint_tolerance, sampled_polygon
from viability.errors import SetError
from viability.limits import JointLimits, RobotLimits
from viability.mpc import MPCConfig
from viability.mpc.build import build_qp, first_bounds, horizon_maps, joint_sets
from viability.paper import ur10_limits
from viability.sets import optimal_polygon

LIM = RobotLimits.symmetric(q=[3.0, 1.5], v=[2.0, 1.0], a=[3.0, 5.0])
T = 0.008


def rollout(x0: np.ndarray, u: np.ndarray, T: float) -> tuple[np.ndarray, np.ndarray]:
    """States at steps 1..N of each joint, (N, n) each, for inputs u (n, N)."""
    n = u.shape[0]
    q, v, qs, vs = x0[:n].copy(), x0[n:].copy(), [], []
    for k in range(u.shape[1]):
        q, v = q + T * v + 0.5 * T * T * u[:, k], v + T * u[:, k]
        qs.append(q)
        vs.append(v)
    return np.array(qs), np.array(vs)


def test_predictions_are_the_double_integrator_rollout() -> None:
    qp = build_qp(LIM, MPCConfig(position_mode="none"))
    rng = np.random.default_rng(0)
    u = rng.uniform(-3, 3, (2, 20))
    x0 = np.array([0.3, -0.2, -0.5, 0.1])
    q, v = qp.predict(x0, u)
    q_ref, v_ref = rollout(x0, u, T)
    np.testing.assert_allclose(q, q_ref, atol=1e-14)
    np.testing.assert_allclose(v, v_ref, atol=1e-14)
    Gq, _, t = horizon_maps(T, 20)
    np.testing.assert_allclose(qp.Gq, Gq)
    assert t[-1] == pytest.approx(0.16)


def test_unconstrained_minimiser_minimises_the_cost_of_eq_34() -> None:
    cfg = MPCConfig(position_mode="none", lam=1e-6)
    qp = build_qp(LIM, cfg)
    x0 = np.array([0.1, 0.2, 0.4, -0.3])
    ref = np.stack([np.linspace(0.0, 0.2, 20), np.full(20, -0.1)], axis=1)
    z = qp.unconstrained(x0, ref)
    u = z * qp.a_scale[:, None]
    for i in range(2):  # least squares on [Gq; sqrt(λ) I] u = [ref - free; 0]
        free = x0[i] + qp.t * x0[2 + i]
        M = np.vstack([qp.Gq, np.sqrt(cfg.lam) * np.eye(20)])
        rhs = np.concatenate([ref[:, i] - free, np.zeros(20)])
        np.testing.assert_allclose(u[i], np.linalg.lstsq(M, rhs, rcond=None)[0], rtol=1e-6,
                                   atol=1e-6)


def test_every_row_is_the_constraint_it_stands_for_on_a_rollout() -> None:
    cfg = MPCConfig(sides=4)
    sets = joint_sets(LIM, cfg)
    qp = build_qp(LIM, cfg, sets)
    rng = np.random.default_rng(1)
    x0 = np.array([0.5, -0.2, 0.3, 0.1])
    u = rng.uniform(-3, 3, (2, 20))
    vec = qp.vectors(x0, np.zeros((20, 2)))
    z = u / qp.a_scale[:, None]
    gz = np.matmul(qp.G, z[:, :, None])[:, :, 0]
    q, v = rollout(x0, u, T)
    for i, s in enumerate(sets):
        assert s is not None
        j = LIM.joint(i)
        eps = joint_tolerance(j, T)
        nrm_v = T * qp.a_scale[i] * np.sqrt(np.arange(1, 21))  # ‖Gv[k]‖ a_s
        # Rows 0..19: velocity at steps 1..20, tightened by ε_v / 2.
        np.testing.assert_allclose((gz[i, :20] - vec.ru[i, :20]) * nrm_v,
                                   v[:, i] - (j.v_max - 0.5 * eps.v), atol=1e-12)
        # Then the set rows, stage-major, relaxed by 1.5 h.
        A, b = s.A, s.b + 1.5 * eps.rows(s.A)
        m = len(b)
        block = (gz[i, 20:20 + 20 * m] - vec.ru[i, 20:20 + 20 * m]).reshape(20, m)
        direct = np.stack([q[:, i], v[:, i]], axis=1) @ A.T - b
        assert np.array_equal(np.sign(np.round(block, 12)), np.sign(np.round(direct, 12)))
        # Then the mid-period positions of periods 1..19.
        mid = q[:-1, i] + 0.5 * T * v[:-1, i] + T * T / 8 * u[i, 1:]
        rows = slice(20 + 20 * m, 20 + 20 * m + 19)
        g = qp.G[i, rows]
        scale = np.linalg.norm(g, axis=1)
        assert np.all(np.isfinite(scale))
        val = (gz[i, rows] - vec.ru[i, rows])
        np.testing.assert_array_equal(val > 0, mid > j.q_max - 0.5 * eps.q)


def test_terminal_only_puts_the_set_on_the_last_state_and_the_box_on_all() -> None:
    every = build_qp(LIM, MPCConfig(sides=3))
    last = build_qp(LIM, MPCConfig(sides=3, terminal_only=True))
    m = optimal_polygon(LIM.joint(0), 3).n_edges
    assert every.rows[0] == 20 + 20 * m + 19
    assert last.rows[0] == 20 + 20 + m + 19  # velocity, box, set once, mid-period


def test_first_input_bound_is_the_exact_admissible_interval() -> None:
    cfg = MPCConfig(sides=4)
    sets = joint_sets(LIM, cfg)
    qp = build_qp(LIM, cfg, sets)
    sb = StepBounds([s for s in sets if s is not None], LIM, T)
    vertex = sets[0].vertices[2]  # on the upper braking chain: braking binds there
    x0 = np.array([vertex[0], 0.0, vertex[1], 0.2])
    first = first_bounds(sb, LIM, x0)
    vec = qp.vectors(x0, np.zeros((20, 2)), first)
    np.testing.assert_allclose(vec.ub[:, 0] * qp.a_scale, first[1])
    np.testing.assert_allclose(vec.lb[:, 0] * qp.a_scale, first[0])
    assert first[1][0] < 0.0  # the joint on its braking chain must brake
    none = first_bounds(None, LIM, x0)
    assert none[0].tolist() == [-3.0, -5.0] and none[1].tolist() == [3.0, 5.0]


def test_receding_horizon_shift_moves_every_constraint_one_stage() -> None:
    qp = build_qp(LIM, MPCConfig(sides=3, horizon=5))
    N = 5
    assert qp.shift[0, :N].tolist() == [1, 2, 3, 4, 4]
    assert qp.shift[0, N:N + 5].tolist() == [N + 1, N + 2, N + 3, N + 4, N + 4]  # velocity rows


@settings(max_examples=30, deadline=None)
@given(lim=wild_joint_limits(), T=wild_periods, h=st.integers(2, 8), seed=st.integers(0, 2**31),
       terminal=st.booleans())
def test_the_braking_rollout_is_feasible_for_the_qp_from_every_certified_state(
        lim: JointLimits, T: float, h: int, seed: int, terminal: bool) -> None:
    """Recursive feasibility, directly: the certificate's rollout meets every row."""
    robot = RobotLimits.from_joints([lim])
    cfg = MPCConfig(period=T, horizon=12, sides=h, terminal_only=terminal)
    try:
        poly = sampled_polygon(lim, h, T)
    except SetError:
        return
    qp = build_qp(robot, cfg, [poly])
    rng = np.random.default_rng(seed)
    V = poly.vertices
    for x in [V[int(rng.integers(len(V)))], rng.dirichlet(np.full(len(V), 0.3)) @ V]:
        sb = StepBounds([poly], robot, T)
        first = first_bounds(sb, robot, np.asarray(x))
        vec = qp.vectors(np.asarray(x), np.zeros((12, 1)), first)
        q, v, us = float(x[0]), float(x[1]), []
        for _ in range(12):
            u = float(braking_acceleration(poly, lim, [q, v], T))
            us.append(u)
            q, v = q + T * v + 0.5 * T * T * u, v + T * u
        z = np.array(us)[None, :] / qp.a_scale[:, None]
        assert qp.violation(z, vec)[0] <= 1e-9


def test_sets_that_are_not_viable_at_the_period_are_refused_at_construction() -> None:
    slow = RobotLimits.symmetric(q=1.0, v=0.05, a=20.0, names=("slow",))
    with pytest.raises(SetError, match=r"^joint 0 \(slow\): the continuous-time polygon is not "
                                       r"viable at T = 0.008 s \(no admissible acceleration"):
        joint_sets(slow, MPCConfig(sides=4, polygon_kind="continuous"))
    user = [optimal_polygon(slow.joint(0), 4)]
    with pytest.raises(SetError, match=r"^joint 0 \(slow\): the user polygon is not viable at "
                                       r"T = 0.008 s .*use position_mode='polygon' with "
                                       r"polygon_kind='sampled'"):
        joint_sets(slow, MPCConfig(polygons=user))
    assert joint_sets(slow, MPCConfig(sides=4))[0] is not None  # sampled: certified


def test_the_paper_robot_builds_one_padded_qp() -> None:
    qp = build_qp(ur10_limits(), MPCConfig(sides=4))
    assert qp.G.shape == (6, 239, 20) and qp.H.shape == (6, 20, 20)
    assert np.allclose(np.linalg.norm(qp.G[0, :239], axis=1), 1.0)
    assert np.all(np.linalg.eigvalsh(qp.H) > 0)
