r"""The maximal viable set of a joint (paper Eq. 7, both bounds).

.. math::

    \mathcal{V} = \{(q, \dot q):\ q_{min} \le q \le q_{max},\
    \dot q_{min} \le \dot q \le \dot q_{max},\
    q + \tfrac{\dot q^2}{2|\ddot q_{min}|} \le q_{max} \text{ if } \dot q > 0,\
    q - \tfrac{\dot q^2}{2\ddot q_{max}} \ge q_{min} \text{ if } \dot q < 0\}

Every state outside it hits a position limit whatever admissible acceleration is applied, so
no viable set can be larger (it is convex, but not a polygon).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability._validate import check_states
from viability.limits import JointLimits, as_joint_limits

__all__ = ["MaximalSet"]


def _half_area(width: float, v_cap: float, decel: float) -> float:
    """∫ max(0, min(width, ...)) of the band of width ``width`` left of the parabola."""
    v_top = min(v_cap, math.sqrt(2.0 * decel * width))
    return width * v_top - v_top**3 / (6.0 * decel)


@dataclass(frozen=True)
class MaximalSet:
    """The maximal viable set of one joint (paper Eq. 7).

    Attributes:
        limits: The joint's limits.

    Examples:
        >>> from viability.limits import JointLimits
        >>> m = MaximalSet(JointLimits.symmetric(3.14, 2.16, 6.0))
        >>> bool(m.contains([3.1, -1.0])), bool(m.contains([3.1, 1.0]))
        (True, False)
    """

    limits: JointLimits

    def __post_init__(self) -> None:
        object.__setattr__(self, "limits", as_joint_limits(self.limits))

    def margin(self, x: ArrayLike) -> NDArray[np.float64]:
        """Largest violation [rad or rad/s] of the set's inequalities per state (<= 0 inside).

        Args:
            x: States ``(q, q̇)``, shape (..., 2).

        Returns:
            Shape (...,).
        """
        x = check_states(x)
        q, v = x[..., 0], x[..., 1]
        lim = self.limits
        with np.errstate(over="ignore"):  # a huge speed: an infinite braking distance
            stop = lim.braking_distance(v)
        upper = np.where(v > 0, q + stop, q) - lim.q_max
        lower = lim.q_min - np.where(v < 0, q - stop, q)
        out: NDArray[np.float64] = np.max(np.stack([upper, lower, v - lim.v_max, lim.v_min - v]),
                                          axis=0)
        return out

    def contains(self, x: ArrayLike, tol: float = 1e-9) -> NDArray[np.bool_]:
        """Whether each state of ``x`` (shape (..., 2)) is in the set, shape (...,)."""
        return self.margin(x) <= tol

    @property
    def v_top(self) -> tuple[float, float]:
        """Highest speeds ``(towards q_max, towards q_min)`` [rad/s] inside the set."""
        lim = self.limits
        return (min(lim.v_max, math.sqrt(-2.0 * lim.a_min * lim.q_range)),
                min(-lim.v_min, math.sqrt(2.0 * lim.a_max * lim.q_range)))

    @property
    def area(self) -> float:
        """Exact area of the set [rad²/s]."""
        lim = self.limits
        return (_half_area(lim.q_range, lim.v_max, -lim.a_min)
                + _half_area(lim.q_range, -lim.v_min, lim.a_max))

    @property
    def quarter_area(self) -> float:
        """Exact area inside ``[q_mean, q_max] × [0, q̇_max]`` [rad²/s] (Tables 1–2's unit)."""
        lim = self.limits
        return _half_area(0.5 * lim.q_range, lim.v_max, -lim.a_min)

    def boundary(self, n: int = 200) -> NDArray[np.float64]:
        """Points on the boundary, counter-clockwise from ``(q_max, 0)``, shape (2 n + 4, 2)."""
        lim = self.limits
        up, lo = self.v_top
        v = np.linspace(0.0, up, n)
        upper = np.stack([lim.q_max - v**2 / (-2 * lim.a_min), v], axis=1)
        w = np.linspace(0.0, lo, n)
        lower = np.stack([lim.q_min + w**2 / (2 * lim.a_max), -w], axis=1)
        corners = np.array([[lim.q_min, up], [lim.q_min, 0.0]])
        return np.vstack([upper, corners, lower, [[lim.q_max, -lo], [lim.q_max, 0.0]]])
