r"""Validated, immutable joint and robot limits.

A joint is a double integrator with state ``(q, q̇)`` and input ``q̈``, bounded by

.. math::

    q_{min} \le q \le q_{max}, \quad \dot q_{min} \le \dot q \le \dot q_{max},
    \quad \ddot q_{min} \le \ddot q \le \ddot q_{max}

(paper Eqs. 1–3). Limits may be asymmetric; the velocity and acceleration intervals must
contain zero strictly (a joint must be able to stand still and to brake both ways).

**Supported range.** Every magnitude the geometry depends on — the range ``q_max - q_min``,
``|q̇_min|``, ``q̇_max``, ``|q̈_min|``, ``q̈_max`` — must lie in ``[1e-9, 1e9]`` (in the joint's
units), the position limits within ``±1e9``, and the range must span at least ``2^20`` units
in the last place of ``max(|q_min|, |q_max|)`` (about six significant digits of the range
survive at that offset: 1 mrad at 1e6 rad is fine, 1e-12 rad at 1e3 rad is not). Outside it,
squares and ratios of the limits over- or underflow double precision; such limits are
rejected with one :class:`~viability.errors.LimitsError` naming the field
(:data:`SUPPORTED`).

Examples:
    >>> from viability.limits import JointLimits
    >>> j = JointLimits.symmetric(q=3.14, v=2.16, a=6.0)
    >>> j.q_min, j.v_max, j.a_min
    (-3.14, 2.16, -6.0)
    >>> JointLimits(q_min=1.0, q_max=0.5, v_min=-1, v_max=1, a_min=-1, a_max=1)
    Traceback (most recent call last):
    ...
    viability.errors.LimitsError: q_min must be < q_max, got q_min=1.0, q_max=0.5
"""

from __future__ import annotations

from viability.limits.joint import FIELDS, JointLimits, as_joint_limits
from viability.limits.range import SUPPORTED
from viability.limits.robot import RobotLimits

# isort: split
from viability.limits.deceleration import deceleration_bounds, with_deceleration

# The API page lists the members in import order: the jerk limits come last, as before.
# isort: split
from viability.limits.jerk import JERK_FIELDS, JerkLimits

__all__ = ["FIELDS", "SUPPORTED", "JointLimits", "RobotLimits", "as_joint_limits"]
__all__ += ["JERK_FIELDS", "JerkLimits"]
__all__ += ["deceleration_bounds", "with_deceleration"]
