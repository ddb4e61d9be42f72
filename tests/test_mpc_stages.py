"""Rows as stage combinations (viability.mpc.stages): every row the builders make fits, exactly.

The compiled plan check evaluates ``G z`` from these fits; here they are checked against ``G``
itself over the configurations a user can build (modes, terminal rows, periods from 1 µs,
polygons of 3 to 50 edges, horizons from 1, random limits over orders of magnitude, the jerk
MPC's rows), and the two ways a fit must be refused.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from viability.jerk import JerkLimits
from viability.limits import JointLimits, RobotLimits
from viability.mpc import JerkMPC, JerkMPCConfig, JointSpaceMPC, MPCConfig
from viability.mpc.build import horizon_maps
from viability.mpc.stages import FIT_TOL, stage_rows
from viability.paper import ur10_limits


def _values(fit: Any, basis: np.ndarray, z: np.ndarray) -> np.ndarray:
    """``G z`` from the fit, as the kernel computes it, per joint and row."""
    resp = np.einsum("bkj,ij->ibk", basis, z)                    # (n, nb, N)
    nxt = np.concatenate([z[:, 1:], np.zeros((z.shape[0], 1))], axis=1)
    at = np.take_along_axis
    s = fit.stage
    out = fit.coef[..., -1] * at(nxt, s, axis=1)
    for b in range(basis.shape[0]):
        out += fit.coef[..., b] * at(resp[:, b], s, axis=1)
    return np.asarray(out)


def _check(G: np.ndarray, rows: np.ndarray, maps: list[np.ndarray], seed: int = 0) -> None:
    basis = np.stack([m / np.abs(m).max() for m in maps])
    fit = stage_rows(G, rows, basis)
    assert fit.ok.all(), fit.error
    assert (fit.error <= FIT_TOL).all()
    z = np.random.default_rng(seed).uniform(-1.0, 1.0, (G.shape[0], G.shape[2]))
    want = np.einsum("imk,ik->im", G, z)
    real = np.arange(G.shape[1])[None, :] < rows[:, None]
    got = _values(fit, basis, z)
    scale = np.abs(G).sum(axis=2)  # ‖g‖₁ max |z| bounds |g z|
    assert (np.abs(got - want)[real] <= 1e-13 * (1.0 + scale[real])).all()
    assert not fit.coef[~real].any() and not fit.stage[~real].any()  # padding rows: zero


@pytest.mark.parametrize("config", [
    {}, {"position_mode": "none"}, {"position_mode": "box"}, {"position_mode": "eq8"},
    {"terminal_only": True}, {"sides": 3}, {"sides": 12}, {"period": 1e-3},
    {"period": 0.05, "horizon": 5}, {"horizon": 1}, {"horizon": 2}, {"horizon": 50},
])
def test_every_row_of_the_acceleration_mpc_fits(config: dict[str, Any]) -> None:
    qp = JointSpaceMPC(ur10_limits(), MPCConfig(core="python", **config)).qp
    _check(np.asarray(qp.G), qp.rows, [qp.Gq, qp.Gv])


def test_fits_hold_over_orders_of_magnitude_short_periods_and_many_edges() -> None:
    rng = np.random.default_rng(11)
    for k in range(6):
        q = 10.0 ** rng.uniform(-2, 2)
        joint = JointLimits.symmetric(q=q, v=q * 10.0 ** rng.uniform(-1, 2),
                                      a=q * 10.0 ** rng.uniform(0, 4))
        off = 10.0 ** rng.uniform(-1, 3)
        shifted = JointLimits(q_min=joint.q_min + off, q_max=joint.q_max + off,
                              v_min=joint.v_min, v_max=joint.v_max,
                              a_min=joint.a_min, a_max=joint.a_max)
        lim = RobotLimits.from_joints([joint, shifted])
        T = float(10.0 ** rng.uniform(-6, -2)) if k % 2 else 1e-6
        sides = int(rng.choice([3, 8, 50]))
        try:
            qp = JointSpaceMPC(lim, MPCConfig(core="python", period=T, sides=sides,
                                              horizon=int(rng.integers(3, 25)))).qp
        except Exception as e:  # a joint with no room at this period is refused: no QP
            assert "room" in str(e) or "viable" in str(e), e
            continue
        _check(np.asarray(qp.G), qp.rows, [qp.Gq, qp.Gv], seed=k)


def test_every_row_of_the_jerk_mpc_fits() -> None:
    lims = [JerkLimits(q_min=-0.3, q_max=0.5, v_min=-1.5, v_max=2.0, a_min=-4.0, a_max=6.0,
                       j_min=-60.0, j_max=40.0),
            JerkLimits(q_min=998.0, q_max=1003.0, v_min=-2.0, v_max=2.0, a_min=-20.0,
                       a_max=20.0, j_min=-2000.0, j_max=2000.0)]
    for mode in ("box", "polytope"):
        qp = JerkMPC(lims, JerkMPCConfig(core="python", period=0.01, horizon=12,
                                         mode=mode)).qp
        _check(np.asarray(qp.G), qp.rows, [qp.Gq, qp.Gv, qp.Ga])


def test_a_row_that_is_no_stage_combination_fails_its_joint_only() -> None:
    Gq, Gv, _ = horizon_maps(0.01, 6)
    basis = np.stack([Gq / Gq.max(), Gv / Gv.max()])
    G = np.zeros((2, 3, 6))
    G[0, 0], G[0, 1] = Gv[4] / Gv.max(), Gq[2] / Gq.max()
    G[1, 0] = Gv[3] / Gv.max()
    G[1, 1] = np.random.default_rng(0).uniform(-1.0, 1.0, 6)  # dense: no stage gives it
    fit = stage_rows(G, np.array([2, 2]), basis)
    assert fit.ok.tolist() == [True, False]
    assert fit.error[1] > 1e-3 and fit.error[0] <= FIT_TOL


def test_maps_that_look_ahead_fit_no_joint() -> None:
    Gq, Gv, _ = horizon_maps(0.01, 4)
    G = Gv[None, :3] / Gv.max()
    ahead = np.stack([Gq.T, Gv])  # not lower triangular: a stage would read later inputs
    fit = stage_rows(G, np.array([3]), ahead)
    assert not fit.ok.any() and np.isinf(fit.error).all()


def test_a_fit_whose_terms_cancel_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    """Maps nearly parallel: the row is their combination only with coefficients of 1e6 that
    cancel, whose round-off would swamp FIT_TOL; such a joint keeps the dense product."""
    from viability.mpc import stages

    Gq, Gv, _ = horizon_maps(1.0, 5)
    near = np.stack([Gv, Gv + 1e-6 * Gq])  # lower triangular, nearly the same map
    G = (Gq[3] / np.abs(Gq[3]).sum())[None, None, :]
    assert not stage_rows(G, np.array([1]), near).ok[0]
    monkeypatch.setattr(stages, "CANCEL_MAX", 1e30)  # the same fit, cancellation allowed:
    exact = stage_rows(G, np.array([1]), near)      # it reproduces the row (to 1e-10 here)
    assert exact.error[0] < 1e-9
    assert np.abs(exact.coef[0, 0, :2]).max() > 1e5  # ... by terms of 1e5 and more
