"""The low-level position loop: exact integration, checked against a fine Euler integration."""

from __future__ import annotations

import numpy as np
import pytest

from viability.errors import SetError
from viability.lab.paper import LowLevelLoop

T, KP = 0.008, 7.0


def euler(u: np.ndarray, lag: float, e0: float, steps: int = 4000) -> np.ndarray:
    """Independent reference: integrate the joint and the loop with tiny Euler steps."""
    q_mpc = v_mpc = 0.0
    q_m, v_m = -e0, 0.0
    dt = T / steps
    out = []
    for a in u:
        for _ in range(steps):
            cmd = v_mpc + KP * (q_mpc - q_m)
            if lag > 0:
                v_m += dt * (cmd - v_m) / lag
            else:
                v_m = cmd
            q_m += dt * v_m
            q_mpc += dt * v_mpc + 0.5 * dt * dt * a
            v_mpc += dt * a
        out.append(q_mpc - q_m)
    return np.array(out)


@pytest.mark.parametrize("lag", [0.0, 0.02])
def test_exact_loop_matches_fine_euler_integration(lag: float) -> None:
    u = np.array([3.0, 3.0, -1.0, -3.0, 0.0, 2.0])
    loop = LowLevelLoop(period=T, kp=KP, lag=lag, e=np.array([1e-3]), d=np.array([0.0]))
    if lag == 0.0:
        loop.d = -KP * loop.e
    got = []
    for a in u:
        loop.advance(np.array([a]))
        got.append(float(loop.e[0]))
    np.testing.assert_allclose(got, euler(u, lag, 1e-3), atol=2e-6)


def test_ideal_tracking_from_matched_states_measures_the_mpc_exactly() -> None:
    loop = LowLevelLoop.start(3, T)
    for _ in range(10):
        loop.advance(np.array([3.0, -3.0, 0.5]))
    q, _ = loop.measured(np.array([1.0, 2.0, 3.0]), np.zeros(3))
    np.testing.assert_array_equal(q, [1.0, 2.0, 3.0])


def test_lagged_joint_trails_an_accelerating_mpc() -> None:
    loop = LowLevelLoop.start(1, T, lag=0.03)
    for _ in range(50):
        loop.advance(np.array([3.0]))
    assert loop.e[0] > 1e-4  # measured behind the MPC


def test_negative_lag_is_rejected() -> None:
    with pytest.raises(SetError, match=r"lag must be >= 0, got -0\.1"):
        LowLevelLoop(period=T, lag=-0.1)
