r"""Certified viable polytopes of a jerk-limited joint: :func:`sampled_polytope` and its family.

Proposition (proven): *the convex hull of states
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
   ``q_min + D_-(w_k)`` (the maximal set's boundary, :mod:`viability.jerk.maximal`);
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
4. the hull is certified by :func:`~viability.jerk.certificate.certify_polytope`; a failing
   one is rebuilt with a larger landing margin (never returned uncertified).

The facets it meets the boundary with are, by step 3, no steeper than one period of braking
allows — the paper's tangent condition, in discrete time. **What is proven:** viability of
every polytope returned (the certificate), containment in the maximal set (by construction:

:func:`polytope_for_facets` picks the largest member of a family of such polytopes
(:data:`FAMILY`) within a budget of rows per position bound.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from viability._validate import check_int
from viability.certify.kernels import intersect
from viability.certify.sampled import sampled_polygon
from viability.certify.tolerance import REL_TOL, SHRINK, check_period, check_tol
from viability.errors import SetError
from viability.jerk.certificate import JerkCertificate, certify_polytope
from viability.jerk.intervals import limit_arrays, limit_intervals, step_maps
from viability.jerk.polytope import JerkPolytope
from viability.jerk.profile import dip_gain, peak_gain
from viability.jerk.tolerance import JerkTolerance, jerk_tolerance
from viability.limits import JerkLimits

__all__ = ["FAMILY", "MIN_FACETS", "polytope_for_facets", "sampled_polytope"]

Array = NDArray[np.float64]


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
    value, jl, jh = _landing_value(A, beta, w, lims, T, sign)
    return _maximise_concave(value, jl, jh, grid)


def _landing_value(A: Array, beta: Array, w: Array, lims: dict[str, Array], T: float,
                   sign: float) -> tuple[Callable[[Array], Array], Array, Array]:
    """``value(j)``: per generator and jerk (k, G), the best ``sign·q`` landing; the jerk range.

    The jerk range ``[jl, jh]`` (each (k, 1)) is the one the limits allow from ``(0, w)``
    (position aside: ``q`` is the unknown); ``value`` is ``-inf`` outside it.
    """
    Phi, Gam = step_maps(T)
    k = len(w)
    v, a = w[:, 0], w[:, 1]
    x0 = np.stack([np.zeros(k), v, a], axis=1)
    groups = limit_intervals(lims, x0, T)
    del groups["position"]
    jl, jh = intersect(*groups.values())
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

    return value, jl, jh


def _maximise_concave(value: Callable[[Array], Array], jl: Array, jh: Array, grid: int
                      ) -> Array:
    """``max value`` over ``[jl, jh]`` per row: a grid of ``grid`` jerks, then golden section."""
    k = len(jl)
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
    lims = limit_arrays(lim_in, tol_eps, 0.0)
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
        The polytope, certified by :func:`~viability.jerk.certificate.certify_polytope`;
        ``info`` holds the certificate's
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
    settings = _Settings(limits=limits, inner=eps.inset(limits, SHRINK), eps=eps, sides=h,
                         rings=m, period=T, tol=rho, max_iter=max_iter)
    failure: JerkCertificate | None = None  # the last certificate that failed
    best: JerkPolytope | None = None
    prev_sv = None
    for sv, r in _footprints(settings.inner, h, m, T, rho):
        out = _attempt(settings, sv, r)
        failure = failure if out.failure is None else out.failure
        if out.polytope is not None:
            best = out.polytope
            if prev_sv is not None and r == 1.0:  # one refinement between fail and success
                ref = _attempt(settings, 0.5 * (sv + prev_sv), 1.0)
                failure = failure if ref.failure is None else ref.failure
                if ref.polytope is not None and ref.polytope.volume > best.volume:
                    best = ref.polytope
            break
        prev_sv = sv if r == 1.0 else None
    if best is not None:
        return best
    reason = failure.witness.reason if failure is not None and failure.witness is not None else ""
    raise SetError(f"no polytope with sides={h}, rings={m} could be certified for "
                   f"T = {T:g} s ({reason or 'no generator state can land in the polytope'})")


@dataclass(frozen=True)
class _Settings:
    """What every attempt of one :func:`sampled_polytope` call shares."""

    limits: JerkLimits  # the joint's
    inner: JerkLimits  # ``limits ⊖ SHRINK ε``, where the generators live
    eps: JerkTolerance
    sides: int
    rings: int
    period: float
    tol: float
    max_iter: int


class _Outcome(NamedTuple):
    """An attempt's certified polytope (or None) and its last failed certificate (or None)."""

    polytope: JerkPolytope | None
    failure: JerkCertificate | None


def _attempt(s: _Settings, sv: float, r: float) -> _Outcome:
    """Steps 1–4 for one footprint ``(sv, r)`` (module docstring)."""
    T = s.period
    w = _generators(_slower(s.inner, sv), s.sides, s.rings, T, s.tol) * r
    failure: JerkCertificate | None = None
    for margin in (8.0, 64.0, 512.0):
        try:
            pts, iters = _iterate(s.inner, w, T, margin, s.max_iter, s.eps)
        except SetError:
            return _Outcome(None, failure)
        P = JerkPolytope.hull(pts, s.limits, period=T)
        cert = certify_polytope(P, T, s.tol)
        if cert.viable:
            info: dict[str, Any] = {
                "sides": s.sides, "rings": s.rings, "iterations": iters,
                "landing_margin": margin, "velocity_scale": sv, "va_scale": r,
                "certified": True, "worst_margin": cert.worst_margin}
            return _Outcome(JerkPolytope(A=P.A, b=P.b, vertices=P.vertices, limits=s.limits,
                                         period=T, info=info), failure)
        failure = cert
    return _Outcome(None, failure)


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


def _largest(ok: Callable[[float], bool]) -> float:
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
