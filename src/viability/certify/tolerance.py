r"""Round-off allowances: what "inside" means for a sampled joint, in one place.

A viable set is a mathematical object; a controller runs in floating point. A state computed
as ``q + T q̇ + T²/2 u`` lands a few units in the last place off the exact one, a solver meets
its rows to a residual, a polygon read from JSON is rounded. A certificate that holds only
for exact states is broken by the first of these. So every set this library certifies is
certified *with an allowance* ``ε = (ε_q, ε_v)`` [rad, rad/s], and every runtime function uses
the same allowance, in the nested way below, so that round-off can never accumulate.

**The allowance** of a joint with period ``T`` (:func:`tolerance`):

.. math::

    ε_q = \max\bigl(64\,\mathrm{ulp}(\bar q),\ \min(ρ L,\ a T^2 / 32,\ T V_s / 32)\bigr),
    \qquad
    ε_v = \max\bigl(64\,\mathrm{ulp}(\bar v),\ \min(ρ V,\ a T / 32,\ ε_q / (8T),
          \ \sqrt{a ε_q} / 8)\bigr),

with ``L = q_max - q_min``; ``V`` the span of the speeds a state inside the limits can have
and still stop (``q̇_max`` capped at ``√(2|q̈_min| L)``, likewise below) and ``V_s``
the slower of those two stopping speeds; ``a = min(|q̈_min|, q̈_max)``; the relative
tolerance ``ρ`` (``tol``, default :data:`REL_TOL` = 1e-9); and ``q̄``, ``v̄`` the largest
magnitudes a step's arithmetic handles (the position limits, ``T`` times those speeds,
``T² |q̈|``; the speeds, ``T |q̈|``). So the allowance scales with the range and the speeds,
never with an offset ``|q|`` — except for the floor of 64 units in the last place, below which
no double computation can resolve a state at that offset — and it stays below what one period
of braking can correct (``a T²/32``, ``a T/32``) and what one period at the stopping speeds
moves (``T V_s/32``: a vertex moved out by the allowance must get back within one
period without leaving the velocity limits). The velocity allowance is also kept small
against the position one (``ε_q / (8T)``, ``√(a ε_q)/8``), so that a state that far over a
velocity bound next to a position bound needs no hard braking between samples to stay
within it.

**Where the period meets the limits** (:func:`room_error`): the caps above bound the
allowance only where the floor does not dominate (there the allowance may exceed them, and
the nesting below still holds: it needs no cap). Where it does — a period whose motion
double precision cannot resolve at that offset, e.g. 1 µs of 1 rad/s² at ``|q| = 1e3`` rad
moves the joint by 4 units in the last place — no set can be certified, and
:func:`~viability.certify.sampled_polygon` refuses at once (a
:class:`~viability.errors.SetError` naming the values and the shortest period that would do)
instead of searching. The supported numeric range is the limits of
:data:`viability.limits.SUPPORTED`, the periods ``[MIN_PERIOD, MAX_PERIOD]`` and this
condition: ``ε_q ≤ min(a T², T V_s)/4``, ``ε_v ≤ a T/4``, ``ε_q ≤ L/64`` and
``ε_v ≤ V_s/64`` (:data:`FITS`, :data:`ROOM`).

**The nesting** (per row ``i`` of a polygon ``A x ≤ b``, ``h_i = ε_q |A_{i,q}| + ε_v
|A_{i,q̇}|``, and limits ``L ⊖ kε`` meaning positions and velocities moved inwards by
``k ε_q``, ``k ε_v``):

========================  =========================  ======================================
who                       states                     what the next step must meet
========================  =========================  ======================================
certificate (exact)       ``A x ≤ b + 2.125h``       ``A x⁺ ≤ b + h``, limits ``L ⊖ ε``
runtime interval, guard   ``A x ≤ b + 2h``           ``A x⁺ ≤ b + 1.5h``, limits ``L ⊖ ε/2``
========================  =========================  ======================================

The certificate proves that every state of ``{A x ≤ b + 2.125h}`` has an acceleration meeting
the certificate's column, so every state of the *certified set* ``S = {A x ≤ b + 2h}`` (its
membership test is :func:`~viability.certify.inside`) does, with room to spare (a state
judged inside by a rounding error on the boundary of ``S`` is still covered). The runtime
interval of such a state contains that acceleration with a slack of ``h/2`` on every set row
and ``ε/2`` on every limit, far above the round-off of evaluating it, so it is never empty:
every one-step function evaluates the same expressions in the set's frame
(:mod:`viability.certify.kernels`: positions relative to a reference position of the set), so
the round-off of a row is a few units in the last place of the range and the speeds, and the
frame costs one rounding of ``q - q_c`` and of ``b - A_q q_c``, each at most a unit in the
last place of ``|q|`` — all far below ``h/2 ≥ 32`` units in the last place of the largest
magnitude. An input taken from it lands ``h/2`` inside ``S``, more than the round-off of the
plant's update (a few units in the last place of ``|q|``), and keeps the position ``ε/2``
inside the true limits between samples. By induction the state stays in ``S`` and inside the
limits for ever. A polygon built by :func:`~viability.certify.sampled_polygon` sits inside
``L ⊖ 4ε`` so that ``S`` fits in the limits. ``tol=0`` gives ``ε = 0``: the exact,
mathematical check.
"""

from __future__ import annotations

import math
import sys
import types
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability._validate import check_positive
from viability.errors import SetError
from viability.limits import JointLimits, as_joint_limits

__all__ = ["MAX_PERIOD", "MIN_PERIOD", "REL_TOL", "ROOM", "Tolerance", "joint_tolerance",
           "room_error", "tolerance"]

#: Default relative tolerance ``ρ``.
REL_TOL = 1e-9
#: Floor of the allowance in units in the last place of the largest magnitude handled.
ULPS = 64
#: Allowance multiples of the nesting table (module docstring).
INSIDE, CERT_STATES, CERT_LAND, CERT_LIMIT, RUN_LAND, RUN_LIMIT = 2.0, 2.125, 1.0, 1.0, 1.5, 0.5
#: An allowance stays below ``1/CORRECTABLE`` of what one period of the input can correct
#: (``a T²/32``, ``a T/32`` here; ``J T³/(6·32)``, ``J T²/(2·32)``, ``J T/32`` for a jerk-limited
#: joint, :func:`viability.jerk.jerk_tolerance`).
CORRECTABLE = 32.0
#: How far inside the limits :func:`~viability.certify.sampled_polygon` builds, in ``ε``.
SHRINK = 4.0
#: Supported sampling periods [s].
MIN_PERIOD, MAX_PERIOD = 1e-6, 10.0
#: The allowance stays below ``1/ROOM`` of the range and of the stopping speeds
#: (:func:`room_error`), so that the limits moved inwards by ``SHRINK ε`` keep most of the
#: range and the speeds.
ROOM = 64.0
#: The supported range asks the allowance to be at most ``1/FITS`` of what one period
#: corrects (:func:`room_error`); where the floor does not dominate it is ``1/CORRECTABLE``
#: of it by construction.
FITS = 4.0


def check_period(period: Any) -> float:
    """``period`` as a float in ``[MIN_PERIOD, MAX_PERIOD]`` [s], or a :class:`SetError`."""
    T = check_positive("period", period)
    if not MIN_PERIOD <= T <= MAX_PERIOD:
        raise SetError(f"period must be in [{MIN_PERIOD:g}, {MAX_PERIOD:g}] s (the supported "
                       f"range), got {T!r}")
    return T


def ulp_allowance(magnitude: float, *caps: float) -> float:
    """One component of ``ε``: ``max(ULPS ulp(magnitude), min(caps))`` (module docstring).

    Relative to the spans (``caps``), never to an offset, but never below the resolution of
    doubles at the largest ``magnitude`` a step's arithmetic handles.

    Examples:
        >>> ulp_allowance(1.0, 1e-9, 2e-9) == 1e-9, ulp_allowance(1e9, 1e-9) == ULPS * 2.0**-23
        (True, True)
    """
    return max(ULPS * math.ulp(magnitude), min(caps))


def check_tol(tol: Any) -> float:
    """``tol`` as a float in ``[0, 1e-3]``, or a :class:`SetError`."""
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not 0 <= tol <= 1e-3:
        raise SetError(f"tol must be a number in [0, 1e-3], got {tol!r}")
    return float(tol)


@dataclass(frozen=True)
class Tolerance:
    """The round-off allowance ``ε`` of one joint at one period (module docstring).

    Attributes:
        q: Position allowance ``ε_q`` [rad].
        v: Velocity allowance ``ε_v`` [rad/s].

    Examples:
        >>> from viability.limits import JointLimits, as_joint_limits
        >>> eps = tolerance(JointLimits.symmetric(3.0, 2.0, 3.0), 0.008)
        >>> f"{eps.q:.3g} rad, {eps.v:.3g} rad/s"
        '6e-09 rad, 4e-09 rad/s'
        >>> [f"{h:.3g}" for h in eps.rows([[1.0, 0.0], [0.6, 0.8]])]
        ['6e-09', '6.8e-09']
    """

    q: float
    v: float

    def rows(self, A: ArrayLike) -> NDArray[np.float64]:
        """``h_i = ε_q |A_{i,q}| + ε_v |A_{i,q̇}|`` for rows ``A`` of shape (m, 2), shape (m,)."""
        arr = np.asarray(A, dtype=float)
        return np.asarray(self.q * np.abs(arr[..., 0]) + self.v * np.abs(arr[..., 1]),
                          dtype=float)

    def scaled(self, k: float) -> Tolerance:
        """``k ε``."""
        return Tolerance(q=k * self.q, v=k * self.v)

    def inset(self, limits: JointLimits, k: float) -> JointLimits:
        """``limits ⊖ k ε``: positions and velocities moved inwards by ``k ε``."""
        if self.q == 0.0 and self.v == 0.0:
            return limits
        return limits.inset(k * self.q, k * self.v)

    @property
    def is_zero(self) -> bool:
        """Whether this is the exact (``tol=0``) allowance."""
        return self.q == 0.0 and self.v == 0.0


def joint_tolerance(limits: JointLimits, period: float | None,
                    tol: float = REL_TOL) -> Tolerance:
    """The allowance ``ε`` of a joint sampled at ``period`` (module docstring).

    Also reachable as :func:`tolerance`, its name in this module.

    Args:
        limits: The joint's limits.
        period: Sampling period ``T`` [s]; ``None`` (continuous time) drops the terms in ``T``.
        tol: Relative tolerance ``ρ`` in ``[0, 1e-3]``; 0 gives the exact allowance ``ε = 0``.

    Returns:
        The :class:`Tolerance`.

    Examples:
        >>> from viability.limits import JointLimits
        >>> joint_tolerance(JointLimits.symmetric(3.0, 2.0, 3.0), 0.008, tol=0)
        Tolerance(q=0.0, v=0.0)
    """
    rho = check_tol(tol)
    lim = as_joint_limits(limits)
    return allowance(lim, None if period is None else check_period(period), rho)


#: :func:`joint_tolerance` under this module's name (``viability.certify.tolerance.tolerance``).
tolerance = joint_tolerance


def allowance(limits: JointLimits, period: float | None, rho: float) -> Tolerance:
    """:func:`joint_tolerance` on validated values (internal): limits, ``T`` or None, ``ρ``."""
    if rho == 0.0:
        return Tolerance(0.0, 0.0)
    T = 0.0 if period is None else float(period)
    a_abs = max(-limits.a_min, limits.a_max)
    a_brake = min(-limits.a_min, limits.a_max)
    L = limits.q_range
    # The fastest speeds a state inside the limits can have and still stop (Eq. 7).
    up = min(limits.v_max, math.sqrt(-2.0 * limits.a_min * L))
    down = min(-limits.v_min, math.sqrt(2.0 * limits.a_max * L))
    q_bar = max(abs(limits.q_min), abs(limits.q_max), T * max(up, down), T * T * a_abs)
    v_bar = max(up, down, T * a_abs)
    if T > 0:
        eps_q = ulp_allowance(q_bar, rho * L, a_brake * T * T / CORRECTABLE,
                              T * min(up, down) / CORRECTABLE)
        eps_v = ulp_allowance(v_bar, rho * (up + down), a_brake * T / CORRECTABLE,
                          eps_q / (8.0 * T), math.sqrt(a_brake * eps_q) / 8.0)
    else:
        eps_q = ulp_allowance(q_bar, rho * L)
        eps_v = ulp_allowance(v_bar, rho * (up + down), math.sqrt(a_brake * eps_q) / 8.0)
    return Tolerance(q=eps_q, v=eps_v)


def room_error(limits: JointLimits, period: float, eps: Tolerance) -> str | None:
    """Why the joint's allowance leaves no room at this period, or None (the supported range).

    Where the period meets the limits: the allowance ``ε`` (:func:`allowance`) must be at
    most ``1/FITS`` (a quarter) of what one period corrects, ``ε_q ≤ a T²/4``,
    ``ε_q ≤ T V_s/4`` and ``ε_v ≤ a T/4`` (``a = min(|q̈_min|, q̈_max)``, ``V_s`` the slower
    stopping speed), and must leave room in the range and the stopping speeds, ``ε_q ≤ L/64``
    and ``ε_v ≤ V_s/64`` (:data:`ROOM`). Above the floor of 64 units in the last place these
    hold by construction (the caps of the module docstring are tighter); they fail only where
    the floor dominates, i.e. where double precision cannot resolve one period's motion at
    that offset ``|q|`` (or speed). A vertex moved out by the allowance must come back by
    more than the allowance in one period, so there no set can be certified, or too little of
    one to matter, and :func:`~viability.certify.sampled_polygon` refuses at once with this
    message rather than search.

    Args:
        limits: The joint's limits.
        period: ``T`` [s].
        eps: Its allowance at ``T``.

    Returns:
        A message naming the values, or None when ``ε`` fits.

    Examples:
        >>> from viability.limits import JointLimits
        >>> lim = JointLimits.symmetric(1.0, 1.0, 10.0)
        >>> room_error(lim, 0.008, allowance(lim, 0.008, REL_TOL)) is None
        True
        >>> far = JointLimits(q_min=1e3, q_max=1e3 + 1e-2, v_min=-1e-5, v_max=1e-5,
        ...                   a_min=-1.0, a_max=1.0)
        >>> room_error(far, 1e-6, allowance(far, 1e-6, REL_TOL))[:46]
        'the position allowance 7.28e-12 rad (64 units '
    """
    if eps.is_zero:
        return None
    T = float(period)
    a = min(-limits.a_min, limits.a_max)
    L = limits.q_range
    up = min(limits.v_max, math.sqrt(-2.0 * limits.a_min * L))
    down = min(-limits.v_min, math.sqrt(2.0 * limits.a_max * L))
    where = (f"joint {limits.name or '(unnamed)'} (|q| up to "
             f"{max(abs(limits.q_min), abs(limits.q_max)):.6g} rad, range {L:.6g} rad, "
             f"stopping speeds {up:.6g}/{down:.6g} rad/s, braking {a:.6g} rad/s^2) at period "
             f"{T:g} s")
    floor = f"({ULPS} units in the last place of the largest magnitude a step handles)"
    # A period shorter than this cannot do: the allowance is never below 64 ulp(|q|).
    least = ulp_allowance(max(abs(limits.q_min), abs(limits.q_max)), 0.0)
    need = (f"a period of at least "
            f"{max(math.sqrt(FITS * least / a), FITS * least / min(up, down)):.3g}"
            f" s is needed")
    if eps.q > a * T * T / FITS:
        return (f"the position allowance {eps.q:.3g} rad {floor} exceeds a quarter of what one "
                f"period of braking corrects, a T^2/{FITS:g} = {a * T * T / FITS:.3g} "
                f"rad, for {where}: {need}")
    if eps.q > T * min(up, down) / FITS:
        return (f"the position allowance {eps.q:.3g} rad {floor} exceeds a quarter of what "
                f"one period at the slower stopping speed moves, T min(up, down)/{FITS:g} = "
                f"{T * min(up, down) / FITS:.3g} rad, for {where}: {need}")
    if eps.v > a * T / FITS:
        return (f"the velocity allowance {eps.v:.3g} rad/s {floor} exceeds a quarter of what one "
                f"period of braking corrects, a T/{FITS:g} = {a * T / FITS:.3g} rad/s, for "
                f"{where}")
    if eps.q > L / ROOM:
        return (f"the position allowance {eps.q:.3g} rad {floor} exceeds 1/{ROOM:g} of the "
                f"range for {where}")
    if eps.v > min(up, down) / ROOM:
        return (f"the velocity allowance {eps.v:.3g} rad/s {floor} exceeds 1/{ROOM:g} of the "
                f"slower stopping speed for {where}")
    return None


class _CallableModule(types.ModuleType):
    """This module, which ``viability.certify.tolerance`` names; callable for one release.

    Until 0.2 the package attribute ``viability.certify.tolerance`` was the function (it
    shadowed this module); calling the module still works, with a :class:`DeprecationWarning`.
    """

    def __call__(self, limits: JointLimits, period: float | None,
                 tol: float = REL_TOL) -> Tolerance:
        warnings.warn("calling viability.certify.tolerance is deprecated: it is the module "
                      "now; call viability.certify.joint_tolerance (also "
                      "viability.certify.tolerance.tolerance)", DeprecationWarning,
                      stacklevel=2)
        return joint_tolerance(limits, period, tol)


sys.modules[__name__].__class__ = _CallableModule
