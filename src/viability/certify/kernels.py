"""The one-step kernels of the sampled joint: the arithmetic every one-step function shares.

:mod:`viability.certify.intervals`, :mod:`~viability.certify.maximal`,
:mod:`~viability.certify.braking`, :mod:`~viability.certify.step` (:class:`StepBounds`) and
:mod:`~viability.certify.certificate` compute their intervals here, so that they always agree
(the formulas are those of the :mod:`~viability.certify.intervals` docstring).

Internal: every function takes *validated* values — states as float arrays of shape (..., 2)
(as :func:`viability._validate.check_states` returns them), a period in the supported range
(:func:`~viability.certify.tolerance.check_period`), a known integration scheme, limits that
are :class:`~viability.limits.JointLimits` — and checks none of them; the public functions
validate, once, and call these.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability.limits import JointLimits
from viability.sets.band import VelocityBand
from viability.sets.geometry import ConvexPolygon

#: ``(lo, hi)`` arrays of the same shape; ``lo > hi`` (or NaN) means empty.
Interval = tuple[NDArray[np.float64], NDArray[np.float64]]

#: Above this many rows, :func:`polygon_bounds` works on the vertex chains instead.
CHAIN_ROWS = 48


def input_gain(Aq: Any, Av: Any, T: float, gq: float) -> Any:
    """How one unit of input moves row ``A x⁺`` (elementwise): ``c = A_q g_q + A_q̇ T``."""
    return Aq * gq + Av * T


def row_terms(Aq: Any, Av: Any, beta: Any, q: Any, v: Any, T: float,
              gq: float) -> tuple[Any, Any]:
    """Row ``A x⁺ ≤ β`` as ``c u ≤ r`` (elementwise): ``c`` of :func:`input_gain`, then ``r``."""
    return input_gain(Aq, Av, T, gq), beta - Aq * (q + T * v) - Av * v


def row_limits(c: NDArray[np.float64], scale: NDArray[np.float64],
               T: float) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """Rows whose ``c`` is clearly positive / negative (a row along ``g`` does not act on u)."""
    tiny = 1e-14 * T * max(T, 1.0) * scale
    return c > tiny, c < -tiny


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
    T = float(period)
    d_, v_ = np.asarray(d, dtype=float), np.asarray(v, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        out = np.where(T * v_ <= 2.0 * d_, 2.0 * (d_ - T * v_) / T**2, -(v_**2) / (2.0 * d_))
    return np.asarray(np.where((d_ < 0) | np.isnan(out), -np.inf, out), dtype=float)


def position_bounds(q: Any, v: Any, q_lo: Any, q_hi: Any, T: float,
                    integration: str) -> Interval:
    """Inputs keeping the position in ``[q_lo, q_hi]`` over the period (elementwise)."""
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


def rows_interval(A: NDArray[np.float64], b: NDArray[np.float64], xs: NDArray[np.float64],
                  T: float, gq: float) -> Interval:
    """Inputs with ``A x⁺ ≤ b`` row by row: ``b`` of shape (m,) or (..., m) per state."""
    c, r = row_terms(A[:, 0], A[:, 1], b, xs[..., :1], xs[..., 1:], T, gq)
    pos, neg = row_limits(c, np.linalg.norm(A, axis=1), T)
    hi = np.min(r[..., pos] / c[pos], axis=-1, initial=np.inf)
    lo = np.max(r[..., neg] / c[neg], axis=-1, initial=-np.inf)
    zero = ~(pos | neg)
    if zero.any():
        bz = np.broadcast_to(b, r.shape)[..., zero]
        blocked = np.any(r[..., zero] < -1e-12 * (1.0 + np.abs(bz)), axis=-1)
        hi = np.where(blocked, -np.inf, hi)
        lo = np.where(blocked, np.inf, lo)
    return np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)


def polygon_bounds(polygon: ConvexPolygon | VelocityBand, xs: NDArray[np.float64], T: float,
                   gq: float, offset: NDArray[np.float64] | None) -> Interval:
    """Inputs putting the next sample in ``A x ≤ b + offset``: ``polygon_interval``'s kernel.

    Rows (:func:`rows_interval`), or for more than :data:`CHAIN_ROWS` rows the vertex chains
    (:func:`chain_interval`); ``offset`` of shape (m,) or None.
    """
    A, b = np.asarray(polygon.A, dtype=float), np.asarray(polygon.b, dtype=float)
    if offset is not None:
        b = b + offset
    if isinstance(polygon, ConvexPolygon) and polygon.n_edges > CHAIN_ROWS and len(
            polygon.vertices) == polygon.n_edges:
        V = (np.asarray(polygon.vertices, dtype=float) if offset is None
             else offset_vertices(polygon, offset))
        return chain_interval(V, xs, T, gq)
    return rows_interval(A, b, xs, T, gq)


def chain_interval(V: NDArray[np.float64], xs: NDArray[np.float64], T: float,
                   gq: float) -> Interval:
    """:func:`rows_interval` in ``O((N + m) log m)`` from the vertices ``V`` (for large ``m``).

    As ``u`` varies, ``x⁺ = x + T (q̇, 0) + u g`` with ``g = (g_q, T)`` runs along a line of
    direction ``g``. In coordinates ``s = n · x`` (``n ⟂ g``) and ``t = e · x`` (``e = g/|g|``)
    the polygon lies between a lower and an upper piecewise-linear chain over ``[s_min, s_max]``
    (the two vertex paths from the ``s``-smallest to the ``s``-largest vertex); the admissible
    ``u`` are ``(t_lo(s) - t) / |g| ≤ u ≤ (t_hi(s) - t) / |g|`` at the line's ``s``.
    """
    d = np.array([gq, T])
    nd = float(np.hypot(d[0], d[1]))
    e = d / nd
    n = np.array([-e[1], e[0]])
    s_v, t_v = V @ n, V @ e
    m = len(V)
    i0, i1 = int(np.argmin(s_v)), int(np.argmax(s_v))
    fwd = (i0 + np.arange((i1 - i0) % m + 1)) % m
    bwd = (i0 - np.arange((i0 - i1) % m + 1)) % m
    s_lo_end, s_hi_end = float(s_v[i0]), float(s_v[i1])
    eps = 1e-13 * (s_hi_end - s_lo_end + float(np.max(np.abs(V))))
    x0 = np.stack([xs[..., 0] + T * xs[..., 1], xs[..., 1]], axis=-1)
    s0, t0 = x0 @ n, x0 @ e
    sq = np.clip(s0, s_lo_end, s_hi_end)
    curves = []
    for path in (fwd, bwd):
        ps, pt = s_v[path], t_v[path]
        keep = np.concatenate([[True], np.diff(ps) > 0])  # a vertical end edge: first point
        curves.append(np.interp(sq, ps[keep], pt[keep]))
    t_hi, t_lo = np.maximum(*curves), np.minimum(*curves)
    for end, sel in ((s_lo_end, s_v <= s_lo_end + eps), (s_hi_end, s_v >= s_hi_end - eps)):
        at_end = np.abs(sq - end) <= eps
        t_hi = np.where(at_end, np.maximum(t_hi, np.max(t_v[sel])), t_hi)
        t_lo = np.where(at_end, np.minimum(t_lo, np.min(t_v[sel])), t_lo)
    ins = (s0 >= s_lo_end - eps) & (s0 <= s_hi_end + eps)
    hi = np.where(ins, (t_hi - t0) / nd, -np.inf)
    lo = np.where(ins, (t_lo - t0) / nd, np.inf)
    return np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)


def offset_vertices(polygon: ConvexPolygon, offset: NDArray[np.float64]) -> NDArray[np.float64]:
    """Vertices of ``{A x ≤ b + offset}`` (``offset ≥ 0``, shape (m,)), in the polygon's order.

    Vertex ``k`` is where the shifted edges ``k - 1`` and ``k`` meet, so it corresponds to
    ``polygon.vertices[k]``. If that construction does not describe the shifted set (an edge
    much shorter than the shift, or rows that are not the polygon's edges in order), the
    vertices come from a half-plane intersection instead, still counter-clockwise.
    """
    A = np.asarray(polygon.A, dtype=float)
    b = np.asarray(polygon.b, dtype=float) + offset
    if not offset.any():
        return np.asarray(polygon.vertices, dtype=float)
    # (A SetError from the fallback means the shifted set cannot be resolved in doubles.)
    Ap, bp = np.roll(A, 1, axis=0), np.roll(b, 1)
    det = Ap[:, 0] * A[:, 1] - Ap[:, 1] * A[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        V = np.stack([(bp * A[:, 1] - Ap[:, 1] * b) / det, (Ap[:, 0] * b - bp * A[:, 0]) / det],
                     axis=1)
    scale = 1.0 + np.abs(np.asarray(polygon.vertices)).max()
    near = np.linalg.norm(V - np.asarray(polygon.vertices), axis=1) <= 1e3 * (
        offset.max() + 1e-12 * scale)
    if (len(V) == len(polygon.vertices) and np.isfinite(V).all() and near.all()
            and np.all(V @ A.T - b <= 1e-12 * scale)):
        return np.asarray(V, dtype=float)
    return np.asarray(ConvexPolygon.from_halfplanes(A, b).vertices, dtype=float)


def relaxed(limits: JointLimits, tol: float) -> JointLimits:
    """The position and velocity limits widened by ``tol`` (relative); accelerations kept."""
    q_tol = tol * max(1.0, abs(limits.q_min), abs(limits.q_max))
    v_tol = tol * max(1.0, -limits.v_min, limits.v_max)
    return JointLimits(q_min=limits.q_min - q_tol, q_max=limits.q_max + q_tol,
                       v_min=limits.v_min - v_tol, v_max=limits.v_max + v_tol,
                       a_min=limits.a_min, a_max=limits.a_max, name=limits.name)


def outside(x: NDArray[np.float64], lim: JointLimits) -> NDArray[np.bool_]:
    """Whether each state (rows of ``x``, (m, 2)) is outside the position or velocity limits."""
    q, v = x[:, 0], x[:, 1]
    return np.asarray((q < lim.q_min) | (q > lim.q_max) | (v < lim.v_min) | (v > lim.v_max)
                      | ~np.isfinite(q) | ~np.isfinite(v))
