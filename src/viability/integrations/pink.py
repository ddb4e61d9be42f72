r"""Certified joint limits for pink (the ``pink`` extra): :class:`ViabilityLimit`.

pink solves for the displacement ``Δq = v dt`` (nv,) in pinocchio's tangent space with rows
``G Δq ≤ h`` from each :class:`pink.limits.Limit`, then the caller integrates
``configuration.integrate_inplace(v, dt)``: the velocity scheme ``q⁺ = q + dt v⁺``
(:mod:`viability.certify.scheme`). :class:`ViabilityLimit` is such a limit whose rows are the
exact box of next velocities that keeps every constrained joint inside its certified viable
set — hence within its position, velocity and acceleration limits at every step, and with an
admissible velocity at every later step (the QP never becomes infeasible because of them)::

    from viability.integrations.pink import ViabilityLimit

    limit = ViabilityLimit.from_files(robot.model, "panda.urdf", "joint_limits.yaml", dt=dt)
    for t in ...:
        v = pink.solve_ik(configuration, tasks, dt, solver="daqp", limits=[limit])
        v, moved = limit.project(configuration, v)  # onto the certified box, any solver
        configuration.integrate_inplace(v, dt)
        limit.set_last_integration(v, dt)      # the state velocity pink does not keep

It replaces pink's ``ConfigurationLimit``, ``VelocityLimit`` and ``AccelerationLimit`` on the
joints it constrains (``limits=[limit]``; add pink's own limits only for other joints).
The velocity it holds starts at zero (or ``velocity=``) and is reset by :meth:`reset`; see
:mod:`viability.integrations.step` for what happens when it is not updated, or when a joint
starts outside its set. The certificate allows for round-off, not for a loose solver:
:meth:`~viability.integrations.limit.StepLimit.project` clips the solver's velocity to the
certified box, so the guarantee holds with any solver (OSQP at its default tolerances too).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability.integrations.constraints import constraints_from_specs, joint_spec
from viability.integrations.errors import IntegrationError, MissingExtraError
from viability.integrations.layout import JointLayout, pinocchio_layout
from viability.integrations.limit import StepLimit
from viability.io import RobotConstraints

try:
    from pink.limits import Limit
except ImportError as e:  # pragma: no cover - exercised only without the extra
    raise MissingExtraError("viability.integrations.pink needs pink: pip install "
                            "'viability[pink]'") from e

__all__ = ["ViabilityLimit"]

#: pink's "no limit" thresholds (its ``VelocityLimit`` and ``AccelerationLimit``).
_NO_LIMIT, _TINY = 1e20, 1e-10


class ViabilityLimit(StepLimit, Limit):  # type: ignore[misc]
    """pink limit: certified viable next velocities of the constrained joints.

    Args:
        model: The ``pinocchio.Model`` of pink's ``Configuration``.
        constraints: Constraints certified for ``integration="velocity"`` and ``dt`` (from
            :meth:`~viability.integrations.limit.StepLimit.from_files`, :meth:`from_model`, or
            ``robot_constraints(..., period=dt, integration="velocity")``), naming joints of
            ``model`` (matched by name; continuous joints get velocity rows only).
        velocity: Velocity held at the start [rad/s], shape (nv,); default zero.

    ``indices`` (tangent indices, pink's convention), ``projection_matrix``, ``step`` and the
    shared methods: :class:`~viability.integrations.limit.StepLimit`.
    """

    @staticmethod
    def _layout(constraints: RobotConstraints, model: Any) -> JointLayout:
        return pinocchio_layout(constraints, model)

    @staticmethod
    def _positions(configuration: Any) -> NDArray[np.float64]:
        return np.asarray(configuration.q)

    @classmethod
    def from_model(cls, model: Any, acceleration_limit: ArrayLike, *, dt: float,
                   sides: int = 4) -> ViabilityLimit:
        """Build from the model's own limits, like pink's ``AccelerationLimit``.

        Positions from ``lowerPositionLimit`` / ``upperPositionLimit`` (a joint without them,
        or a continuous one, gets a velocity band), velocities from ``velocityLimit``; every
        one-dof joint whose velocity and acceleration limits are in ``(1e-10, 1e20)`` (pink's
        thresholds) is constrained.

        Args:
            model: The ``pinocchio.Model``.
            acceleration_limit: ``±`` acceleration limits [rad/s²], shape (nv,).
            dt: pink's integration timestep [s].
            sides: Edges per bound ``h``.
        """
        acc = np.asarray(acceleration_limit, dtype=float).reshape(-1)
        if acc.shape != (model.nv,):
            raise IntegrationError(f"acceleration_limit must have shape ({model.nv},) "
                                   f"(model.nv), got {acc.shape}")
        lo, hi = np.asarray(model.lowerPositionLimit), np.asarray(model.upperPositionLimit)
        has = np.asarray(model.hasConfigurationLimit(), dtype=bool)
        vel = np.asarray(model.velocityLimit, dtype=float)
        specs = []
        for name, joint in zip(list(model.names)[1:], list(model.joints)[1:], strict=True):
            iv, iq = int(joint.idx_v), int(joint.idx_q)
            if joint.nv != 1 or not all(_TINY < x < _NO_LIMIT for x in (vel[iv], acc[iv])):
                continue
            bounded = (joint.nq == 1 and has[iq] and hi[iq] < _NO_LIMIT
                       and hi[iq] > lo[iq] + _TINY)
            kind = "prismatic" if joint.shortname().startswith("JointModelP") else "revolute"
            specs.append(joint_spec(str(name), kind, (lo[iq], hi[iq]) if bounded else None,
                                    float(vel[iv]), float(acc[iv]), "pinocchio model"))
        return cls(model, constraints_from_specs(str(model.name), specs, dt=dt, sides=sides))

    def compute_qp_inequalities(self, configuration: Any, dt: float
                                ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        r"""Rows :math:`G \Delta q \le h` on pink's displacement ``Δq = v dt``.

        Args:
            configuration: pink's ``Configuration`` (its ``q``, shape (nq,)).
            dt: Integration timestep [s]; must be the certified one.

        Returns:
            ``G`` (2 n, nv) and ``h`` (2 n,): ``dt v⁺_lo ≤ Δq[indices] ≤ dt v⁺_hi``.
        """
        return self._rows(configuration, dt)
