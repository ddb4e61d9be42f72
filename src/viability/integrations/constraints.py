"""Certified constraints for a velocity-level IK: from files, or from a model's own limits.

Both build every joint's set for the *velocity* scheme (``q⁺ = q + dt v⁺``, what pink and mink
integrate) and the stack's ``dt``, and certify it (:func:`~viability.io.robot.build_constraints`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from numbers import Real
from pathlib import Path
from typing import Any

from viability.integrations.errors import IntegrationError
from viability.io import RobotConstraints, robot_constraints
from viability.io.describe import Defaults, JointSpec, RobotDescription
from viability.io.robot import build_constraints

__all__ = ["constraints_from_specs", "joint_spec", "velocity_constraints"]


def velocity_constraints(description: str | Path, limits_yaml: str | Path | None = None, *,
                         dt: float, sides: int = 4, default_acceleration: Defaults = None,
                         **options: Any) -> RobotConstraints:
    """:func:`~viability.io.robot_constraints` for the velocity scheme and period ``dt``.

    Args:
        description: URDF, xacro or MJCF file.
        limits_yaml: MoveIt ``joint_limits.yaml`` (accelerations, overrides), or None.
        dt: The IK's integration timestep [s] (the period certified).
        sides: Edges per bound ``h`` of each joint's polygon.
        default_acceleration: ``±`` this [rad/s²] for joints without one (or patterns).
        **options: Keyword arguments of :func:`~viability.io.describe_robot` (``joints``,
            ``exclude``, ``default_velocity``, ...).
    """
    return robot_constraints(description, limits_yaml, sides=sides, period=dt,
                             default_acceleration=default_acceleration,
                             integration="velocity", **options)


def joint_spec(name: str, kind: str, q_range: tuple[float, float] | None, v_max: float,
               a_max: float, source: str) -> JointSpec:
    """A symmetric-limit :class:`~viability.io.JointSpec` read from a model.

    Args:
        name: Joint name.
        kind: ``"revolute"``, ``"prismatic"`` or ``"continuous"``.
        q_range: ``(q_min, q_max)`` [rad] or [m], or None for no position limit.
        v_max: Velocity limit [rad/s] (``±``), > 0.
        a_max: Acceleration limit [rad/s²] (``±``), > 0.
        source: Where the limits came from (kept in ``sources``).
    """
    for what, val in (("velocity", v_max), ("acceleration", a_max)):
        if not (isinstance(val, Real) and not isinstance(val, bool) and math.isfinite(val)
                and val > 0):
            raise IntegrationError(f"joint {name!r}: {what} limit must be a finite number > 0, "
                                   f"got {val!r}")
    if q_range is not None:
        try:
            lo_q, hi_q = q_range
        except (TypeError, ValueError) as e:
            raise IntegrationError(f"joint {name!r}: q_range must be (q_min, q_max) or None, "
                                   f"got {q_range!r:.60}") from e
        for what, val in (("q_min", lo_q), ("q_max", hi_q)):
            if not (isinstance(val, Real) and not isinstance(val, bool) and math.isfinite(val)):
                raise IntegrationError(f"joint {name!r}: {what} must be a finite number, got "
                                       f"{val!r}")
    lo, hi = (None, None) if q_range is None else (float(q_range[0]), float(q_range[1]))
    return JointSpec(name=name, type="continuous" if q_range is None else kind, q_min=lo,
                     q_max=hi, v_min=-float(v_max), v_max=float(v_max), a_min=-float(a_max),
                     a_max=float(a_max), sources=(("position", source), ("velocity", source),
                                                  ("acceleration", source)))


def constraints_from_specs(name: str, specs: Sequence[JointSpec], *, dt: float,
                           sides: int = 4) -> RobotConstraints:
    """Certified velocity-scheme constraints for the joints ``specs`` (in that order)."""
    if not specs:
        raise IntegrationError(f"{name}: no joint to constrain (none has both a velocity and "
                               f"an acceleration limit)")
    return build_constraints(RobotDescription(name=name, joints=tuple(specs)), sides, dt,
                             integration="velocity")
