"""States too far outside the limits for the step arithmetic: a nearer stand-in, same verdict.

One period can change a joint's velocity by at most ``T (q̈_max - q̈_min)`` and its position by
about ``T`` times its speed; a state ``10⁶`` such spans outside the limits is outside every
certified set, has no admissible input, and is brought back by the braking law's full
deceleration. The arithmetic of the one-step functions, though, is done in doubles: from
``|q̇| ≳ 10¹⁶`` spans (``(1e308, -1e308)``, say) an input no longer changes the next state at
all, the least-violation search of the braking law loses its meaning and squares overflow.

So the public one-step functions evaluate such a state at its *stand-in*: the state clipped to
the box :func:`reach_box` (its limits widened by :data:`REACH` spans on each side). A clipped
coordinate is at least :data:`REACH` spans outside its limits, so the stand-in is outside every
certified set and its admissible interval is empty, as the state's is; its braking input is
the law's best effort for the state: finite, within the acceleration limits, braking towards
the limits. States inside the box are not touched.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from viability.limits import JointLimits

__all__ = ["REACH", "reach_box", "stand_in"]

#: How far outside its limits [spans] a state is evaluated as it is (module docstring).
REACH = 1e6


def reach_box(lim: JointLimits, T: float) -> tuple[float, float, float, float]:
    """``(q_lo, q_hi, v_lo, v_hi)``: the limits widened by :data:`REACH` spans [rad, rad/s].

    The velocity span is ``q̇_max - q̇_min + T (q̈_max - q̈_min)``, the position span
    ``q_max - q_min + T`` times that.
    """
    sv = (lim.v_max - lim.v_min) + T * (lim.a_max - lim.a_min)
    sq = lim.q_range + T * sv
    return (lim.q_min - REACH * sq, lim.q_max + REACH * sq,
            lim.v_min - REACH * sv, lim.v_max + REACH * sv)


def stand_in(xs: NDArray[np.float64], lim: JointLimits, T: float) -> NDArray[np.float64]:
    """The states ``xs`` (..., 2) clipped to :func:`reach_box` (finite states, validated)."""
    q_lo, q_hi, v_lo, v_hi = reach_box(lim, T)
    return np.clip(xs, (q_lo, v_lo), (q_hi, v_hi))
