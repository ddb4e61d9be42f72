"""The campaign's oracle: the exact sampled joint, and any excess over a limit in one step.

Independent of the library's closed forms: the position's extremes over a period are those of
the explicit parabola (acceleration scheme) or of the segment (velocity scheme), and a
violation is any excess over a limit, however small (``> 0``, no tolerance).
"""

from __future__ import annotations

import math

from viability.limits import JointLimits

__all__ = ["excursion", "plant_step", "violation"]


def excursion(q: float, v: float, u: float, T: float, integration: str) -> tuple[float, float]:
    """Highest and lowest position [rad] over one period, from the explicit trajectory.

    Acceleration scheme: the parabola ``q + t v + t² u / 2``, its vertex counted when inside
    ``(0, T)``; velocity scheme: the segment from ``q`` to ``q + T (v + T u)``.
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


def violation(lim: JointLimits, q: float, v: float, u: float, v1: float, T: float,
              integration: str) -> float:
    """The largest excess over a limit in one step (0 when none) [rad, rad/s, rad/s²]."""
    hi, lo = excursion(q, v, u, T, integration)
    excess = max(hi - lim.q_max, lim.q_min - lo, v1 - lim.v_max, lim.v_min - v1,
                 u - lim.a_max, lim.a_min - u, 0.0)
    return excess if math.isfinite(excess) else math.inf
