r"""The discrete-time maximal set ``V_T``: greedy-braking peaks and the per-step bound into it.

The maximal-set algebra of the sampled joint, apart from the one-step kernels
(:mod:`viability.certify.kernels`) it sits beside:

* :func:`sampled_peak` — the lowest peak position greedy braking reaches (acceleration scheme),
  :func:`greedy_peak` — the same for either scheme;
* :func:`maximal_interval` — the inputs that put the next sample inside ``V_T``, in closed form
  (Del Prete's bound, derived independently);
* :func:`contained_in_maximal` — whether a polygon lies inside the maximal set (Eq. 7 in
  continuous time, ``V_T`` otherwise), the certificate's cross-check.

Maximal sets are exact objects (their boundary is the edge of viability, there is nothing to
spare): everything here is computed with no round-off allowance. :func:`maximal_bounds`,
:func:`in_sampled_maximal` and :func:`polygon_in_maximal` are internal: they take validated
values and check none of them.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability._validate import check_states
from viability.certify.kernels import Interval, outside, relaxed
from viability.certify.scheme import check_integration
from viability.certify.tolerance import check_period
from viability.limits import JointLimits, as_joint_limits
from viability.sets.geometry import ConvexPolygon
from viability.sets.maximal import MaximalSet

__all__ = ["contained_in_maximal", "greedy_peak", "maximal_interval", "sampled_peak"]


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
    xs = check_states(x)
    return maximal_bounds(maximal.limits, xs, check_period(period))


def maximal_bounds(lim: JointLimits, xs: NDArray[np.float64], T: float) -> Interval:
    """:func:`maximal_interval` on validated values (internal): limits, states (..., 2), ``T``."""
    q, v = xs[..., 0], xs[..., 1]
    hi = _upper_maximal_bound(lim.q_max - q, v, -lim.a_min, -lim.v_min, T)
    lo = -_upper_maximal_bound(q - lim.q_min, -v, lim.a_max, lim.v_max, T)
    return lo, hi


def in_sampled_maximal(lim: JointLimits, xs: NDArray[np.float64], T: float) -> NDArray[np.bool_]:
    """Membership of ``V_T`` per state (internal: validated limits, states (..., 2), ``T``).

    Greedy braking keeps the position within its limits and the state is inside the velocity
    box; False for a non-finite state.
    """
    finite = np.all(np.isfinite(xs), axis=-1)
    q, v = xs[..., 0], xs[..., 1]
    with np.errstate(invalid="ignore"):
        up = sampled_peak(q, v, -lim.a_min, -lim.v_min, T) <= lim.q_max
        down = -sampled_peak(-q, -v, lim.a_max, lim.v_max, T) >= lim.q_min
        box = (v >= lim.v_min) & (v <= lim.v_max)
    return np.asarray(finite & up & down & box)


def greedy_peak(q: NDArray[np.float64], v: NDArray[np.float64], decel: float, v_back: float,
                period: float, integration: str = "acceleration") -> NDArray[np.float64]:
    """Lowest reachable peak position [rad] moving towards a bound (the bound's frame).

    For the acceleration scheme this is :func:`sampled_peak`. For the velocity scheme the
    position moves by ``T v_k`` per step with the greedy speeds ``v_k = v - k a T`` (``k ≥ 1``)
    while they are positive, so the peak is ``q + T (K v - a T K (K + 1) / 2)`` with
    ``K = ⌊v / (a T)⌋`` (and ``q`` for ``v ≤ 0``).
    """
    if integration == "acceleration":
        return sampled_peak(q, v, decel, v_back, period)
    aT = decel * period
    K = np.floor(np.maximum(v, 0.0) / aT)
    return np.asarray(q + period * (K * v - aT * K * (K + 1) / 2.0), dtype=float)


def contained_in_maximal(polygon: ConvexPolygon, limits: JointLimits, period: float | None = None,
                         tol: float = 0.0, integration: str = "acceleration") -> bool:
    """Whether the polygon lies inside the maximal viable set (a necessary condition).

    For ``period=None`` the set is the paper's Eq. 7; otherwise the discrete-time maximal set
    of the scheme (greedy-braking peaks within the position limits, :func:`greedy_peak`).
    Both sets are convex, so the vertices decide.

    Args:
        polygon: Any convex polygon.
        limits: Joint limits.
        period: Sampling period [s] or None.
        tol: Relative loosening of the limits (for rounding).
        integration: ``"acceleration"`` or ``"velocity"``.

    Returns:
        True when every vertex is inside.
    """
    lim = as_joint_limits(limits)
    T = None if period is None else check_period(period)
    return polygon_in_maximal(polygon, lim, T, tol, check_integration(integration))


def polygon_in_maximal(polygon: ConvexPolygon, lim: JointLimits, T: float | None, tol: float,
                       integration: str) -> bool:
    """:func:`contained_in_maximal` on validated values (internal)."""
    x = np.asarray(polygon.vertices, dtype=float)
    lim = relaxed(lim, tol)
    if outside(x, lim).any():
        return False
    if T is None:
        return bool(np.all(MaximalSet(lim).margin(x) <= 0))
    q, v = x[:, 0], x[:, 1]
    up = greedy_peak(q, v, -lim.a_min, -lim.v_min, T, integration)
    down = -greedy_peak(-q, -v, lim.a_max, lim.v_max, T, integration)
    return bool(np.all(up <= lim.q_max) and np.all(down >= lim.q_min))
