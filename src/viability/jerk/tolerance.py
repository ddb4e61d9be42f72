r"""The round-off allowance of a jerk-limited joint: the second-order discipline, one order up.

The discipline is that of :mod:`viability.certify.tolerance`, with its constants: the
allowance ``ε = (ε_q, ε_v, ε_a)`` (:func:`jerk_tolerance`) is relative to the spans, floored at
``ULPS`` units in the last place (:func:`~viability.certify.tolerance.ulp_allowance`), and below
``1/CORRECTABLE`` of what one period of jerk can correct; per row ``i`` of a polytope
``A x ≤ b``, ``h_i = ε·|A_i|`` (:meth:`JerkTolerance.rows`), nested as in the second-order
table (``INSIDE``, ``CERT_STATES``, ``CERT_LAND``, ``CERT_LIMIT``, ``RUN_LAND``,
``RUN_LIMIT``):

========================  =========================  ======================================
who                       states                     what the next step must meet
========================  =========================  ======================================
certificate (exact)       ``A x ≤ b + 2.125h``       ``A x⁺ ≤ b + h``, limits ``⊖ ε``
runtime interval, guard   ``A x ≤ b + 2h``           ``A x⁺ ≤ b + 1.5h``, limits ``⊖ ε/2``
========================  =========================  ======================================

So the runtime interval (:func:`~viability.jerk.intervals.jerk_interval`,
:class:`~viability.jerk.step.JerkStepBounds`) contains the certified jerk with a slack of
``h/2`` and ``ε/2``, far above the round-off of evaluating it, and a state that lands ``h/2``
inside ``S = {A x ≤ b + 2h}`` stays in ``S`` after the plant's rounding: the guarantee holds
for ever in floating point. A sampled polytope is built ``SHRINK ε`` inside the limits.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability.certify.tolerance import (
    CORRECTABLE,
    REL_TOL,
    check_period,
    check_tol,
    ulp_allowance,
)
from viability.errors import SetError
from viability.limits import JerkLimits

__all__ = ["JerkTolerance", "jerk_tolerance"]

Array = NDArray[np.float64]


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
    spans, never to an offset, and below ``1/32`` of what one period of jerk can correct
    (``J T³/6``, ``J T²/2``, ``J T``).

    Args:
        limits: The joint's limits.
        period: ``T`` [s].
        tol: Relative tolerance ``ρ`` in ``[0, 1e-3]``; 0 gives ``ε = 0``.

    Examples:
        >>> eps = jerk_tolerance(JerkLimits.symmetric(q=1.0, v=1.0, a=5.0, j=500.0), 0.01)
        >>> f"{eps.q:.3g} rad, {eps.v:.3g} rad/s, {eps.a:.3g} rad/s²"
        '2e-09 rad, 2e-09 rad/s, 1e-08 rad/s²'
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
    return JerkTolerance(q=ulp_allowance(q_bar, rho * L, J * T**3 / (6.0 * CORRECTABLE)),
                         v=ulp_allowance(v_bar, rho * V, J * T**2 / (2.0 * CORRECTABLE)),
                         a=ulp_allowance(a_bar, rho * A, J * T / CORRECTABLE))

