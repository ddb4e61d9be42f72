r"""The low-level joint loop of the paper's experiments, integrated exactly.

The robot's position controller (paper Section 5) commands each joint the velocity

.. math::

    \dot q_{cmd} = \dot q_{mpc}(t) + K_p\,(q_{mpc}(t) - q_m), \qquad K_p = 7\ \mathrm{s^{-1}},

where ``(q_mpc, q̇_mpc)`` is the MPC's own trajectory (piecewise quadratic: the acceleration is
held over each period). We model the loop in continuous time and the joint as **ideal velocity
tracking** (``q̇_m = q̇_cmd``) or, optionally, as a **first-order lag** ``τ v̇_m = q̇_cmd - v_m``.
With ``e = q_mpc - q_m`` and ``d = q̇_mpc - v_m`` the loop is linear with the MPC acceleration
``u`` (constant over a period) as input,

.. math::

    \dot e = d, \qquad \dot d = u - (d + K_p e) / τ \quad (τ > 0); \qquad
    \dot e = -K_p e \quad (τ = 0),

so one period is one exact matrix exponential (no sub-stepping error). With ideal tracking and
matched initial states the measured position equals the MPC's exactly; the lag is what makes
them differ, as on the real robot.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import expm

from viability._validate import check_positive, check_real
from viability.errors import SetError

__all__ = ["LowLevelLoop"]


@dataclass
class LowLevelLoop:
    """Measured joint positions driven by the position loop, one MPC period at a time.

    Attributes:
        period: MPC sampling period ``T`` [s].
        kp: Proportional gain [1/s] (7 in the paper).
        lag: Velocity-tracking time constant ``τ`` [s]; 0 is ideal tracking.
        e: Tracking error ``q_mpc - q_m`` per joint [rad], shape (n,).
        d: Velocity error ``q̇_mpc - v_m`` per joint [rad/s], shape (n,).

    Examples:
        >>> loop = LowLevelLoop(period=0.008, kp=7.0, lag=0.0, e=np.array([1e-3]))
        >>> loop.advance(np.array([2.0])); round(float(loop.e[0]), 8)
        0.00094554
    """

    period: float
    kp: float = 7.0
    lag: float = 0.0
    e: NDArray[np.float64] = field(default_factory=lambda: np.zeros(1))
    d: NDArray[np.float64] = field(default_factory=lambda: np.zeros(1))

    def __post_init__(self) -> None:
        self.period = check_positive("period", self.period)
        self.kp = check_positive("kp", self.kp)
        self.lag = check_real("lag", self.lag)
        if self.lag < 0:
            raise SetError(f"lag must be >= 0, got {self.lag!r}")
        self.e = np.array(self.e, dtype=float, ndmin=1)
        self.d = np.zeros_like(self.e) if self.d.shape != self.e.shape else np.array(self.d)
        if self.lag > 0:
            M = np.zeros((3, 3))
            M[0, 1] = 1.0
            M[1, 0], M[1, 1], M[1, 2] = -self.kp / self.lag, -1.0 / self.lag, 1.0
            self._phi = expm(M * self.period)
        else:
            self._decay = float(np.exp(-self.kp * self.period))

    @classmethod
    def start(cls, n: int, period: float, kp: float = 7.0, lag: float = 0.0) -> LowLevelLoop:
        """A loop of ``n`` joints starting on the MPC's state (zero errors)."""
        return cls(period=period, kp=kp, lag=lag, e=np.zeros(n), d=np.zeros(n))

    def advance(self, u: ArrayLike) -> None:
        """Advance one period with the MPC acceleration ``u`` [rad/s²], shape (n,)."""
        if self.lag > 0:
            s = np.stack([self.e, self.d, np.asarray(u, dtype=float) * np.ones_like(self.e)])
            nxt = self._phi @ s
            self.e, self.d = nxt[0], nxt[1]
        else:
            self.e = self.e * self._decay
            self.d = -self.kp * self.e

    def measured(self, q_mpc: ArrayLike, qd_mpc: ArrayLike) -> tuple[NDArray[np.float64], ...]:
        """Measured ``(q_m, v_m)`` given the MPC's current state, each shape (n,)."""
        return np.asarray(q_mpc) - self.e, np.asarray(qd_mpc) - self.d
