"""Runtime of a robot of jerk-limited joints: per-joint jerk intervals, inside, braking.

:class:`JerkStepBounds` holds one certified polytope per joint and answers, for the stacked
states ``x`` (n, 3), the runtime admissible jerk interval of every joint in one vectorised
call (the computation of :func:`~viability.jerk.intervals.jerk_interval`, with the row maps
precomputed), the membership test of the certified sets, and the braking law's jerk.

**Braking law** (:func:`braking_jerk`): the admissible jerk closest to the time-optimal stop
to rest (:func:`~viability.jerk.profile.rest_profile`'s first jerk, rate-limited so that it
does not chatter): inside the certified set every jerk of the interval keeps the joint there
for ever, so the law only decides how it comes to rest.

Padding rows (joints with fewer rows than the longest) are ``0 · x ≤ FREE``
(:data:`viability._numeric.FREE`): finite, so that their ratio ``FREE · 0`` is 0, not NaN.

**Compiled core.** Where numba loads and ``VIABILITY_CORE`` allows it
(:mod:`viability._compiled`), :meth:`JerkStepBounds.interval` and
:meth:`~JerkStepBounds.braking` are each one compiled call (:mod:`viability.jerk.compiled`) on a
float64 array of shape (n, 3): the same operations in the same order, the same ends bit for
bit; any other input (another shape, another dtype, a non-finite entry) takes the numpy path,
as before.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability._compiled import compiled_core
from viability._numeric import FREE
from viability.certify.kernels import intersect
from viability.certify.tolerance import (
    INSIDE,
    REL_TOL,
    RUN_LAND,
    RUN_LIMIT,
    check_period,
    check_tol,
)
from viability.errors import SetError
from viability.jerk.intervals import Interval, limit_arrays, limit_intervals, step_maps
from viability.jerk.polytope import JerkPolytope
from viability.jerk.tolerance import jerk_tolerance
from viability.limits import JerkLimits

if TYPE_CHECKING:
    from viability.jerk.compiled import JerkCore

__all__ = ["JerkStepBounds", "braking_jerk"]

Array = NDArray[np.float64]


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
        self.b = np.full((n, m), FREE)  # padding rows: free
        self.h = np.zeros((n, m))
        for i, (p, e) in enumerate(zip(self.polytopes, self.eps, strict=True)):
            r = p.A.shape[0]
            self.A[i, :r], self.b[i, :r], self.h[i, :r] = p.A, p.b, e.rows(p.A)
        self.run_lims = limit_arrays(self.limits, self.eps, RUN_LIMIT)
        # precomputed row maps: the next state's rows are  beta - (A Φ) x  over  (A Γ) j
        Phi, Gam = step_maps(self.period)
        self._APhi = self.A @ Phi  # (n, m, 3)
        self._APhi_cols = tuple(np.ascontiguousarray(self._APhi[:, :, k]) for k in range(3))
        g = self.A @ Gam  # (n, m)
        self._beta = self.b + RUN_LAND * self.h
        with np.errstate(divide="ignore"):
            self._ginv = np.where(g != 0, 1.0 / np.where(g != 0, g, 1.0), 0.0)
        self._up_pad = np.where(g > 0, 0.0, np.inf)  # rows that bound j from above
        self._lo_pad = np.where(g < 0, 0.0, -np.inf)
        self._flat = g == 0
        self._core: JerkCore | None = None
        if compiled_core("JerkStepBounds"):
            from viability.jerk.compiled import JerkCore

            self._core = JerkCore(self)
            self._core.warm_up()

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
        # (A Φ) x in a fixed order (einsum's own order is numpy's choice), so that the compiled
        # core (viability.jerk.compiled) gives the same numbers bit for bit
        P0, P1, P2 = self._APhi_cols
        c = self._beta - ((P0 * xs[:, 0:1] + P1 * xs[:, 1:2]) + P2 * xs[:, 2:3])
        r = c * self._ginv
        hi = np.min(r + self._up_pad, axis=1)
        lo = np.max(r + self._lo_pad, axis=1)
        blocked = np.any(self._flat & (c < 0), axis=1)  # a row no jerk can meet
        g["polytope"] = (np.where(blocked, np.inf, lo), np.where(blocked, -np.inf, hi))
        return g

    @property
    def compiled(self) -> bool:
        """Whether :meth:`interval` runs on the compiled core (:mod:`viability.jerk.compiled`)."""
        return self._core is not None

    def interval(self, x: ArrayLike) -> Interval:
        """The runtime admissible jerk interval per joint, each (n,)."""
        core = self._core
        if (core is not None and type(x) is np.ndarray and x.dtype == np.float64
                and x.shape == (core.n, 3) and x.flags.c_contiguous):
            try:
                out = core.interval(x)
            except ValueError:  # a non-finite entry: the numpy path's answer
                pass
            else:
                return out[0], out[1]
        return self._interval(x)

    def _interval(self, x: ArrayLike) -> Interval:
        """:meth:`interval` on the numpy path (the reference)."""
        return intersect(*self.groups(x).values())

    def braking(self, x: ArrayLike) -> Array:
        """The braking law's jerk per joint [rad/s³], shape (n,) (:func:`braking_jerk`)."""
        core = self._core
        if (core is not None and type(x) is np.ndarray and x.dtype == np.float64
                and x.shape == (core.n, 3) and x.flags.c_contiguous):
            try:
                return core.braking(x)
            except ValueError:  # a non-finite entry: the numpy path's answer
                pass
        xs = np.asarray(x, dtype=float)
        lo, hi = self._interval(xs)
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
    j0 = -(v + 1.5 * period * a) / (period * period)  # as the compiled law: T·T, not pow
    j1 = -a / period - j0
    near = (j0 >= jmin) & (j0 <= jmax) & (j1 >= jmin) & (j1 <= jmax)
    j_stop = np.where(near, j0, j_stop)
    lo_a, hi_a = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    ok = lo_a <= hi_a
    with np.errstate(invalid="ignore"):  # a blocked row's (inf, -inf): NaN, then j_stop
        fallback = np.clip(0.5 * (lo_a + hi_a), jmin, jmax)
    fallback = np.where(np.isfinite(fallback), fallback, j_stop)
    return np.asarray(np.where(ok, np.clip(j_stop, lo_a, np.maximum(lo_a, hi_a)), fallback),
                      dtype=float)
