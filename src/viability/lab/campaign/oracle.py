"""The campaign's oracle: the sampled joint, judged exactly in rational arithmetic.

Independent of the library's closed forms and of its floating point. The plant is stepped in
floating point as a user's simulator would (:func:`plant_step`); what it produced is then
judged exactly: every double is converted to a :class:`fractions.Fraction` without rounding,
and the step from ``(q, q̇)`` under ``u`` for ``T`` is the exact trajectory of the scheme —

* acceleration scheme: the parabola ``q + t q̇ + t² u / 2`` on ``[0, T]``, its extreme
  ``q - q̇² / (2u)`` counted when ``-q̇/u ∈ (0, T)``, and the velocity ``q̇ + T u`` at the next
  sample;
* velocity scheme: the segment from ``q`` to ``q + T (q̇ + T u)`` and the velocity
  ``q̇ + T u``;

plus the state the float plant actually produced and the input itself, against the
acceleration limits or, for a joint with a deceleration limit ``d`` (ros2_control's
meaning), against both of its bounds (:meth:`ExactJoint.input_excess`). A violation is any
excess over a limit, however small (``> 0`` exactly, no tolerance): :func:`exact_excess`.
Membership of the certified set ``{A x <= b + 2h}`` (:func:`viability.certify.inside`) is
judged exactly too (:class:`ExactSet`), so "inside" in the campaign's counts is exact.
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any

import numpy as np

from viability.certify import joint_tolerance
from viability.certify.tolerance import INSIDE, REL_TOL
from viability.limits import JointLimits

__all__ = ["ExactJoint", "ExactSet", "exact_excess", "excursion", "judge_input", "plant_step",
           "violation"]

_ZERO = Fraction(0)
#: Relative rounding bound of a float row evaluation ``a·x - b - 2h`` (generous): rows whose
#: float value is further than this from 0 need no rational arithmetic.
_ROUND = 64 * 2.0**-53


def excursion(q: float, v: float, u: float, T: float, integration: str) -> tuple[float, float]:
    """Highest and lowest position [rad] over one period, from the explicit trajectory (floats).

    Acceleration scheme: the parabola ``q + t v + t² u / 2``, its vertex counted when inside
    ``(0, T)``; velocity scheme: the segment from ``q`` to ``q + T (v + T u)``. The campaign
    judges with :func:`exact_excess`; this is the same formula in floating point.
    """
    if integration == "velocity":
        end = q + T * (v + T * u)
        return max(q, end), min(q, end)
    end = q + T * v + 0.5 * T * T * u
    hi, lo = max(q, end), min(q, end)
    if u != 0.0:
        ts = -v / u
        if 0.0 < ts < T:
            peak = q - v * v / (2.0 * u)
            hi, lo = max(hi, peak), min(lo, peak)
    return hi, lo


def plant_step(q: float, v: float, u: float, T: float, integration: str) -> tuple[float, float]:
    """The exact sampled joint of the scheme, in floating point as a user would write it."""
    if integration == "velocity":
        v1 = v + T * u
        return q + T * v1, v1
    return q + T * v + 0.5 * T * T * u, v + T * u


class ExactJoint:
    """A joint's limits and period as rationals, to judge its steps (:func:`exact_excess`).

    Args:
        limits: The joint's limits (``a_min``/``a_max``: while speeding up, when
            ``deceleration`` is given).
        period: ``T`` [s].
        integration: ``"acceleration"`` or ``"velocity"``.
        deceleration: ros2_control's deceleration limit ``d`` [rad/s²] (``|q̈| <= d`` while
            slowing down), or None: the acceleration limits bound every input.
    """

    def __init__(self, limits: JointLimits, period: float, integration: str,
                 deceleration: float | None = None) -> None:
        self.limits, self.integration = limits, integration
        F = Fraction
        self.q_min, self.q_max = F(limits.q_min), F(limits.q_max)
        self.v_min, self.v_max = F(limits.v_min), F(limits.v_max)
        self.a_min, self.a_max = F(limits.a_min), F(limits.a_max)
        self.d = None if deceleration is None else F(deceleration)
        self.T = F(period)
        self.half_T2 = self.T * self.T / 2

    def excess(self, q: float, v: float, u: float, q1: float, v1: float) -> Fraction | None:
        """The largest excess over a limit of one step, exactly; ``None`` when not finite.

        Args:
            q: Position at the sample [rad] (a double, converted exactly).
            v: Velocity at the sample [rad/s].
            u: The input applied over the period [rad/s²].
            q1: Position the float plant produced at the next sample [rad].
            v1: Velocity the float plant produced [rad/s].

        Returns:
            ``max(0, every excess)`` as a :class:`~fractions.Fraction` (``> 0`` is a
            violation), or ``None`` when an input or state is not finite.
        """
        if not (math.isfinite(q) and math.isfinite(v) and math.isfinite(u)
                and math.isfinite(q1) and math.isfinite(v1)):
            return None
        F = Fraction
        fq, fv, fu, fq1, fv1 = F(q), F(v), F(u), F(q1), F(v1)
        end, v_end = self._step(fq, fv, fu)
        hi, lo = max(fq, end, fq1), min(fq, end, fq1)
        if self.integration == "acceleration" and fu != 0:
            ts = -fv / fu
            if 0 < ts < self.T:
                peak = fq - fv * fv / (2 * fu)
                hi, lo = max(hi, peak), min(lo, peak)
        return max(_ZERO, hi - self.q_max, self.q_min - lo,
                   max(fv, v_end, fv1) - self.v_max, self.v_min - min(fv, v_end, fv1),
                   self.input_excess(fv, fu))

    def input_excess(self, fv: Fraction, fu: Fraction) -> Fraction:
        """The input's excess over its bound from velocity ``fv``, exactly (``<= 0``: none).

        Without a deceleration limit, ``max(u - a_max, a_min - u)``. With one, ros2_control's
        rule over the period, where the velocity runs from ``q̇`` to ``q̇ + T u``:

        * speeding up — ``u q̇ > 0``, or ``q̇ = 0`` (any ``u`` moves the joint away from rest):
          ``a_min <= u <= a_max``;
        * slowing down — ``u q̇ < 0``: ``|u| <= d``;
        * both, when the velocity changes sign within the period (``q̇ (q̇ + T u) < 0``): the
          joint slows down to rest, then speeds up the other way under the same ``u``, so
          ``u`` must satisfy both bounds. Ending at rest (``q̇ + T u = 0``) is slowing down
          alone.

        Args:
            fv: Velocity at the sample [rad/s], exactly.
            fu: The input [rad/s²], exactly.

        Returns:
            The largest excess [rad/s²] of the bounds that apply.
        """
        speed_up = max(fu - self.a_max, self.a_min - fu)
        if self.d is None or fu == 0:
            return speed_up
        if fv == 0 or (fu > 0) == (fv > 0):
            return speed_up
        slow_down = abs(fu) - self.d
        if fv * (fv + self.T * fu) < 0:
            return max(slow_down, speed_up)
        return slow_down

    def _step(self, fq: Fraction, fv: Fraction, fu: Fraction) -> tuple[Fraction, Fraction]:
        """:meth:`step` on rationals."""
        v_end = fv + self.T * fu
        if self.integration == "velocity":
            return fq + self.T * v_end, v_end
        return fq + self.T * fv + self.half_T2 * fu, v_end

    def step(self, q: float, v: float, u: float) -> tuple[Fraction, Fraction]:
        """The exact next state of the scheme from doubles (no rounding anywhere).

        Args:
            q: Position at the sample [rad].
            v: Velocity at the sample [rad/s].
            u: The input applied over the period [rad/s²].

        Returns:
            ``(q⁺, q̇⁺)`` as :class:`~fractions.Fraction`: ``q + T q̇ + T² u / 2`` (acceleration
            scheme) or ``q + T (q̇ + T u)`` (velocity scheme), and ``q̇ + T u``.
        """
        return self._step(Fraction(q), Fraction(v), Fraction(u))


def exact_excess(lim: JointLimits, q: float, v: float, u: float, T: float,
                 integration: str, deceleration: float | None = None) -> Fraction | None:
    """:meth:`ExactJoint.excess` of one step, the float plant's next state included."""
    q1, v1 = plant_step(q, v, u, T, integration)
    return ExactJoint(lim, T, integration, deceleration).excess(q, v, u, q1, v1)


def violation(lim: JointLimits, q: float, v: float, u: float, v1: float, T: float,
              integration: str) -> float:
    """The largest excess over a limit in one step (0 when none) [rad, rad/s, rad/s²].

    Judged exactly (:func:`exact_excess`; ``v1`` the float plant's next velocity), returned
    as the nearest double (at least the smallest positive one when there is any excess), or
    ``inf`` when something is not finite.
    """
    q1, _ = plant_step(q, v, u, T, integration)
    ex = ExactJoint(lim, T, integration).excess(q, v, u, q1, v1)
    return to_float(ex)


def to_float(excess: Fraction | None) -> float:
    """An exact excess as a double: ``inf`` for ``None``, never 0 for a positive excess."""
    if excess is None:
        return math.inf
    if excess <= 0:
        return 0.0
    return max(float(excess), 5e-324)


class ExactSet:
    """The certified set ``{A x <= b + 2h}`` of a polygon, judged in rational arithmetic.

    ``h_i = ε_q |A_{i,q}| + ε_v |A_{i,q̇}|`` with ``ε`` the allowance of
    :func:`~viability.certify.joint_tolerance` (doubles, as the library has them), and the sum
    ``b + 2h`` and the products ``A x`` exact. Rows whose float value is far from 0 are
    decided in floating point (the bound :data:`_ROUND` is generous); only the rest use
    rationals.

    Args:
        poly: A polygon (``A``, ``b``).
        limits: Its joint's limits.
        period: ``T`` [s].
        tol: Relative tolerance of the allowance.
    """

    def __init__(self, poly: Any, limits: JointLimits, period: float,
                 tol: float = REL_TOL) -> None:
        self.A = np.asarray(poly.A, dtype=float)
        self.b = np.asarray(poly.b, dtype=float)
        eps = joint_tolerance(limits, period, tol)
        F = Fraction
        eq, ev = F(eps.q), F(eps.v)
        self._rows = [(F(float(a)), F(float(c))) for a, c in self.A]
        self.rhs = [F(float(bi)) + F(INSIDE) * (eq * abs(a) + ev * abs(c))
                    for (a, c), bi in zip(self._rows, self.b, strict=True)]
        self._h = INSIDE * (eps.q * np.abs(self.A[:, 0]) + eps.v * np.abs(self.A[:, 1]))

    def contains(self, q: float, v: float) -> bool:
        """Whether ``(q, q̇)`` is in the certified set, exactly (False when not finite)."""
        if not (math.isfinite(q) and math.isfinite(v)):
            return False
        return self._holds(q, v, Fraction(q), Fraction(v))

    def contains_exact(self, q: Fraction, v: Fraction) -> bool:
        """Whether the rational point ``(q, q̇)`` is in the certified set, exactly.

        For a state no double holds, such as the exact next state of
        :meth:`ExactJoint.step`: the rows are screened at its nearest doubles (the bound
        :data:`_ROUND` covers that rounding too), the rest decided in rationals.

        Args:
            q: Position [rad].
            v: Velocity [rad/s].

        Returns:
            Membership of ``{A x <= b + 2h}``; False beyond the range of doubles.
        """
        try:
            qf, vf = float(q), float(v)
        except OverflowError:
            return False
        if not (math.isfinite(qf) and math.isfinite(vf)):
            return False
        return self._holds(qf, vf, Fraction(q), Fraction(v))

    def _holds(self, q: float, v: float, fq: Fraction, fv: Fraction) -> bool:
        """Rows screened in floats at ``(q, v)``, the undecided ones judged at ``(fq, fv)``."""
        with np.errstate(over="ignore", invalid="ignore"):
            r = self.A[:, 0] * q + self.A[:, 1] * v - self.b - self._h
            bound = _ROUND * (np.abs(self.A[:, 0] * q) + np.abs(self.A[:, 1] * v)
                              + np.abs(self.b) + self._h) + 1e-300
        if bool(np.any(r > bound)):
            return False
        near = np.nonzero(~(r < -bound))[0]
        if near.size == 0:
            return True
        for i in near.tolist():
            a, c = self._rows[i]
            if a * fq + c * fv > self.rhs[i]:
                return False
        return True


def judge_input(joint: ExactJoint, cert: ExactSet, q: float, v: float, u: float) -> bool:
    """Whether the input ``u`` from ``(q, q̇)`` keeps the one-step guarantee, exactly.

    What one end (or any point) of an admissible interval must do: ``u`` finite, no excess
    over a limit (:meth:`ExactJoint.excess`: the input, the state at the sample, the position
    over the period with the parabola's extreme, the next velocity, and the exact next state
    rounded to the nearest doubles as the plant's), and the exact next state
    (:meth:`ExactJoint.step`) in the certified set (:meth:`ExactSet.contains_exact`).

    Args:
        joint: The joint's limits, period and scheme as rationals.
        cert: Its certified set.
        q: Position at the sample [rad].
        v: Velocity at the sample [rad/s].
        u: The input [rad/s²].

    Returns:
        True when every check holds.
    """
    if not (math.isfinite(q) and math.isfinite(v) and math.isfinite(u)):
        return False
    q1, v1 = joint.step(q, v, u)
    try:
        fq1, fv1 = float(q1), float(v1)
    except OverflowError:
        return False
    excess = joint.excess(q, v, u, fq1, fv1)
    return excess is not None and excess == 0 and cert.contains_exact(q1, v1)
