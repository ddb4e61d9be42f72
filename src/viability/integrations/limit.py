"""What pink's and mink's ``ViabilityLimit`` share: construction, the held velocity, the box.

Each stack's limit is this mixin plus the stack's ``Limit`` base class and one method,
``compute_qp_inequalities``, in the stack's return type; the logic is
:class:`~viability.integrations.step.VelocityStep`'s.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability.integrations.constraints import velocity_constraints
from viability.integrations.layout import JointLayout
from viability.integrations.step import VelocityStep
from viability.io import RobotConstraints
from viability.io.describe import Defaults

__all__ = ["StepLimit"]

_L = TypeVar("_L", bound="StepLimit")


class StepLimit:
    """The stack-independent half of a ``ViabilityLimit`` (see the stacks' modules).

    Attributes:
        model: The stack's model.
        indices: Tangent indices of the constrained joints, shape (n,).
        projection_matrix: Rows of the identity at :attr:`indices`, shape (n, nv).
        step: The :class:`~viability.integrations.step.VelocityStep` holding the logic.
    """

    def __init__(self, model: Any, constraints: RobotConstraints, *,
                 velocity: ArrayLike | None = None) -> None:
        self.model = model
        self.step = VelocityStep(constraints, self._layout(constraints, model), velocity)
        self.indices = self.step.layout.v_index
        self.projection_matrix = self.step.projection_matrix

    @staticmethod
    def _layout(constraints: RobotConstraints, model: Any) -> JointLayout:
        """Where ``constraints``' joints sit in the stack's vectors (per stack)."""
        raise NotImplementedError

    @staticmethod
    def _positions(configuration: Any) -> NDArray[np.float64]:
        """The stack's configuration vector ``q`` (nq,) of ``configuration`` (per stack)."""
        raise NotImplementedError

    @classmethod
    def from_files(cls: type[_L], model: Any, description: str | Path,
                   limits_yaml: str | Path | None = None, *, dt: float, sides: int = 4,
                   default_acceleration: Defaults = None, **options: Any) -> _L:
        """Build from a URDF, xacro or MJCF file and a MoveIt ``joint_limits.yaml``.

        MJCF has no velocity or acceleration limits, URDF no acceleration limits: give them
        in the YAML, or as ``default_acceleration=`` / ``default_velocity=`` (numbers or
        ``PATTERN=VALUE`` strings).

        Args:
            model: The stack's model (``pinocchio.Model`` for pink, ``mujoco.MjModel`` for
                mink), holding every joint to constrain.
            description: The robot description file.
            limits_yaml: ``joint_limits.yaml`` (accelerations, overrides), or None.
            dt: The stack's integration timestep [s].
            sides: Edges per bound ``h`` of each joint's polygon.
            default_acceleration: ``±`` this [rad/s²] for joints without one (or patterns).
            **options: Of :func:`~viability.io.describe_robot` (``joints``, ``exclude``,
                ``default_velocity``, ...).
        """
        return cls(model, velocity_constraints(description, limits_yaml, dt=dt, sides=sides,
                                               default_acceleration=default_acceleration,
                                               **options))

    @property
    def constraints(self) -> RobotConstraints:
        """The certified constraints."""
        return self.step.constraints

    @property
    def velocity(self) -> NDArray[np.float64]:
        """The held velocity [rad/s], shape (nv,)."""
        return self.step.velocity

    @property
    def outside(self) -> tuple[str, ...]:
        """Joints that were outside their set at the last step (braked)."""
        return self.step.outside

    def set_last_integration(self, v_prev: ArrayLike, dt: float) -> None:
        """Set the velocity the stack integrated (``configuration.integrate_inplace(v, dt)``).

        Named as pink's ``AccelerationLimit.set_last_integration``.

        Args:
            v_prev: Latest integrated velocity [rad/s], shape (nv,).
            dt: Integration timestep [s].
        """
        self.step.set_last_integration(v_prev, dt)

    def reset(self, velocity: ArrayLike | None = None) -> None:
        """Forget the history and hold ``velocity`` [rad/s] (nv,) (default zero: at rest)."""
        self.step.reset(velocity)

    def velocity_box(self, configuration: Any) -> tuple[NDArray[np.float64],
                                                         NDArray[np.float64]]:
        """``[v⁺_lo, v⁺_hi]`` [rad/s] of the constrained joints, each (n,)."""
        return self.step.velocity_box(self._positions(configuration))

    def project(self, configuration: Any, velocity: ArrayLike
                ) -> tuple[NDArray[np.float64], float]:
        """The solver's velocity clipped to this step's certified box, before it is integrated.

        A QP solver meets the rows only to its tolerance (OSQP's defaults let a joint overshoot
        its limit by a tenth of a radian); clipping each constrained joint's velocity to the
        box the rows came from makes the guarantee independent of the solver::

            v = solve_ik(configuration, tasks, dt, solver=..., limits=[limit])
            v, moved = limit.project(configuration, v)
            configuration.integrate_inplace(v, dt)
            limit.set_last_integration(v, dt)

        The state is the one the rows used (the positions of ``configuration``, the held
        velocity); entries of joints without rows (a free flyer, a mimic, a skipped joint) are
        untouched; a joint outside its set gets its braking velocity (:attr:`outside`).

        Args:
            configuration: The stack's ``Configuration``, before integrating.
            velocity: The solver's tangent velocity [rad/s] (m/s for a slide), shape (nv,).

        Returns:
            ``(velocity, moved)``: the clipped velocity, a new array of shape (nv,) in the
            stack's tangent layout, and ``moved`` [rad/s], the ∞-norm of the change (``inf``
            when the solver's velocity had NaN or infinite entries: those of constrained
            joints become their braking velocity, the others 0).

        Raises:
            IntegrationError: ``velocity`` of the wrong shape or not real numbers.
            StaleVelocityError: The configuration moved since the last step without
                :meth:`set_last_integration`.
        """
        return self.step.project(self._positions(configuration), velocity)

    def _rows(self, configuration: Any, dt: float
              ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return self.step.inequalities(self._positions(configuration), dt)
