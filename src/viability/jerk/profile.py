r"""Exact braking profiles of a jerk-limited joint: the minimal peak ``D_±`` and the stop to rest.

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

Pure numpy.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability.limits import JerkLimits

__all__ = ["dip_gain", "peak_gain", "profile_segments", "rest_profile", "va_boundary"]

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
