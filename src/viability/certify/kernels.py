"""The one-step kernels of the sampled joint: the arithmetic every one-step function shares.

:mod:`viability.certify.intervals`, :mod:`~viability.certify.maximal`,
:mod:`~viability.certify.braking`, :mod:`~viability.certify.step` (:class:`StepBounds`) and
:mod:`~viability.certify.certificate` compute their intervals here, so that they always agree
(the formulas are those of the :mod:`~viability.certify.intervals` docstring): the certificate,
the runtime interval, the braking law and :class:`StepBounds` evaluate the same elementwise
expressions in the same order, so that a state gets bit-identical interval ends from each.

**Frame.** Every set's rows are evaluated in coordinates relative to the set: a reference
position ``q_c`` (:func:`reference`, the midpoint of a polygon's position extent, 0 for a
velocity band) is subtracted from every position, and each row ``A x ≤ b`` is used as
``A (x - x_c) ≤ b_c`` with ``b_c = b - A_q q_c`` (:func:`frame`), the limits likewise. So the
arithmetic of a step handles magnitudes of the order of the range and the speeds, never of the
offset ``|q|``: the only rounding at the scale of ``|q|`` is that of ``q - q_c`` (exact when
``q`` and ``q_c`` are within a factor of 2, Sterbenz) and of ``b_c`` (half a unit in the last
place of ``|A_q q_c|``, once per set), both far below the allowance's floor of 64 units in the
last place of ``|q|`` (:mod:`viability.certify.tolerance`). Every tolerance here is relative
to the rows and the period, none to the offset. One kernel for every set and every number of
rows: :func:`rows_interval`, ``O(N m)`` for ``N`` states and ``m ≤ 2·50 + 2`` rows.

Internal: every function takes *validated* values — states as float arrays of shape (..., 2)
(as :func:`viability._validate.check_states` returns them), a period in the supported range
(:func:`~viability.certify.tolerance.check_period`), a known integration scheme, limits that
are :class:`~viability.limits.JointLimits` — and checks none of them; the public functions
validate, once, and call these.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability.limits import JointLimits
from viability.sets.band import VelocityBand
from viability.sets.geometry import ConvexPolygon

#: ``(lo, hi)`` arrays of the same shape; ``lo > hi`` (or NaN) means empty.
Interval = tuple[NDArray[np.float64], NDArray[np.float64]]


def reference(set_: Any) -> float:
    """The reference position ``q_c`` [rad] of a set's frame (module docstring).

    The midpoint of a polygon's position extent (its vertices), 0 for anything else (a
    velocity band, a maximal set: their arithmetic is already relative).
    """
    if isinstance(set_, ConvexPolygon) and len(set_.vertices):
        q = np.asarray(set_.vertices, dtype=float)[:, 0]
        return float(0.5 * float(q.min()) + 0.5 * float(q.max()))
    return 0.0


@dataclass(frozen=True)
class Frame:
    """A set's rows in its frame: ``A (x - (q_c, 0)) ≤ b_c`` (module docstring).

    Attributes:
        qc: Reference position ``q_c`` [rad].
        A: Rows, shape (m, 2) (those of the set).
        b: ``b_c = b - A_q q_c``, shape (m,).
    """

    qc: float
    A: NDArray[np.float64]
    b: NDArray[np.float64]


#: Frames of the sets seen (sets are immutable), dropped with their set.
_FRAMES: weakref.WeakKeyDictionary[Any, Frame] = weakref.WeakKeyDictionary()


def frame(set_: ConvexPolygon | VelocityBand) -> Frame:
    """The :class:`Frame` of a polygon or band (the one every kernel user computes).

    Computed once per set (sets are immutable) and kept while the set lives.
    """
    try:
        return _FRAMES[set_]
    except (KeyError, TypeError):
        pass
    A = np.asarray(set_.A, dtype=float)
    b = np.asarray(set_.b, dtype=float)
    qc = reference(set_)
    fr = Frame(qc, A, b - A[:, 0] * qc if qc != 0.0 else b)
    fr.b.setflags(write=False)
    try:
        _FRAMES[set_] = fr
    except TypeError:  # not weakly referenceable: computed each time
        pass
    return fr


def relative(xs: NDArray[np.float64], qc: float) -> NDArray[np.float64]:
    """States ``(q - q_c, q̇)`` of shape (..., 2) (``xs`` itself when ``q_c = 0``)."""
    if qc == 0.0:
        return xs
    out = np.array(xs, dtype=float)
    out[..., 0] -= qc
    return out


def input_gain(Aq: Any, Av: Any, T: float, gq: float) -> Any:
    """How one unit of input moves row ``A x⁺`` (elementwise): ``c = A_q g_q + A_q̇ T``."""
    return Aq * gq + Av * T


def row_bound(Aq: Any, Av: Any, beta: Any, c: Any, y: Any, v: Any, T: float) -> Any:
    """The bound ``r / c`` of row ``A y⁺ ≤ β`` on ``u`` (elementwise, relative position ``y``).

    ``r = β - A_q (y + T q̇) - A_q̇ q̇``: an upper bound on ``u`` where ``c > 0``, a lower one
    where ``c < 0``. This is the one expression of a set row that every user evaluates
    (:func:`row_value` of the free position ``p = y + T q̇``).
    """
    return row_value(Aq, Av, beta, c, y + T * v, v)


def row_value(Aq: Any, Av: Any, beta: Any, c: Any, p: Any, v: Any) -> Any:
    """``(β - A_q p - A_q̇ q̇) / c`` elementwise: :func:`row_bound` given ``p = y + T q̇``."""
    return (beta - Aq * p - Av * v) / c


def row_terms(Aq: Any, Av: Any, beta: Any, q: Any, v: Any, T: float,
              gq: float) -> tuple[Any, Any]:
    """Row ``A x⁺ ≤ β`` as ``c u ≤ r`` (elementwise): ``c`` of :func:`input_gain`, then ``r``."""
    return input_gain(Aq, Av, T, gq), beta - Aq * (q + T * v) - Av * v


def row_limits(c: NDArray[np.float64], scale: NDArray[np.float64],
               T: float) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """Rows whose ``c`` is clearly positive / negative (a row along ``g`` does not act on u)."""
    tiny = 1e-14 * T * max(T, 1.0) * scale
    return c > tiny, c < -tiny


def position_cap(d: NDArray[np.float64], v: NDArray[np.float64],
                 T: float) -> NDArray[np.float64]:
    """``U(d, q̇)`` of :func:`upper_position_bound` on float arrays of one shape, no errstate.

    The expression :func:`upper_position_bound` and :class:`~viability.certify.StepBounds`
    share (so that their results are bit-identical): ``(d - T q̇) · (2/T²)`` where the sample
    binds, ``-q̇² / (2 d)`` where the peak falls inside the period, ``-inf`` where ``d < 0``
    or (``d = 0`` and ``q̇ > 0``). NaN stays NaN; floating-point warnings are the caller's.
    """
    tv = T * v
    out = (d - tv) * (2.0 / (T * T))
    # Near a bound (rare): fmin, so that a NaN elsewhere does not hide it; empty arrays pass.
    if np.fmin.reduce(np.fmin(2.0 * d - tv, d), axis=None, initial=np.inf) < 0:
        peak = tv > 2.0 * d  # the position peaks inside the period
        ratio = np.divide(v * v, 2.0 * d, out=np.full_like(out, np.inf), where=d > 0)
        out = np.where(peak, -ratio, out)
        out = np.where(d < 0, -np.inf, out)
    return np.asarray(out, dtype=float)


def upper_position_bound(d: ArrayLike, v: ArrayLike, period: float) -> NDArray[np.float64]:
    """Largest ``u`` keeping ``q(t) ≤ q_max`` on ``[0, T]``: ``U(d, q̇)`` (intervals docstring).

    Args:
        d: Distance to the bound ``q_max - q`` [rad], any shape.
        v: Velocity towards the bound [rad/s], broadcastable with ``d``.
        period: ``T`` [s], > 0 (not checked).

    Returns:
        ``U`` [rad/s²], broadcast shape; ``-inf`` where ``d < 0`` or (``d = 0`` and ``v > 0``).

    Examples:
        >>> round(float(upper_position_bound(1.0, 0.0, 0.1)), 9)  # the sample binds: 2 d / T²
        200.0
        >>> float(upper_position_bound(0.01, 1.0, 0.1))  # the peak binds: -v² / (2 d)
        -50.0
    """
    d_, v_ = np.broadcast_arrays(np.asarray(d, dtype=float), np.asarray(v, dtype=float))
    with np.errstate(all="ignore"):
        out = position_cap(d_, v_, float(period))
    return np.asarray(np.where(np.isnan(out), -np.inf, out), dtype=float)


def position_bounds(q: Any, v: Any, q_lo: Any, q_hi: Any, T: float,
                    integration: str) -> Interval:
    """Inputs keeping the position in ``[q_lo, q_hi]`` over the period (elementwise).

    Positions and limits in any one frame (the kernels use the set's, module docstring).
    """
    d_hi, d_lo = q_hi - q, q - q_lo
    if integration == "acceleration":
        return -upper_position_bound(d_lo, -v, T), upper_position_bound(d_hi, v, T)
    T2 = T * T
    with np.errstate(invalid="ignore"):
        hi = np.where(d_hi >= 0, (d_hi - T * v) / T2, -np.inf)
        lo = np.where(d_lo >= 0, -(d_lo + T * v) / T2, np.inf)
    return np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)


def velocity_bounds(v: Any, v_lo: Any, v_hi: Any, T: float) -> Interval:
    """Inputs keeping the next sample's velocity in ``[v_lo, v_hi]`` (elementwise)."""
    return np.asarray((v_lo - v) / T, dtype=float), np.asarray((v_hi - v) / T, dtype=float)


def acceleration_bounds(limits: JointLimits, shape: tuple[int, ...]) -> Interval:
    """The acceleration limits broadcast to ``shape``."""
    return np.full(shape, limits.a_min), np.full(shape, limits.a_max)


def intersect(*intervals: Interval) -> Interval:
    """The intersection ``[max lo, min hi]`` of intervals, elementwise (shapes broadcast).

    Used by both stacks: the second-order requirements in :mod:`viability.certify`, the jerk
    ones in :mod:`viability.jerk.intervals`; ``lo > hi`` where the intersection is empty.

    Examples:
        >>> lo, hi = intersect((-1.0, 2.0), (np.array([0.0, 3.0]), np.array([1.0, 4.0])))
        >>> lo.tolist(), hi.tolist()
        ([0.0, 3.0], [1.0, 2.0])
    """
    lo = np.maximum.reduce(np.broadcast_arrays(*(np.asarray(i[0], dtype=float)
                                                 for i in intervals)))
    hi = np.minimum.reduce(np.broadcast_arrays(*(np.asarray(i[1], dtype=float)
                                                 for i in intervals)))
    return np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)


def rows_interval(A: NDArray[np.float64], b: NDArray[np.float64], ys: NDArray[np.float64],
                  T: float, gq: float) -> Interval:
    """Inputs with ``A y⁺ ≤ b`` row by row, in one frame: ``b`` (m,) or (..., m) per state.

    ``ys`` (..., 2) and ``b`` in the same frame (:func:`frame`, :func:`relative`); each row's
    bound is :func:`row_bound`. A row with ``c = 0`` (along ``g``) does not depend on ``u``
    and empties the interval when its ``r`` is negative beyond round-off.
    """
    Aq, Av = A[:, 0], A[:, 1]
    c = input_gain(Aq, Av, T, gq)
    pos, neg = row_limits(c, np.linalg.norm(A, axis=1), T)
    y, v = ys[..., :1], ys[..., 1:]
    bb = np.asarray(b, dtype=float)
    hi = np.min(row_bound(Aq[pos], Av[pos], bb[..., pos], c[pos], y, v, T), axis=-1,
                initial=np.inf)
    lo = np.max(row_bound(Aq[neg], Av[neg], bb[..., neg], c[neg], y, v, T), axis=-1,
                initial=-np.inf)
    zero = ~(pos | neg)
    if zero.any():
        bz = bb[..., zero]
        _, r = row_terms(Aq[zero], Av[zero], bz, y, v, T, gq)
        blocked = np.any(r < -1e-12 * (1.0 + np.abs(bz)), axis=-1)
        hi = np.where(blocked, -np.inf, hi)
        lo = np.where(blocked, np.inf, lo)
    return np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)


def polygon_bounds(fr: Frame, ys: NDArray[np.float64], T: float, gq: float,
                   offset: NDArray[np.float64] | None) -> Interval:
    """Inputs putting the next sample in ``A x ≤ b + offset``: ``polygon_interval``'s kernel.

    ``fr`` the set's :func:`frame`, ``ys`` (..., 2) states in it; ``offset`` of shape (m,) or
    None. Row by row (:func:`rows_interval`) for every set.
    """
    beta = fr.b if offset is None else fr.b + offset
    return rows_interval(fr.A, beta, ys, T, gq)


def frame_vertices(fr: Frame, polygon: ConvexPolygon,
                   offset: NDArray[np.float64]) -> NDArray[np.float64]:
    """Vertices of ``{A y ≤ b_c + offset}`` in the polygon's frame (``offset ≥ 0``, (m,)).

    Vertex ``k`` is where the shifted edges ``k - 1`` and ``k`` meet, so it corresponds to
    ``polygon.vertices[k]``. If that construction does not describe the shifted set (an edge
    much shorter than the shift, or rows that are not the polygon's edges in order), the
    vertices come from a half-plane intersection instead, still counter-clockwise. All in
    the frame, so that no rounding at the scale of the offset ``|q|`` enters.

    Returns:
        Shape (m', 2): ``(q - q_c, q̇)`` of each vertex.

    Raises:
        SetError: When the shifted set cannot be resolved in double precision.
    """
    A, b = fr.A, fr.b + offset
    W = relative(np.asarray(polygon.vertices, dtype=float), fr.qc)
    if not offset.any():
        return W
    m = len(b)
    prev = np.arange(-1, m - 1)  # edge k - 1 (cyclic)
    Ap, bp, op = A[prev], b[prev], offset[prev]
    det = Ap[:, 0] * A[:, 1] - Ap[:, 1] * A[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        V = np.stack([(bp * A[:, 1] - Ap[:, 1] * b) / det, (Ap[:, 0] * b - bp * A[:, 0]) / det],
                     axis=1)
        moved = (offset + op) / np.abs(det)  # how far a shift moves a vertex: δ / sin(angle)
    # Consecutive intersections of rows in angular order bound a polygon that contains the
    # shifted set (where an edge vanishes, the two points beside it lie beyond the true
    # vertex, on the neighbouring lines): checking them is exact or conservative. Only when
    # they stray further than the shift itself (rows out of order, a vanished edge much
    # shorter than the shift) are the exact vertices needed.
    if len(W) == m and np.isfinite(V).all():
        span = np.abs(W).max(axis=0)  # the frame's extent in q and in q̇
        D = V - W
        near = np.hypot(D[:, 0], D[:, 1]) <= 4.0 * moved + 1e-12 * float(span.max())
        if near.all() and np.all(V @ A.T - b <= offset.max() + 1e-13 * (np.abs(A) @ span)):
            return np.asarray(V, dtype=float)
    return np.asarray(ConvexPolygon.from_halfplanes(A, b).vertices, dtype=float)


def offset_vertices(polygon: ConvexPolygon, offset: NDArray[np.float64]) -> NDArray[np.float64]:
    """Vertices of ``{A x ≤ b + offset}`` (``offset ≥ 0``, shape (m,)), in the polygon's order.

    :func:`frame_vertices`, computed in the polygon's frame and moved back by ``q_c`` (which
    rounds each position to the double grid at ``|q|``).
    """
    fr = frame(polygon)
    V = frame_vertices(fr, polygon, offset)
    if fr.qc == 0.0:
        return V
    out = np.array(V, dtype=float)
    out[:, 0] += fr.qc
    return out


def relaxed(limits: JointLimits, tol: float) -> JointLimits:
    """The position and velocity limits widened by ``tol`` (relative); accelerations kept."""
    q_tol = tol * max(1.0, abs(limits.q_min), abs(limits.q_max))
    v_tol = tol * max(1.0, -limits.v_min, limits.v_max)
    return JointLimits(q_min=limits.q_min - q_tol, q_max=limits.q_max + q_tol,
                       v_min=limits.v_min - v_tol, v_max=limits.v_max + v_tol,
                       a_min=limits.a_min, a_max=limits.a_max, name=limits.name)


def outside(x: NDArray[np.float64], lim: JointLimits, qc: float = 0.0) -> NDArray[np.bool_]:
    """Whether each state (rows of ``x``, (m, 2)) is outside the position or velocity limits.

    ``x`` in the frame of reference position ``qc`` (:func:`relative`; default absolute).
    """
    q, v = x[:, 0], x[:, 1]
    return np.asarray((q < lim.q_min - qc) | (q > lim.q_max - qc) | (v < lim.v_min)
                      | (v > lim.v_max) | ~np.isfinite(q) | ~np.isfinite(v))
