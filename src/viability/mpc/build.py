r"""Pure construction of the condensed, per-joint QP of the paper's Eq. 34 (no solver here).

Each joint is a double integrator sampled at ``T`` with the acceleration held over a period;
the joints are decoupled, so each has its own QP. The decision of joint ``i`` is its ``N``
accelerations, scaled to ``z = u / a_s`` with ``a_s = min(max(|q̈_min|, q̈_max), R / T²)``
(``R`` the position range): the simple bounds are of order one, unless one period at full
acceleration would carry the joint further than its whole range; then the scale is what one
period can use before the position rows bind, so that the feasible set still spans an order
of one in ``z`` (a joint that full acceleration carries 1e11 times across its range in one
period is not squeezed into a sliver of 1e-11 that DAQP's absolute tolerances cannot
resolve, and called infeasible). The velocity span is not used the same way: on a
velocity-limited joint with a far target, ``z`` scaled by ``V_s / T`` put the unconstrained
minimiser at 1e11 and DAQP failed or missed the plan check; the states are eliminated
(*condensed*):

.. math::

    q = q_0 + t\,\dot q_0 + G_q u, \qquad \dot q = \dot q_0 + G_v u, \qquad
    t = (1..N)\,T,\quad G_q[j-1, k] = T^2 (j - k - \tfrac12),\quad G_v[j-1, k] = T
    \quad (k < j).

The cost of Eq. 34 is ``‖q_des - q‖² + λ‖u‖²``; as ``½ zᵀ H z + fᵀ z``, divided by
``2 a_s² d`` with ``d`` the largest diagonal entry of ``G_qᵀ G_q + λ I`` (which changes no
minimiser, and makes the Hessian's largest entry 1 whatever the period, weight and limits):
``H = (G_qᵀ G_q + λ I) / d`` — the same for every joint — and
``f = G_qᵀ (q_0 + t q̇_0 - q_des) / (a_s d)``.

**Constraints** ``l ≤ G z ≤ u`` per joint, every row scaled to unit norm (so that one solver
tolerance means the same on every row, in units of ``z``):

* velocity limits at every predicted state;
* the set's rows ``A (q_j, q̇_j) ≤ b`` on every predicted state (Eqs. 36–38), or on the last
  one only (``terminal_only``, with the position box on every state);
* the position box on every state (Eq. 35) in ``box`` mode;
* in the viable modes, the position at the *middle* of every period ``j ≥ 1``
  (``q_j + T q̇_j/2 + T² u_j/8``) within the limits: a necessary condition of the position
  staying within them between samples (the first period is handled exactly, below).

In the viable modes every bound is that of the *runtime* column of
:mod:`viability.certify.tolerance` (set rows relaxed by ``1.5 h``, limits tightened by
``ε/2``), and the first input's simple bound is the exact admissible interval of the state
(:class:`~viability.certify.StepBounds`: inter-sample position, velocity, next state in the
set). So the braking law's rollout is a feasible point of the QP from every state of the
certified set (its inputs meet every one of these rows by construction): the QP is never
infeasible there, and a first input within its bound keeps the joint in the set for ever.
In ``none``/``box`` mode the rows are the paper's, exactly, and the first input is only
bounded by the acceleration limits.

All joints are padded to one row count (padding rows are free), so that every vector of a
step is built for all joints at once: :meth:`CondensedQP.vectors`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability.certify import StepBounds, certify_polygon, sampled_polygon
from viability.certify.sampled import room_allowance
from viability.certify.tolerance import RUN_LAND, RUN_LIMIT, SHRINK, tolerance
from viability.certify.trust import record_certified
from viability.errors import SetError
from viability.limits import RobotLimits
from viability.mpc.config import MPCConfig
from viability.mpc.qp import FREE, BatchQP, QPVectors, Row, shift_map, stack_rows
from viability.sets.geometry import ConvexPolygon
from viability.sets.linear import linear_set
from viability.sets.polygon import optimal_polygon

# FREE, QPVectors and shift_map live in viability.mpc.qp (shared with the jerk MPC); they are
# still importable from here.
__all__ = [
    "FREE", "CondensedQP", "QPVectors", "build_qp", "horizon_maps", "input_scale", "joint_sets",
    "shift_map",
]


def horizon_maps(period: float, horizon: int) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                                      NDArray[np.float64]]:
    """``(G_q, G_v, t)`` of the module docstring: shapes (N, N), (N, N), (N,).

    Examples:
        >>> Gq, Gv, t = horizon_maps(1.0, 3)
        >>> Gq.tolist(), t.tolist()
        ([[0.5, 0.0, 0.0], [1.5, 0.5, 0.0], [2.5, 1.5, 0.5]], [1.0, 2.0, 3.0])
    """
    T, N = float(period), int(horizon)
    j = np.arange(1, N + 1)[:, None]
    k = np.arange(N)[None, :]
    Gq = np.where(k < j, T * T * (j - k - 0.5), 0.0)
    Gv = np.where(k < j, T, 0.0)
    return Gq, Gv, T * np.arange(1, N + 1, dtype=float)


@dataclass(frozen=True, eq=False)
class CondensedQP(BatchQP):
    """The condensed QPs of ``n`` joints over a horizon ``N`` (module docstring).

    The arrays of :class:`~viability.mpc.qp.BatchQP` (``H``, ``F``, ``G``, ``cl``, ``cu``,
    ``rows``, ``z_lo``, ``z_hi``, ``shift``; ``f = F[i] @ (q_0 + t q̇_0 - q_des)``), and the
    state's coefficients: rows of joint ``i`` read ``rl ≤ G[i] z ≤ ru`` with
    ``ru = cu[i] - cq[i] q_0 - cv[i] q̇_0`` (likewise ``rl`` with ``cl``).

    Attributes:
        cq: Row coefficients of ``q_0``, shape (n, m).
        cv: Row coefficients of ``q̇_0``, shape (n, m).
        a_scale: ``a_s`` per joint [rad/s²], shape (n,) (``u = a_s z``).
        Gq: Position map, shape (N, N) [s²].
        Gv: Velocity map, shape (N, N) [s].
        t: Prediction times, shape (N,) [s].
        K: Unconstrained minimiser ``z* = -K[i] @ (q_0 + t q̇_0 - q_des)``, shape (n, N, N).
    """

    cq: NDArray[np.float64]
    cv: NDArray[np.float64]
    a_scale: NDArray[np.float64]
    Gq: NDArray[np.float64]
    Gv: NDArray[np.float64]
    t: NDArray[np.float64]
    K: NDArray[np.float64]

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("cq", "cv", "a_scale", "Gq", "Gv", "t", "K"):
            getattr(self, name).setflags(write=False)

    @property
    def input_scale(self) -> NDArray[np.float64]:
        """``a_s`` per joint [rad/s²]."""
        return self.a_scale

    def error(self, x0: NDArray[np.float64], q_ref: NDArray[np.float64]) -> NDArray[np.float64]:
        """``q_0 + t q̇_0 - q_des`` per joint, shape (n, N); ``x0`` (2 n,), ``q_ref`` (N, n)."""
        n = self.n
        e: NDArray[np.float64] = x0[:n, None] + self.t * x0[n:, None]
        e -= q_ref.T
        return e

    def offsets(self, x0: NDArray[np.float64]) -> NDArray[np.float64]:
        """``cq q_0 + cv q̇_0`` per joint and row, shape (n, m); ``x0`` (2 n,)."""
        n = self.n
        off: NDArray[np.float64] = self.cq * x0[:n, None]
        off += self.cv * x0[n:, None]
        return off

    def vectors(self, x0: NDArray[np.float64], q_ref: NDArray[np.float64],
                first: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
                ) -> QPVectors:
        """The step's vectors for ``x0`` (2 n,) and ``q_ref`` (N, n), all joints at once.

        Args:
            x0: Stacked state ``(q_1..q_n, q̇_1..q̇_n)`` [rad, rad/s].
            q_ref: Desired positions at steps ``1..N`` [rad].
            first: Bounds ``(lo, hi)`` [rad/s²] of the first input per joint (each (n,)),
                e.g. the exact admissible interval; default the acceleration limits.

        Returns:
            The :class:`QPVectors`.
        """
        return super().vectors(x0, q_ref, first)

    def unconstrained(self, x0: NDArray[np.float64], q_ref: NDArray[np.float64]
                      ) -> NDArray[np.float64]:
        """The minimiser without any constraint, ``z*`` per joint, shape (n, N)."""
        return np.asarray(-np.matmul(self.K, self.error(x0, q_ref)[:, :, None])[:, :, 0],
                          dtype=float)

    def predict(self, x0: NDArray[np.float64], u: NDArray[np.float64]
                ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Predicted ``(q, q̇)`` at steps ``1..N``, each (N, n), from inputs ``u`` (n, N)."""
        n = self.n
        q = x0[None, :n] + self.t[:, None] * x0[None, n:] + self.Gq @ u.T
        return np.asarray(q, dtype=float), np.asarray(x0[None, n:] + self.Gv @ u.T, dtype=float)


def joint_sets(limits: RobotLimits, config: MPCConfig) -> tuple[ConvexPolygon | None, ...]:
    """The certified set each joint's predicted states are held in (``None`` for none/box).

    ``polygon`` gives :func:`~viability.certify.sampled_polygon` (``polygon_kind="sampled"``,
    the default), or the paper's continuous-time optimum (``"continuous"``), or the user's
    ``polygons``; ``eq8`` gives :func:`~viability.sets.linear_set`. The last three are built
    ``4 ε`` inside the limits where they are ours, and every set is certified for the
    period with the round-off allowance: one that is not is a :class:`SetError` naming the
    joint and the witness, here, at construction — never a silently infeasible QP later.
    A joint whose allowance leaves no room at the period
    (:func:`~viability.certify.tolerance.room_error`) is refused before any set is searched
    for, so a refusal costs milliseconds, not the other joints' searches.
    """
    mode = config.position_mode
    if mode in ("none", "box"):
        return (None,) * limits.n
    T, rho = config.period, config.tol
    if config.polygons is not None:
        if len(config.polygons) != limits.n:
            raise SetError(f"polygons must hold one polygon per joint ({limits.n}), got "
                           f"{len(config.polygons)}")
        sets = list(config.polygons)
    elif mode == "polygon" and config.polygon_kind == "sampled":
        for i, j in enumerate(limits):  # refused before any joint's search, not after it
            try:
                room_allowance(j, T, "acceleration", rho)
            except SetError as e:
                raise SetError(f"joint {i}: {e}") from e
        return tuple(sampled_polygon(j, config.sides, T, tol=rho) for j in limits)
    else:
        inner = [tolerance(j, T, rho).inset(j, SHRINK) for j in limits]
        sets = [linear_set(j) if mode == "eq8" else optimal_polygon(j, config.sides)
                for j in inner]
    for i, (s, j) in enumerate(zip(sets, limits, strict=True)):
        cert = certify_polygon(s, j, T, rho)
        if not cert.viable:
            what = "user polygon" if config.polygons is not None else (
                "Eq. 8 set" if mode == "eq8" else "continuous-time polygon")
            reason = cert.witness.reason if cert.witness is not None else ""
            raise SetError(f"joint {i} ({j.name or 'unnamed'}): the {what} is not viable at "
                           f"T = {T:g} s ({reason}); use position_mode='polygon' with "
                           f"polygon_kind='sampled' (sampled_polygon) instead")
        record_certified(s, j, T, "acceleration", rho)  # StepBounds trusts it, not re-certifies
    return tuple(sets)


def _joint_rows(limits: RobotLimits, config: MPCConfig, i: int, s: ConvexPolygon | None,
                Gq: NDArray[np.float64], Gv: NDArray[np.float64], t: NDArray[np.float64]
                ) -> list[Row]:
    """Rows of one joint, in ``u`` (not yet scaled): :class:`~viability.mpc.qp.Row`.

    Each reads ``lo - c_q q_0 - c_v q̇_0 ≤ g u ≤ up - c_q q_0 - c_v q̇_0`` with
    ``c = (c_q, c_v)``; ``key = (kind, stage, r)`` identifies it along the horizon.
    """
    N, T = config.horizon, config.period
    j = limits.joint(i)
    viable = s is not None
    eps = tolerance(j, T, config.tol) if viable else None
    kq = RUN_LIMIT * eps.q if eps is not None else 0.0
    kv = RUN_LIMIT * eps.v if eps is not None else 0.0
    rows: list[Row] = []
    for k in range(N):  # velocity limits at every predicted state
        rows.append(Row(Gv[k], j.v_min + kv, j.v_max - kv, (0.0, 1.0), (0, k, 0)))
    box = config.position_mode == "box" or (viable and config.terminal_only)
    if box:
        for k in range(N):
            rows.append(Row(Gq[k], j.q_min + kq, j.q_max - kq, (1.0, float(t[k])), (1, k, 0)))
    if s is not None and eps is not None:
        A, b = np.asarray(s.A, dtype=float), np.asarray(s.b, dtype=float)
        beta = b + RUN_LAND * eps.rows(A)
        stages = [N - 1] if config.terminal_only else range(N)
        for k in stages:
            for r in range(len(b)):
                g = A[r, 0] * Gq[k] + A[r, 1] * Gv[k]
                rows.append(Row(g, -FREE, float(beta[r]),
                                (float(A[r, 0]), float(A[r, 0] * t[k] + A[r, 1])), (2, k, r)))
        for k in range(1, N):  # mid-period positions of periods 1..N-1
            g = Gq[k - 1] + 0.5 * T * Gv[k - 1]
            g = g.copy()
            g[k] += T * T / 8.0
            rows.append(Row(g, j.q_min + kq, j.q_max - kq, (1.0, float(t[k - 1] + 0.5 * T)),
                            (3, k, 0)))
    return rows


def build_qp(limits: RobotLimits, config: MPCConfig,
             sets: Sequence[ConvexPolygon | None] | None = None) -> CondensedQP:
    """The robot's condensed QPs (module docstring), built once.

    Args:
        limits: Robot limits, ``n`` joints.
        config: The MPC configuration.
        sets: Per-joint certified sets (default :func:`joint_sets`).

    Returns:
        The :class:`CondensedQP`.

    Examples:
        >>> from viability.paper import ur10_limits
        >>> qp = build_qp(ur10_limits(), MPCConfig(sides=4))
        >>> qp.n, qp.horizon, qp.m  # 20 velocity + 20 x 10 polygon + 19 mid-period rows
        (6, 20, 239)
    """
    sets = joint_sets(limits, config) if sets is None else tuple(sets)
    N, T = config.horizon, config.period
    Gq, Gv, t = horizon_maps(T, N)
    per = [_joint_rows(limits, config, i, s, Gq, Gv, t) for i, s in enumerate(sets)]
    a_s = input_scale(limits, T)
    blk = stack_rows(per, a_s, N, 2)
    base = Gq.T @ Gq + config.lam * np.eye(N)
    # The cost divided by its Hessian's largest diagonal entry, which moves no minimiser:
    # scaled by T⁴ only, ``a_s² λ / T⁴`` reached 1e15 at short periods, and DAQP's pivot tests
    # (absolute) then took every dual pivot for zero and answered z = 0 with rows broken.
    c = 1.0 / float(np.max(np.diag(base)))
    H = np.repeat((c * base)[None], len(a_s), axis=0)
    F = np.stack([(c / a) * Gq.T for a in a_s])
    K = np.stack([np.linalg.solve(Hi, Fi) for Hi, Fi in zip(H, F, strict=True)])
    return CondensedQP(H=H, F=F, G=blk.G, cl=blk.cl, cu=blk.cu,
                       cq=np.ascontiguousarray(blk.C[:, :, 0]),
                       cv=np.ascontiguousarray(blk.C[:, :, 1]), rows=blk.rows, a_scale=a_s,
                       z_lo=limits.a_min / a_s, z_hi=limits.a_max / a_s, Gq=Gq, Gv=Gv, t=t,
                       K=K, shift=blk.shift)


def input_scale(limits: RobotLimits, period: float) -> NDArray[np.float64]:
    """The scale ``a_s`` of each joint's inputs (module docstring) [rad/s²], shape (n,).

    Examples:
        >>> from viability.limits import JointLimits
        >>> fast = JointLimits.symmetric(q=1.0, v=2.0, a=3.0)   # a T² < R
        >>> thin = JointLimits.symmetric(q=1e-8, v=0.05, a=30.0)  # R / T² < a
        >>> [float(f"{s:.3g}") for s in input_scale(RobotLimits.from_joints([fast, thin]), 0.01)]
        [3.0, 0.0002]
    """
    T = float(period)
    a_s = np.maximum(-limits.a_min, limits.a_max)
    scale: NDArray[np.float64] = np.minimum(a_s, (limits.q_max - limits.q_min) / (T * T))
    return scale


def first_bounds(step: StepBounds | None, limits: RobotLimits, x0: ArrayLike
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The first input's bounds [rad/s²], each (n,).

    The exact admissible interval in the viable modes, the acceleration limits otherwise
    (``step`` None).
    """
    if step is None:
        return limits.a_min.copy(), limits.a_max.copy()
    return step.acceleration_box(x0)
