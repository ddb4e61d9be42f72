r"""What every condensed per-joint MPC QP has, and hands to a backend: :class:`BatchQP`.

Both MPCs of this package condense ``n`` decoupled joints into one small dense QP each, over
the horizon ``N``, in scaled inputs ``z = u / s`` (``s`` per joint: ``a_s`` for
:class:`~viability.mpc.build.CondensedQP`, ``j_s`` for :class:`~viability.mpc.jerk.JerkQP`):

.. math::

    \min_z\ \tfrac12 z^T H_i z + f_i^T z \quad\text{s.t.}\quad
    z_{lo} \le z \le z_{hi},\quad c_l - C_i x_{0,i} \le G_i z \le c_u - C_i x_{0,i},

with ``f_i = F_i e_i`` (``e_i`` the free response's position error over the horizon) and the
first input's simple bound replaced, each step, by the state's exact admissible interval. A
:class:`BatchQP` holds these arrays for all joints, padded to one row count ``m`` (padding
rows are ``0 z`` within ``±FREE``), and builds a step's :class:`QPVectors` and the check of a
plan for all joints at once; a subclass says only how its state enters (:meth:`BatchQP.error`,
:meth:`BatchQP.offsets`). A backend (:mod:`viability.mpc.backend`) reads ``H``, ``G``,
``rows``, ``z_lo``, ``z_hi``, ``shift``, ``n`` and ``horizon``, whatever the MPC.

The rows are built per joint as :class:`Row` (unscaled inputs) and stacked by
:func:`stack_rows`: every row scaled to unit norm in ``z``, so that one solver tolerance means
the same on every row.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from viability._numeric import FREE

__all__ = ["FREE", "BatchQP", "QPVectors", "Row", "RowBlock", "shift_map", "stack_rows"]

Array = NDArray[np.float64]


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
class BatchQP(ABC):
    """The condensed QPs of ``n`` joints over a horizon ``N``, as a backend sees them.

    Rows of joint ``i``: ``rl ≤ G[i] z ≤ ru`` with ``ru = cu[i] - C[i] x0_i`` (likewise
    ``rl`` with ``cl``; :meth:`offsets` computes ``C[i] x0_i``), so a step's bounds are one
    broadcast expression. The arrays are read-only.

    Attributes:
        H: Cost Hessian per joint, shape (n, N, N) (positive definite).
        F: ``f = F[i] @ e`` with ``e`` the position error of :meth:`error`, shape (n, N, N).
        G: Row matrices, unit rows, shape (n, m, N); padding rows are zero.
        cl: Lower row offsets, shape (n, m) (``-FREE`` for a row without one).
        cu: Upper row offsets, shape (n, m) (``FREE`` for a row without one).
        rows: Real (non-padding) rows per joint, shape (n,).
        z_lo: Input limits in ``z``, lower, shape (n,).
        z_hi: Upper, shape (n,).
        shift: Receding-horizon map of the constraints (the ``N`` simple bounds, then the
            ``m`` rows): constraint ``c`` of this step is constraint ``shift[i, c]`` of the
            previous step one stage later (itself at the end of the horizon), shape
            (n, N + m); for hot-starting an active set.
    """

    H: Array
    F: Array
    G: Array
    cl: Array
    cu: Array
    rows: NDArray[np.intp]
    z_lo: Array
    z_hi: Array
    shift: NDArray[np.intp]
    _lower: Array = field(init=False, repr=False)
    _upper: Array = field(init=False, repr=False)
    _Gb: Array = field(init=False, repr=False)

    def __post_init__(self) -> None:
        for name in ("H", "F", "G", "cl", "cu", "rows", "z_lo", "z_hi", "shift"):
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

    @property
    @abstractmethod
    def input_scale(self) -> Array:
        """``s`` per joint (``u = s z``), shape (n,)."""

    @abstractmethod
    def error(self, x0: Array, q_ref: Array) -> Array:
        """The free response's position error ``e`` per joint, shape (n, N)."""

    @abstractmethod
    def offsets(self, x0: Array) -> Array:
        """``C[i] x0_i`` per joint and row, shape (n, m)."""

    def vectors(self, x0: Array, q_ref: Array,
                first: tuple[Array, Array] | None = None) -> QPVectors:
        """The step's vectors for state ``x0`` and ``q_ref`` (N, n), all joints at once.

        Args:
            x0: The state, in the subclass's layout.
            q_ref: Desired positions at steps ``1..N`` [rad].
            first: Bounds ``(lo, hi)`` of the first input per joint (each (n,), in the
                input's units), e.g. the exact admissible interval; default the input limits.

        Returns:
            The :class:`QPVectors`.
        """
        N = self.horizon
        f = np.matmul(self.F, self.error(x0, q_ref)[:, :, None])[:, :, 0]
        off = self.offsets(x0)
        lower, upper = self._lower.copy(), self._upper.copy()
        np.subtract(self.cl, off, out=lower[:, N:])
        np.subtract(self.cu, off, out=upper[:, N:])
        if first is not None:
            np.divide(first[0], self.input_scale, out=lower[:, 0])
            np.divide(first[1], self.input_scale, out=upper[:, 0])
        return QPVectors(f=f, lower=lower, upper=upper)

    def violation(self, z: Array, vec: QPVectors,
                  joints: NDArray[np.intp] | None = None) -> Array:
        """Largest violation of any bound or row of each joint's plan ``z`` (n, N), shape (n,).

        In units of ``z`` (rows are unit); ``<= 0`` when feasible; ``inf`` for a plan with a
        non-finite or huge (``|z| > 1e150``) entry, which is not multiplied out (no overflow,
        no warning). With ``joints`` (k,), ``z`` (k, N) holds the plans of those joints only.
        """
        if joints is None:
            return _worst(self._Gb, z, vec.lower, vec.upper)
        return _worst(self._Gb[joints], z, vec.lower[joints], vec.upper[joints])

    def check(self, z: Array, vec: QPVectors, joints: NDArray[np.intp] | None = None
              ) -> tuple[Array, Array]:
        """:meth:`violation` and each plan's scale, ``1 + max |[I; G] z|``, both shape (n,).

        A relative test of a plan reads ``violation <= tol * scale``: the criterion a
        solver's own relative tolerance meets (OSQP's ``eps_abs + eps_rel max(‖Az‖, ‖y‖)``),
        so that a plan accurate to the solver's tolerance on rows of value ~10 is not rejected
        for being 1e-9 off in absolute terms. ``scale`` is 1 where ``violation`` is ``inf``.
        """
        if joints is None:
            return _violation(self._Gb, z, vec.lower, vec.upper)
        return _violation(self._Gb[joints], z, vec.lower[joints], vec.upper[joints])


#: Plans with an entry beyond this are not multiplied out (they fail every check): ``[I; G] z``
#: of unit rows stays below ``sqrt(N) 1e150``, far from overflow.
_HUGE = 1e150


def _violation(Gb: NDArray[np.float64], z: NDArray[np.float64], lower: NDArray[np.float64],
               upper: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Largest violation of ``lower ≤ [I; G] z ≤ upper`` per joint, and ``1 + max |[I; G] z|``.

    ``(inf, 1)`` for a plan with a NaN, infinite or huge entry.
    """
    gz = _rows(Gb, z)
    worst: NDArray[np.float64] = np.maximum(gz - upper, lower - gz).max(axis=1)
    scale: NDArray[np.float64] = np.abs(gz).max(axis=1)
    scale += 1.0
    scale[np.isinf(worst)] = 1.0
    return worst, scale


def _worst(Gb: NDArray[np.float64], z: NDArray[np.float64], lower: NDArray[np.float64],
           upper: NDArray[np.float64]) -> NDArray[np.float64]:
    """The violation of :func:`_violation` alone (the controller's usual, absolute test)."""
    gz = _rows(Gb, z)
    worst: NDArray[np.float64] = np.maximum(gz - upper, lower - gz).max(axis=1)
    return worst


def _rows(Gb: NDArray[np.float64], z: NDArray[np.float64]) -> NDArray[np.float64]:
    """``[I; G] z`` per joint; ``inf`` on every row of a plan with a bad entry (no warning)."""
    if not z.size or (-_HUGE <= z.min() and z.max() <= _HUGE):  # usual (NaN compares False)
        gz: NDArray[np.float64] = np.matmul(Gb, z[:, :, None])[:, :, 0]
        return gz
    bad: NDArray[np.bool_] = np.asarray(~(np.abs(z) <= _HUGE).all(axis=1))
    out: NDArray[np.float64] = np.matmul(Gb, np.where(bad[:, None], 0.0, z)[:, :, None])[:, :, 0]
    out[bad] = np.inf
    return out


class Row(NamedTuple):
    """One row of one joint, in the unscaled inputs ``u``: ``lo - c·x0 ≤ g u ≤ up - c·x0``.

    Attributes:
        g: Coefficients of the ``N`` inputs, shape (N,).
        lo: Lower bound (``-FREE``: none).
        up: Upper bound (``FREE``: none).
        c: Coefficients of the joint's initial state (its components, in order).
        key: ``(kind, stage, index)``: the same row one stage later has ``stage + 1``
            (:func:`shift_map`).
    """

    g: Array
    lo: float
    up: float
    c: Sequence[float] | Array
    key: tuple[int, int, int]


class RowBlock(NamedTuple):
    """The stacked rows of :func:`stack_rows` (shapes of :class:`BatchQP`; ``C`` (n, m, k))."""

    G: Array
    cl: Array
    cu: Array
    C: Array
    rows: NDArray[np.intp]
    shift: NDArray[np.intp]


def stack_rows(per: Sequence[Sequence[Row]], scale: Array, horizon: int, width: int
               ) -> RowBlock:
    """Every joint's rows in ``z = u / scale[i]``, each scaled to unit norm, padded to ``m``.

    Args:
        per: Per joint, its rows.
        scale: The input scale per joint, shape (n,).
        horizon: ``N``.
        width: Components of a joint's state (2: ``(q, q̇)``; 3: ``(q, q̇, q̈)``).

    Returns:
        ``G``, ``cl``, ``cu``, ``C`` (a row bounded on neither side keeps ``C = 0``), the real
        rows per joint and the :func:`shift_map`.
    """
    n, N = len(per), horizon
    m = max(len(r) for r in per)
    G = np.zeros((n, m, N))
    cl, cu = np.full((n, m), -FREE), np.full((n, m), FREE)
    C = np.zeros((n, m, width))
    for i, rows in enumerate(per):
        for r, row in enumerate(rows):
            gs = row.g * scale[i]
            nrm = float(np.linalg.norm(gs))
            G[i, r] = gs / nrm
            cl[i, r] = row.lo / nrm if row.lo > -FREE else -FREE
            cu[i, r] = row.up / nrm if row.up < FREE else FREE
            if abs(row.lo) < FREE or abs(row.up) < FREE:
                C[i, r] = np.asarray(row.c, dtype=float) / nrm
    return RowBlock(G=G, cl=cl, cu=cu, C=C, rows=np.array([len(r) for r in per], dtype=np.intp),
                    shift=shift_map(per, N, m))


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
