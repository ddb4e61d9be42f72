r"""The compiled twins of :class:`~viability.jerk.JerkStepBounds`' interval and braking law.

One numba call gives every joint's runtime admissible jerk interval (:func:`interval`; the
jerk MPC's compiled step calls :func:`interval_into`): the limit requirements
of :func:`~viability.jerk.intervals.limit_intervals` (jerk, acceleration, velocity and
position at and between samples, the closed-form minimum of
:func:`~viability.jerk.intervals._min_poly`) and the landing rows of the polytope, with the
*same operations in the same order* as the numpy path, so that the ends are bit for bit the
same (only the sign of a zero end could differ). No fastmath: IEEE arithmetic throughout.
:func:`braking` is the braking law's jerk at that interval (:func:`braking_jerk_one`, the
numpy :func:`~viability.jerk.braking_jerk` of one joint, its operations in its order).

Imported by :class:`~viability.jerk.JerkStepBounds` at construction, when
:func:`viability._compiled.compiled_core` says the compiled core runs, and by the jerk MPC's
compiled step (:mod:`viability.mpc.jerk_core`), which calls :func:`interval_into` and
:func:`braking_jerk_one` inside its own kernel (this module imports numba; ``import viability``
does not); the kernels are cached on disk.

Internal: the kernel takes a float64 state array of shape (n, 3), C-contiguous, and raises a
``ValueError`` on a non-finite entry (the caller then takes the Python path).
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
    from viability.jerk.step import JerkStepBounds

__all__ = ["JerkCore"]

Array = NDArray[np.float64]

#: The limit arrays of ``run_lims``, in the float table's order.
_LIMS = ("q_lo", "q_hi", "v_lo", "v_hi", "a_lo", "a_hi", "j_lo", "j_hi")


@njit(cache=True)
def _p(c3: float, c2: float, c1: float, s: float) -> float:  # pragma: no cover
    return ((c3 * s + c2) * s + c1) * s


@njit(cache=True)
def _min_poly(d: float, c3: float, c2: float, c1: float,
              s0: float) -> float:  # pragma: no cover
    """The bound of :mod:`viability.jerk.intervals`: its ``_min_poly`` where ``d >= 0``."""
    if d < 0:
        return -np.inf
    if c3 < 0 or (c3 == 0 and c2 < 0) or (c3 == 0 and c2 == 0 and c1 < 0):
        return -np.inf
    val = _p(c3, c2, c1, s0)
    disc = c2 * c2 - 3.0 * c3 * c1
    r = math.sqrt(max(disc, 0.0))
    if c3 > 0 and disc >= 0:
        sp = -c1 / (c2 + r) if c2 > 0 else (r - c2) / (3.0 * c3)
        if sp > s0:
            val = min(val, _p(c3, c2, c1, sp))
    if c3 == 0 and c2 > 0:
        sq = -c1 / (2.0 * c2)
        if sq > s0:
            val = min(val, _p(c3, c2, c1, sq))
    return val


@njit(cache=True, nogil=True)
def interval_into(F: Array, K: NDArray[np.intp], x: Array, out: Array) -> None:  # pragma: no cover
    """Every joint's ``[lo; hi]`` into ``out`` (2, n), from states ``x`` (n, 3)."""
    n, m = K[0], K[1]
    T = F[0]
    s0 = 1.0 / T
    L = 1  # the limits: 8 rows of n
    A = L + 8 * n  # A Φ: (n, m, 3)
    B = A + 3 * n * m  # β, then 1/g, the up and low pads, flat: (n, m) each
    G, U, D, Z = B + n * m, B + 2 * n * m, B + 3 * n * m, B + 4 * n * m
    for i in range(n):
        x0, x1, x2 = x[i, 0], x[i, 1], x[i, 2]
        if not (math.isfinite(x0) and math.isfinite(x1) and math.isfinite(x2)):
            raise ValueError("x holds a non-finite entry")
        q, v, a = x0 + 0.0, x1 + 0.0, x2 + 0.0
        q_lo, q_hi = F[L + i], F[L + n + i]
        v_lo, v_hi = F[L + 2 * n + i], F[L + 3 * n + i]
        a_lo, a_hi = F[L + 4 * n + i], F[L + 5 * n + i]
        lo = F[L + 6 * n + i] + 0.0
        hi = F[L + 7 * n + i] + 0.0
        lo = max(lo, (a_lo - a) / T)
        hi = min(hi, (a_hi - a) / T)
        dv_hi, dv_lo = v_hi - v, v - v_lo
        dq_hi, dq_lo = q_hi - q, q - q_lo
        lo = max(lo, -_min_poly(dv_lo, 0.0, 2.0 * dv_lo, 2.0 * a, s0))
        hi = min(hi, _min_poly(dv_hi, 0.0, 2.0 * dv_hi, -2.0 * a, s0))
        lo = max(lo, -_min_poly(dq_lo, 6.0 * dq_lo, 6.0 * v, 3.0 * a, s0))
        hi = min(hi, _min_poly(dq_hi, 6.0 * dq_hi, -6.0 * v, -3.0 * a, s0))
        p_lo, p_hi = -np.inf, np.inf
        blocked = False
        for r in range(m):
            k = i * m + r
            c = F[B + k] - (F[A + 3 * k] * x0 + F[A + 3 * k + 1] * x1 + F[A + 3 * k + 2] * x2)
            rr = c * F[G + k]
            p_hi = min(p_hi, rr + F[U + k])
            p_lo = max(p_lo, rr + F[D + k])
            if F[Z + k] != 0.0 and c < 0:
                blocked = True
        if blocked:
            p_lo, p_hi = np.inf, -np.inf
        out[0, i] = max(lo, p_lo)
        out[1, i] = min(hi, p_hi)


@njit(cache=True, nogil=True)
def interval(F: Array, K: NDArray[np.intp], x: Array) -> Array:  # pragma: no cover
    """Every joint's ``[lo; hi]``, shape (2, n), from states ``x`` (n, 3)."""
    out = np.empty((2, x.shape[0]))
    interval_into(F, K, x, out)
    return out


@njit(cache=True, nogil=True)
def _clip(x: float, lo: float, hi: float) -> float:  # pragma: no cover
    """``np.clip`` of one number: ``minimum(maximum(x, lo), hi)``, NaN propagating."""
    y = x if (x != x or x >= lo) else lo
    if lo != lo:
        y = lo
    if y != y:
        return y
    if hi != hi:
        return hi
    return y if y <= hi else hi


@njit(cache=True, nogil=True)
def braking_jerk_one(v: float, a: float, j_min: float, j_max: float, a_min: float,
                     a_max: float, period: float, lo: float,
                     hi: float) -> float:  # pragma: no cover
    """:func:`~viability.jerk.braking_jerk` of one joint, the same operations in its order."""
    den = -2.0 * j_min if a > 0 else 2.0 * j_max
    sigma = v + a * abs(a) / den
    J = -j_min if sigma > 0 else j_max
    sign = 1.0 if sigma > 0 else -1.0 if sigma < 0 else sigma  # np.sign (0 and NaN kept)
    a_ref = -sign * math.sqrt(2.0 * J * abs(sigma))
    a_ref = _clip(a_ref, a_min, a_max)
    j_stop = _clip((a_ref - a) / period, j_min, j_max)
    j0 = -(v + 1.5 * period * a) / (period * period)
    j1 = -a / period - j0
    if j0 >= j_min and j0 <= j_max and j1 >= j_min and j1 <= j_max:
        j_stop = j0
    if lo <= hi:
        return _clip(j_stop, lo, hi if hi >= lo else lo)
    fallback = _clip(0.5 * (lo + hi), j_min, j_max)
    return fallback if math.isfinite(fallback) else j_stop


@njit(cache=True, nogil=True)
def braking(F: Array, K: NDArray[np.intp], x: Array) -> Array:  # pragma: no cover
    """The braking law's jerk per joint (n,) from states ``x`` (n, 3), at their interval."""
    n = x.shape[0]
    box = np.empty((2, n))
    interval_into(F, K, x, box)
    R = 1 + 8 * n + 8 * n * K[1]  # the raw limits: j_min, j_max, a_min, a_max, n each
    out = np.empty(n)
    for i in range(n):
        out[i] = braking_jerk_one(x[i, 1], x[i, 2], F[R + i], F[R + n + i], F[R + 2 * n + i],
                                  F[R + 3 * n + i], F[0], box[0, i], box[1, i])
    return out


class JerkCore:
    """The tables of one :class:`~viability.jerk.JerkStepBounds` and its compiled interval.

    Args:
        bounds: The jerk step bounds whose precomputed arrays to pack (read, never changed).

    Attributes ``interval`` and ``braking``: the kernels bound to the tables, called with the
    states alone.
    """

    def __init__(self, bounds: JerkStepBounds) -> None:
        n, m = bounds.b.shape
        self.n = n
        lims = np.stack([np.broadcast_to(np.asarray(bounds.run_lims[k], dtype=float), (n,))
                         for k in _LIMS])
        self.F = np.ascontiguousarray(np.concatenate(
            [[float(bounds.period)], lims.ravel(), bounds._APhi.ravel(),
             bounds._beta.ravel(), bounds._ginv.ravel(), bounds._up_pad.ravel(),
             bounds._lo_pad.ravel(), bounds._flat.astype(float).ravel(),
             [li.j_min for li in bounds.limits], [li.j_max for li in bounds.limits],
             [li.a_min for li in bounds.limits], [li.a_max for li in bounds.limits]]),
            dtype=np.float64)
        self.K = np.array([n, m], dtype=np.intp)
        self.interval: Callable[[Array], Array] = partial(interval, self.F, self.K)
        self.braking: Callable[[Array], Array] = partial(braking, self.F, self.K)

    def warm_up(self) -> None:
        """Compile (or load from the disk cache) the kernels: one call each at the origin."""
        self.interval(np.zeros((self.n, 3)))
        self.braking(np.zeros((self.n, 3)))
