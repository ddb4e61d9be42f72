r"""The compiled numpy path of :class:`~viability.certify.batch.BatchStepBounds`: one numba loop.

:class:`BatchCore` packs the tables of every environment's
:class:`~viability.certify.StepBounds` as :class:`~viability.certify.compiled.StepCore` does
for one robot, one after the other, and its kernels loop over the robots of a batch of
states (the flattened leading axes, ``(M, 2 n)``; robot ``m`` is in environment ``m mod E``)
and their joints, with the elements of :mod:`viability.certify.compiled` (its tables, its
numpy-exact minimum and maximum, its position cap) and the operations of its per-joint
bodies (:func:`~viability.certify.compiled.joint_box`,
:func:`~viability.certify.compiled.joint_inside`), which are those of the array-API path in
its order, numpy's minimum and maximum (NaN first, ties to the second), so that every
result is bit for bit the array-API numpy path's. Every joint of a chunk of robots
(:data:`_CHUNK`), then the next chunk: each row of a set is one loop over the chunk's
robots (which the compiler vectorises), no temporary array of the batch.

What the kernels leave to Python: the braking law's least-violation search of the joints
whose box is empty (outside the set; rare), which runs on the array-API path for just those
joints (:meth:`BatchCore.recover`).

Imported only by :class:`~viability.certify.batch.BatchStepBounds` at construction, when
:func:`viability._compiled.compiled_core` says the compiled core runs. Kernels cached on
disk (``@njit(cache=True)``). Serial loops: on the 2 shared cores this was measured on,
``parallel=True`` (``prange`` over the robots, on an earlier scalar form of these kernels)
was four times slower at 4,096 robots and its results were not identical, so the kernels
stay on one thread.

Internal: the kernels take validated float64 arrays, C-contiguous, of the shapes named.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from viability.certify.batch import _ACCELERATION as ACCELERATION
from viability.certify.batch import _DELTA as DELTA
from viability.certify.batch import _VELOCITY as VELOCITY
from viability.certify.compiled import (
    _HEAD,
    _NP,
    _QC,
    _QHI,
    _QLO,
    _XHI_Q,
    _XHI_V,
    _XLO_Q,
    _XLO_V,
    StepCore,
    _cap,
    _max2,
    _min2,
)

if TYPE_CHECKING:
    from viability.certify.step import StepBounds

__all__ = ["BatchCore"]

Array = NDArray[np.float64]
IntArray = NDArray[np.intp]

#: Robots per pass: every joint of a chunk of robots, then the next chunk (in the caches).
_CHUNK = 256


@njit(cache=True)
def _stand_ins(F: Array, fo: int, n: int, X: Array, e: int, E: int, i: int, k0: int, nk: int,
               Y: Array, V: Array) -> None:  # pragma: no cover
    """``y = q - q_c`` and ``q̇`` of joint ``i`` at its stand-in, for environment ``e``.

    Robot ``k0 + j`` of the environment (row ``e + (k0 + j) E``) into ``Y[j]``, ``V[j]``, for
    ``j < nk``: ``minimum(maximum(x, x_lo), x_hi)`` (NaN stays NaN).
    """
    qc = F[fo + 1 + _QC * n + i]
    xlq, xhq = F[fo + 1 + _XLO_Q * n + i], F[fo + 1 + _XHI_Q * n + i]
    xlv, xhv = F[fo + 1 + _XLO_V * n + i], F[fo + 1 + _XHI_V * n + i]
    for j in range(nk):
        m = e + (k0 + j) * E
        Y[j] = _min2(_max2(X[m, i], xlq), xhq) - qc
        V[j] = _min2(_max2(X[m, n + i], xlv), xhv)


@njit(cache=True)
def _fold(F: Array, r0: int, nr: int, a: int, b: int, nk: int, P: Array, V: Array, out: Array,
          upper: bool) -> None:  # pragma: no cover
    """Rows ``a..b-1`` folded first to last (numpy's reduction), per robot into ``out``.

    The minimum of their bounds (``upper``) or the maximum; one row at a time over the robots.
    """
    Aq, Av, beta, c = F[r0 + a], F[r0 + nr + a], F[r0 + 2 * nr + a], F[r0 + 3 * nr + a]
    for k in range(nk):
        out[k] = (beta - Aq * P[k] - Av * V[k]) / c
    for r in range(a + 1, b):
        Aq, Av, beta, c = F[r0 + r], F[r0 + nr + r], F[r0 + 2 * nr + r], F[r0 + 3 * nr + r]
        if upper:
            for k in range(nk):
                out[k] = _min2(out[k], (beta - Aq * P[k] - Av * V[k]) / c)
        else:
            for k in range(nk):
                out[k] = _max2(out[k], (beta - Aq * P[k] - Av * V[k]) / c)


@njit(cache=True)
def _joint_boxes(F: Array, fo: int, K: IntArray, ko: int, X: Array, e: int, E: int, i: int,
                 k0: int, nk: int, g: float, Y: Array, V: Array, P: Array, L: Array,
                 H: Array) -> None:  # pragma: no cover
    """The box ``[L, H]`` of joint ``i`` of environment ``e``'s robots (stand-ins ``Y``, ``V``).

    :func:`~viability.certify.compiled.joint_box`'s operations, one row at a time over the
    robots (a loop the compiler vectorises).
    """
    n, nr = K[ko], K[ko + 1]
    T = F[fo]
    _stand_ins(F, fo, n, X, e, E, i, k0, nk, Y, V)
    for k in range(nk):
        P[k] = Y[k] + T * V[k]
    r0 = fo + 1 + _NP * n
    s = ko + _HEAD
    _fold(F, r0, nr, K[s + i], K[s + i + 1], nk, P, V, H, True)
    _fold(F, r0, nr, K[s + n + 1 + i], K[s + n + 2 + i], nk, P, V, L, False)
    q_lo, q_hi = F[fo + 1 + _QLO * n + i], F[fo + 1 + _QHI * n + i]
    if K[ko + 3] == 1:
        for k in range(nk):
            y, w = Y[k], V[k]
            H[k] = _min2(H[k], _cap(q_hi - y, w, T))
            L[k] = _max2(L[k], -_cap(-q_lo - g * y, g * w, T))
    else:
        T2 = T * T
        for k in range(nk):
            y, w = Y[k], V[k]
            d_hi, d_lo = q_hi - y, y - q_lo
            H[k] = _min2(H[k], (d_hi - T * w) / T2 if d_hi >= 0 else -np.inf)
            L[k] = _max2(L[k], -(d_lo + T * w) / T2 if d_lo >= 0 else np.inf)


@njit(cache=True)
def _boxes(F: Array, Fo: IntArray, K: IntArray, Ko: IntArray, X: Array, neg: Array, mode: int,
           lo: Array, hi: Array) -> None:  # pragma: no cover
    """Every robot's box (``mode``: :data:`ACCELERATION`, ...) into ``lo``, ``hi`` (M, n)."""
    M = X.shape[0]
    E = Fo.shape[0]
    n = K[Ko[0]]
    T = F[Fo[0]]
    g = neg[0]
    cnt = M // E
    ch = min(cnt, _CHUNK)
    Y, V, P, L, H = np.empty(ch), np.empty(ch), np.empty(ch), np.empty(ch), np.empty(ch)
    for e in range(E):
        fo, ko = Fo[e], Ko[e]
        for k0 in range(0, cnt, _CHUNK):
            nk = min(_CHUNK, cnt - k0)
            for i in range(n):
                _joint_boxes(F, fo, K, ko, X, e, E, i, k0, nk, g, Y, V, P, L, H)
                for k in range(nk):
                    m = e + (k0 + k) * E
                    a, b = L[k], H[k]
                    if mode != ACCELERATION:
                        v = X[m, n + i]
                        a, b = v + T * a, v + T * b
                        if mode == DELTA:
                            a, b = T * a, T * b
                    lo[m, i] = a
                    hi[m, i] = b


@njit(cache=True)
def _inside(F: Array, Fo: IntArray, K: IntArray, Ko: IntArray, X: Array,
            out: NDArray[np.bool_]) -> None:  # pragma: no cover
    """Every robot's ``inside`` into ``out`` (M, n).

    :func:`~viability.certify.compiled.joint_inside`'s operations, a row at a time.
    """
    M = X.shape[0]
    E = Fo.shape[0]
    n = K[Ko[0]]
    cnt = M // E
    ch = min(cnt, _CHUNK)
    Y, V, Wst = np.empty(ch), np.empty(ch), np.empty(ch)
    for e in range(E):
        fo, ko = Fo[e], Ko[e]
        nr, ms = K[ko + 1], K[ko + 2]
        s0 = fo + 1 + _NP * n + 4 * nr
        t = ko + _HEAD + 2 * n + 2
        for k0 in range(0, cnt, _CHUNK):
            nk = min(_CHUNK, cnt - k0)
            for i in range(n):
                _stand_ins(F, fo, n, X, e, E, i, k0, nk, Y, V)
                Wst[:] = -np.inf
                for r in range(K[t + i], K[t + i + 1]):
                    Aq, Av, b = F[s0 + r], F[s0 + ms + r], F[s0 + 2 * ms + r]
                    for k in range(nk):
                        Wst[k] = _max2(Wst[k], Aq * Y[k] + Av * V[k] - b)
                for k in range(nk):
                    out[e + (k0 + k) * E, i] = Wst[k] <= 0 and Y[k] == Y[k] and V[k] == V[k]


@njit(cache=True)
def _braking(F: Array, Fo: IntArray, K: IntArray, Ko: IntArray, X: Array, neg: Array,
             u: Array, bad: NDArray[np.bool_]) -> int:  # pragma: no cover
    """``clip(-q̇/T, lo, hi)`` into ``u`` (M, n); ``bad``: the empty boxes; their count."""
    M = X.shape[0]
    E = Fo.shape[0]
    n = K[Ko[0]]
    T = F[Fo[0]]
    g = neg[0]
    cnt = M // E
    ch = min(cnt, _CHUNK)
    Y, V, P, L, H = np.empty(ch), np.empty(ch), np.empty(ch), np.empty(ch), np.empty(ch)
    count = 0
    for e in range(E):
        fo, ko = Fo[e], Ko[e]
        for k0 in range(0, cnt, _CHUNK):
            nk = min(_CHUNK, cnt - k0)
            for i in range(n):
                _joint_boxes(F, fo, K, ko, X, e, E, i, k0, nk, g, Y, V, P, L, H)
                for k in range(nk):
                    m = e + (k0 + k) * E
                    a, b = L[k], H[k]
                    u[m, i] = _min2(_max2(-V[k] / T, a), b)
                    empty = not (a <= b)
                    bad[m, i] = empty
                    count += empty
    return count


@njit(cache=True)
def _project(F: Array, Fo: IntArray, K: IntArray, Ko: IntArray, X: Array, W: Array,
             neg: Array, mode: int, out: Array, moved: Array, braked: NDArray[np.bool_],
             pending: NDArray[np.bool_]) -> int:  # pragma: no cover
    """Actions ``W`` (M, n) clipped to the box of ``mode`` into ``out``; ``moved`` (M,).

    A joint with an empty box or a non-finite action gets the braking input (moved to the
    velocity or the position delta); where that needs the least-violation search its
    ``pending`` is set (``out`` NaN there, the robot's ``moved`` to be computed by the
    caller). Returns the count of pending joints.
    """
    M = X.shape[0]
    E = Fo.shape[0]
    n = K[Ko[0]]
    T = F[Fo[0]]
    g = neg[0]
    cnt = M // E
    ch = min(cnt, _CHUNK)
    Y, V, P, L, H = np.empty(ch), np.empty(ch), np.empty(ch), np.empty(ch), np.empty(ch)
    count = 0
    for e in range(E):
        fo, ko = Fo[e], Ko[e]
        for k0 in range(0, cnt, _CHUNK):
            nk = min(_CHUNK, cnt - k0)
            for i in range(n):
                _joint_boxes(F, fo, K, ko, X, e, E, i, k0, nk, g, Y, V, P, L, H)
                for k in range(nk):
                    m = e + (k0 + k) * E
                    la, ha = L[k], H[k]
                    a, b = la, ha
                    v = X[m, n + i]
                    if mode != ACCELERATION:
                        a, b = v + T * a, v + T * b
                        if mode == DELTA:
                            a, b = T * a, T * b
                    wi = W[m, i]
                    o = _min2(_max2(wi, a), b)
                    br = not (a <= b)
                    pend = False
                    if br or not np.isfinite(wi):
                        if la <= ha:
                            o = _min2(_max2(-V[k] / T, la), ha)
                            if mode != ACCELERATION:
                                o = v + T * o
                                if mode == DELTA:
                                    o = T * o
                        else:
                            o = np.nan
                            pend = True
                            count += 1
                    out[m, i] = o
                    braked[m, i] = br
                    pending[m, i] = pend
    for m in range(M):  # the largest change over the joints, folded as numpy's max
        mv = 0.0
        for i in range(n):
            wi = W[m, i]
            d = abs(out[m, i] - wi) if np.isfinite(wi) else np.inf
            mv = d if i == 0 else _max2(mv, d)
        moved[m] = mv
    return count


class BatchCore:
    """The packed tables of ``E`` environments' :class:`~viability.certify.StepBounds`.

    Args:
        bounds: One :class:`~viability.certify.StepBounds` per environment (one for a
            single table), all with the same joints, period and scheme.

    Each method takes states ``X`` (M, 2 n), float64, C-contiguous (robot ``m`` in
    environment ``m mod E``) and returns new arrays with one row per robot.
    """

    def __init__(self, bounds: Sequence[StepBounds]) -> None:
        cores = [StepCore(sb) for sb in bounds]
        self.n = cores[0].n
        self.period = float(bounds[0].period)
        self.F = np.ascontiguousarray(np.concatenate([c.F for c in cores]))
        self.K = np.ascontiguousarray(np.concatenate([c.K for c in cores]))
        self.Fo = np.cumsum([0] + [len(c.F) for c in cores[:-1]]).astype(np.intp)
        self.Ko = np.cumsum([0] + [len(c.K) for c in cores[:-1]]).astype(np.intp)
        self._neg = np.array([-1.0])  # read at run time: sign * y stays a multiplication

    def boxes(self, X: Array, mode: int) -> tuple[Array, Array]:
        """The box of each joint of each robot (``mode`` :data:`ACCELERATION`, ...), (M, n)."""
        lo = np.empty((X.shape[0], self.n))
        hi = np.empty((X.shape[0], self.n))
        _boxes(self.F, self.Fo, self.K, self.Ko, X, self._neg, mode, lo, hi)
        return lo, hi

    def inside(self, X: Array) -> NDArray[np.bool_]:
        """Whether each joint of each robot is in its certified set, (M, n)."""
        out = np.empty((X.shape[0], self.n), dtype=np.bool_)
        _inside(self.F, self.Fo, self.K, self.Ko, X, out)
        return out

    def braking(self, X: Array) -> tuple[Array, NDArray[np.bool_], int]:
        """``(u, bad, count)``: the braking clip (M, n), the empty boxes, how many."""
        u = np.empty((X.shape[0], self.n))
        bad = np.empty((X.shape[0], self.n), dtype=np.bool_)
        count = _braking(self.F, self.Fo, self.K, self.Ko, X, self._neg, u, bad)
        return u, bad, int(count)

    def project(self, X: Array, W: Array, mode: int
                ) -> tuple[Array, Array, NDArray[np.bool_], NDArray[np.bool_], int]:
        """``(out, moved, braked, pending, count)`` of :func:`_project` (``W`` (M, n))."""
        M = X.shape[0]
        out = np.empty((M, self.n))
        moved = np.empty(M)
        braked = np.empty((M, self.n), dtype=np.bool_)
        pending = np.empty((M, self.n), dtype=np.bool_)
        count = _project(self.F, self.Fo, self.K, self.Ko, X, W, self._neg, mode, out, moved,
                         braked, pending)
        return out, moved, braked, pending, int(count)

    def warm_up(self) -> None:
        """Compile (or load from the disk cache) every kernel: one call each, at the origin."""
        X = np.zeros((1, 2 * self.n))
        for mode in (ACCELERATION, VELOCITY, DELTA):
            self.boxes(X, mode)
            self.project(X, np.zeros((1, self.n)), mode)
        self.inside(X)
        self.braking(X)


def gathered(table: Any, env: NDArray[np.intp] | None, joint: NDArray[np.intp]) -> Any:
    """Entries of a joint table at the given environments and joints, one per element.

    ``table`` (n,) or (E, n), or with a last axis of rows; as ``broadcast_to(table)[mask]``.
    """
    return table[joint] if env is None else table[env, joint]
