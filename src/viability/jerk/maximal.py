r"""The maximal viable set of a jerk-limited joint (its outer bound ``V̄``).

With ``W`` the maximal set of the velocity–acceleration subsystem and ``D_±`` the minimal
peak and dip (:mod:`viability.jerk.profile`, Theorem 1 there):

**The maximal set.** Every viable state satisfies

.. math::

    \bar{\mathcal V} = \{x:\ (\dot q, \ddot q) \in W,\ q_{min} + D_-(\dot q, \ddot q) \le q
    \le q_{max} - D_+(\dot q, \ddot q)\}

(:class:`JerkMaximalSet`), since no motion peaks below ``D_+`` or dips above ``D_-``. It is
the maximal viable set exactly when one motion can meet both guards at once, i.e. whenever
the range is longer than the greedy's excursion back (the back-motion after a peak is at most
``|q̈_min|³/(3 J_+²)`` plus what ``W`` forces); for short ranges it is an outer bound. The
viability kernel of a linear system with convex constraints is convex, so the maximal set is
convex and ``D_±`` are convex on ``W``. :attr:`JerkMaximalSet.volume` integrates
``(q_{max} - q_{min} - D_+ - D_-)_+`` over ``W`` by tensor Gauss–Legendre quadrature.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability.errors import SetError
from viability.jerk.profile import dip_gain, peak_gain, va_boundary
from viability.limits import JerkLimits
from viability.sets.maximal import MaximalSet

__all__ = ["JerkMaximalSet"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class JerkMaximalSet:
    r"""The maximal viable set of a jerk-limited joint (its outer bound ``V̄``, docstring).

    Attributes:
        limits: The joint's limits.

    Examples:
        >>> m = JerkMaximalSet(JerkLimits.symmetric(q=3.0, v=2.0, a=10.0, j=1000.0))
        >>> bool(m.contains([2.9, 1.0, 0.0])), bool(m.contains([2.96, 1.0, 0.0]))
        (True, False)
    """

    limits: JerkLimits

    def margin(self, x: ArrayLike) -> Array:
        """Largest violation [rad] of the set's inequalities per state (``<= 0`` inside).

        Args:
            x: States ``(q, q̇, q̈)``, shape (..., 3).

        Returns:
            Shape (...,); the ``W`` part is converted to [rad] by one period of travel.
        """
        xs = np.asarray(x, dtype=float)
        if xs.shape[-1:] != (3,):
            raise SetError(f"x must have shape (..., 3), got {xs.shape}")
        lim = self.limits
        q, v, a = xs[..., 0], xs[..., 1], xs[..., 2]
        w = va_boundary(lim, v, a)
        inside_w = w <= 0
        vc = np.clip(v, lim.v_min, lim.v_max)
        ac = np.clip(a, lim.a_min, lim.a_max)
        up = q + peak_gain(lim, vc, ac) - lim.q_max
        lo = lim.q_min + dip_gain(lim, vc, ac) - q
        t_scale = (lim.q_max - lim.q_min) / (lim.v_max - lim.v_min)
        out: Array = np.where(inside_w, np.maximum(up, lo), np.maximum(np.maximum(up, lo),
                                                                        w * t_scale))
        return out

    def contains(self, x: ArrayLike, tol: float = 1e-9) -> NDArray[np.bool_]:
        """Whether each state (shape (..., 3)) is in the set, shape (...,)."""
        return self.margin(x) <= tol

    def boundary(self, v: ArrayLike, a: ArrayLike) -> tuple[Array, Array]:
        """The set's position bounds over ``(q̇, q̈) ∈ W``: ``(q_min + D_-, q_max - D_+)``.

        Args:
            v: Velocities [rad/s], broadcast with ``a``.
            a: Accelerations [rad/s²].

        Returns:
            ``(lower, upper)`` [rad]; ``lower > upper`` where no position is viable.

        Examples:
            >>> m = JerkMaximalSet(JerkLimits.symmetric(q=3.0, v=2.0, a=10.0, j=1000.0))
            >>> lo, up = m.boundary(1.0, 0.0)
            >>> float(lo), round(float(up), 6)
            (-3.0, 2.945042)
        """
        lim = self.limits
        return lim.q_min + dip_gain(lim, v, a), lim.q_max - peak_gain(lim, v, a)

    def _slice_width(self, v: Array, a: Array) -> Array:
        lim = self.limits
        return np.maximum((lim.q_max - lim.q_min) - peak_gain(lim, v, a) - dip_gain(lim, v, a), 0.0)

    def volume_quadrature(self, nodes: int = 160) -> float:
        """``∫_W (q_max - q_min - D_+ - D_-)_+`` [rad²/s³] by tensor Gauss–Legendre.

        Args:
            nodes: Nodes per dimension and per half ``q̈ ≷ 0`` (error ``O(nodes⁻²)``: the
                integrand has kinks).
        """
        lim = self.limits
        xg, wg = np.polynomial.legendre.leggauss(int(nodes))
        total = 0.0
        for a_lo, a_hi in ((lim.a_min, 0.0), (0.0, lim.a_max)):
            a = 0.5 * (a_hi - a_lo) * xg + 0.5 * (a_hi + a_lo)
            wa = 0.5 * (a_hi - a_lo) * wg
            v_hi = np.where(a > 0, lim.v_max + a * a / (2.0 * lim.j_min), lim.v_max)
            v_lo = np.where(a < 0, lim.v_min + a * a / (2.0 * lim.j_max), lim.v_min)
            span = np.maximum(v_hi - v_lo, 0.0)
            V = 0.5 * span[:, None] * xg[None, :] + 0.5 * (v_hi + v_lo)[:, None]
            wv = 0.5 * span[:, None] * wg[None, :]
            f = self._slice_width(V, np.broadcast_to(a[:, None], V.shape))
            total += float(np.sum(wa[:, None] * wv * f))
        return total

    @cached_property
    def volume(self) -> float:
        """Volume of the set [rad²/s³] (:meth:`volume_quadrature` at 160 nodes)."""
        return self.volume_quadrature()

    @cached_property
    def va_area(self) -> float:
        """Area of ``W`` [rad²/s³] (the lifted Eq. 7 set)."""
        return MaximalSet(self.limits.lifted).area
