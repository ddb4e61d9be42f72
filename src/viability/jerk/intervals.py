r"""Exact admissible jerk intervals of a jerk-limited joint sampled with period ``T``.

**Model.** Sampling period ``T``, jerk ``j`` held over each period. With ``x = (q, q̇, q̈)``

.. math::

    x^+ = Φ x + Γ j,\quad
    q(t) = q + \dot q t + \ddot q \tfrac{t^2}{2} + j \tfrac{t^3}{6},\
    \dot q(t) = \dot q + \ddot q t + j \tfrac{t^2}{2},\ \ddot q(t) = \ddot q + j t,

so between samples the acceleration is linear (its samples decide it), the velocity quadratic
and the position cubic in ``t ∈ [0, T]``.

**The admissible jerk interval of a state (exact).** Each requirement is, for fixed ``x``, a
family of half-lines in ``j``, so their intersection is an interval ``[lo, hi]``:

* ``j_min ≤ j ≤ j_max``; ``q̈_min ≤ q̈ + T j ≤ q̈_max``;
* ``q̇(t) ≤ q̇_hi`` for all ``t ∈ (0, T]``: with ``s = 1/t ≥ 1/T`` and ``d = q̇_hi - q̇ ≥ 0``,
  ``j ≤ \min_{s ≥ 1/T} (2 d s^2 - 2 q̈ s)``, a convex quadratic in ``s``: its minimum is at
  ``s = q̈/(2d)`` when that exceeds ``1/T`` (value ``-q̈²/(2d)``), else at ``s = 1/T``;
* ``q(t) ≤ q_hi`` for all ``t ∈ (0, T]``: with ``d = q_hi - q``,
  ``j ≤ \min_{s ≥ 1/T} p(s)``, ``p(s) = 6 d s^3 - 6 \dot q s^2 - 3 \ddot q s``; ``p → ∞``
  and its only local minimum is the larger root of ``p'(s) = 0``, so the minimum is that of
  ``p(1/T)`` and ``p(s_+)`` (when ``s_+ > 1/T``) — closed form, no sampling of ``t``;
* the lower bounds by symmetry; the next state in a polytope: ``(A Γ) j ≤ b - A Φ x``.

The runtime interval (:func:`jerk_interval`) asks for the next state in ``A x⁺ ≤ b + 1.5h`` and
the limits ``⊖ ε/2`` (:mod:`viability.jerk.tolerance`); :func:`inside_polytope` is the one
predicate of "inside the certified set" ``A x ≤ b + 2h``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability.certify.kernels import intersect
from viability.certify.tolerance import INSIDE, REL_TOL, RUN_LAND, RUN_LIMIT, check_period
from viability.errors import SetError
from viability.jerk.polytope import JerkPolytope
from viability.jerk.tolerance import JerkTolerance, jerk_tolerance
from viability.limits import JerkLimits

__all__ = ["Interval", "inside_polytope", "jerk_interval", "landing_interval", "limit_arrays",
           "limit_intervals", "polytope_period", "step_maps"]

Array = NDArray[np.float64]
Interval = tuple[Array, Array]


def step_maps(period: float) -> tuple[Array, Array]:
    """``(Φ, Γ)`` of ``x⁺ = Φ x + Γ j``: shapes (3, 3), (3,).

    Examples:
        >>> Phi, Gam = step_maps(1.0)
        >>> Phi.tolist(), Gam.tolist()
        ([[1.0, 1.0, 0.5], [0.0, 1.0, 1.0], [0.0, 0.0, 1.0]], [0.16666666666666666, 0.5, 1.0])
    """
    T = float(period)
    Phi = np.array([[1.0, T, 0.5 * T * T], [0.0, 1.0, T], [0.0, 0.0, 1.0]])
    return Phi, np.array([T**3 / 6.0, 0.5 * T * T, T])


def _min_poly(c3: Array, c2: Array, c1: Array, s0: float) -> Array:
    """``min_{s ≥ s0} c3 s³ + c2 s² + c1 s`` (``-inf`` when unbounded), vectorised, exact."""
    c3, c2, c1 = np.broadcast_arrays(c3, c2, c1)

    def p(s: Array) -> Array:
        return np.asarray(((c3 * s + c2) * s + c1) * s, dtype=float)

    val = p(np.full(c3.shape, s0))
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        disc = c2 * c2 - 3.0 * c3 * c1
        r = np.sqrt(np.maximum(disc, 0.0))
        sp = np.where(c2 > 0, -c1 / (c2 + r), (r - c2) / (3.0 * c3))
        cubic = (c3 > 0) & (disc >= 0) & (sp > s0)
        val = np.where(cubic, np.minimum(val, p(np.where(cubic, sp, s0))), val)
        sq = -c1 / (2.0 * c2)
        quad = (c3 == 0) & (c2 > 0) & (sq > s0)
        val = np.where(quad, np.minimum(val, p(np.where(quad, sq, s0))), val)
    unbounded = (c3 < 0) | ((c3 == 0) & (c2 < 0)) | ((c3 == 0) & (c2 == 0) & (c1 < 0))
    out: Array = np.where(unbounded, -np.inf, val)
    return out


def limit_arrays(limits: JerkLimits | Sequence[JerkLimits], eps: JerkTolerance | Sequence[
        JerkTolerance], k: float) -> dict[str, Array]:
    """Limit arrays (per joint) tightened by ``k ε``: the ``lims`` of :func:`limit_intervals`."""
    ls = [limits] if isinstance(limits, JerkLimits) else list(limits)
    es = [eps] if isinstance(eps, JerkTolerance) else list(eps)

    def col(f: str, sign: float, e: str | None) -> Array:
        return np.array([getattr(li, f) + (sign * k * getattr(ei, e) if e else 0.0)
                         for li, ei in zip(ls, es, strict=True)])

    return {"q_lo": col("q_min", 1, "q"), "q_hi": col("q_max", -1, "q"),
            "v_lo": col("v_min", 1, "v"), "v_hi": col("v_max", -1, "v"),
            "a_lo": col("a_min", 1, "a"), "a_hi": col("a_max", -1, "a"),
            "j_lo": col("j_min", 1, None), "j_hi": col("j_max", 1, None)}


def limit_intervals(lims: dict[str, Array], x: ArrayLike, period: float
                    ) -> dict[str, Interval]:
    """The exact jerk bounds [rad/s³] from the limits, per requirement (module docstring).

    Args:
        lims: Limit arrays (``q_lo``, ``q_hi``, ``v_lo``, ``v_hi``, ``a_lo``, ``a_hi``,
            ``j_lo``, ``j_hi``), each broadcastable to the states' leading shape.
        x: States, shape (..., 3).
        period: ``T`` [s].

    Returns:
        ``{"jerk", "acceleration", "velocity", "position"}`` → ``(lo, hi)`` arrays.
    """
    xs = np.asarray(x, dtype=float)
    zero = np.zeros(np.broadcast_shapes(xs.shape[:-1], *(np.shape(v) for v in lims.values())))
    q, v, a = xs[..., 0] + zero, xs[..., 1] + zero, xs[..., 2] + zero
    T = float(period)
    s0 = 1.0 / T
    jerk = (lims["j_lo"] + zero, lims["j_hi"] + zero)
    acc = ((lims["a_lo"] - a) / T, (lims["a_hi"] - a) / T)
    dv_hi, dv_lo = lims["v_hi"] - v, v - lims["v_lo"]
    dq_hi, dq_lo = lims["q_hi"] - q, q - lims["q_lo"]
    # the four bounds (velocity low/high, position low/high) in one vectorised call
    d = np.stack(np.broadcast_arrays(dv_lo, dv_hi, dq_lo, dq_hi))
    c3 = np.stack(np.broadcast_arrays(zero, zero, 6.0 * dq_lo, 6.0 * dq_hi))
    c2 = np.stack(np.broadcast_arrays(2.0 * dv_lo, 2.0 * dv_hi, 6.0 * v, -6.0 * v))
    c1 = np.stack(np.broadcast_arrays(2.0 * a, -2.0 * a, 3.0 * a, -3.0 * a))
    m = _bounded(d, _min_poly(c3, c2, c1, s0))
    vel = (-m[0], m[1])
    pos = (-m[2], m[3])
    return {"jerk": jerk, "acceleration": acc, "velocity": vel, "position": pos}


def _bounded(d: Array, val: Array) -> Array:
    """``val``, or ``-inf`` where the state itself is already beyond the bound (``d < 0``)."""
    return np.asarray(np.where(d < 0, -np.inf, val), dtype=float)


def landing_interval(A: Array, beta: Array, x: ArrayLike, period: float) -> Interval:
    """Jerks whose next state meets ``A x⁺ ≤ beta`` (rows (..., m, 3), ``beta`` (..., m))."""
    xs = np.asarray(x, dtype=float)
    Phi, Gam = step_maps(period)
    nxt = xs @ Phi.T
    g = A @ Gam
    c = beta - np.einsum("...mk,...k->...m", A, nxt)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = c / g
    hi = np.where(g > 0, r, np.where((g == 0) & (c < 0), -np.inf, np.inf)).min(axis=-1)
    lo = np.where(g < 0, r, np.where((g == 0) & (c < 0), np.inf, -np.inf)).max(axis=-1)
    return np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)


def inside_polytope(polytope: JerkPolytope, x: ArrayLike, tol: float = REL_TOL) -> NDArray[
        np.bool_]:
    """The one predicate of "inside the certified set": ``A x ≤ b + 2h``, shape (...,)."""
    eps = jerk_tolerance(polytope.limits, polytope_period(polytope), tol)
    h = eps.rows(polytope.A)
    xs = np.asarray(x, dtype=float)
    return np.asarray(np.all(xs @ polytope.A.T <= polytope.b + INSIDE * h, axis=-1))


def polytope_period(polytope: JerkPolytope, period: float | None = None) -> float:
    """``period``, or the polytope's own [s] (checked); a :class:`SetError` if neither."""
    T = period if period is not None else polytope.period
    if T is None:
        raise SetError("period must be given for a polytope built without one")
    return check_period(T)


def jerk_interval(polytope: JerkPolytope, x: ArrayLike, period: float | None = None,
                  tol: float = REL_TOL) -> Interval:
    """The runtime admissible jerk interval [rad/s³] of states ``x`` (shape (..., 3)).

    Returns ``(lo, hi)``, each of shape (...,).

    Next state in ``A x⁺ ≤ b + 1.5h``, limits ``⊖ ε/2`` at and between samples (module
    docstring); ``lo > hi`` where no jerk is admissible.

    Examples:
        >>> from viability.jerk import sampled_polytope
        >>> lim = JerkLimits.symmetric(q=1.0, v=1.0, a=5.0, j=500.0)
        >>> P = sampled_polytope(lim, sides=2, rings=1, period=0.01)
        >>> lo, hi = jerk_interval(P, [0.0, 0.0, 0.0])
        >>> bool(lo < 0 < hi)
        True
    """
    T = polytope_period(polytope, period)
    lim = polytope.limits
    eps = jerk_tolerance(lim, T, tol)
    beta = polytope.b + RUN_LAND * eps.rows(polytope.A)
    groups = limit_intervals(limit_arrays(lim, eps, RUN_LIMIT), x, T)
    xs = np.asarray(x, dtype=float)
    groups["polytope"] = landing_interval(
        np.broadcast_to(polytope.A, (*xs.shape[:-1], *polytope.A.shape)),
        np.broadcast_to(beta, (*xs.shape[:-1], beta.size)), xs, T)
    lo, hi = intersect(*groups.values())
    return lo.reshape(xs.shape[:-1]), hi.reshape(xs.shape[:-1])


