r"""Third-order (jerk-limited) joints: exact braking profiles, the maximal set, polytopes.

A jerk-limited joint is a triple integrator: state ``x = (q, q̇, q̈)``, input the jerk
``j ∈ [j_min, j_max]``, bounds on ``q``, ``q̇``, ``q̈`` (all asymmetric allowed,
:class:`~viability.limits.JerkLimits`). Write ``J₋ = -j_min``, ``J₊ = j_max``.

**The velocity–acceleration subsystem.** ``(q̇, q̈)`` with input ``j`` obeys the equations of
``(q, q̇)`` with input ``q̈``, so its maximal viable set is the paper's Eq. 7 one order up
(:attr:`~viability.limits.JerkLimits.lifted`):

.. math::

    W = \{\dot q_{min} \le \dot q \le \dot q_{max},\ \ddot q_{min} \le \ddot q \le \ddot q_{max},\
        \dot q + \tfrac{\ddot q^2}{2 J_-} \le \dot q_{max} \text{ if } \ddot q > 0,\
        \dot q - \tfrac{\ddot q^2}{2 J_+} \ge \dot q_{min} \text{ if } \ddot q < 0\}.

**The minimal peak (Theorem 1, proven here).** From ``w = (q̇₀, q̈₀) ∈ W`` let the *greedy*
profile apply ``j_min`` until ``q̈`` meets the lower boundary of ``W``,
``a_low(q̇) = max(q̈_min, -\sqrt{2 J_+ (q̇ - q̇_{min})})``, and then follow that boundary
(hold ``q̈_min``, then ``j_max`` along the parabola to ``(q̇_min, 0)``). Its velocity
``v*(t)`` is the pointwise smallest of every trajectory that keeps ``(q̇, q̈)`` in ``W``:
before the boundary ``q̈*`` falls at the largest rate; after it, if some ``v(t) < v*(t)``,
take the last ``t₀`` with ``v(t₀) = v*(t₀)``; on ``(t₀, t]`` ``a ≥ a_low(v) ≥ a_low(v*) = a*``
(``a_low`` is non-increasing), so ``v - v*`` cannot have decreased — a contradiction. So
``q*(t)`` is pointwise smallest too, and the smallest peak of ``q`` any admissible motion
reaches is that of the greedy profile,

.. math::

    D_+(\dot q, \ddot q) = \max\Bigl(0,\ \int_0^{t^*} v^*(t)\,dt\Bigr),
    \qquad t^* = \text{the first time } v^* \text{ falls through } 0,

in closed form (three constant-jerk segments, :func:`peak_gain`). After the peak the joint
stops with ``j_max`` from ``(0, q̈*(t*))``, which stays in ``W`` and only lowers ``q``. The
lower guard is the mirror image, ``D_-(q̇, q̈) = D_+^{mirror}(-q̇, -q̈)``. The greedy
profile is *not* the time-optimal stop to rest (Ruckig's braking, :func:`rest_profile`): it
keeps braking through ``q̇ = 0`` and lets the joint move back, so ``D_+`` is up to
``|q̈|³/(3 J_+²)``-ish shorter than the stop-at-rest distance.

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

**Polytopes** (:class:`JerkPolytope`): ``A x ≤ b`` on ``x = (q, q̇, q̈)`` with unit rows, built
as the convex hull of a finite set of states. The discrete-time construction and its
certificate are in :mod:`viability.certify.jerk` (layer 3).

Pure numpy/scipy.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability.errors import SetError
from viability.limits import JerkLimits

__all__ = ["JerkMaximalSet", "JerkPolytope", "dip_gain", "peak_gain", "profile_segments",
           "rest_profile", "stack_polytopes", "va_boundary"]

Array = NDArray[np.float64]


def _states(v: ArrayLike, a: ArrayLike) -> tuple[Array, Array]:
    vv, aa = np.broadcast_arrays(np.asarray(v, dtype=float), np.asarray(a, dtype=float))
    return np.array(vv, dtype=float), np.array(aa, dtype=float)


def va_boundary(limits: JerkLimits, v: ArrayLike, a: ArrayLike) -> Array:
    """Largest violation of ``W`` per state (``<= 0`` inside) [rad/s]; shapes broadcast."""
    vv, aa = _states(v, a)
    up = np.where(aa > 0, vv + aa * aa / (-2.0 * limits.j_min), vv) - limits.v_max
    lo = limits.v_min - np.where(aa < 0, vv - aa * aa / (2.0 * limits.j_max), vv)
    # Accelerations are converted to a velocity scale by one ramp time, for one max.
    scale = (limits.v_max - limits.v_min) / (limits.a_max - limits.a_min)
    acc = np.maximum(aa - limits.a_max, limits.a_min - aa) * scale
    out: Array = np.maximum(np.maximum(up, lo), acc)
    return out


def profile_segments(limits: JerkLimits, v: ArrayLike, a: ArrayLike
                     ) -> tuple[Array, Array]:
    r"""The greedy (minimal-peak) profile from ``(q̇, q̈)``: three constant-jerk segments.

    Segment 1: ``j_min`` until ``q̈`` meets ``a_low(q̇)`` (module docstring); segment 2:
    ``j = 0`` at ``q̈_min`` until the parabola ``q̇ - q̈²/(2 J_+) = q̇_min``; segment 3:
    ``j_max`` along it to ``(q̇_min, 0)``. Each duration is ``>= 0`` (zero when skipped).

    Args:
        limits: The joint's limits.
        v: Velocities [rad/s]; broadcast with ``a``; states must lie in ``W``.
        a: Accelerations [rad/s²].

    Returns:
        ``(jerks, durations)``, each of shape (..., 3) [rad/s³], [s].
    """
    vv, aa = _states(v, a)
    J1, J2, amin, vmin = -limits.j_min, limits.j_max, limits.a_min, limits.v_min
    c = 1.0 + J1 / J2
    t_flat = np.maximum((aa - amin) / J1, 0.0)
    # phi(t) = v - v_min - a^2/(2 J2) along j_min: its larger root (after a = 0; phi may be
    # negative at the start when a > 0, where W's lower boundary does not apply yet).
    phi0 = vv - vmin - aa * aa / (2.0 * J2)
    phi0 = np.where(aa <= 0, np.maximum(phi0, 0.0), phi0)
    disc = np.maximum(aa * aa * c * c + 2.0 * J1 * c * phi0, 0.0)
    t_curve = (aa * c + np.sqrt(disc)) / (J1 * c)
    t_curve = np.where(aa * c + np.sqrt(disc) < 0, 0.0, t_curve)
    tA = np.minimum(t_flat, t_curve)
    aA = aa - J1 * tA
    vA = vv + aa * tA - 0.5 * J1 * tA * tA
    tB = np.where(t_flat < t_curve, np.maximum(vA - vmin - amin * amin / (2.0 * J2), 0.0)
                  / (-amin), 0.0)
    aC = np.where(t_flat < t_curve, amin, aA)
    tC = np.maximum(-aC / J2, 0.0)
    jerks = np.stack(np.broadcast_arrays(-J1, 0.0, J2), axis=-1)
    jerks = np.broadcast_to(jerks, (*vv.shape, 3)).copy()
    return jerks, np.stack([tA, tB, tC], axis=-1)


def _down_root(v0: Array, a0: Array, j: float, dur: Array) -> Array:
    """First ``τ ∈ [0, dur]`` where ``v0 + a0 τ + j τ²/2`` falls through 0, else NaN."""
    with np.errstate(invalid="ignore", divide="ignore"):
        if j < 0:  # concave: the larger root
            disc = a0 * a0 - 2.0 * j * v0
            s = np.sqrt(np.maximum(disc, 0.0))
            tau = np.where(a0 <= 0, 2.0 * v0 / np.maximum(s - a0, 1e-300), (a0 + s) / (-j))
            ok = (disc >= 0) & (tau >= 0) & (tau <= dur) & ((v0 >= 0) | (a0 > 0))
        elif j > 0:  # convex, starting downwards: the smaller root
            disc = a0 * a0 - 2.0 * j * v0
            s = np.sqrt(np.maximum(disc, 0.0))
            tau = 2.0 * v0 / np.maximum(-a0 + s, 1e-300)
            ok = (v0 >= 0) & (a0 < 0) & (disc >= 0) & (tau <= dur)
        else:
            tau = v0 / np.maximum(-a0, 1e-300)
            ok = (v0 >= 0) & (a0 < 0) & (tau <= dur)
    return np.where(ok, tau, np.nan)


def peak_gain(limits: JerkLimits, v: ArrayLike, a: ArrayLike) -> Array:
    """``D_+``: the smallest rise of ``q`` over any admissible motion from ``(q̇, q̈)`` [rad].

    Exact (Theorem 1 of the module docstring), vectorised; shape of ``v`` and ``a``
    broadcast. States outside ``W`` are projected on it first (their rise is then a lower
    bound of nothing: such states are not viable).

    Examples:
        >>> lim = JerkLimits.symmetric(q=3.0, v=2.0, a=10.0, j=1000.0)
        >>> float(peak_gain(lim, 0.0, 0.0)), round(float(peak_gain(lim, 1.0, 0.0)), 6)
        (0.0, 0.054958)
    """
    vv, aa = _states(v, a)
    _, durs = profile_segments(limits, vv, aa)
    gain = np.zeros_like(vv)
    found = np.zeros(vv.shape, dtype=bool)
    vs, as_ = vv.copy(), aa.copy()
    for k, j in enumerate((limits.j_min, 0.0, limits.j_max)):
        dur = durs[..., k]
        tau = _down_root(vs, as_, j, dur)
        hit = ~found & np.isfinite(tau)
        t = np.where(hit, tau, dur)
        step = vs * t + 0.5 * as_ * t * t + j * t**3 / 6.0
        gain = np.where(found, gain, gain + step)
        found |= hit
        vs, as_ = vs + as_ * dur + 0.5 * j * dur * dur, as_ + j * dur
    out: Array = np.where(found, np.maximum(gain, 0.0), 0.0)
    return out


def dip_gain(limits: JerkLimits, v: ArrayLike, a: ArrayLike) -> Array:
    """``D_-``: the smallest fall of ``q`` below its start over any admissible motion [rad]."""
    vv, aa = _states(v, a)
    return peak_gain(limits.mirrored(), -vv, -aa)


def rest_profile(limits: JerkLimits, v: ArrayLike, a: ArrayLike) -> tuple[Array, Array]:
    r"""The time-optimal stop to rest ``(q̇, q̈) = (0, 0)`` (Ruckig's braking), in closed form.

    With ``v_z`` the velocity reached by taking ``q̈`` straight to zero, the stop is
    ``j_min`` to ``a_p``, a hold at ``q̈_min`` if ``a_p`` would pass it, and ``j_max`` to
    rest, when ``v_z >= 0`` (and the mirror image otherwise), where

    .. math::

        a_p = -\sqrt{\frac{\dot q + \ddot q^2 / (2 J_-)}{1/(2J_-) + 1/(2J_+)}}.

    Velocity limits are not enforced (as in Ruckig's velocity interface).

    Args:
        limits: The joint's limits.
        v: Velocities [rad/s], broadcast with ``a``.
        a: Accelerations [rad/s²], within the acceleration limits.

    Returns:
        ``(duration, distance)`` [s], [rad]: the stop's time and signed displacement.
    """
    vv, aa = _states(v, a)
    vz = np.where(aa >= 0, vv + aa * aa / (-2.0 * limits.j_min), vv - aa * aa / (2 * limits.j_max))
    dn = _rest_down(limits, vv, aa)
    up = _rest_down(limits.mirrored(), -vv, -aa)
    pos = vz >= 0
    return np.where(pos, dn[0], up[0]), np.where(pos, dn[1], -up[1])


def _rest_down(lim: JerkLimits, v: Array, a: Array) -> tuple[Array, Array]:
    """Duration and distance of the decelerating stop (``v_z >= 0``)."""
    J1, J2, amin = -lim.j_min, lim.j_max, lim.a_min
    num = np.maximum(v + a * a / (2 * J1), 0.0)
    ap = -np.sqrt(num / (0.5 / J1 + 0.5 / J2))
    ap = np.maximum(ap, amin)
    t1 = np.maximum((a - ap) / J1, 0.0)
    v1 = v + a * t1 - 0.5 * J1 * t1 * t1
    t3 = -ap / J2
    th = np.maximum((v1 - ap * ap / (2 * J2)) / (-ap + 1e-300), 0.0)
    th = np.where(ap > amin, 0.0, th)
    d1 = v * t1 + 0.5 * a * t1 * t1 - J1 * t1**3 / 6
    d2 = v1 * th + 0.5 * ap * th * th
    v2 = v1 + ap * th
    d3 = v2 * t3 + 0.5 * ap * t3 * t3 + J2 * t3**3 / 6
    return t1 + th + t3, d1 + d2 + d3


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
        from viability.sets.maximal import MaximalSet

        return MaximalSet(self.limits.lifted).area


def _merge_facets(eq: Array, tol: float) -> Array:
    """Unique facet equations ``[n, -c]`` (unit ``n``) up to ``tol``, shape (m, 4)."""
    keys = np.round(eq / tol).astype(np.int64)
    _, idx = np.unique(keys, axis=0, return_index=True)
    return eq[np.sort(idx)]


@dataclass(frozen=True, eq=False)
class JerkPolytope:
    """A convex polytope ``A x ≤ b`` in ``(q, q̇, q̈)`` with its vertices.

    Attributes:
        A: Rows ``[a_q, a_q̇, a_q̈]``, unit Euclidean norm, shape (m, 3).
        b: Offsets, shape (m,).
        vertices: Extreme points, shape (k, 3) [rad, rad/s, rad/s²].
        limits: The joint's limits.
        period: Sampling period [s] it was built for, or None.
        info: Construction details (JSON-ready).
    """

    A: Array
    b: Array
    vertices: Array
    limits: JerkLimits
    period: float | None = None
    info: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ("A", "b", "vertices"):
            arr = np.array(getattr(self, name), dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        if self.A.ndim != 2 or self.A.shape[1] != 3 or self.b.shape != (self.A.shape[0],):
            raise SetError(f"A must have shape (m, 3) and b (m,), got {self.A.shape} and "
                           f"{self.b.shape}")

    @classmethod
    def hull(cls, points: ArrayLike, limits: JerkLimits, period: float | None = None,
             info: dict[str, Any] | None = None) -> JerkPolytope:
        """The convex hull of ``points`` (shape (k, 3), k >= 4, not coplanar)."""
        from scipy.spatial import ConvexHull, QhullError

        pts = np.asarray(points, dtype=float)
        scale = _scale(limits)
        try:
            h = ConvexHull(pts / scale)
        except (QhullError, ValueError) as e:
            raise SetError(f"points must span a 3-D polytope: {e}") from e
        eq = _merge_facets(h.equations, 1e-11)
        A = eq[:, :3] / scale
        nrm = np.linalg.norm(A, axis=1)
        A = A / nrm[:, None]
        verts = pts[h.vertices]
        b = np.max(verts @ A.T, axis=0)  # every vertex inside its own hull, exactly
        return cls(A=A, b=b, vertices=verts, limits=limits, period=period,
                   info=dict(info or {}))

    def margin(self, x: ArrayLike) -> Array:
        """``max_i (A_i x - b_i)`` per state (``<= 0`` inside), shape (...,)."""
        xs = np.asarray(x, dtype=float)
        out: Array = np.max(xs @ self.A.T - self.b, axis=-1)
        return out

    def contains(self, x: ArrayLike, tol: float = 0.0) -> NDArray[np.bool_]:
        """Whether each state (shape (..., 3)) satisfies ``A x ≤ b + tol``."""
        return self.margin(x) <= tol

    @cached_property
    def volume(self) -> float:
        """Volume [rad²/s³]."""
        from scipy.spatial import ConvexHull

        scale = _scale(self.limits)
        return float(ConvexHull(self.vertices / scale).volume * np.prod(scale))

    @property
    def facet_counts(self) -> dict[str, int]:
        """Rows guarding ``q_max`` (``a_q > 0``), ``q_min`` (``a_q < 0``), and the others."""
        aq = self.A[:, 0]
        tiny = 1e-12
        return {"upper": int(np.sum(aq > tiny)), "lower": int(np.sum(aq < -tiny)),
                "velocity_acceleration": int(np.sum(np.abs(aq) <= tiny))}

    def volume_ratio(self) -> float:
        """Volume relative to the maximal set's (:class:`JerkMaximalSet`)."""
        return self.volume / JerkMaximalSet(self.limits).volume

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: ``A``, ``b``, ``vertices``, ``volume``, ``volume_ratio``, more."""
        return {"A": self.A.tolist(), "b": self.b.tolist(), "vertices": self.vertices.tolist(),
                "volume": self.volume, "volume_ratio": self.volume_ratio(),
                "facets": self.facet_counts, "rows": int(self.A.shape[0]),
                "limits": self.limits.to_dict(), "period": self.period, **self.info}


def stack_polytopes(polytopes: Sequence[JerkPolytope]) -> tuple[Array, Array, tuple[slice, ...]]:
    """Stack one polytope per joint into ``A x ≤ b`` on ``x = (q_1…q_n, q̇_1…q̇_n, q̈_1…q̈_n)``.

    Joint ``i``'s rows become rows on columns ``i``, ``n + i`` and ``2n + i``, in order (the
    layout of :func:`viability.sets.stack`, one derivative more).

    Args:
        polytopes: One :class:`JerkPolytope` per joint.

    Returns:
        ``(A, b, rows)``: shapes (Σ m_i, 3 n) and (Σ m_i,); ``rows[i]`` slices joint ``i``'s.

    Raises:
        SetError: No polytope given.

    Examples:
        >>> P = JerkPolytope.hull([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]],
        ...                       JerkLimits.symmetric(1, 1, 1, 10))
        >>> A, b, rows = stack_polytopes([P, P])
        >>> A.shape, rows[1]
        ((8, 6), slice(4, 8, None))
    """
    n = len(polytopes)
    if n == 0:
        raise SetError("polytopes must hold at least one polytope, got 0")
    m = [int(p.A.shape[0]) for p in polytopes]
    A = np.zeros((sum(m), 3 * n))
    rows, start = [], 0
    for i, (p, mi) in enumerate(zip(polytopes, m, strict=True)):
        A[start:start + mi, [i, n + i, 2 * n + i]] = p.A
        rows.append(slice(start, start + mi))
        start += mi
    b = np.concatenate([p.b for p in polytopes])
    A.setflags(write=False)
    b.setflags(write=False)
    return A, b, tuple(rows)


def _scale(limits: JerkLimits) -> Array:
    """Per-axis scale ``(q range, q̇ span, q̈ span)`` for well-conditioned hulls."""
    return np.array([limits.q_max - limits.q_min, limits.v_max - limits.v_min,
                     limits.a_max - limits.a_min])
