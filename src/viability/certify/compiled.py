r"""The compiled twin of :class:`~viability.certify.StepBounds`: one numba call per step.

:class:`StepCore` packs the arrays a :class:`~viability.certify.StepBounds` precomputes into
three contiguous float64 / intp tables, and evaluates the admissible acceleration box (both
integration schemes), the velocity box, the certified-set predicate and the braking law's
clip for all ``n`` joints in one compiled call, with the *same operations in the same order*
as the numpy path (:mod:`viability.certify.kernels`: ``row_value``, ``position_cap``,
``position_bounds``), so that the results are bit for bit those of the Python path: every
minimum and maximum is numpy's (NaN first, a tie of ``0.0`` and ``-0.0`` gives the second),
folded over the rows in numpy's order. No fused multiply-add, no fastmath: numba's defaults
keep IEEE arithmetic. The batch kernels of :mod:`viability.certify.batch_compiled` share
these tables and elements and repeat the per-joint bodies (:func:`joint_box`,
:func:`joint_inside`) one row at a time over many robots.

Imported only by :class:`~viability.certify.StepBounds` at construction, when
:func:`viability._compiled.compiled_core` says the compiled core runs (this module imports
numba; ``import viability`` does not). The kernels are cached on disk
(``@njit(cache=True)``), so a process compiles them once per machine.

Internal: the kernels take validated values only — a float64 state of shape (2 n,), the
tables built here — and check nothing but finiteness (a non-finite entry returns a flag and
the caller raises the Python path's error).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import partial
from typing import TYPE_CHECKING

import numpy as np
from numba import njit
from numpy.typing import NDArray

if TYPE_CHECKING:
    from viability.certify.step import StepBounds

__all__ = ["StepCore"]

Array = NDArray[np.float64]

# The float table F (1-D): T, then 7 per-joint rows of n (``_QC`` ...), then the rows R (4 of
# nr: A_q, A_q̇, β, c), then the set rows S (3 of ms: A_q, A_q̇, b + 2h). The int table K:
# n, nr, ms, accel (1 or 0), then seg (2 n + 2: upper rows of joint i are seg[i]..seg[i+1],
# lower ones seg[n+1+i]..seg[n+2+i]), then starts (n + 1: set rows of joint i).
_QC, _XLO_Q, _XHI_Q, _XLO_V, _XHI_V, _QLO, _QHI = range(7)
_NP = 7
_HEAD = 4


@njit(cache=True)
def _joint(x: Array, F: Array, n: int, i: int) -> tuple[float, float]:  # pragma: no cover
    """``(q, q̇)`` of joint ``i`` at its stand-in; a ValueError on a non-finite entry."""
    q, w = x[i], x[n + i]
    if not (math.isfinite(q) and math.isfinite(w)):
        raise ValueError("x holds a non-finite entry")
    # the stand-in of a far state (StepBounds._split's clip; a no-op inside the box)
    lo, hi = F[1 + _XLO_Q * n + i], F[1 + _XHI_Q * n + i]
    if q < lo:
        q = lo
    elif q > hi:
        q = hi
    lo, hi = F[1 + _XLO_V * n + i], F[1 + _XHI_V * n + i]
    if w < lo:
        w = lo
    elif w > hi:
        w = hi
    return q, w


@njit(cache=True)
def _max2(a: float, b: float) -> float:  # pragma: no cover
    """``np.maximum(a, b)`` exactly: NaN propagates (``a``'s first), a tie gives ``b``."""
    return a if (a > b or a != a) else b


@njit(cache=True)
def _min2(a: float, b: float) -> float:  # pragma: no cover
    """``np.minimum(a, b)`` exactly: NaN propagates (``a``'s first), a tie gives ``b``."""
    return a if (a < b or a != a) else b


@njit(cache=True)
def _cap(d: float, w: float, T: float) -> float:  # pragma: no cover
    """``position_cap`` of :mod:`viability.certify.kernels`, one element (NaN stays NaN)."""
    tv = T * w
    out = (d - tv) * (2.0 / (T * T))
    if tv > 2.0 * d:  # the position peaks inside the period
        out = -(w * w / (2.0 * d)) if d > 0 else -np.inf
    if d < 0:
        out = -np.inf
    return out


@njit(cache=True)
def _row(F: Array, r0: int, nr: int, r: int, p: float, w: float) -> float:  # pragma: no cover
    """Row ``r``'s bound ``((β - A_q p) - A_q̇ q̇) / c`` (``row_value``'s order)."""
    out: float = (F[r0 + 2 * nr + r] - F[r0 + r] * p - F[r0 + nr + r] * w) / F[r0 + 3 * nr + r]
    return out


@njit(cache=True)
def joint_box(F: Array, fo: int, K: NDArray[np.intp], ko: int, q: float, w: float, i: int,
              neg: float) -> tuple[float, float]:  # pragma: no cover
    """``(lo, hi)`` of joint ``i`` at its stand-in ``(q, q̇)``: the one body of every box.

    The tables ``F``, ``K`` of one robot start at ``fo``, ``ko`` (:class:`StepCore`'s
    layout). numpy's order and ties (:func:`_max2`, :func:`_min2`: each reduction folds its
    rows first to last), so the ends are bit for bit numpy's, NaN included. ``neg`` is
    ``-1.0``, passed as a value read at run time: ``neg * y`` is then a multiplication, as
    numpy's ``sign * y`` (a NaN keeps its sign), not a negation.
    """
    n, nr = K[ko], K[ko + 1]
    T = F[fo]
    r0 = fo + 1 + _NP * n  # where R starts in F
    s = ko + _HEAD  # where seg starts in K
    y = q - F[fo + 1 + _QC * n + i]
    p = y + T * w
    a, b = K[s + i], K[s + i + 1]
    hi = _row(F, r0, nr, a, p, w)
    for r in range(a + 1, b):
        hi = _min2(hi, _row(F, r0, nr, r, p, w))
    a, b = K[s + n + 1 + i], K[s + n + 2 + i]
    lo = _row(F, r0, nr, a, p, w)
    for r in range(a + 1, b):
        lo = _max2(lo, _row(F, r0, nr, r, p, w))
    q_lo, q_hi = F[fo + 1 + _QLO * n + i], F[fo + 1 + _QHI * n + i]
    if K[ko + 3] == 1:  # acceleration scheme: bound - sign y, sign q̇ (StepBounds' order)
        hi = _min2(hi, _cap(q_hi - y, w, T))
        lo = _max2(lo, -_cap(-q_lo - neg * y, neg * w, T))
    else:
        T2 = T * T
        d_hi, d_lo = q_hi - y, y - q_lo
        hi = _min2(hi, (d_hi - T * w) / T2 if d_hi >= 0 else -np.inf)
        lo = _max2(lo, -(d_lo + T * w) / T2 if d_lo >= 0 else np.inf)
    return lo, hi


@njit(cache=True)
def joint_inside(F: Array, fo: int, K: NDArray[np.intp], ko: int, q: float, w: float,
                 i: int) -> bool:  # pragma: no cover
    """``A (x - x_c) ≤ b + 2h`` of joint ``i`` at its stand-in (False for NaN)."""
    n, nr, ms = K[ko], K[ko + 1], K[ko + 2]
    s0 = fo + 1 + _NP * n + 4 * nr  # where S starts in F
    t = ko + _HEAD + 2 * n + 2  # where starts starts in K
    y = q - F[fo + 1 + _QC * n + i]
    worst = -np.inf
    for r in range(K[t + i], K[t + i + 1]):
        worst = _max2(worst, F[s0 + r] * y + F[s0 + ms + r] * w - F[s0 + 2 * ms + r])
    return worst <= 0 and q == q and w == w


@njit(cache=True)
def _box(F: Array, K: NDArray[np.intp], x: Array, out: Array) -> None:  # pragma: no cover
    """``acceleration_box`` of :class:`StepBounds` into ``out`` (2, n), in its order."""
    n = K[0]
    for i in range(n):
        q, w = _joint(x, F, n, i)
        lo, hi = joint_box(F, 0, K, 0, q, w, i, -1.0)
        out[0, i] = lo
        out[1, i] = hi


@njit(cache=True)
def acceleration_box(F: Array, K: NDArray[np.intp], x: Array) -> Array:  # pragma: no cover
    """The box ``[lo; hi]``, shape (2, n), of the validated state ``x`` (2 n,)."""
    n = K[0]
    out = np.empty((2, n))
    _box(F, K, x, out)
    return out


@njit(cache=True)
def velocity_box(F: Array, K: NDArray[np.intp], x: Array) -> Array:  # pragma: no cover
    """``q̇ + T [lo; hi]`` of :func:`acceleration_box`, on the state as given, (2, n)."""
    n = K[0]
    out = acceleration_box(F, K, x)
    T = F[0]
    for i in range(n):
        out[0, i] = x[n + i] + T * out[0, i]
        out[1, i] = x[n + i] + T * out[1, i]
    return out


@njit(cache=True)
def inside(F: Array, K: NDArray[np.intp], x: Array) -> NDArray[np.bool_]:  # pragma: no cover
    """``A (x - x_c) ≤ b + 2h`` per joint, (n,), in StepBounds' order."""
    n = K[0]
    out = np.empty(n, dtype=np.bool_)
    for i in range(n):
        qi, vi = _joint(x, F, n, i)
        out[i] = joint_inside(F, 0, K, 0, qi, vi, i)
    return out


@njit(cache=True)
def braking(F: Array, K: NDArray[np.intp], x: Array) -> Array:  # pragma: no cover
    """``clip(-q̇/T, lo, hi)`` per joint, then the count of empty boxes: shape (n + 1,).

    A joint with an empty box (``lo > hi``) gets NaN: it needs the least-violation search
    (Python, rare).
    """
    n = K[0]
    T = F[0]
    u = np.empty(n + 1)
    box = np.empty((2, n))
    _box(F, K, x, box)
    empty = 0
    for i in range(n):
        lo, hi = box[0, i], box[1, i]
        if lo <= hi:
            w = -_joint(x, F, n, i)[1] / T
            if w < lo:
                w = lo
            if w > hi:
                w = hi
            u[i] = w
        else:
            u[i] = np.nan
            empty += 1
    u[n] = empty
    return u


class StepCore:
    """The tables of one :class:`~viability.certify.StepBounds`, and its compiled methods.

    Args:
        sb: The step bounds whose precomputed arrays to pack (read, never changed).

    Attributes ``box``, ``velocity_box``, ``inside``, ``braking``: the kernels of the same
    names bound to this object's tables, each called with the state alone. Each takes a
    validated float64 state of shape (2 n,), C-contiguous, and raises a
    ``ValueError`` when it holds a non-finite entry (the caller raises its own error).
    """

    def __init__(self, sb: StepBounds) -> None:
        n = sb.n
        self.n = n
        P = np.zeros((_NP, n))
        P[_QC], P[_QLO], P[_QHI] = sb._qc, sb._q_lo, sb._q_hi
        P[_XLO_Q], P[_XHI_Q] = sb._x_lo[:n], sb._x_hi[:n]
        P[_XLO_V], P[_XHI_V] = sb._x_lo[n:], sb._x_hi[n:]
        R = np.stack([sb._rAq, sb._rAv, sb._rbeta, sb._rc])
        S = np.stack([sb._Aq, sb._Av, sb._inside_b])
        self.F = np.ascontiguousarray(np.concatenate(
            [[float(sb.period)], P.ravel(), R.ravel(), S.ravel()]), dtype=np.float64)
        self.K = np.ascontiguousarray(np.concatenate(
            [[n, R.shape[1], S.shape[1], int(sb.integration == "acceleration")],
             sb._sp, [sb._split_at], sb._sn, [len(sb._rj)],
             sb._starts, [S.shape[1]]]).astype(np.intp))

        # One positional partial per kernel: the call costs the kernel's dispatch only.
        self.box: Callable[[Array], Array] = partial(acceleration_box, self.F, self.K)
        self.velocity_box: Callable[[Array], Array] = partial(velocity_box, self.F, self.K)
        self.inside: Callable[[Array], NDArray[np.bool_]] = partial(inside, self.F, self.K)
        self.braking: Callable[[Array], Array] = partial(braking, self.F, self.K)

    def warm_up(self) -> None:
        """Compile (or load from the disk cache) every kernel: one call each, at the origin."""
        x = np.zeros(2 * self.n)
        self.box(x)
        self.velocity_box(x)
        self.inside(x)
        self.braking(x)
