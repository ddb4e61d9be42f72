r"""The exact reference: a nonlinear MPC holding every predicted state in the maximal set (Eq. 7).

It solves the paper's Eq. 34 with the position box and, instead of a linear set, Eq. 7 on every
predicted state ``j = 1 … N`` of every joint:

.. math::

    q_j + \frac{\max(\dot q_j, 0)^2}{2 |\ddot q_{min}|} \le q_{max}, \qquad
    q_j - \frac{\max(-\dot q_j, 0)^2}{2 \ddot q_{max}} \ge q_{min}.

Writing the ``if`` of Eq. 7 as ``max(·, 0)²`` is exact (for ``q̇ ≤ 0`` the upper condition is
``q ≤ q_max``, which the position box holds anyway) and continuously differentiable, so IPOPT's
Newton steps are well defined (the second derivative jumps at ``q̇ = 0``). The problem is
written with CasADi's ``Opti`` and handed to IPOPT through ``nlpsol`` (exact Hessian, MUMPS),
warm-started at each step from the previous solution shifted by one step, primal and dual.
Tolerances are IPOPT's defaults (``tol = 1e-8``) unless overridden.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability._validate import check_int, check_positive
from viability.limits import RobotLimits

__all__ = ["IPOPT_OPTIONS", "ExactNMPC", "NMPCStep", "eq7_margin"]

#: IPOPT settings (quiet; warm start from the shifted previous primal-dual solution).
IPOPT_OPTIONS: dict[str, Any] = {
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": False,
    "ipopt.warm_start_init_point": "yes",
    "ipopt.max_iter": 500,
}

_BLOCKS = 7  # dynamics q, dynamics q̇, q̇ bounds, q̈ bounds, q box, Eq. 7 upper, Eq. 7 lower


def eq7_margin(limits: RobotLimits, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]:
    """Largest violation of Eq. 7 and the position box per state, shape (...,) (<= 0 inside).

    Args:
        limits: Robot limits, ``n`` joints.
        q: Positions [rad], shape (..., n).
        qd: Velocities [rad/s], shape (..., n).

    Returns:
        ``max`` over joints and over the upper and lower conditions [rad].

    Examples:
        >>> from viability.paper import ur10_limits
        >>> float(eq7_margin(ur10_limits(), np.zeros(6), np.zeros(6)))
        -3.0
    """
    q, v = np.asarray(q, float), np.asarray(qd, float)
    up = q + np.maximum(v, 0.0) ** 2 / (2 * -limits.a_min) - limits.q_max
    lo = limits.q_min - (q - np.maximum(-v, 0.0) ** 2 / (2 * limits.a_max))
    return np.asarray(np.max(np.maximum(up, lo), axis=-1))


@dataclass(frozen=True)
class NMPCStep:
    """One step of :class:`ExactNMPC`.

    Attributes:
        u: First input [rad/s²], shape (n,).
        status: IPOPT's return status (``"Solve_Succeeded"`` when solved).
        success: Whether IPOPT reports success.
        iterations: IPOPT iterations.
        wall_s: Wall time of the whole step call [s].
        solve_time_s: Wall time of the IPOPT call alone [s] (without the shift and unpacking).
        predicted_q: Predicted positions [rad], shape (N, n), steps 1…N.
        predicted_qd: Predicted velocities [rad/s], shape (N, n).
    """

    u: NDArray[np.float64]
    status: str
    success: bool
    iterations: int
    wall_s: float
    solve_time_s: float
    predicted_q: NDArray[np.float64] = field(repr=False)
    predicted_qd: NDArray[np.float64] = field(repr=False)


class ExactNMPC:
    """Nonlinear MPC of Eq. 34 with the exact maximal set (Eq. 7) on every predicted state.

    Args:
        limits: Robot limits, ``n`` joints.
        period: Sampling period ``T`` [s].
        horizon: ``N`` [steps].
        lam: Weight ``λ`` of the acceleration term.
        ipopt_options: Overrides of :data:`IPOPT_OPTIONS` (CasADi ``nlpsol`` options).

    Examples:
        >>> from viability.paper import ur10_limits
        >>> mpc = ExactNMPC(ur10_limits(), period=0.008, horizon=5, lam=1e-6)
        >>> res = mpc.step(np.zeros(12), np.full((5, 6), 0.01))
        >>> res.success, res.u.shape
        (True, (6,))
    """

    def __init__(self, limits: RobotLimits, period: float = 0.008, horizon: int = 20,
                 lam: float = 1e-6, ipopt_options: dict[str, Any] | None = None) -> None:
        self.limits = limits
        self.T = check_positive("period", period)
        self.N = check_int("horizon", horizon, 1)
        self.lam = float(lam)
        self.options = {**IPOPT_OPTIONS, **(ipopt_options or {})}
        self._build()
        self.reset()

    def _build(self) -> None:
        import casadi as ca

        lim, n, N, T = self.limits, self.limits.n, self.N, self.T
        opti = ca.Opti()
        q, v, u = opti.variable(n, N), opti.variable(n, N), opti.variable(n, N)
        x0, ref = opti.parameter(2 * n), opti.parameter(n, N)
        col = lambda a: ca.repmat(ca.DM(np.asarray(a, float)), 1, N)  # noqa: E731
        q_prev = ca.horzcat(x0[:n], q[:, :N - 1])
        v_prev = ca.horzcat(x0[n:], v[:, :N - 1])
        opti.subject_to(q - q_prev - T * v_prev - 0.5 * T**2 * u == 0)
        opti.subject_to(v - v_prev - T * u == 0)
        opti.subject_to(opti.bounded(col(lim.v_min), v, col(lim.v_max)))
        opti.subject_to(opti.bounded(col(lim.a_min), u, col(lim.a_max)))
        opti.subject_to(opti.bounded(col(lim.q_min), q, col(lim.q_max)))
        up = q + ca.fmax(v, 0) ** 2 / col(2 * -lim.a_min)
        lo = q - ca.fmax(-v, 0) ** 2 / col(2 * lim.a_max)
        opti.subject_to(ca.vec(up - col(lim.q_max)) <= 0)
        opti.subject_to(ca.vec(col(lim.q_min) - lo) <= 0)
        opti.minimize(ca.sumsqr(q - ref) + self.lam * ca.sumsqr(u))
        nlp = {"x": opti.x, "p": opti.p, "f": opti.f, "g": opti.g}
        self._solver = ca.nlpsol("exact_nmpc", "ipopt", nlp, self.options)
        bounds = ca.Function("bounds", [opti.p], [opti.lbg, opti.ubg])
        lbg, ubg = bounds(np.zeros(opti.p.shape[0]))
        self._lbg = np.asarray(lbg, float).ravel()
        self._ubg = np.asarray(ubg, float).ravel()
        if self._lbg.size != _BLOCKS * n * N:
            raise RuntimeError(f"unexpected constraint count {self._lbg.size}")

    def reset(self) -> None:
        """Forget the warm start (the next step starts from rest at ``x0``)."""
        self._x: NDArray[np.float64] | None = None
        self._lam_g: NDArray[np.float64] | None = None
        self._lam_x: NDArray[np.float64] | None = None

    def _shift(self, flat: NDArray[np.float64], blocks: int) -> NDArray[np.float64]:
        n, N = self.limits.n, self.N
        arr = flat.reshape(blocks, N, n)  # column-major (n, N) blocks: step-major rows
        out = np.concatenate([arr[:, 1:], arr[:, -1:]], axis=1)
        return out.reshape(-1)

    def _guess(self, x0: NDArray[np.float64]) -> NDArray[np.float64]:
        if self._x is not None:
            return self._shift(self._x, 3)
        n, N = self.limits.n, self.N
        rest = np.concatenate([np.tile(x0[:n], N), np.tile(x0[n:], N), np.zeros(n * N)])
        return rest

    def step(self, x0: ArrayLike, q_ref: ArrayLike) -> NMPCStep:
        """Solve one step from ``x0`` (shape (2 n,)) for ``q_ref`` (shape (N, n), steps 1…N).

        Returns:
            The :class:`NMPCStep`; the warm start is kept for the next call.
        """
        n, N = self.limits.n, self.N
        t0 = time.perf_counter()
        x = np.asarray(x0, float).reshape(2 * n)
        ref = np.asarray(q_ref, float).reshape(N, n)
        args: dict[str, Any] = {"x0": self._guess(x), "p": np.concatenate([x, ref.ravel()]),
                                "lbg": self._lbg, "ubg": self._ubg}
        if self._lam_g is not None and self._lam_x is not None:
            args["lam_g0"] = self._shift(self._lam_g, _BLOCKS)
            args["lam_x0"] = self._shift(self._lam_x, 3)
        t1 = time.perf_counter()
        sol = self._solver(**args)
        solve_s = time.perf_counter() - t1
        stats = self._solver.stats()
        z = np.asarray(sol["x"], float).ravel()
        self._x = z
        self._lam_g = np.asarray(sol["lam_g"], float).ravel()
        self._lam_x = np.asarray(sol["lam_x"], float).ravel()
        wall = time.perf_counter() - t0
        blocks = z.reshape(3, N, n)
        return NMPCStep(u=blocks[2, 0].copy(), status=str(stats.get("return_status", "")),
                        success=bool(stats.get("success", False)),
                        iterations=int(stats.get("iter_count", -1)), wall_s=wall,
                        solve_time_s=solve_s,
                        predicted_q=blocks[0].copy(), predicted_qd=blocks[1].copy())
