r"""Discrete-time certificates for jerk-limited joints: exact jerk intervals, polytopes, braking.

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

**Vertex certificate (exact).** The set ``G`` of pairs ``(x, j)`` meeting all of the above is
convex (an intersection of half-spaces of ``(x, j)``, one per row and per ``t``), so a polytope
``P`` has an admissible jerk at every state iff every *vertex* has one: a state
``x = Σ λ_k s_k`` takes ``j = Σ λ_k j_k``. The certificate (:func:`certify_polytope`) computes
each vertex's interval in closed form; the margin is its width ``hi - lo`` [rad/s³], the
witness the vertex with the most negative one and the two requirements that conflict there.

**Round-off allowance** (the discipline of :mod:`viability.certify.tolerance`): with
``ε = (ε_q, ε_v, ε_a)`` (:func:`jerk_tolerance`) and ``h_i = ε·|A_i|``, the certificate checks
the vertices of ``{A x ≤ b + 2.125 h}`` landing in ``{A x⁺ ≤ b + h}`` within the limits
``⊖ ε``; the runtime (:func:`jerk_interval`, :class:`JerkStepBounds`) accepts states of
``S = {A x ≤ b + 2h}`` (:func:`inside_polytope`) and asks for ``b + 1.5h`` and ``⊖ ε/2``. The
runtime interval therefore contains the certified jerk with a slack of ``h/2`` and ``ε/2``,
far above the round-off of evaluating it, and a state that lands ``h/2`` inside ``S`` stays in
``S`` after the plant's rounding: the guarantee holds for ever in floating point.

**The polytope (:func:`sampled_polytope`).** Proposition (proven): *the convex hull of states
each of which has an admissible jerk landing in that hull is viable* — the vertex argument
above. The construction makes such a hull from generator states ``(q_k, w_k)``:

1. ``w_k = (q̇_k, q̈_k)`` are the vertices of a certified viable polygon of the ``(q̇, q̈)``
   subsystem (:func:`~viability.certify.sampled_polygon` of
   :attr:`~viability.limits.JerkLimits.lifted`: it *is* the paper's construction one order
   up), a grid inside it (``2 rings + 1`` acceleration levels, the speeds where ``D_±``
   become zero on each), scaled copies on ``rings - 1`` inner rings, and rest ``(0, 0)``;
   for a range too short for the braking distances, the polygon's velocity limits are
   lowered (then the polygon scaled towards rest) until step 3 has a fixed point;
2. each ``w_k`` gets an upper state at ``q_max - D_+(w_k)`` and a lower one at
   ``q_min + D_-(w_k)`` (the maximal set's boundary, :mod:`viability.sets.jerk`);
3. a monotone fixed-point iteration moves each upper state down (lower state up) to the
   largest position from which *some* jerk lands in the current hull, inter-sample bounds
   included — a 2-variable problem ``max q s.t. α_i q + γ_i j ≤ c_i`` solved by a grid over
   ``j`` refined by golden section (the objective is concave in ``j``). Positions only
   decrease and stay above the opposite bound (else no polytope of this footprint exists, a
   :class:`SetError` that step 1 answers with a smaller footprint), so they converge; at
   the fixed point every generator lands in the hull with a margin, the premise of the
   proposition. A vertex's own facets move with it, so its drops shrink geometrically with
   a ratio close to 1; each drop is extrapolated by ``1/(1 - ratio)`` (capped at 50), which
   may overshoot the largest fixed point — safe (lower is never less viable) but it costs
   volume (measured on Panda joints 1–2: 0.1–0.15 % of the volume against a cap of 20,
   which needs 2–3× more iterations);
4. the hull is certified by :func:`certify_polytope`; a failing one is rebuilt with a
   larger landing margin (never returned uncertified).

The facets it meets the boundary with are, by step 3, no steeper than one period of braking
allows — the paper's tangent condition, in discrete time. **What is proven:** viability of
every polytope returned (the certificate), containment in the maximal set (by construction:
positions never exceed ``q_max - D_+``). **Not proven:** optimality among polytopes with as
many facets; the gap to the maximal set's volume is *measured*, not bounded.

**Braking law** (:func:`braking_jerk`): the admissible jerk closest to the time-optimal stop
to rest (:func:`~viability.sets.jerk.rest_profile`'s first jerk, rate-limited so that it
does not chatter): inside the certified set every jerk of the interval keeps the joint there
for ever, so the law only decides how it comes to rest.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability._validate import check_int
from viability.certify.sampled import sampled_polygon
from viability.certify.tolerance import (
    CERT_LAND,
    CERT_LIMIT,
    CERT_STATES,
    INSIDE,
    REL_TOL,
    RUN_LAND,
    RUN_LIMIT,
    SHRINK,
    ULPS,
    check_period,
    check_tol,
)
from viability.errors import SetError
from viability.limits import JerkLimits
from viability.sets.jerk import JerkPolytope, dip_gain, peak_gain

__all__ = [
    "FAMILY",
    "MIN_FACETS",
    "JerkCertificate",
    "JerkStepBounds",
    "JerkTolerance",
    "JerkWitness",
    "braking_jerk",
    "certify_polytope",
    "inside_polytope",
    "jerk_interval",
    "jerk_tolerance",
    "limit_intervals",
    "offset_vertices",
    "polytope_for_facets",
    "rows_interval",
    "sampled_polytope",
    "step_maps",
]

Array = NDArray[np.float64]
Interval = tuple[Array, Array]
_BIG = 1e300


@dataclass(frozen=True)
class JerkTolerance:
    """The round-off allowance of a jerk-limited joint.

    Attributes:
        q: Position allowance ``ε_q`` [rad].
        v: Velocity allowance ``ε_v`` [rad/s].
        a: Acceleration allowance ``ε_a`` [rad/s²].
    """

    q: float
    v: float
    a: float

    def rows(self, A: ArrayLike) -> Array:
        """``h_i = ε_q |A_iq| + ε_v |A_iv| + ε_a |A_ia|`` for rows of shape (m, 3)."""
        arr = np.abs(np.asarray(A, dtype=float))
        return np.asarray(arr @ np.array([self.q, self.v, self.a]), dtype=float)

    def inset(self, limits: JerkLimits, k: float) -> JerkLimits:
        """``limits ⊖ k ε`` (jerk limits kept); raises :class:`SetError` if a range empties."""
        if k * self.q * 2 >= limits.q_max - limits.q_min or k * self.v >= min(
                limits.v_max, -limits.v_min) or k * self.a >= min(limits.a_max, -limits.a_min):
            raise SetError(f"the allowance {k:g} ε leaves no room in the limits {limits}")
        return JerkLimits(q_min=limits.q_min + k * self.q, q_max=limits.q_max - k * self.q,
                          v_min=limits.v_min + k * self.v, v_max=limits.v_max - k * self.v,
                          a_min=limits.a_min + k * self.a, a_max=limits.a_max - k * self.a,
                          j_min=limits.j_min, j_max=limits.j_max, name=limits.name)


def jerk_tolerance(limits: JerkLimits, period: float, tol: float = REL_TOL) -> JerkTolerance:
    r"""The allowance ``ε`` of a jerk-limited joint sampled at ``period``.

    .. math::

        ε_q = \max(64\,\mathrm{ulp}(\bar q),\ \min(ρ L, J T^3/192)),\
        ε_v = \max(64\,\mathrm{ulp}(\bar v),\ \min(ρ V, J T^2/64)),\
        ε_a = \max(64\,\mathrm{ulp}(\bar a),\ \min(ρ A, J T/32)),

    with ``L``, ``V``, ``A`` the spans of position, velocity, acceleration, ``J`` the smaller
    jerk magnitude and ``q̄``, ``v̄``, ``ā`` the largest magnitudes of each: relative to the
    spans, never to an offset, and below what one period of jerk can correct.

    Args:
        limits: The joint's limits.
        period: ``T`` [s].
        tol: Relative tolerance ``ρ`` in ``[0, 1e-3]``; 0 gives ``ε = 0``.
    """
    rho = check_tol(tol)
    if rho == 0.0:
        return JerkTolerance(0.0, 0.0, 0.0)
    T = check_period(period)
    J = min(-limits.j_min, limits.j_max)
    L = limits.q_max - limits.q_min
    V = limits.v_max - limits.v_min
    A = limits.a_max - limits.a_min
    q_bar = max(abs(limits.q_min), abs(limits.q_max))
    v_bar = max(-limits.v_min, limits.v_max)
    a_bar = max(-limits.a_min, limits.a_max)
    return JerkTolerance(q=max(ULPS * math.ulp(q_bar), min(rho * L, J * T**3 / 192.0)),
                         v=max(ULPS * math.ulp(v_bar), min(rho * V, J * T**2 / 64.0)),
                         a=max(ULPS * math.ulp(a_bar), min(rho * A, J * T / 32.0)))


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


def _lims(limits: JerkLimits | Sequence[JerkLimits], eps: JerkTolerance | Sequence[
        JerkTolerance], k: float) -> dict[str, Array]:
    """Limit arrays (per joint) tightened by ``k ε``."""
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


def rows_interval(A: Array, beta: Array, x: ArrayLike, period: float) -> Interval:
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


def _combine(groups: dict[str, Interval]) -> Interval:
    los = np.broadcast_arrays(*(np.asarray(g[0], dtype=float) for g in groups.values()))
    his = np.broadcast_arrays(*(np.asarray(g[1], dtype=float) for g in groups.values()))
    return (np.asarray(np.max(np.stack(los), axis=0), dtype=float),
            np.asarray(np.min(np.stack(his), axis=0), dtype=float))


def inside_polytope(polytope: JerkPolytope, x: ArrayLike, tol: float = REL_TOL) -> NDArray[
        np.bool_]:
    """The one predicate of "inside the certified set": ``A x ≤ b + 2h``, shape (...,)."""
    eps = jerk_tolerance(polytope.limits, _period(polytope), tol)
    h = eps.rows(polytope.A)
    xs = np.asarray(x, dtype=float)
    return np.asarray(np.all(xs @ polytope.A.T <= polytope.b + INSIDE * h, axis=-1))


def _period(polytope: JerkPolytope, period: float | None = None) -> float:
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
        >>> lim = JerkLimits.symmetric(q=1.0, v=1.0, a=5.0, j=500.0)
        >>> P = sampled_polytope(lim, sides=2, rings=1, period=0.01)
        >>> lo, hi = jerk_interval(P, [0.0, 0.0, 0.0])
        >>> bool(lo < 0 < hi)
        True
    """
    T = _period(polytope, period)
    lim = polytope.limits
    eps = jerk_tolerance(lim, T, tol)
    beta = polytope.b + RUN_LAND * eps.rows(polytope.A)
    groups = limit_intervals(_lims(lim, eps, RUN_LIMIT), x, T)
    xs = np.asarray(x, dtype=float)
    groups["polytope"] = rows_interval(np.broadcast_to(polytope.A, (*xs.shape[:-1],
                                                                    *polytope.A.shape)),
                                       np.broadcast_to(beta, (*xs.shape[:-1], beta.size)), xs, T)
    lo, hi = _combine(groups)
    return lo.reshape(xs.shape[:-1]), hi.reshape(xs.shape[:-1])


@dataclass(frozen=True)
class JerkWitness:
    """A checked state with no admissible jerk, and the two requirements that conflict.

    Attributes:
        state: ``(q, q̇, q̈)`` [rad, rad/s, rad/s²].
        reason: Human-readable explanation.
        vertex: Index of the checked vertex.
    """

    state: tuple[float, float, float]
    reason: str
    vertex: int

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {"state": list(self.state), "reason": self.reason, "vertex": self.vertex}


@dataclass(frozen=True, eq=False)
class JerkCertificate:
    """The verdict of :func:`certify_polytope`.

    Attributes:
        viable: Whether every checked vertex has an admissible jerk.
        margins: Per-vertex width ``hi - lo`` [rad/s³], shape (k,).
        lo: Lower ends, shape (k,).
        hi: Upper ends, shape (k,).
        vertices: The states checked (vertices of ``A x ≤ b + 2.125h``), shape (k, 3).
        worst_vertex: Index of the smallest margin.
        witness: None when viable, else the worst vertex and why.
        period: ``T`` [s].
        tol: Relative tolerance ``ρ``.
        tolerance: The allowance ``ε``.
    """

    viable: bool
    margins: Array
    lo: Array
    hi: Array
    vertices: Array
    worst_vertex: int
    witness: JerkWitness | None
    period: float
    tol: float
    tolerance: JerkTolerance = field(default_factory=lambda: JerkTolerance(0.0, 0.0, 0.0))

    def __bool__(self) -> bool:
        return self.viable

    @property
    def worst_margin(self) -> float:
        """Smallest margin [rad/s³]."""
        return float(self.margins[self.worst_vertex])

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        wm = self.worst_margin
        return {"viable": self.viable, "worst_margin": wm if math.isfinite(wm) else None,
                "vertices_checked": int(self.vertices.shape[0]), "period": self.period,
                "tol": self.tol, "witness": None if self.witness is None
                else self.witness.to_dict(),
                "tolerance": {"q": self.tolerance.q, "v": self.tolerance.v,
                              "a": self.tolerance.a}}


def offset_vertices(polytope: JerkPolytope, offset: Array) -> Array:
    """Vertices of ``{A x ≤ b + offset}`` (shape (k, 3)), by half-space intersection."""
    from scipy.spatial import HalfspaceIntersection, QhullError

    if not np.any(offset):
        return np.array(polytope.vertices, dtype=float)
    lim = polytope.limits
    scale = np.array([lim.q_max - lim.q_min, lim.v_max - lim.v_min, lim.a_max - lim.a_min])
    As = polytope.A * scale
    nrm = np.linalg.norm(As, axis=1)
    hs = np.hstack([As / nrm[:, None], (-(polytope.b + offset) / nrm)[:, None]])
    centre = polytope.vertices.mean(axis=0) / scale
    try:
        hsi = HalfspaceIntersection(hs, centre)
    except (QhullError, ValueError) as e:
        raise SetError(f"the polytope's expanded vertices cannot be computed: {e}") from e
    pts = np.asarray(hsi.intersections, dtype=float) * scale
    return np.asarray(np.unique(np.round(pts, 15), axis=0), dtype=float)


def certify_polytope(polytope: JerkPolytope, period: float | None = None,
                     tol: float = REL_TOL) -> JerkCertificate:
    """The exact discrete-time certificate of a polytope (module docstring).

    Args:
        polytope: ``A x ≤ b`` with its vertices and limits.
        period: ``T`` [s]; default the polytope's own.
        tol: Relative tolerance ``ρ`` of the allowance (0: the exact mathematical check).

    Returns:
        The :class:`JerkCertificate`.
    """
    T = _period(polytope, period)
    rho = check_tol(tol)
    lim = polytope.limits
    eps = jerk_tolerance(lim, T, rho)
    h = eps.rows(polytope.A)
    X = offset_vertices(polytope, CERT_STATES * h)
    groups = limit_intervals(_lims(lim, eps, CERT_LIMIT), X, T)
    beta = polytope.b + CERT_LAND * h
    groups["polytope"] = rows_interval(np.broadcast_to(polytope.A, (len(X), *polytope.A.shape)),
                                       np.broadcast_to(beta, (len(X), beta.size)), X, T)
    lo, hi = _combine(groups)
    with np.errstate(invalid="ignore"):
        margins = np.where(np.isfinite(hi - lo), hi - lo, -np.inf)
    k = int(np.argmin(margins))
    viable = bool(margins[k] >= 0)
    witness = None if viable else JerkWitness(
        state=(float(X[k, 0]), float(X[k, 1]), float(X[k, 2])),
        reason=_reason(groups, k), vertex=k)
    return JerkCertificate(viable=viable, margins=margins, lo=lo, hi=hi, vertices=X,
                           worst_vertex=k, witness=witness, period=T, tol=rho, tolerance=eps)


def _reason(groups: dict[str, Interval], k: int) -> str:
    lo_name = max(groups, key=lambda g: float(groups[g][0][k]))
    hi_name = min(groups, key=lambda g: float(groups[g][1][k]))
    return (f"{lo_name} needs j >= {float(groups[lo_name][0][k]):.6g} rad/s^3 but {hi_name} "
            f"needs j <= {float(groups[hi_name][1][k]):.6g} rad/s^3")


# --- construction -------------------------------------------------------------------------

def _generators(limits: JerkLimits, sides: int, rings: int, T: float, tol: float) -> Array:
    """``(q̇, q̈)`` generators: a certified lifted polygon's vertices and a grid inside it.

    The grid has ``rings + 2`` speeds per level on ``2 rings + 1`` acceleration levels
    (end points on the polygon's boundary), plus, on every level, the two speeds where the
    braking distances start to be zero (``D_+ = 0`` for ``q̇ ≤ 0, q̈ ≤ 0`` and for
    ``q̇ ≤ -q̈²/(2J_-)``, the mirror for ``D_-``): the faces ``q = q_max`` and ``q = q_min``
    of the polytope then reach rest, so a state near rest can always brake into them.
    """
    poly = sampled_polygon(limits.lifted, sides, T, tol=tol)
    V = np.asarray(poly.vertices, dtype=float)
    A, b = np.asarray(poly.A, dtype=float), np.asarray(poly.b, dtype=float)
    pts = [V, np.zeros((1, 2))]
    a_lo, a_hi = float(V[:, 1].min()), float(V[:, 1].max())
    for a in np.unique(np.concatenate([np.linspace(a_lo, a_hi, 2 * rings + 1), V[:, 1]])):
        # speeds on the polygon at this acceleration: A_v v <= b - A_a a
        c = b - A[:, 1] * a
        with np.errstate(divide="ignore", invalid="ignore"):
            r = c / A[:, 0]
        v_hi = float(np.min(np.where(A[:, 0] > 1e-12, r, np.inf)))
        v_lo = float(np.max(np.where(A[:, 0] < -1e-12, r, -np.inf)))
        if v_hi > v_lo:
            flat_up = -a * a / (-2.0 * limits.j_min) if a > 0 else 0.0
            flat_lo = a * a / (2.0 * limits.j_max) if a < 0 else 0.0
            vs = np.concatenate([np.linspace(v_lo, v_hi, rings + 2),
                                 np.clip([flat_up, flat_lo], v_lo, v_hi)])
            pts.append(np.column_stack([vs, np.full(vs.shape, a)]))
    for r_ in range(1, rings):
        pts.append(V * (r_ / rings))
    out = np.vstack(pts)
    return np.asarray(np.unique(np.round(out, 12), axis=0), dtype=float)


def _cubic_peak(v: Array, a: Array, j: Array, T: float, sign: float) -> Array:
    """``max_{t∈[0,T]} sign·(v t + a t²/2 + j t³/6)`` (broadcast), exactly."""
    v, a, j = sign * v, sign * a, sign * j
    best = np.maximum(0.0, v * T + 0.5 * a * T * T + j * T**3 / 6.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        disc = a * a - 2.0 * j * v
        r = np.sqrt(np.maximum(disc, 0.0))
        for root in ((-a + r) / j, (-a - r) / j):
            ok = (j != 0) & (disc >= 0) & (root > 0) & (root < T)
            t = np.where(ok, root, 0.0)
            best = np.where(ok, np.maximum(best, v * t + 0.5 * a * t * t + j * t**3 / 6.0), best)
        tl = -v / a
        ok = (j == 0) & (a != 0) & (tl > 0) & (tl < T)
        t = np.where(ok, tl, 0.0)
        best = np.where(ok, np.maximum(best, v * t + 0.5 * a * t * t), best)
    return np.asarray(best, dtype=float)


def _best_position(A: Array, beta: Array, w: Array, lims: dict[str, Array], T: float,
                   sign: float, grid: int = 33) -> Array:
    """Per generator ``w`` (k, 2): ``max sign·q`` such that some jerk lands in ``A x ≤ beta``.

    Inter-sample position and the limits included; ``-inf`` where none does.
    """
    Phi, Gam = step_maps(T)
    k = len(w)
    v, a = w[:, 0], w[:, 1]
    x0 = np.stack([np.zeros(k), v, a], axis=1)
    groups = limit_intervals(lims, x0, T)
    del groups["position"]
    jl, jh = _combine(groups)
    jl, jh = jl[:, None], jh[:, None]
    Aq = A[:, 0]
    r = (x0 @ Phi.T) @ A.T  # (k, m): A Φ x without the q term
    g = A @ Gam  # (m,)

    def value(j: Array) -> Array:  # j (k, G) -> max sign*q
        c = beta[None, None, :] - r[:, None, :] - j[:, :, None] * g[None, None, :]
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = c / Aq
        up = np.where(Aq > 1e-12, ratio, np.inf).min(axis=2)
        lo = np.where(Aq < -1e-12, ratio, -np.inf).max(axis=2)
        flat = np.where(np.abs(Aq) <= 1e-12, c, np.inf).min(axis=2)
        up = np.minimum(up, lims["q_hi"] - _cubic_peak(v[:, None], a[:, None], j, T, 1.0))
        lo = np.maximum(lo, lims["q_lo"] + _cubic_peak(v[:, None], a[:, None], j, T, -1.0))
        best = up if sign > 0 else -lo
        other = lo if sign > 0 else -up
        ok = (flat >= 0) & (best >= other) & (j >= jl) & (j <= jh)
        return np.asarray(np.where(ok, best, -np.inf), dtype=float)

    span = np.maximum(jh - jl, 0.0)
    js = jl + span * np.linspace(0.0, 1.0, grid)[None, :]
    vals = value(js)
    i = np.argmax(vals, axis=1)
    step = span[:, 0] / (grid - 1)
    lo_j = np.maximum(js[np.arange(k), i] - step, jl[:, 0])
    hi_j = np.minimum(js[np.arange(k), i] + step, jh[:, 0])
    gr = (math.sqrt(5.0) - 1.0) / 2.0
    for _ in range(32):  # golden section on a concave function
        m1 = hi_j - gr * (hi_j - lo_j)
        m2 = lo_j + gr * (hi_j - lo_j)
        f = value(np.stack([m1, m2], axis=1))
        f1, f2 = f[:, 0], f[:, 1]
        lo_j = np.where(f1 < f2, m1, lo_j)
        hi_j = np.where(f1 < f2, hi_j, m2)
    fin = value(np.stack([lo_j, hi_j], axis=1)).max(axis=1)
    return np.asarray(np.maximum(vals.max(axis=1), fin), dtype=float)


def _iterate(lim_in: JerkLimits, w: Array, T: float, margin: float, max_iter: int,
             tol_eps: JerkTolerance) -> tuple[Array, int]:
    """The fixed point of step 3 (module docstring): states (2k, 3) and iterations used."""
    L = lim_in.q_max - lim_in.q_min
    up = lim_in.q_max - peak_gain(lim_in, w[:, 0], w[:, 1])
    lo = lim_in.q_min + dip_gain(lim_in, w[:, 0], w[:, 1])
    mid = 0.5 * (up + lo)
    up, lo = np.maximum(up, mid), np.minimum(lo, mid)
    lims = _lims(lim_in, tol_eps, 0.0)
    it = 0
    prev = np.zeros(2 * len(w))
    for it in range(1, max_iter + 1):  # noqa: B007 - `it` is reported
        pts = np.vstack([np.column_stack([up, w]), np.column_stack([lo, w])])
        P = JerkPolytope.hull(pts, lim_in)
        beta = P.b - margin * tol_eps.rows(P.A)
        new_up = np.minimum(up, _best_position(P.A, beta, w, lims, T, 1.0))
        new_lo = np.maximum(lo, -_best_position(P.A, beta, w, lims, T, -1.0))
        # Over-relaxation: a vertex's own facets move with it, so its drop shrinks
        # geometrically (ratio r); jump by 1/(1 - r) of it. Any drop is safe (monotone).
        drop = np.concatenate([up - new_up, new_lo - lo])
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(prev > 0, drop / prev, 0.0)
            omega = np.where((ratio > 0) & (ratio < 1), np.minimum(1.0 / (1.0 - ratio), 50.0),
                             1.0)
        prev = drop
        k = len(w)
        new_up = up - omega[:k] * (up - new_up)
        new_lo = lo + omega[k:] * (new_lo - lo)
        if not (np.all(np.isfinite(new_up)) and np.all(np.isfinite(new_lo))):
            raise SetError("no generator state can land in the polytope: the range is too short "
                           "for these limits at this period")
        bad = new_up < new_lo
        new_up, new_lo = np.where(bad, 0.5 * (new_up + new_lo), new_up), np.where(
            bad, 0.5 * (new_up + new_lo), new_lo)
        change = max(float(np.max(up - new_up)), float(np.max(new_lo - lo)))
        up, lo = new_up, new_lo
        if change <= 1e-11 * L:
            break
    return np.vstack([np.column_stack([up, w]), np.column_stack([lo, w])]), it


def sampled_polytope(limits: JerkLimits, sides: int = 3, rings: int = 2,
                     period: float = 0.001, *, tol: float = REL_TOL,
                     max_iter: int = 400) -> JerkPolytope:
    """A certified viable polytope of a jerk-limited joint (module docstring, steps 1–4).

    Args:
        limits: The joint's limits (asymmetric allowed).
        sides: ``h >= 2``: edges per bound of the ``(q̇, q̈)`` polygon (as in the paper).
        rings: ``>= 1``: rings of generators (more rings, more facets, larger volume).
        period: ``T`` [s].
        tol: Relative tolerance of the round-off allowance.
        max_iter: Cap on the fixed-point iterations.

    Returns:
        The polytope, certified by :func:`certify_polytope`; ``info`` holds the certificate's
        worst margin, iterations, sides and rings.

    Raises:
        SetError: When no member of the family can be certified (say so, never returns one).
    """
    h = check_int("sides", sides, 2, 50)
    m = check_int("rings", rings, 1, 20)
    T = check_period(period)
    rho = check_tol(tol)
    if not isinstance(limits, JerkLimits):
        raise SetError(f"limits must be a JerkLimits, got {type(limits).__name__}")
    P = _sampled_polytope(limits, h, m, T, rho, check_int("max_iter", max_iter, 1, 100_000))
    return JerkPolytope(A=P.A, b=P.b, vertices=P.vertices, limits=P.limits, period=P.period,
                        info=dict(P.info))  # a copy: the memoised one stays untouched


@lru_cache(maxsize=128)
def _sampled_polytope(limits: JerkLimits, h: int, m: int, T: float, rho: float,
                      max_iter: int) -> JerkPolytope:
    """:func:`sampled_polytope`, memoised (its result is immutable)."""
    eps = jerk_tolerance(limits, T, rho)
    inner = eps.inset(limits, SHRINK)
    failed: list[JerkCertificate | None] = []
    best: JerkPolytope | None = None
    prev_sv = None
    for sv, r in _footprints(inner, h, m, T, rho):
        P = _attempt(limits, inner, eps, h, m, T, rho, max_iter, sv, r, failed)
        if P is not None:
            best = P
            if prev_sv is not None and r == 1.0:  # one refinement between fail and success
                Q = _attempt(limits, inner, eps, h, m, T, rho, max_iter, 0.5 * (sv + prev_sv),
                             1.0, failed)
                if Q is not None and Q.volume > P.volume:
                    best = Q
            break
        prev_sv = sv if r == 1.0 else None
    if best is not None:
        return best
    last = next((c for c in reversed(failed) if c is not None), None)
    reason = last.witness.reason if last is not None and last.witness is not None else ""
    raise SetError(f"no polytope with sides={h}, rings={m} could be certified for "
                   f"T = {T:g} s ({reason or 'no generator state can land in the polytope'})")


def _attempt(limits: JerkLimits, inner: JerkLimits, eps: JerkTolerance, h: int, m: int,
             T: float, rho: float, max_iter: int, sv: float, r: float,
             failed: list[JerkCertificate | None]) -> JerkPolytope | None:
    """Steps 1–4 for one footprint ``(sv, r)``: the certified polytope, or None."""
    w = _generators(_slower(inner, sv), h, m, T, rho) * r
    for margin in (8.0, 64.0, 512.0):
        try:
            pts, iters = _iterate(inner, w, T, margin, max_iter, eps)
        except SetError:
            failed.append(None)
            return None
        P = JerkPolytope.hull(pts, limits, period=T)
        cert = certify_polytope(P, T, rho)
        if cert.viable:
            info: dict[str, Any] = {
                "sides": h, "rings": m, "iterations": iters, "landing_margin": margin,
                "velocity_scale": sv, "va_scale": r, "certified": True,
                "worst_margin": cert.worst_margin}
            return JerkPolytope(A=P.A, b=P.b, vertices=P.vertices, limits=limits, period=T,
                                info=info)
        failed.append(cert)
    return None


#: The family's members in order of size: ``(sides, rings)``.
FAMILY: tuple[tuple[int, int], ...] = ((2, 1), (3, 1), (3, 2), (4, 2), (4, 3), (5, 3), (5, 4),
                                       (6, 4), (6, 5), (7, 6))
#: Smallest ``facets`` accepted; the smallest member needs 6 to 17 rows per bound
#: depending on the limits (a budget below its count is a :class:`SetError` giving it).
MIN_FACETS = 1


def polytope_for_facets(limits: JerkLimits, facets: int, period: float = 0.001, *,
                        tol: float = REL_TOL) -> JerkPolytope:
    """The largest certified member of the family with at most ``facets`` rows per bound.

    Members (:data:`FAMILY`) are built in order of size until one has more than ``facets``
    rows guarding ``q_max`` or ``q_min``; the largest in volume of those within the budget is
    returned. (The rows on ``(q̇, q̈)`` alone, the lifted polygon's, are not counted.)

    Args:
        limits: The joint's limits.
        facets: Budget of rows per position bound, ``>= 1``.
        period: ``T`` [s].
        tol: Relative tolerance of the allowance.

    Raises:
        SetError: ``facets`` below the smallest member's count, or nothing certifiable.
    """
    F = check_int("facets", facets, MIN_FACETS, 10_000)
    best: JerkPolytope | None = None
    for h, m in FAMILY:
        P = sampled_polytope(limits, h, m, period, tol=tol)
        c = P.facet_counts
        if max(c["upper"], c["lower"]) > F:
            if best is None:
                raise SetError(f"facets must be at least {max(c['upper'], c['lower'])} for "
                               f"these limits (the smallest member's rows per bound), got {F}")
            break
        if best is None or P.volume > best.volume:
            best = P
    if best is None:  # pragma: no cover - FAMILY is not empty
        raise SetError("no member of the family was built")
    return best


def _slower(limits: JerkLimits, s: float) -> JerkLimits:
    """``limits`` with both velocity limits multiplied by ``s ∈ (0, 1]``."""
    if s >= 1.0:
        return limits
    return JerkLimits(**{**limits.to_dict(), "v_min": s * limits.v_min,
                         "v_max": s * limits.v_max})


def _fits(limits: JerkLimits, w: Array) -> bool:
    """Whether every generator's braking distances fit the range (``D_+ + D_- ≤ 0.95 L``)."""
    d = peak_gain(limits, w[:, 0], w[:, 1]) + dip_gain(limits, w[:, 0], w[:, 1])
    return bool(np.max(d) <= 0.95 * (limits.q_max - limits.q_min))


def _largest(ok: Any) -> float:
    """The largest ``s ∈ (0, 1]`` with ``ok(s)`` (bisection; ``ok`` monotone), or 0."""
    if ok(1.0):
        return 1.0
    lo, hi = 0.0, 1.0
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo


def _footprints(limits: JerkLimits, h: int, m: int, T: float, rho: float
                ) -> list[tuple[float, float]]:
    """``(velocity scale, (q̇, q̈) scale)`` pairs to try, largest footprint first.

    For a range too short for the braking distances the polytope's fixed point does not
    exist with the full ``(q̇, q̈)`` polygon (upper and lower states meet). First the velocity
    limits of that polygon are lowered, keeping the full acceleration range — from the
    largest scale whose generators fit the range (``D_+ + D_- ≤ 0.95 L``, by bisection) in
    steps of 0.1 — then the polygon is also scaled towards rest. A polygon built for lower
    velocity limits, or a scaled copy of a viable one (the system is linear and the bounds
    contain zero), is viable, so both only trade footprint for shorter braking distances.
    """
    sv = _largest(lambda s: _fits(limits, _generators(_slower(limits, s), h, m, T, rho)))
    sv = max(sv, 1e-3)
    out = [(sv * (1.0 - 0.1 * k), 1.0) for k in range(9)]
    w = _generators(_slower(limits, out[-1][0]), h, m, T, rho)
    r = _largest(lambda r_: _fits(limits, w * r_))
    return out + [(out[-1][0], r * 0.8**k) for k in range(1, 8) if r > 0]


# --- runtime: robot-level bounds and the braking law ---------------------------------------

class JerkStepBounds:
    """Runtime jerk intervals and braking for ``n`` joints, each with its certified polytope.

    Args:
        polytopes: One certified :class:`JerkPolytope` per joint.
        period: ``T`` [s].
        tol: Relative tolerance ``ρ`` (the same as the certificate's).
    """

    def __init__(self, polytopes: Sequence[JerkPolytope], period: float,
                 tol: float = REL_TOL) -> None:
        self.polytopes = tuple(polytopes)
        if not self.polytopes:
            raise SetError("polytopes must hold one polytope per joint, got 0")
        self.period = check_period(period)
        self.tol = check_tol(tol)
        self.limits = tuple(p.limits for p in self.polytopes)
        self.eps = tuple(jerk_tolerance(li, self.period, self.tol) for li in self.limits)
        n, m = len(self.polytopes), max(p.A.shape[0] for p in self.polytopes)
        self.A = np.zeros((n, m, 3))
        self.b = np.full((n, m), _BIG)
        self.h = np.zeros((n, m))
        for i, (p, e) in enumerate(zip(self.polytopes, self.eps, strict=True)):
            r = p.A.shape[0]
            self.A[i, :r], self.b[i, :r], self.h[i, :r] = p.A, p.b, e.rows(p.A)
        self.run_lims = _lims(self.limits, self.eps, RUN_LIMIT)
        # precomputed row maps: the next state's rows are  beta - (A Φ) x  over  (A Γ) j
        Phi, Gam = step_maps(self.period)
        self._APhi = self.A @ Phi  # (n, m, 3)
        g = self.A @ Gam  # (n, m)
        self._beta = self.b + RUN_LAND * self.h
        with np.errstate(divide="ignore"):
            self._ginv = np.where(g != 0, 1.0 / np.where(g != 0, g, 1.0), 0.0)
        self._up_pad = np.where(g > 0, 0.0, np.inf)  # rows that bound j from above
        self._lo_pad = np.where(g < 0, 0.0, -np.inf)
        self._flat = g == 0

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.polytopes)

    def inside(self, x: ArrayLike) -> NDArray[np.bool_]:
        """Per joint, whether ``x`` (shape (n, 3)) is in its certified set ``A x ≤ b + 2h``."""
        xs = np.asarray(x, dtype=float)
        return np.asarray(np.all(np.einsum("nmk,nk->nm", self.A, xs) <= self.b + INSIDE
                                 * self.h, axis=1))

    def groups(self, x: ArrayLike) -> dict[str, Interval]:
        """Every requirement's interval, per joint, for states ``x`` (n, 3)."""
        xs = np.asarray(x, dtype=float)
        g = limit_intervals(self.run_lims, xs, self.period)
        c = self._beta - np.einsum("nmk,nk->nm", self._APhi, xs)
        r = c * self._ginv
        hi = np.min(r + self._up_pad, axis=1)
        lo = np.max(r + self._lo_pad, axis=1)
        blocked = np.any(self._flat & (c < 0), axis=1)  # a row no jerk can meet
        g["polytope"] = (np.where(blocked, np.inf, lo), np.where(blocked, -np.inf, hi))
        return g

    def interval(self, x: ArrayLike) -> Interval:
        """The runtime admissible jerk interval per joint, each (n,)."""
        return _combine(self.groups(x))

    def braking(self, x: ArrayLike) -> Array:
        """The braking law's jerk per joint [rad/s³], shape (n,) (:func:`braking_jerk`)."""
        xs = np.asarray(x, dtype=float)
        lo, hi = self.interval(xs)
        return braking_jerk(self.limits, xs, self.period, lo, hi)


def braking_jerk(limits: Sequence[JerkLimits], x: ArrayLike, period: float, lo: ArrayLike,
                 hi: ArrayLike) -> Array:
    """The admissible jerk closest to a stop: ``clip(j_stop, lo, hi)`` per joint.

    ``j_stop`` takes ``(q̇, q̈)`` to rest: the jerk that brings the acceleration within one
    period to ``a_ref = -sign(σ) sqrt(2 J |σ|)`` (clipped to the acceleration limits), where
    ``σ`` is the velocity reached at zero acceleration (the switching function of the
    time-optimal stop); near rest, the two-step dead-beat jerk
    ``j₀ = -(q̇ + 1.5 T q̈)/T²`` (followed by ``j₁ = -q̈/T - j₀``) when both are within
    limits. Where ``lo > hi`` (a state outside its set) the jerk of least violation
    ``(lo + hi)/2`` clipped to the jerk limits is returned.

    Args:
        limits: Per joint.
        x: States, shape (n, 3).
        period: ``T`` [s].
        lo: Interval lower ends, shape (n,).
        hi: Interval upper ends, shape (n,).
    """
    xs = np.asarray(x, dtype=float)
    v, a = xs[:, 1], xs[:, 2]
    jmin = np.array([li.j_min for li in limits])
    jmax = np.array([li.j_max for li in limits])
    amin = np.array([li.a_min for li in limits])
    amax = np.array([li.a_max for li in limits])
    sigma = v + a * np.abs(a) / np.where(a > 0, -2.0 * jmin, 2.0 * jmax)
    J = np.where(sigma > 0, -jmin, jmax)
    a_ref = -np.sign(sigma) * np.sqrt(2.0 * J * np.abs(sigma))
    a_ref = np.clip(a_ref, amin, amax)
    j_stop = np.clip((a_ref - a) / period, jmin, jmax)
    # near rest: the two-step dead-beat jerk, when both of its jerks are within limits
    j0 = -(v + 1.5 * period * a) / period**2
    j1 = -a / period - j0
    near = (j0 >= jmin) & (j0 <= jmax) & (j1 >= jmin) & (j1 <= jmax)
    j_stop = np.where(near, j0, j_stop)
    lo_a, hi_a = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    ok = lo_a <= hi_a
    fallback = np.clip(0.5 * (lo_a + hi_a), jmin, jmax)
    fallback = np.where(np.isfinite(fallback), fallback, j_stop)
    return np.asarray(np.where(ok, np.clip(j_stop, lo_a, np.maximum(lo_a, hi_a)), fallback),
                      dtype=float)
