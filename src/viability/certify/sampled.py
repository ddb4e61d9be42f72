r"""Sampling-aware polygons: the largest braking-chain polygon certified for a period ``T``.

**Why the continuous-time polygon can fail.** The chains of
:func:`~viability.sets.optimal_polygon` are tangent to the braking parabola of full
deceleration ``a``. Sampled, full braking from a vertex follows that parabola exactly (so the
next state stays under the chain and the peak position under ``q_max``) — *unless* the period
ends with the velocity beyond the polygon's lowest velocity ``-v_top`` on the other side: from
a low vertex with speed ``w < a T - v_top``, braking at ``a`` for a whole period overshoots,
and braking less lets the position peak above the chain or ``q_max`` between samples. That is
the case of a reduced-speed joint with a strong drive (``|q̇| ≤ 0.05`` rad/s, ``a = 20``
rad/s², ``T = 8`` ms: ``a T = 0.16`` rad/s).

**Round-off allowance.** Every candidate is built for the limits moved inwards by ``4 ε``
(:data:`~viability.certify.tolerance.SHRINK` times the joint's allowance, a few 1e-9 of the
range) and certified with the allowance against the true limits
(:mod:`viability.certify.tolerance`), so the certified set ``A x ≤ b + 2h`` fits inside the
limits and every closed loop built on the runtime interval stays inside for ever.

**Construction.** For ``h`` sides, if the continuous-time polygon is certified for ``T`` it
is returned as it is (it dominates every member of the family with ``h`` or fewer sides).
Otherwise the largest certified member of the family below is returned, searched over every
``h' ≤ h`` (so more sides never give a smaller set; a candidate count ``h'`` is skipped once
the best found is at least the continuous-time optimum with ``h'`` sides, which bounds
every member with ``h'`` sides or fewer):

1. *Lower braking decelerations* ``a' ≤ a`` on each side, same ``h``. The argument above then
   holds with ``a'``: from every vertex of the upper chain, braking at ``a'`` keeps the next
   state in the polygon whenever ``a'_up T ≤ v_top,lo`` (the lower chain's top speed) and vice
   versa, so the fixed point of

   .. math::

       a'_{up} = \min(a_{up},\ v_{top,lo}(a'_{lo}) / T), \qquad
       a'_{lo} = \min(a_{lo},\ v_{top,up}(a'_{up}) / T)

   is a safe start (``v_top`` grows with ``a'``, so the iteration decreases to it; it exists
   because ``v_top ∝ \sqrt{a'}`` for short joints). For very short ranges the state reached
   after a reversal must also clear the opposite chain; when the certificate still rejects the
   start, both decelerations are halved until it accepts (as ``a' → 0`` the polygon tends to a
   thin box around ``q̇ = 0``, which is viable). Since area grows with ``a'``, a bisection on
   ``log a'`` (both sides together, then each alone) moves them from the start towards ``a``,
   keeping only candidates whose certificate margin is ``≥ 0`` (not merely within tolerance).
2. *Fewer sides*: the continuous-time polygon with ``h' < h`` sides, when certified. Many
   sides put the lowest chain vertices at speeds below ``a T``, where braking for a whole
   period overshoots; fewer sides keep the chain's first breakpoint higher.

Every candidate is checked by the exact certificate :func:`~viability.certify.certify_polygon`
with the allowance — nothing uncertified is returned. The result is the best of this family,
not a proven optimum over all ``h``-sided polygons. A joint whose round-off allowance does
not fit at this period (:func:`~viability.certify.tolerance.room_error`: double precision
cannot resolve one period's motion at its offset) is refused before any search; one for which
no member can be certified (it cannot brake within its range at this period) after it. Both
are a :class:`~viability.errors.SetError` saying why, at construction.

**Cost.** The chain's excluded area is ``v_top³ E / a'``, so lowering ``a'`` costs little
when ``v_top`` is small (the reduced-speed case) and more when ``a T`` is large against
large velocity limits. :func:`sampling_cost` reports the area ratio against
:func:`~viability.sets.optimal_polygon`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from functools import lru_cache

import numpy as np

from viability._validate import check_int, check_positive
from viability.certify.certificate import certify_unchecked, discrete_margin
from viability.certify.scheme import check_integration
from viability.certify.tolerance import (
    REL_TOL,
    SHRINK,
    Tolerance,
    allowance,
    check_period,
    check_tol,
    room_error,
)
from viability.certify.trust import record_certified
from viability.errors import SetError
from viability.limits import JointLimits, as_joint_limits
from viability.sets.chain import BrakingChain, optimal_chain
from viability.sets.geometry import ConvexPolygon
from viability.sets.polygon import MAX_SIDES, ViablePolygon, optimal_polygon

__all__ = ["chain_polygon", "sampled_polygon", "sampling_cost"]

_BISECT = 20
_BISECT_SIDE = 12
_MAX_HALVINGS = 200


def chain_polygon(limits: JointLimits, sides: int, decel_up: float, decel_lo: float,
                  period: float | None = None) -> ViablePolygon:
    """The braking-chain polygon of ``limits`` built for the given braking decelerations.

    Args:
        limits: The joint's limits (stored on the result).
        sides: ``h >= 2`` edges per bound.
        decel_up: Deceleration [rad/s²] the upper chain brakes with, in ``(0, |q̈_min|]``.
        decel_lo: Deceleration [rad/s²] the lower chain brakes with, in ``(0, q̈_max]``.
        period: Stored as the polygon's ``period`` (not checked here).

    Returns:
        The polygon; ``upper.decel`` and ``lower.decel`` record the decelerations.
    """
    h = check_int("sides", sides, 2, MAX_SIDES)
    up = optimal_chain(limits.q_range, limits.v_max, check_positive("decel_up", decel_up), h - 1)
    lo = optimal_chain(limits.q_range, -limits.v_min, check_positive("decel_lo", decel_lo), h - 1)
    verts = _vertices(limits, up, lo)
    scale = min(limits.q_range, up.v_top + lo.v_top)
    base = ConvexPolygon.from_vertices(verts, tol=1e-10 * min(1.0, scale))
    return ViablePolygon(A=base.A, b=base.b, vertices=base.vertices, limits=limits, sides=h,
                         upper=up, lower=lo, period=period)


def _vertices(limits: JointLimits, up: BrakingChain, lo: BrakingChain) -> np.ndarray:
    upper = np.stack([limits.q_max - up.offsets, up.heights], axis=1)
    lower = np.stack([limits.q_min + lo.offsets, -lo.heights], axis=1)
    return np.vstack([upper, [[limits.q_min, up.v_top]], lower, [[limits.q_max, -lo.v_top]]])


def _safe_pair(limits: JointLimits, h: int, T: float) -> tuple[float, float]:
    """The fixed point of the module docstring (decreasing iteration from ``a``)."""
    a_up, a_lo = -limits.a_min, limits.a_max
    d_up, d_lo = a_up, a_lo
    for _ in range(200):
        v_up = optimal_chain(limits.q_range, limits.v_max, d_up, h - 1).v_top
        v_lo = optimal_chain(limits.q_range, -limits.v_min, d_lo, h - 1).v_top
        n_up, n_lo = min(a_up, v_lo / T), min(a_lo, v_up / T)
        if n_up >= d_up * (1 - 1e-12) and n_lo >= d_lo * (1 - 1e-12):
            break
        d_up, d_lo = min(d_up, n_up), min(d_lo, n_lo)
    return d_up, d_lo


def sampled_polygon(limits: JointLimits, sides: int, period: float, *,
                    integration: str = "acceleration", tol: float = REL_TOL) -> ViablePolygon:
    """The largest braking-chain polygon certified viable for the sampling period ``T``.

    See the module docstring for the construction. The result always satisfies
    ``certify_polygon(poly, limits, period, tol, integration=integration).viable``, and its
    area never decreases with ``sides``. Results are cached (limits are immutable).

    Args:
        limits: Joint limits (asymmetric allowed).
        sides: ``h >= 2`` edges per bound, as in :func:`~viability.sets.optimal_polygon`.
        period: Sampling period ``T`` [s].
        integration: ``"acceleration"`` or ``"velocity"`` (:mod:`viability.certify.scheme`).
        tol: Relative tolerance of the round-off allowance (0: exact, no margin).

    Returns:
        A :class:`~viability.sets.ViablePolygon` with ``.period == period`` and the original
        ``limits``; its chains' ``decel`` fields give the decelerations it was built for, and
        ``sides`` may be smaller than requested when that gives more area.

    Raises:
        SetError: Bad arguments, or no certifiable polygon (module docstring).

    Examples:
        >>> from viability.certify import certify_polygon
        >>> from viability.limits import JointLimits
        >>> slow = JointLimits.symmetric(1.0, 0.05, 20.0)
        >>> p = sampled_polygon(slow, 4, 0.008)
        >>> p.period, certify_polygon(p, slow, 0.008).viable
        (0.008, True)
    """
    lim = as_joint_limits(limits)
    h = check_int("sides", sides, 2, MAX_SIDES)
    return sampled_unchecked(lim, h, check_period(period), check_integration(integration),
                             check_tol(tol))


@lru_cache(maxsize=1024)
def sampled_unchecked(lim: JointLimits, h: int, T: float, scheme: str,
                      rho: float) -> ViablePolygon:
    """:func:`sampled_polygon` on validated values (internal), cached (limits are frozen)."""
    eps = room_allowance(lim, T, scheme, rho)  # decided before any search
    inner = eps.inset(lim, SHRINK)  # fits: room_error keeps SHRINK ε below 1/16 of each span
    ok = _Judge(lim, T, scheme, rho)
    best: ViablePolygon | None = None
    for hh in range(h, 1, -1):
        cont = optimal_polygon(inner, hh)
        if best is not None and best.area >= cont.area:
            break  # nothing with hh sides or fewer can beat it
        if ok(cont):
            best = cont
            break  # it dominates every member with hh sides or fewer
        cand = _reduced_decel(inner, hh, T, ok)
        if cand is not None and (best is None or cand.area > best.area):
            best = cand
    if best is None:
        witness = certify_unchecked(optimal_polygon(inner, 2), lim, T, rho, scheme).witness
        why = f" (Eq. 8: {witness.reason})" if witness is not None else ""
        raise SetError(f"no polygon can be certified for joint {lim.name or '(unnamed)'} at "
                       f"period {T:g} s with {scheme} integration: in one period its "
                       f"accelerations can neither brake it within its range nor undo its "
                       f"round-off allowance ({eps.q:.3g} rad, {eps.v:.3g} rad/s){why}")
    return record_certified(dataclasses.replace(best, limits=lim, period=T, integration=scheme,
                                                tol=rho), lim, T, scheme, rho)


def room_allowance(lim: JointLimits, T: float, scheme: str, rho: float) -> Tolerance:
    """The joint's round-off allowance at ``T``, where it leaves room for a set (internal).

    Raises:
        SetError: It does not (:func:`~viability.certify.tolerance.room_error`: double
            precision cannot hold a set at this period), so no polygon can be certified;
            the message names the joint, the period and the values.
    """
    eps = allowance(lim, T, rho)
    room = room_error(lim, T, eps)
    if room is not None:
        raise SetError(f"no polygon can be certified for joint {lim.name or '(unnamed)'} at "
                       f"period {T:g} s with {scheme} integration: {room}")
    return eps


class _Judge:
    """The certificate's verdict on a candidate (strict: margin >= 0), for one joint and T."""

    def __init__(self, limits: JointLimits, T: float, scheme: str, rho: float) -> None:
        self.args = (limits, T, rho, scheme)

    def __call__(self, poly: ConvexPolygon | None) -> bool:
        lim, T, rho, scheme = self.args
        return poly is not None and discrete_margin(poly, lim, T, rho, scheme) >= 0.0


def _reduced_decel(limits: JointLimits, h: int, T: float,
                   ok: Callable[[ConvexPolygon | None], bool]) -> ViablePolygon | None:
    """The chain polygon with ``h`` sides and the largest certified braking decelerations."""
    a_up, a_lo = -limits.a_min, limits.a_max
    s_up, s_lo = _safe_pair(limits, h, T)
    base = _try_chain(limits, h, s_up, s_lo, T)
    for _ in range(_MAX_HALVINGS):
        if ok(base):
            break
        s_up, s_lo = s_up / 2, s_lo / 2
        base = _try_chain(limits, h, s_up, s_lo, T)
    if base is None or not ok(base):
        return None
    best: ViablePolygon = base

    def at(frac: float, lo_val: float, hi_val: float) -> float:
        return lo_val * math.exp(frac * math.log(hi_val / lo_val))

    def search(make: Callable[[float], ViablePolygon | None], steps: int) -> None:
        nonlocal best
        lo_f, hi_f = 0.0, 1.0
        for _ in range(steps):
            mid = 0.5 * (lo_f + hi_f)
            cand = make(mid)
            if cand is not None and ok(cand):
                lo_f = mid
                if cand.area > best.area:
                    best = cand
            else:
                hi_f = mid

    search(lambda f: _try_chain(limits, h, at(f, s_up, a_up), at(f, s_lo, a_lo), T), _BISECT)
    b_up, b_lo = best.upper.decel, best.lower.decel
    search(lambda f: _try_chain(limits, h, at(f, b_up, a_up), b_lo, T), _BISECT_SIDE)
    b_up = best.upper.decel
    search(lambda f: _try_chain(limits, h, b_up, at(f, b_lo, a_lo), T), _BISECT_SIDE)
    return best


def _try_chain(limits: JointLimits, h: int, decel_up: float, decel_lo: float,
               period: float) -> ViablePolygon | None:
    """:func:`chain_polygon`, or None when the decelerations make it degenerate."""
    try:
        return chain_polygon(limits, h, decel_up, decel_lo, period)
    except SetError:
        return None


def sampling_cost(limits: JointLimits, sides: int, period: float, *,
                  integration: str = "acceleration") -> float:
    """Area of :func:`sampled_polygon` over that of :func:`~viability.sets.optimal_polygon`.

    Examples:
        >>> from viability.paper import ur10_joint1
        >>> round(sampling_cost(ur10_joint1(), 4, 0.008), 6)
        1.0
    """
    return (sampled_polygon(limits, sides, period, integration=integration).area
            / optimal_polygon(limits, sides).area)
