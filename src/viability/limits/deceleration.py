r"""A deceleration limit (ros2_control's ``max_deceleration``) as one acceleration bound per side.

ros2_control bounds ``|q̈|`` by the acceleration limits while a joint speeds up and by a
deceleration limit ``d`` while it slows down. The sets of this library carry one acceleration
bound per direction, used both to speed up and to brake, so a joint with such a limit is
given the convex inner approximation

.. math::

    \max(\ddot q_{min}, -d) \le \ddot q \le \min(\ddot q_{max}, d),

every input of which is admissible under both rules. It costs acceleration when speeding up
for ``d < a`` (tracking) and braking, hence area of the viable set, for ``d > a``
(``docs/ros2.md`` measures both).
"""

from __future__ import annotations

from viability._validate import check_real
from viability.errors import LimitsError
from viability.limits.joint import JointLimits

__all__ = ["deceleration_bounds", "with_deceleration"]


def deceleration_bounds(a_min: float, a_max: float, deceleration: float
                        ) -> tuple[float, float]:
    """The acceleration bounds that respect a deceleration limit both ways.

    Args:
        a_min: Lower acceleration limit [rad/s²], ``< 0``.
        a_max: Upper acceleration limit [rad/s²], ``> 0``.
        deceleration: ``d`` [rad/s²], ``> 0``: ``|q̈| <= d`` while slowing down.

    Returns:
        ``(max(a_min, -d), min(a_max, d))`` [rad/s²].

    Raises:
        LimitsError: A value that is not finite, ``a_min >= 0``, ``a_max <= 0`` or ``d <= 0``.

    Examples:
        >>> deceleration_bounds(-6.0, 4.0, 5.0)
        (-5.0, 4.0)
    """
    lo = check_real("a_min", a_min, LimitsError)
    hi = check_real("a_max", a_max, LimitsError)
    d = check_real("deceleration", deceleration, LimitsError)
    for name, val, ok in (("a_min", lo, lo < 0), ("a_max", hi, hi > 0),
                          ("deceleration", d, d > 0)):
        if not ok:
            raise LimitsError(f"{name} must be {'< 0' if name == 'a_min' else '> 0'}, "
                              f"got {val!r}")
    return max(lo, -d), min(hi, d)


def with_deceleration(limits: JointLimits, deceleration: float) -> JointLimits:
    """``limits`` with a deceleration limit folded into its acceleration limits.

    Args:
        limits: The joint's limits; ``a_min``/``a_max`` bound ``q̈`` while speeding up
            [rad/s²].
        deceleration: ``d`` [rad/s²], ``> 0``: ``|q̈| <= d`` while slowing down.

    Returns:
        The same limits with ``a_min = max(a_min, -d)`` and ``a_max = min(a_max, d)``
        (:func:`deceleration_bounds`): a subset of what the two rules admit, so every set
        certified for them holds for the joint.

    Raises:
        LimitsError: ``d`` is not a finite number > 0, or the bounds leave the supported range.

    Examples:
        >>> lim = JointLimits.symmetric(q=3.0, v=2.0, a=6.0)
        >>> with_deceleration(lim, 3.0).as_array().tolist()
        [-3.0, 3.0, -2.0, 2.0, -3.0, 3.0]
        >>> with_deceleration(lim, 12.0) == lim  # braking capacity above a is not used
        True
    """
    a_min, a_max = deceleration_bounds(limits.a_min, limits.a_max, deceleration)
    return JointLimits(q_min=limits.q_min, q_max=limits.q_max, v_min=limits.v_min,
                       v_max=limits.v_max, a_min=a_min, a_max=a_max, name=limits.name)
