r"""The MPC's QP as a competent cvxpy user writes it: sparse state-space form, Parameters.

:class:`CvxpyMPC` is written from the paper and the library's *public* pieces (the certified
sets, :func:`~viability.certify.joint_tolerance` and :class:`~viability.certify.StepBounds`), not
from :mod:`viability.mpc.build`, so that agreeing first inputs check our condensed
formulation too. States ``q_j, q̇_j`` (``j = 0 … N``) and inputs ``u_j`` are variables tied by
the double-integrator dynamics; the problem is compiled **once** with ``cvxpy.Parameter``
objects for the state, the reference window and the first input's bounds, and each step only
assigns them and calls ``solve``:

.. math::

    \min \sum_{j=1}^N \|q_j - q^{ref}_j\|^2 + λ \sum_{j=0}^{N-1} \|u_j\|^2 \quad
    \text{s.t.}\quad q̇_{min} + κ_v ≤ q̇_j ≤ q̇_{max} - κ_v,\
    q̈_{min} ≤ u_j ≤ q̈_{max},\ u_0 ∈ [u_{lo}, u_{hi}],

plus, in the viable modes (the same rows the library's MPC imposes, see
:mod:`viability.mpc.build`): the set's rows ``A (q_j, q̇_j) ≤ b + 1.5 h`` on every predicted
state (or on the last one, with the position box on all, ``terminal_only``), and the position
at the middle of every period ``j = 1 … N-1``, ``q_j + T q̇_j / 2 + T² u_j / 8``, within
``[q_min + κ_q, q_max - κ_q]`` (``κ = ε / 2``, :mod:`viability.certify.tolerance`); ``u_0``'s
bounds are the exact admissible interval (:meth:`~viability.certify.StepBounds.acceleration_box`,
computed outside the timed solve). In ``box`` mode the rows are the paper's Eq. 35 and
``u_0`` is only bounded by the acceleration limits.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability.certify import StepBounds, joint_tolerance
from viability.certify.tolerance import RUN_LAND, RUN_LIMIT

__all__ = ["CvxpyMPC", "CvxpyStep"]


@dataclass(frozen=True)
class CvxpyStep:
    """One cvxpy step.

    Attributes:
        u: First input [rad/s²], shape (n,) (NaN when the solver returned none).
        status: cvxpy's status string.
        wall_s: Wall time of assigning the Parameters and ``solve`` [s].
        solve_s: The solver's own time as cvxpy reports it [s] (NaN when not reported).
        iterations: Solver iterations (-1 when not reported).
    """

    u: NDArray[np.float64]
    status: str
    wall_s: float
    solve_s: float
    iterations: int


class CvxpyMPC:
    """The library's MPC QP in cvxpy (module docstring), compiled once.

    Args:
        mpc: A :class:`~viability.mpc.JointSpaceMPC` whose limits, configuration and sets
            are copied (mode ``box``, ``eq8`` or ``polygon``).
        solver: A cvxpy solver name (``"OSQP"``, ``"CLARABEL"``, ``"DAQP"``, ...).
        options: Keyword arguments passed to ``Problem.solve`` (the solver's settings).

    Raises:
        ValueError: For position mode ``none``.
    """

    def __init__(self, mpc: Any, solver: str = "CLARABEL",
                 options: dict[str, Any] | None = None) -> None:
        import cvxpy as cp

        cfg, lim = mpc.config, mpc.limits
        if cfg.position_mode == "none":
            raise ValueError("CvxpyMPC needs position_mode box, eq8 or polygon, got 'none'")
        self.limits, self.config = lim, cfg
        self.solver, self.options = solver, dict(options or {})
        n, N = lim.n, cfg.horizon
        self.n, self.N = n, N
        self.bounds = (StepBounds([s for s in mpc.sets if s is not None], lim, cfg.period,
                                  tol=cfg.tol) if cfg.viable else None)
        self.p_q0, self.p_v0 = cp.Parameter(n), cp.Parameter(n)
        self.p_ref = cp.Parameter((N, n))
        self.p_lo, self.p_hi = cp.Parameter(n), cp.Parameter(n)
        self.prob, self.u = self._problem(mpc.sets)
        self.compile_s = 0.0

    def _problem(self, sets: Any) -> tuple[Any, Any]:
        import cvxpy as cp

        sum_squares: Any = getattr(cp, "sum_squares")  # noqa: B009 (untyped in cvxpy stubs)
        lim, cfg, n, N = self.limits, self.config, self.n, self.N
        T = cfg.period
        q, v, u = cp.Variable((N + 1, n)), cp.Variable((N + 1, n)), cp.Variable((N, n))
        eps = [joint_tolerance(j, T, cfg.tol) for j in lim] if cfg.viable else None
        kq = np.array([RUN_LIMIT * e.q for e in eps]) if eps else np.zeros(n)
        kv = np.array([RUN_LIMIT * e.v for e in eps]) if eps else np.zeros(n)
        cons = [q[0] == self.p_q0, v[0] == self.p_v0,
                q[1:] == q[:-1] + T * v[:-1] + 0.5 * T * T * u, v[1:] == v[:-1] + T * u,
                v[1:] <= lim.v_max - kv, v[1:] >= lim.v_min + kv,
                u[1:] <= lim.a_max, u[1:] >= lim.a_min,
                u[0] <= self.p_hi, u[0] >= self.p_lo]
        box = cfg.position_mode == "box" or (cfg.viable and cfg.terminal_only)
        if box:
            cons += [q[1:] <= lim.q_max - kq, q[1:] >= lim.q_min + kq]
        if cfg.viable and eps is not None:
            stages = [N] if cfg.terminal_only else list(range(1, N + 1))
            for i, s in enumerate(sets):
                A, b = np.asarray(s.A, float), np.asarray(s.b, float)
                beta = b + RUN_LAND * eps[i].rows(A)
                for r in range(len(b)):
                    cons.append(A[r, 0] * q[stages, i] + A[r, 1] * v[stages, i] <= beta[r])
            mid = q[1:N] + 0.5 * T * v[1:N] + T * T / 8.0 * u[1:]
            cons += [mid <= lim.q_max - kq, mid >= lim.q_min + kq]
        cost = sum_squares(q[1:] - self.p_ref) + cfg.lam * sum_squares(u)
        return cp.Problem(cp.Minimize(cost), cons), u

    def first_bounds(self, x0: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
        """``u_0``'s bounds [rad/s²] for state ``x0`` (2 n,): the exact interval or the limits."""
        if self.bounds is None:
            return self.limits.a_min.copy(), self.limits.a_max.copy()
        lo, hi = self.bounds.acceleration_box(x0)
        return lo, np.maximum(lo, hi)

    def step(self, x0: ArrayLike, q_ref: ArrayLike,
             first: tuple[NDArray[np.float64], ...] | None = None) -> CvxpyStep:
        """Solve one step from ``x0`` (2 n,) for ``q_ref`` (N, n).

        Args:
            x0: State.
            q_ref: Reference at steps ``1 … N`` [rad].
            first: ``u_0``'s bounds (default :meth:`first_bounds`, computed before the timer).

        Returns:
            The :class:`CvxpyStep`.
        """
        x = np.asarray(x0, float)
        lo, hi = self.first_bounds(x) if first is None else first
        t0 = time.perf_counter()
        self.p_q0.value, self.p_v0.value = x[:self.n], x[self.n:]
        self.p_ref.value = np.asarray(q_ref, float)
        self.p_lo.value, self.p_hi.value = lo, hi
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # cvxpy's "solution may be inaccurate"
            try:
                self.prob.solve(solver=self.solver, warm_start=True, **self.options)
            except Exception as e:  # a solver error is data here
                return CvxpyStep(u=np.full(self.n, np.nan), status=f"error: {e}"[:80],
                                 wall_s=time.perf_counter() - t0, solve_s=float("nan"),
                                 iterations=-1)
        wall = time.perf_counter() - t0
        stats = getattr(self.prob, "solver_stats", None)
        solve = getattr(stats, "solve_time", None)
        iters = getattr(stats, "num_iters", None)
        val = self.u.value
        return CvxpyStep(u=np.asarray(val[0], float) if val is not None
                         else np.full(self.n, np.nan), status=str(self.prob.status),
                         wall_s=wall, solve_s=float(solve) if solve is not None else float("nan"),
                         iterations=int(iters) if iters is not None else -1)
