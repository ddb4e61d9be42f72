r"""Admissible acceleration intervals of the sampled joint (the per-step box of a QP controller).

With a sampling period ``T`` and an input ``u`` held over the period, the next state is
``x⁺ = (q + T q̇ + g_q u, q̇ + T u)`` (``g_q = T²/2`` for the ``"acceleration"`` scheme, ``T²``
for ``"velocity"``, see :mod:`viability.certify.scheme`). Every requirement on one step is a
set of ``u`` that is an *interval*:

* **acceleration limits** ``u ∈ [q̈_min, q̈_max]``;
* **velocity at the next sample** ``q̇ + T u ∈ [q̇_min, q̇_max]`` (the velocity is affine in
  ``t``, so the samples decide it);
* **position** ``q(t) ≤ q_max``. For the velocity scheme the position is affine over the
  period: ``q ≤ q_max`` and ``q + T q̇ + T² u ≤ q_max``. For the acceleration scheme it must
  hold for every ``t ∈ [0, T]``; for fixed ``t`` it is a half-line in ``u``, so the set is an
  intersection of half-lines. With ``d = q_max - q ≥ 0``, writing ``s = 1/t``, the bound
  ``u ≤ 2 d s² - 2 q̇ s`` is a convex quadratic in ``s ∈ [1/T, ∞)`` whose minimum gives the
  closed form

  .. math::

      u \le U(d, \dot q) = \begin{cases}
          2 (d - T \dot q) / T^2 & \text{if } T \dot q \le 2 d
              \quad\text{(the sample at } t = T \text{ binds, Eq. 4)} \\
          -\dot q^2 / (2 d) & \text{otherwise (the peak } q - \dot q^2/(2u)
              \text{ falls inside the period)}
      \end{cases}

  and ``q(t) ≥ q_min`` mirrors it: ``u ≥ -U(q - q_min, -q̇)``. A state already outside the
  position limits has no admissible ``u`` (the ``t = 0`` condition fails);
* **next state in a convex polygon** ``A x⁺ ≤ b``: one half-line per row,
  ``(A_q g_q + A_q̇ T) u ≤ b - A_q (q + T q̇) - A_q̇ q̇``;
* **next state in the discrete-time maximal set** (see :func:`maximal_interval`).

All of these constraints are jointly convex in ``(x, u)``, which is what makes the vertex
certificate of :mod:`viability.certify.certificate` exact.

**Allowances.** :func:`admissible_interval` is the *runtime* interval of
:mod:`viability.certify.tolerance`: the next state must meet the set's rows relaxed by
``1.5 h`` and the limits tightened by ``ε/2``, which holds, with room to spare, for every
state of a certified set (``A x ≤ b + 2h``, :func:`inside`). The certificate uses the same
kernels with its own multiples. Maximal sets are exact objects (their boundary is the edge of
viability, there is nothing to spare) and are always handled with ``ε = 0``.

Empty intervals are reported as ``lo > hi`` (never raised). Everything is vectorised over the
leading axes of the states.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability._validate import check_states
from viability.certify.scheme import check_integration, position_gain
from viability.certify.tolerance import (
    INSIDE,
    REL_TOL,
    RUN_LAND,
    RUN_LIMIT,
    Tolerance,
    check_period,
    tolerance,
)
from viability.errors import SetError
from viability.limits import JointLimits, RobotLimits, as_joint_limits
from viability.sets.band import VelocityBand
from viability.sets.geometry import ConvexPolygon
from viability.sets.maximal import MaximalSet

__all__ = [
    "Interval",
    "SetLike",
    "acceleration_interval",
    "admissible_interval",
    "constraint_intervals",
    "inside",
    "intersect",
    "maximal_interval",
    "offset_vertices",
    "polygon_interval",
    "position_interval",
    "sampled_peak",
    "upper_position_bound",
    "velocity_interval",
]

#: Sets accepted by :func:`admissible_interval`.
SetLike = ConvexPolygon | VelocityBand | MaximalSet

#: ``(lo, hi)`` arrays of the same shape; ``lo > hi`` (or NaN) means empty.
Interval = tuple[NDArray[np.float64], NDArray[np.float64]]

#: Above this many rows, :func:`polygon_interval` works on the vertex chains instead.
_CHAIN_ROWS = 48

#: Group names of :func:`constraint_intervals`, in the order a witness names them.
GROUPS: tuple[str, ...] = ("acceleration limits", "velocity limits at the next sample",
                           "position limits between samples",
                           "set constraints at the next sample")


def _states(x: ArrayLike) -> NDArray[np.float64]:
    return check_states(x)


def upper_position_bound(d: ArrayLike, v: ArrayLike, period: float) -> NDArray[np.float64]:
    """Largest ``u`` keeping ``q(t) ≤ q_max`` on ``[0, T]``: ``U(d, q̇)`` of the module docstring.

    Args:
        d: Distance to the bound ``q_max - q`` [rad], any shape.
        v: Velocity towards the bound [rad/s], broadcastable with ``d``.
        period: ``T`` [s], > 0.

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


def _position_bounds(q: Any, v: Any, q_lo: Any, q_hi: Any, T: float,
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


def _velocity_bounds(v: Any, v_lo: Any, v_hi: Any, T: float) -> Interval:
    return np.asarray((v_lo - v) / T, dtype=float), np.asarray((v_hi - v) / T, dtype=float)


def _row_terms(Aq: Any, Av: Any, beta: Any, q: Any, v: Any, T: float,
               gq: float) -> tuple[Any, Any]:
    """Row ``A x⁺ ≤ β`` as ``c u ≤ r`` (elementwise): ``c = A_q g_q + A_q̇ T``."""
    return Aq * gq + Av * T, beta - Aq * (q + T * v) - Av * v


def _row_limits(c: NDArray[np.float64], scale: NDArray[np.float64],
                T: float) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """Rows whose ``c`` is clearly positive / negative (a row along ``g`` does not act on u)."""
    tiny = 1e-14 * T * max(T, 1.0) * scale
    return c > tiny, c < -tiny


def polygon_interval(polygon: ConvexPolygon | VelocityBand, x: ArrayLike, period: float, *,
                     integration: str = "acceleration",
                     offset: ArrayLike | None = None) -> Interval:
    """Inputs that put the next sample inside ``A x ≤ b + offset``.

    Row ``i`` reads ``c_i u ≤ r_i`` with ``c_i = A_{i,q} g_q + A_{i,q̇} T`` and
    ``r_i = b_i + offset_i - A_{i,q} (q + T q̇) - A_{i,q̇} q̇``; a row with ``c_i = 0`` (a normal
    along ``(1, -g_q/T)``) does not depend on ``u`` and empties the interval when
    ``r_i < 0``. For polygons with more than 48 rows the same interval is computed from the
    vertex chains in ``O((N + m) log m)`` instead of ``O(N m)`` (see :func:`_chain_interval`).

    Args:
        polygon: Any convex polygon or velocity band (``A`` rows need not be unit).
        x: States, shape (..., 2).
        period: ``T`` [s].
        integration: ``"acceleration"`` or ``"velocity"``.
        offset: Relaxation of each row, shape (m,) (default 0).

    Returns:
        ``(lo, hi)``, shape (...,), ``±inf`` where no row binds on that side.
    """
    xs = _states(x)
    T = check_period(period)
    gq = position_gain(T, check_integration(integration))
    A, b = np.asarray(polygon.A, dtype=float), np.asarray(polygon.b, dtype=float)
    if offset is not None:
        b = b + np.asarray(offset, dtype=float)
    if isinstance(polygon, ConvexPolygon) and polygon.n_edges > _CHAIN_ROWS and len(
            polygon.vertices) == polygon.n_edges:
        V = (np.asarray(polygon.vertices, dtype=float) if offset is None
             else offset_vertices(polygon, np.asarray(offset, dtype=float)))
        return _chain_interval(V, xs, T, gq)
    return rows_interval(A, b, xs, T, gq)


def rows_interval(A: NDArray[np.float64], b: NDArray[np.float64], xs: NDArray[np.float64],
                  T: float, gq: float) -> Interval:
    """The row kernel of :func:`polygon_interval`: ``b`` of shape (m,) or (..., m) per state."""
    c, r = _row_terms(A[:, 0], A[:, 1], b, xs[..., :1], xs[..., 1:], T, gq)
    pos, neg = _row_limits(c, np.linalg.norm(A, axis=1), T)
    hi = np.min(r[..., pos] / c[pos], axis=-1, initial=np.inf)
    lo = np.max(r[..., neg] / c[neg], axis=-1, initial=-np.inf)
    zero = ~(pos | neg)
    if zero.any():
        bz = np.broadcast_to(b, r.shape)[..., zero]
        blocked = np.any(r[..., zero] < -1e-12 * (1.0 + np.abs(bz)), axis=-1)
        hi = np.where(blocked, -np.inf, hi)
        lo = np.where(blocked, np.inf, lo)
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


def _chain_interval(V: NDArray[np.float64], xs: NDArray[np.float64], T: float,
                    gq: float) -> Interval:
    """:func:`polygon_interval` in ``O((N + m) log m)`` from the vertices (for large ``m``).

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


def position_interval(limits: JointLimits, x: ArrayLike, period: float, *,
                      integration: str = "acceleration") -> Interval:
    """Inputs keeping the position within its limits over the period (module docstring).

    Args:
        limits: Joint limits (only the position limits are used).
        x: States ``(q, q̇)``, shape (..., 2) [rad, rad/s].
        period: ``T`` [s].
        integration: ``"acceleration"`` (between samples) or ``"velocity"`` (at samples).

    Returns:
        ``(lo, hi)`` [rad/s²], each of shape (...,); infinite where a side does not bind
        from below/above, and empty (``lo > hi``) for a state outside the position limits.

    Examples:
        >>> from viability.limits import JointLimits
        >>> lim = JointLimits.symmetric(1.0, 1.0, 10.0)
        >>> lo, hi = position_interval(lim, [0.99, 1.0], 0.1)
        >>> round(float(hi), 6)  # peak at q - v²/(2u) <= 1 needs u <= -50
        -50.0
    """
    xs = _states(x)
    lim = as_joint_limits(limits)
    return _position_bounds(xs[..., 0], xs[..., 1], lim.q_min, lim.q_max, check_period(period),
                            check_integration(integration))


def velocity_interval(limits: JointLimits, x: ArrayLike, period: float) -> Interval:
    """Accelerations keeping the next sample's velocity in ``[q̇_min, q̇_max]``, shape (...,)."""
    lim = as_joint_limits(limits)
    return _velocity_bounds(_states(x)[..., 1], lim.v_min, lim.v_max, check_period(period))


def acceleration_interval(limits: JointLimits, x: ArrayLike) -> Interval:
    """The acceleration limits ``[q̈_min, q̈_max]`` broadcast to the states' shape (...,)."""
    lim = as_joint_limits(limits)
    shape = _states(x).shape[:-1]
    return np.full(shape, lim.a_min), np.full(shape, lim.a_max)


def sampled_peak(q: ArrayLike, v: ArrayLike, decel: float, v_back: float,
                 period: float) -> NDArray[np.float64]:
    r"""Lowest possible peak position [rad] of the sampled joint moving towards a bound.

    In the bound's frame (``q`` increases towards it, ``v`` is the speed towards it), with
    braking deceleration ``decel = a`` and the velocity limit ``v_back = |q̇|`` allowed the other
    way, the pointwise-lowest admissible velocity profile is the *greedy* one,
    ``v_{k+1} = max(v_k - a T, -v_back)`` (any admissible profile satisfies
    ``v_{k+1} ≥ max(v_k - aT, -v_back)``, and the right side is increasing in ``v_k``), so it
    also gives the lowest peak. It brakes fully while ``v_k ≥ ν = a T - v_back``; if ``ν ≤ 0``
    the peak is the continuous one, ``q + v²/(2a)`` (paper Eq. 7). Otherwise, with ``v_K`` the
    first sample speed below ``ν``, the last period may only decelerate by ``(v_K + v_back)/T``:

    .. math::

        q_{peak} = q + \frac{v^2 - v_K^2}{2a} + \frac{T v_K^2}{2 (v_K + v_{back})}
        \quad (v_K > 0).

    Args:
        q: Positions in the bound's frame [rad], any shape.
        v: Speeds towards the bound [rad/s], broadcastable with ``q``.
        decel: ``a > 0`` [rad/s²].
        v_back: Speed limit away from the bound [rad/s], > 0.
        period: ``T`` [s], > 0.

    Returns:
        Peak positions, broadcast shape (``q`` itself where ``v ≤ 0``).

    Examples:
        >>> float(sampled_peak(0.0, 2.0, 1.0, 5.0, 0.1))  # a T <= v_back: continuous peak
        2.0
    """
    q_, v_ = np.broadcast_arrays(np.asarray(q, dtype=float), np.asarray(v, dtype=float))
    a, T = float(decel), float(period)
    cont = q_ + np.maximum(v_, 0.0) ** 2 / (2.0 * a)
    nu = a * T - v_back
    if nu <= 0:
        return np.asarray(cont, dtype=float)
    steps = np.maximum(np.ceil((v_ - nu) / (a * T)), 0.0)
    v_k = v_ - steps * a * T
    part = np.where(v_k > 0, v_k, 0.0)
    tail = q_ + (v_**2 - part**2) / (2.0 * a) + T * part**2 / (2.0 * (part + v_back))
    return np.asarray(np.where((v_ > 0) & (v_k > 0), tail, cont), dtype=float)


def _quad_speed(rhs: NDArray[np.float64], a: float, T: float) -> NDArray[np.float64]:
    """Root ``w ≥ 0`` of ``T w / 2 + w² / (2a) = rhs`` (``rhs ≥ 0``)."""
    return np.asarray(-a * T / 2.0 + np.sqrt((a * T / 2.0) ** 2 + 2.0 * a * np.maximum(rhs, 0)),
                      dtype=float)


def _window_root(base: NDArray[np.float64], k: NDArray[np.float64], a: float, v_back: float,
                 T: float) -> NDArray[np.float64]:
    """Crossing speed ``w = k a T + z``, ``z ∈ (0, ν]``, of ``g(w) = base``; NaN if none there.

    Multiplying ``g(w) = base`` by ``2a (z + v_back)`` cancels the cubic terms (``ν + v_back =
    a T``) and leaves ``2 (c + a T) z² + A_1 z + A_0 = 0`` with ``c = k a T``,
    ``A_1 = c² + a T c + v_back (2c + a T) - 2 a base`` and
    ``A_0 = v_back (c² + a T c - 2 a base)`` (``A_0 ≤ 0`` iff ``g(c) ≤ base``).
    """
    aT = a * T
    nu = aT - v_back
    c = k * aT
    a2 = 2.0 * (c + aT)
    a1 = c**2 + aT * c + v_back * (2.0 * c + aT) - 2.0 * a * base
    a0 = v_back * (c**2 + aT * c - 2.0 * a * base)
    root = np.sqrt(np.maximum(a1**2 - 4.0 * a2 * a0, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(a1 > 0, -2.0 * a0 / (a1 + root), (root - a1) / (2.0 * a2))
    ok = (k >= 0) & (a0 <= 0) & (z > 0) & (z <= nu * (1 + 1e-12))
    return np.asarray(np.where(ok, c + np.minimum(z, nu), np.nan), dtype=float)


def _upper_maximal_bound(d: NDArray[np.float64], v: NDArray[np.float64], a: float,
                         v_back: float, T: float) -> NDArray[np.float64]:
    """Largest ``u`` with ``x⁺`` inside the upper side of ``V_T`` (bound's frame), closed form.

    With ``w = q̇ + T u`` the next speed and ``base = d - T q̇ / 2``, ``x⁺`` is inside iff
    ``T w / 2 ≤ base`` when ``w ≤ 0`` and ``g(w) = T w/2 + w²/(2a) + φ(w) ≤ base`` when
    ``w > 0``; ``g`` grows with ``w`` (the greedy peak is monotone). Without ``φ``
    (``a T ≤ v_back``) the root ``w_E`` is that of a quadratic (Del Prete's). Otherwise the
    crossing lies in ``[w_L, w_E]``, ``w_L`` being the root for ``φ = max φ ≤ ν²/(8a)``; that
    bracket is shorter than ``a T / 4`` (``g' ≥ T/2``), so it meets at most the braking windows
    ``k_E`` and ``k_E - 1`` of ``w_E``, each solved exactly by :func:`_window_root`.
    """
    base = d - T * v / 2.0
    w_e = _quad_speed(base, a, T)
    aT, nu = a * T, a * T - v_back
    w_star = w_e
    if nu > 0:
        k_e = np.maximum(np.ceil((w_e - nu) / aT), 0.0)
        flat = w_e - k_e * aT <= 0  # the crossing is where φ = 0: g = quadratic
        cands = [np.where(flat, w_e, np.nan), _window_root(base, k_e, a, v_back, T),
                 _window_root(base, k_e - 1.0, a, v_back, T)]
        stacked = np.stack(cands)
        found = ~np.all(np.isnan(stacked), axis=0)
        best = np.max(np.where(np.isnan(stacked), -np.inf, stacked), axis=0)
        w_star = np.where(found, best, _quad_speed(base - nu**2 / (8.0 * a), a, T))
    u = np.where(base < 0, 2.0 * (d - T * v) / T**2, (w_star - v) / T)
    return np.asarray(np.where(d < 0, -np.inf, u), dtype=float)


def maximal_interval(maximal: MaximalSet, x: ArrayLike, period: float) -> Interval:
    """Accelerations that put the next sample inside the *discrete-time* maximal set ``V_T``.

    ``V_T`` is the set of states, inside the velocity box, from which greedy braking (see
    :func:`sampled_peak`) keeps the position within limits at all times (acceleration scheme).
    When ``a T ≤ |q̇|`` on the side away from each bound it is the paper's Eq. 7; otherwise it is
    smaller, because braking at full deceleration for a whole period would overshoot the
    velocity limit: the greedy peak exceeds the continuous one by
    ``φ = v_K² (ν - v_K) / (2a (v_K + |q̇_back|))``. ``V_T`` is convex (the states with an
    admissible future are the projection of a convex set, the dynamics being linear), and the
    peak grows with ``u``, so ``{u : x⁺ ∈ V_T}`` is an interval.

    This is the exact per-step bound of A. Del Prete, "Joint Position and Velocity Bounds in
    Discrete-Time Acceleration/Torque Control of Robot Manipulators", IEEE RA-L 3(1):281–288,
    2018, derived here independently: when ``a T ≤ |q̇_min|`` the upper condition is his
    quadratic ``T² u² + T (2 q̇ + a T) u + q̇² - 2 a (q_max - q - T q̇) ≤ 0`` (the next state
    can stop before ``q_max``), solved in closed form; for ``a T > |q̇_min|`` the penalty ``φ``
    is added, and the bound is still the root of a quadratic within one braking window.
    ``V_T`` is invariant (greedy braking from any of its states lands in it) when the range is
    long enough that a joint reversing at a speed of at most ``min(a T, |q̇|)`` next to one
    bound can still stop before the other; for shorter ranges an empty interval is reported
    where that fails.

    Args:
        maximal: The maximal set (its limits define the set).
        x: States, shape (..., 2).
        period: ``T`` [s], > 0.

    Returns:
        ``(lo, hi)`` [rad/s²], shape (...,) (not yet clipped to the acceleration limits).
    """
    xs = _states(x)
    T = check_period(period)
    lim = maximal.limits
    q, v = xs[..., 0], xs[..., 1]
    hi = _upper_maximal_bound(lim.q_max - q, v, -lim.a_min, -lim.v_min, T)
    lo = -_upper_maximal_bound(q - lim.q_min, -v, lim.a_max, lim.v_max, T)
    return lo, hi


def intersect(*intervals: Interval) -> Interval:
    """The intersection ``[max lo, min hi]`` of intervals, elementwise (shapes broadcast).

    Used by both stacks: the second-order requirements here, the jerk ones in
    :mod:`viability.jerk.intervals`; ``lo > hi`` where the intersection is empty.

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


def _check_set(set_: Any) -> SetLike:
    if not isinstance(set_, (ConvexPolygon, VelocityBand, MaximalSet)):
        raise SetError(f"set_ must be a ConvexPolygon, a VelocityBand or a MaximalSet, got "
                       f"{type(set_).__name__}")
    return set_


def constraint_intervals(set_: SetLike, limits: JointLimits, x: ArrayLike, period: float, *,
                         integration: str = "acceleration", eps: Tolerance | None = None,
                         land: float = RUN_LAND, limit: float = RUN_LIMIT,
                         ) -> dict[str, Interval]:
    """Every one-step requirement as its own interval, keyed by :data:`GROUPS`.

    Args:
        set_: Polygon, velocity band or maximal set (the next state's target).
        limits: Joint limits.
        x: States, shape (..., 2).
        period: ``T`` [s].
        integration: The scheme (:mod:`viability.certify.scheme`).
        eps: The allowance (default: :func:`~viability.certify.tolerance` of the joint;
            maximal sets always use 0).
        land: Multiple of ``h`` the set's rows are relaxed by for the next state.
        limit: Multiple of ``ε`` the position and velocity limits are tightened by.

    Returns:
        ``{group: (lo, hi)}``; for the velocity scheme the position group holds the positions
        at the next sample (the same key, so that callers need not care).
    """
    _check_set(set_)
    scheme = check_integration(integration)
    T = check_period(period)
    lim = as_joint_limits(limits)
    xs = _states(x)
    if isinstance(set_, MaximalSet):
        if scheme != "acceleration":
            raise SetError("the discrete-time maximal set is implemented for "
                           "integration='acceleration' only; use a polygon")
        e, in_set = Tolerance(0.0, 0.0), maximal_interval(set_, xs, T)
    else:
        e = tolerance(lim, T) if eps is None else eps
        in_set = polygon_interval(set_, xs, T, integration=scheme,
                                  offset=None if e.is_zero else land * e.rows(set_.A))
    q, v = xs[..., 0], xs[..., 1]
    kq, kv = limit * e.q, limit * e.v
    return {
        GROUPS[0]: acceleration_interval(lim, xs),
        GROUPS[1]: _velocity_bounds(v, lim.v_min + kv, lim.v_max - kv, T),
        GROUPS[2]: _position_bounds(q, v, lim.q_min + kq, lim.q_max - kq, T, scheme),
        GROUPS[3]: in_set,
    }


def admissible_interval(set_: SetLike | Sequence[SetLike],
                        limits: JointLimits | RobotLimits | Sequence[JointLimits],
                        x: ArrayLike, period: float, *, integration: str = "acceleration",
                        tol: float = REL_TOL) -> Interval:
    """The interval ``[u_lo, u_hi]`` of inputs that are admissible for one period.

    An admissible ``u`` respects the acceleration limits, keeps the velocity at the next sample
    and the position over the period within the limits tightened by ``ε/2``, and puts the next
    state in ``set_`` relaxed by ``1.5 h`` (the runtime column of
    :mod:`viability.certify.tolerance`). For every state of a certified set
    (:func:`inside`) it is non-empty, and any ``u`` from it keeps the joint in that set and
    inside its limits for ever. Maximal sets are exact (``ε = 0``).

    Args:
        set_: A :class:`~viability.sets.ConvexPolygon` (e.g. from
            :func:`~viability.certify.sampled_polygon`), a
            :class:`~viability.sets.VelocityBand` or a :class:`~viability.sets.MaximalSet`;
            or a sequence of ``n`` of them, one per joint.
        limits: :class:`~viability.limits.JointLimits` for one set; for ``n`` sets a
            :class:`~viability.limits.RobotLimits` or a sequence of ``n`` JointLimits.
        x: States ``(q, q̇)`` [rad, rad/s]: shape (..., 2) for one set, (..., n, 2) for ``n``.
            (For a whole robot on the stacked state ``(q_1..q_n, q̇_1..q̇_n)``, see
            :class:`~viability.certify.StepBounds`.)
        period: Sampling period ``T`` [s].
        integration: ``"acceleration"`` or ``"velocity"`` (:mod:`viability.certify.scheme`).
        tol: Relative tolerance of the allowance (0: exact, no allowance).

    Returns:
        ``(lo, hi)`` [rad/s²], each of shape ``x.shape[:-1]``. ``lo > hi`` means that no
        admissible input exists (reported, not raised).

    Examples:
        >>> from viability.limits import JointLimits
        >>> from viability.certify import sampled_polygon
        >>> lim = JointLimits.symmetric(1.0, 1.0, 10.0)
        >>> lo, hi = admissible_interval(sampled_polygon(lim, 4, 0.008), lim, [0.0, 0.0], 0.008)
        >>> float(lo), float(hi)
        (-10.0, 10.0)
    """
    joints = split_joints(set_, limits, x)
    if joints is None:
        one = cast(SetLike, set_)
        lim = as_joint_limits(limits)
        eps = tolerance(lim, check_period(period), tol)
        return intersect(*constraint_intervals(one, lim, x, period, integration=integration,
                                               eps=eps).values())
    parts = [admissible_interval(s, j, xi, period, integration=integration, tol=tol)
             for s, j, xi in joints]
    return (np.stack([p[0] for p in parts], axis=-1), np.stack([p[1] for p in parts], axis=-1))


def inside(set_: SetLike, limits: JointLimits, x: ArrayLike, period: float, *,
           tol: float = REL_TOL) -> NDArray[np.bool_]:
    """Whether each state is in the *certified set* of ``set_``: the one predicate of "inside".

    For a polygon or band ``A x ≤ b`` that is ``A x ≤ b + 2h`` (the round-off allowance of
    :mod:`viability.certify.tolerance`): exactly the states a certificate speaks for, the
    states from which :func:`admissible_interval` is never empty, and what the MPC's guard and
    the test-suite's oracle test. For a maximal set it is membership of the discrete-time
    maximal set (greedy braking keeps the position within limits), exact.

    Args:
        set_: Polygon, band or maximal set.
        limits: The joint's limits.
        x: States, shape (..., 2).
        period: ``T`` [s].
        tol: Relative tolerance of the allowance.

    Returns:
        Shape (...,); False for a non-finite state.

    Examples:
        >>> from viability.limits import JointLimits
        >>> from viability.certify import sampled_polygon
        >>> lim = JointLimits.symmetric(1.0, 1.0, 10.0)
        >>> p = sampled_polygon(lim, 4, 0.008)
        >>> inside(p, lim, [[0.0, 0.0], [1.0, 0.0]], 0.008).tolist()
        [True, False]
    """
    xs = _states(x)
    T = check_period(period)
    lim = as_joint_limits(limits)
    finite = np.all(np.isfinite(xs), axis=-1)
    if isinstance(_check_set(set_), MaximalSet):
        q, v = xs[..., 0], xs[..., 1]
        with np.errstate(invalid="ignore"):
            up = sampled_peak(q, v, -lim.a_min, -lim.v_min, T) <= lim.q_max
            down = -sampled_peak(-q, -v, lim.a_max, lim.v_max, T) >= lim.q_min
            box = (v >= lim.v_min) & (v <= lim.v_max)
        return np.asarray(finite & up & down & box)
    A = np.asarray(set_.A, dtype=float)  # type: ignore[union-attr]
    b = np.asarray(set_.b, dtype=float)  # type: ignore[union-attr]
    allow = INSIDE * tolerance(lim, T, tol).rows(A)
    with np.errstate(invalid="ignore"):
        ok = np.all(xs @ A.T <= b + allow, axis=-1)
    return np.asarray(finite & ok)


def split_joints(set_: SetLike | Sequence[SetLike],
                 limits: JointLimits | RobotLimits | Sequence[JointLimits],
                 x: ArrayLike) -> list[tuple[SetLike, JointLimits, NDArray[np.float64]]] | None:
    """Validate the one-set or ``n``-set calling form shared by the per-step functions.

    Returns:
        None for one set (``limits`` checked to be JointLimits), else one ``(set, limits,
        states (..., 2))`` triple per joint, taken from ``x`` of shape (..., n, 2).
    """
    if isinstance(set_, (ConvexPolygon, VelocityBand, MaximalSet)):
        as_joint_limits(limits)
        return None
    if isinstance(set_, (str, bytes)) or not isinstance(set_, Sequence):
        raise SetError(f"set_ must be a ConvexPolygon, a VelocityBand, a MaximalSet or a "
                       f"sequence of them, got {type(set_).__name__}")
    sets = [_check_set(s) for s in set_]
    if isinstance(limits, JointLimits):
        joints = [limits]
    elif isinstance(limits, (RobotLimits, Sequence)):
        joints = [as_joint_limits(j) for j in limits]
    else:
        joints = [as_joint_limits(limits)]
    xs = _states(x)
    if len(joints) != len(sets) or xs.ndim < 2 or xs.shape[-2] != len(sets):
        raise SetError(f"{len(sets)} sets need {len(sets)} joint limits and x of shape "
                       f"(..., {len(sets)}, 2), got {len(joints)} limits and x {xs.shape}")
    return [(s, j, xs[..., i, :]) for i, (s, j) in enumerate(zip(sets, joints, strict=True))]
