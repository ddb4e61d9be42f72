r"""Pure construction of the condensed, per-joint QP of the paper's Eq. 34 (no solver here).

Each joint is a double integrator sampled at ``T`` with the acceleration held over a period;
the joints are decoupled, so each has its own QP. The decision of joint ``i`` is its ``N``
accelerations, scaled to ``z = u / a_s`` (``a_s = max(|q̈_min|, q̈_max)``, so the simple
bounds are of order one); the states are eliminated (*condensed*):

.. math::

    q = q_0 + t\,\dot q_0 + G_q u, \qquad \dot q = \dot q_0 + G_v u, \qquad
    t = (1..N)\,T,\quad G_q[j-1, k] = T^2 (j - k - \tfrac12),\quad G_v[j-1, k] = T
    \quad (k < j).

The cost of Eq. 34 is ``‖q_des - q‖² + λ‖u‖²``; as ``½ zᵀ H z + fᵀ z`` (divided by ``T⁴`` so
that its entries are of order one, which changes no minimiser)
``H = a_s² (G_qᵀ G_q + λ I) / (T⁴/2)`` — the same for every joint of the same ``a_s`` — and
``f = a_s G_qᵀ (q_0 + t q̇_0 - q_des) / (T⁴/2)``.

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
from contextlib import nullcontext
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability.certify import StepBounds, certify_polygon, sampled_polygon
from viability.certify.tolerance import RUN_LAND, RUN_LIMIT, SHRINK, tolerance
from viability.errors import SetError
from viability.limits import RobotLimits
from viability.mpc.config import MPCConfig
from viability.sets.geometry import ConvexPolygon
from viability.sets.linear import linear_set
from viability.sets.polygon import optimal_polygon

__all__ = [
    "FREE", "CondensedQP", "QPVectors", "build_qp", "horizon_maps", "joint_sets", "shift_map",
]

#: Magnitude of a bound that does not bind (padding rows, one-sided rows).
FREE = 1e30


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


class QPVectors:
    """The vectors of one step, for all joints.

    Each joint's QP is ``min ½zᵀHz + f_iᵀz`` s.t. ``lb ≤ z ≤ ub`` and ``rl ≤ G_i z ≤ ru``;
    the bounds are stored side by side, ``lower = [lb, rl]`` and ``upper = [ub, ru]``, as
    solvers with simple bounds first (DAQP) take them.

    Args:
        f: Linear costs, shape (n, N).
        lb: Lower simple bounds on ``z``, shape (n, N) (or give ``lower``).
        ub: Upper simple bounds, shape (n, N) (or give ``upper``).
        rl: Lower row bounds, shape (n, m) (``-FREE`` where a row has none).
        ru: Upper row bounds, shape (n, m).
        lower: ``[lb, rl]``, shape (n, N + m).
        upper: ``[ub, ru]``, shape (n, N + m).
    """

    __slots__ = ("f", "lower", "upper")

    def __init__(self, f: NDArray[np.float64], lb: NDArray[np.float64] | None = None,
                 ub: NDArray[np.float64] | None = None, rl: NDArray[np.float64] | None = None,
                 ru: NDArray[np.float64] | None = None, *,
                 lower: NDArray[np.float64] | None = None,
                 upper: NDArray[np.float64] | None = None) -> None:
        self.f = f
        self.lower = lower if lower is not None else np.concatenate([lb, rl], axis=1)
        self.upper = upper if upper is not None else np.concatenate([ub, ru], axis=1)

    @property
    def lb(self) -> NDArray[np.float64]:
        """Lower simple bounds, shape (n, N) (a view)."""
        return self.lower[:, :self.f.shape[1]]

    @property
    def ub(self) -> NDArray[np.float64]:
        """Upper simple bounds, shape (n, N) (a view)."""
        return self.upper[:, :self.f.shape[1]]

    @property
    def rl(self) -> NDArray[np.float64]:
        """Lower row bounds, shape (n, m) (a view)."""
        return self.lower[:, self.f.shape[1]:]

    @property
    def ru(self) -> NDArray[np.float64]:
        """Upper row bounds, shape (n, m) (a view)."""
        return self.upper[:, self.f.shape[1]:]


@dataclass(frozen=True, eq=False)
class CondensedQP:
    """The condensed QPs of ``n`` joints over a horizon ``N`` (module docstring).

    Rows of joint ``i``: ``rl ≤ G[i] z ≤ ru`` with ``ru = cu[i] - cq[i] q_0 - cv[i] q̇_0``
    (likewise ``rl`` with ``cl``), so a step's bounds are one broadcast expression.

    Attributes:
        H: Cost Hessian per joint, shape (n, N, N) (positive definite).
        F: ``f = F[i] @ (q_0 + t q̇_0 - q_des)``, shape (n, N, N).
        G: Row matrices, unit rows, shape (n, m, N); padding rows are zero.
        cl: Lower row offsets, shape (n, m) (``-FREE`` for a row without one).
        cu: Upper row offsets, shape (n, m) (``FREE`` for a row without one).
        cq: Row coefficients of ``q_0``, shape (n, m).
        cv: Row coefficients of ``q̇_0``, shape (n, m).
        rows: Real (non-padding) rows per joint, shape (n,).
        a_scale: ``a_s`` per joint [rad/s²], shape (n,) (``u = a_s z``).
        z_lo: Acceleration limits in ``z``, lower, shape (n,).
        z_hi: Upper, shape (n,).
        Gq: Position map, shape (N, N) [s²].
        Gv: Velocity map, shape (N, N) [s].
        t: Prediction times, shape (N,) [s].
        K: Unconstrained minimiser ``z* = -K[i] @ (q_0 + t q̇_0 - q_des)``, shape (n, N, N).
        shift: Receding-horizon map of the constraints (the ``N`` simple bounds, then the
            ``m`` rows): constraint ``c`` of this step is constraint ``shift[i, c]`` of the
            previous step one stage later (itself at the end of the horizon), shape
            (n, N + m); for hot-starting an active set.
    """

    H: NDArray[np.float64]
    F: NDArray[np.float64]
    G: NDArray[np.float64]
    cl: NDArray[np.float64]
    cu: NDArray[np.float64]
    cq: NDArray[np.float64]
    cv: NDArray[np.float64]
    rows: NDArray[np.intp]
    a_scale: NDArray[np.float64]
    z_lo: NDArray[np.float64]
    z_hi: NDArray[np.float64]
    Gq: NDArray[np.float64]
    Gv: NDArray[np.float64]
    t: NDArray[np.float64]
    K: NDArray[np.float64]
    shift: NDArray[np.intp]
    _lower: NDArray[np.float64] = field(init=False, repr=False)
    _upper: NDArray[np.float64] = field(init=False, repr=False)
    _Gb: NDArray[np.float64] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        for name in ("H", "F", "G", "cl", "cu", "cq", "cv", "rows", "a_scale", "z_lo", "z_hi",
                     "Gq", "Gv", "t", "K", "shift"):
            getattr(self, name).setflags(write=False)
        N, n = self.horizon, self.n
        object.__setattr__(self, "_lower", np.concatenate(
            [np.repeat(self.z_lo[:, None], N, axis=1), self.cl], axis=1))
        object.__setattr__(self, "_upper", np.concatenate(
            [np.repeat(self.z_hi[:, None], N, axis=1), self.cu], axis=1))
        object.__setattr__(self, "_Gb", np.concatenate(
            [np.broadcast_to(np.eye(N), (n, N, N)), self.G], axis=1))

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.G.shape[0])

    @property
    def horizon(self) -> int:
        """Horizon ``N`` [steps]."""
        return int(self.G.shape[2])

    @property
    def m(self) -> int:
        """Rows per joint (padded)."""
        return int(self.G.shape[1])

    def error(self, x0: NDArray[np.float64], q_ref: NDArray[np.float64]) -> NDArray[np.float64]:
        """``q_0 + t q̇_0 - q_des`` per joint, shape (n, N); ``x0`` (2 n,), ``q_ref`` (N, n)."""
        n = self.n
        e: NDArray[np.float64] = x0[:n, None] + self.t * x0[n:, None]
        e -= q_ref.T
        return e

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
        n, N = self.n, self.horizon
        q0, v0 = x0[:n, None], x0[n:, None]
        f = np.matmul(self.F, self.error(x0, q_ref)[:, :, None])[:, :, 0]
        off = self.cq * q0
        off += self.cv * v0
        lower, upper = self._lower.copy(), self._upper.copy()
        np.subtract(self.cl, off, out=lower[:, N:])
        np.subtract(self.cu, off, out=upper[:, N:])
        if first is not None:
            np.divide(first[0], self.a_scale, out=lower[:, 0])
            np.divide(first[1], self.a_scale, out=upper[:, 0])
        return QPVectors(f=f, lower=lower, upper=upper)

    def unconstrained(self, x0: NDArray[np.float64], q_ref: NDArray[np.float64]
                      ) -> NDArray[np.float64]:
        """The minimiser without any constraint, ``z*`` per joint, shape (n, N)."""
        return np.asarray(-np.matmul(self.K, self.error(x0, q_ref)[:, :, None])[:, :, 0],
                          dtype=float)

    def violation(self, z: NDArray[np.float64], vec: QPVectors,
                  joints: NDArray[np.intp] | None = None) -> NDArray[np.float64]:
        """Largest violation of any bound or row of each joint's plan ``z`` (n, N), shape (n,).

        In units of ``z`` (rows are unit); ``<= 0`` when feasible; ``inf`` for a non-finite
        plan. With ``joints`` (k,), ``z`` (k, N) holds the plans of those joints only.
        """
        if joints is None:
            return _violation(self._Gb, z, vec.lower, vec.upper)
        return _violation(self._Gb[joints], z, vec.lower[joints], vec.upper[joints])

    def predict(self, x0: NDArray[np.float64], u: NDArray[np.float64]
                ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Predicted ``(q, q̇)`` at steps ``1..N``, each (N, n), from inputs ``u`` (n, N)."""
        n = self.n
        q = x0[None, :n] + self.t[:, None] * x0[None, n:] + self.Gq @ u.T
        return np.asarray(q, dtype=float), np.asarray(x0[None, n:] + self.Gv @ u.T, dtype=float)


def _violation(Gb: NDArray[np.float64], z: NDArray[np.float64], lower: NDArray[np.float64],
               upper: NDArray[np.float64]) -> NDArray[np.float64]:
    """Largest violation of ``lower ≤ [I; G] z ≤ upper`` per joint (``inf`` for NaN)."""
    finite = bool(np.isfinite(z).all())  # the usual case: no warnings to silence
    with nullcontext() if finite else np.errstate(invalid="ignore", over="ignore"):
        gz = np.matmul(Gb, z[:, :, None])[:, :, 0]
        worst: NDArray[np.float64] = np.maximum(gz - upper, lower - gz).max(axis=1)
    if not finite:  # a NaN or inf plan fails the check
        worst[np.isnan(worst)] = np.inf
    return worst


def joint_sets(limits: RobotLimits, config: MPCConfig) -> tuple[ConvexPolygon | None, ...]:
    """The certified set each joint's predicted states are held in (``None`` for none/box).

    ``polygon`` gives :func:`~viability.certify.sampled_polygon` (``polygon_kind="sampled"``,
    the default), or the paper's continuous-time optimum (``"continuous"``), or the user's
    ``polygons``; ``eq8`` gives :func:`~viability.sets.linear_set`. The last three are built
    ``4 ε`` inside the limits where they are ours, and every set is certified for the
    period with the round-off allowance: one that is not is a :class:`SetError` naming the
    joint and the witness, here, at construction — never a silently infeasible QP later.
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
    return tuple(sets)


_Row = tuple[NDArray[np.float64], float, float, float, float, tuple[int, int, int]]


def _joint_rows(limits: RobotLimits, config: MPCConfig, i: int, s: ConvexPolygon | None,
                Gq: NDArray[np.float64], Gv: NDArray[np.float64], t: NDArray[np.float64]
                ) -> list[_Row]:
    """Rows ``(g, lo, up, c_q, c_v, key)`` of one joint, in ``u`` (not yet scaled).

    Each reads ``lo - c_q q_0 - c_v q̇_0 ≤ g u ≤ up - c_q q_0 - c_v q̇_0``;
    ``key = (kind, stage, r)`` identifies it along the horizon.
    """
    N, T = config.horizon, config.period
    j = limits.joint(i)
    viable = s is not None
    eps = tolerance(j, T, config.tol) if viable else None
    kq = RUN_LIMIT * eps.q if eps is not None else 0.0
    kv = RUN_LIMIT * eps.v if eps is not None else 0.0
    rows: list[_Row] = []
    for k in range(N):  # velocity limits at every predicted state
        rows.append((Gv[k], j.v_min + kv, j.v_max - kv, 0.0, 1.0, (0, k, 0)))
    box = config.position_mode == "box" or (viable and config.terminal_only)
    if box:
        for k in range(N):
            rows.append((Gq[k], j.q_min + kq, j.q_max - kq, 1.0, float(t[k]), (1, k, 0)))
    if s is not None and eps is not None:
        A, b = np.asarray(s.A, dtype=float), np.asarray(s.b, dtype=float)
        beta = b + RUN_LAND * eps.rows(A)
        stages = [N - 1] if config.terminal_only else range(N)
        for k in stages:
            for r in range(len(b)):
                g = A[r, 0] * Gq[k] + A[r, 1] * Gv[k]
                rows.append((g, -FREE, float(beta[r]), float(A[r, 0]),
                             float(A[r, 0] * t[k] + A[r, 1]), (2, k, r)))
        for k in range(1, N):  # mid-period positions of periods 1..N-1
            g = Gq[k - 1] + 0.5 * T * Gv[k - 1]
            g = g.copy()
            g[k] += T * T / 8.0
            rows.append((g, j.q_min + kq, j.q_max - kq, 1.0, float(t[k - 1] + 0.5 * T),
                         (3, k, 0)))
    return rows



def shift_map(per: Sequence[Sequence[tuple[Any, ...]]], N: int, m: int) -> NDArray[np.intp]:
    """Where each variable and row of a step's QP stands one step later (warm starts).

    Args:
        per: Per joint, its rows, each ending with a key ``(kind, k, e)``: row ``e`` of kind
            ``kind`` at horizon step ``k``.
        N: Horizon [steps].
        m: Rows per joint (the longest joint's count).

    Returns:
        ``(n, N + m)`` indices: input ``k`` maps to ``k + 1``, a row keyed ``(kind, k, e)`` to
        the row keyed ``(kind, k + 1, e)`` (itself where there is none).
    """
    shift = np.tile(np.arange(N + m), (len(per), 1))
    for i, rows in enumerate(per):
        where = {key: N + r for r, (*_, key) in enumerate(rows)}
        for r, (*_, (kind, k, e)) in enumerate(rows):
            shift[i, N + r] = where.get((kind, k + 1, e), N + r)
        shift[i, :N - 1] = np.arange(1, N)
    return shift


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
    n, N, T = limits.n, config.horizon, config.period
    Gq, Gv, t = horizon_maps(T, N)
    per = [_joint_rows(limits, config, i, s, Gq, Gv, t) for i, s in enumerate(sets)]
    m = max(len(r) for r in per)
    a_s = np.maximum(-limits.a_min, limits.a_max)
    G = np.zeros((n, m, N))
    cl, cu = np.full((n, m), -FREE), np.full((n, m), FREE)
    cq, cv = np.zeros((n, m)), np.zeros((n, m))
    shift = shift_map(per, N, m)
    for i, rows in enumerate(per):
        for r, (g, lo, up, c_q, c_v, _) in enumerate(rows):
            gs = g * a_s[i]
            nrm = float(np.linalg.norm(gs))
            G[i, r] = gs / nrm
            cl[i, r] = lo / nrm if lo > -FREE else -FREE
            cu[i, r] = up / nrm if up < FREE else FREE
            cq[i, r] = c_q / nrm if abs(lo) < FREE or abs(up) < FREE else 0.0
            cv[i, r] = c_v / nrm if abs(lo) < FREE or abs(up) < FREE else 0.0
    scale = 0.5 * T**4
    base = Gq.T @ Gq + config.lam * np.eye(N)
    H = np.stack([a * a * base / scale for a in a_s])
    F = np.stack([a * Gq.T / scale for a in a_s])
    K = np.stack([np.linalg.solve(Hi, Fi) for Hi, Fi in zip(H, F, strict=True)])
    return CondensedQP(H=H, F=F, G=G, cl=cl, cu=cu, cq=cq, cv=cv,
                       rows=np.array([len(r) for r in per], dtype=np.intp), a_scale=a_s,
                       z_lo=limits.a_min / a_s, z_hi=limits.a_max / a_s, Gq=Gq, Gv=Gv, t=t,
                       K=K, shift=shift)


def first_bounds(step: StepBounds | None, limits: RobotLimits, x0: ArrayLike
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The first input's bounds [rad/s²], each (n,).

    The exact admissible interval in the viable modes, the acceleration limits otherwise
    (``step`` None).
    """
    if step is None:
        return limits.a_min.copy(), limits.a_max.copy()
    return step.acceleration_box(x0)
