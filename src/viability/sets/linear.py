"""The conservative linear viable set of Faroni et al. (paper Eq. 8, both bounds).

The upper bound keeps ``q̇ ≤ (|q̈_min| / q̇_max) (q_max - q)``: the line through ``(q_max, 0)``
whose slope is the braking parabola's at ``q̇ = q̇_max``; the lower bound mirrors it with
``q̈_max`` and ``q̇_min``. Intersected with the position and velocity box it is viable. (The
paper's Eq. 36 prints ``Q̈_min / Q̈_max`` where Eq. 8 has ``q̈_min / q̇_max``; Eq. 8 is right.)
"""

from __future__ import annotations

import numpy as np

from viability.limits import JointLimits, as_joint_limits
from viability.sets.geometry import ConvexPolygon

__all__ = ["box_halfplanes", "linear_set"]


def box_halfplanes(limits: JointLimits) -> tuple[np.ndarray, np.ndarray]:
    """The position and velocity box as ``A x <= b``: A (4, 2), b (4,)."""
    A = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    b = np.array([limits.q_max, -limits.q_min, limits.v_max, -limits.v_min])
    return A, b


def linear_set(limits: JointLimits) -> ConvexPolygon:
    """The Eq. 8 set of one joint, intersected with its position and velocity box.

    Examples:
        >>> from viability.limits import JointLimits, as_joint_limits
        >>> p = linear_set(JointLimits.symmetric(3.14, 2.16, 6.0))
        >>> len(p.vertices)
        6
    """
    limits = as_joint_limits(limits)
    ku = -limits.a_min / limits.v_max
    kl = limits.a_max / -limits.v_min
    A = np.array([[ku, 1.0], [-kl, -1.0]])
    b = np.array([ku * limits.q_max, -kl * limits.q_min])
    Ab, bb = box_halfplanes(limits)
    return ConvexPolygon.from_halfplanes(np.vstack([A, Ab]), np.concatenate([b, bb]))
