"""The supported numeric range of joint limits, and the checks that name the first violation.

The range of the limits alone (:data:`SUPPORTED`, checked by every
:class:`~viability.limits.JointLimits` and :class:`~viability.limits.RobotLimits`) is half of
it. The other half is decided where a period meets the limits, since what double precision
resolves depends on both: the joint's round-off allowance at that period (64 units in the
last place of ``|q|`` at least) must be one that a period of braking corrects and that leaves
room in the range and the speeds (:func:`viability.certify.tolerance.room_error`, checked by
:func:`~viability.certify.sampled_polygon` before it searches). Within both, every set the
library builds is certified and every runtime interval of its certified set is exact (up to
the allowance); outside either, one :class:`~viability.errors.ViabilityError` names the
values, at once.

Both checks take ``get(field) -> float`` and ``label(field) -> str``, so they serve a single
:class:`~viability.limits.JointLimits` and each index of a
:class:`~viability.limits.RobotLimits` alike.
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["SUPPORTED"]

#: The supported numeric range (see the module docstring): smallest and largest magnitude of
#: the range, speeds and accelerations, largest ``|q|``, and the fewest units in the last
#: place of ``max(|q_min|, |q_max|)`` that the range must span.
SUPPORTED: dict[str, float] = {"min_magnitude": 1e-9, "max_magnitude": 1e9,
                               "max_position": 1e9, "min_range_ulps": float(2**20)}


def range_error(get: Any, label: Any = str) -> str | None:
    """The first message for a value outside :data:`SUPPORTED`, or None."""
    lo, hi = SUPPORTED["min_magnitude"], SUPPORTED["max_magnitude"]
    for name in ("q_max", "q_min"):
        if abs(get(name)) > SUPPORTED["max_position"]:
            return (f"{label(name)} must be within ±{SUPPORTED['max_position']:g} (the supported "
                    f"range), got {get(name)!r}")
    span = get("q_max") - get("q_min")
    offset = max(abs(get("q_min")), abs(get("q_max")))
    if not lo <= span <= hi:
        return (f"{label('q_max')} - {label('q_min')} must be in [{lo:g}, {hi:g}] (the supported "
                f"range), got {span!r}")
    if span < SUPPORTED["min_range_ulps"] * math.ulp(offset):
        return (f"{label('q_max')} - {label('q_min')} = {span!r} is below the resolution of "
                f"double precision at |q| = {offset:g} (it must span at least 2^20 units in the "
                f"last place, {SUPPORTED['min_range_ulps'] * math.ulp(offset):.3g})")
    for name in ("v_min", "v_max", "a_min", "a_max"):
        if not lo <= abs(get(name)) <= hi:
            return (f"{label(name)} must have a magnitude in [{lo:g}, {hi:g}] (the supported "
                    f"range), got {get(name)!r}")
    return None


def order_error(get: Any, label: Any = str) -> str | None:
    """Return the first ordering error message, or None (scalar or per-index ``get``)."""
    lo, hi = label("q_min"), label("q_max")
    if not get("q_min") < get("q_max"):
        return f"{lo} must be < {hi}, got {lo}={get('q_min')!r}, {hi}={get('q_max')!r}"
    for name, sign in (("v_min", -1), ("v_max", 1), ("a_min", -1), ("a_max", 1)):
        val = get(name)
        if not sign * val > 0:
            rel = "< 0" if sign < 0 else "> 0"
            return f"{label(name)} must be {rel}, got {val!r}"
    return None
