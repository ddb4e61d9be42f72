r"""Certified joint limits for mink (the ``mink`` extra): :class:`ViabilityLimit`.

mink solves for the tangent displacement ``Δq = v dt`` (nv,) of a MuJoCo model with rows
``G Δq ≤ h`` from each :class:`mink.Limit` (``compute_qp_inequalities(configuration, dt) ->
Constraint(G, h)``), then the caller integrates ``configuration.integrate_inplace(v, dt)``
(``mj_integratePos``): the velocity scheme ``q⁺ = q + dt v⁺`` (:mod:`viability.certify.scheme`).
:class:`ViabilityLimit` returns the exact box of next velocities that keeps every constrained
hinge and slide joint inside its certified viable set — within its position, velocity and
acceleration limits at every step, with an admissible velocity at every later one::

    from viability.integrations.mink import ViabilityLimit

    limit = ViabilityLimit.from_files(model, "panda.xml", "joint_limits.yaml", dt=dt)
    for t in ...:
        v = mink.solve_ik(configuration, tasks, dt, solver="daqp", limits=[limit])
        v, moved = limit.project(configuration, v)  # onto the certified box, any solver
        configuration.integrate_inplace(v, dt)
        limit.set_last_integration(v, dt)      # the state velocity mink does not keep

It replaces mink's ``ConfigurationLimit`` and ``VelocityLimit`` on the joints it constrains
(mink has no acceleration limit: with its own limits a joint may stop within one step). Joints
are matched by name through ``jnt_qposadr`` / ``jnt_dofadr``; an unlimited hinge gets velocity
rows only. The held velocity starts at zero (or ``velocity=``) and is reset by :meth:`reset`
(:mod:`viability.integrations.step`). :meth:`~viability.integrations.limit.StepLimit.project`
clips the solver's velocity to the certified box, so the guarantee holds with any solver (OSQP
at its default tolerances too), not only with one that meets inequalities to round-off.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from viability.integrations.constraints import constraints_from_specs, joint_spec
from viability.integrations.errors import IntegrationError, MissingExtraError
from viability.integrations.layout import JointLayout, mujoco_joint_names, mujoco_layout
from viability.integrations.limit import StepLimit
from viability.io import RobotConstraints

try:
    from mink import Limit
    from mink.limits import Constraint
except ImportError as e:  # pragma: no cover - exercised only without the extra
    raise MissingExtraError("viability.integrations.mink needs mink: pip install "
                            "'viability[mink]'") from e

__all__ = ["ViabilityLimit"]

#: MuJoCo joint types that can carry rows: slide (2), hinge (3).
_KINDS = {2: "prismatic", 3: "revolute"}


class ViabilityLimit(StepLimit, Limit):  # type: ignore[misc]
    """mink limit: certified viable next velocities of the constrained joints.

    Args:
        model: The ``mujoco.MjModel`` of mink's ``Configuration``.
        constraints: Constraints certified for ``integration="velocity"`` and ``dt`` (from
            :meth:`~viability.integrations.limit.StepLimit.from_files`, :meth:`from_model`, or
            ``robot_constraints(..., period=dt, integration="velocity")``), naming hinge or
            slide joints of ``model``.
        velocity: Velocity held at the start [rad/s], shape (nv,); default zero.

    ``indices`` (dof indices, mink's convention), ``projection_matrix``, ``step`` and the
    shared methods: :class:`~viability.integrations.limit.StepLimit`.
    """

    @staticmethod
    def _layout(constraints: RobotConstraints, model: Any) -> JointLayout:
        return mujoco_layout(constraints, model)

    @staticmethod
    def _positions(configuration: Any) -> NDArray[np.float64]:
        return np.asarray(configuration.data.qpos)

    @classmethod
    def from_model(cls, model: Any, velocities: Mapping[str, float],
                   accelerations: Mapping[str, float], *, dt: float,
                   sides: int = 4) -> ViabilityLimit:
        """Build from the model's ranges and per-joint limits, like mink's ``VelocityLimit``.

        Args:
            model: The ``mujoco.MjModel``; positions from ``jnt_range`` of limited joints (an
                unlimited hinge gets a velocity band).
            velocities: Joint name -> ``±`` velocity limit [rad/s] (or [m/s]).
            accelerations: Joint name -> ``±`` acceleration limit [rad/s²]; the same names.
            dt: mink's integration timestep [s].
            sides: Edges per bound ``h``.
        """
        if set(velocities) != set(accelerations):
            raise IntegrationError(f"velocities and accelerations must name the same joints, "
                                   f"got {sorted(velocities)} and {sorted(accelerations)}")
        available = mujoco_joint_names(model)
        specs = []
        for name in available:
            if name not in velocities:
                continue
            jid = available.index(name)
            kind = _KINDS.get(int(model.jnt_type[jid]))
            if kind is None:
                raise IntegrationError(f"joint {name!r} is not a hinge or slide joint")
            q_range = ((float(model.jnt_range[jid, 0]), float(model.jnt_range[jid, 1]))
                       if model.jnt_limited[jid] else None)
            specs.append(joint_spec(name, kind, q_range, float(velocities[name]),
                                    float(accelerations[name]), "MuJoCo model"))
        unknown = sorted(set(velocities) - set(available))
        if unknown:
            raise IntegrationError(f"MuJoCo model has no joint {', '.join(unknown)}; "
                                   f"available: {', '.join(available)}")
        return cls(model, constraints_from_specs("mujoco", specs, dt=dt, sides=sides))

    def compute_qp_inequalities(self, configuration: Any, dt: float) -> Constraint:
        r"""Rows :math:`G \Delta q \le h` on mink's tangent displacement ``Δq = v dt``.

        Args:
            configuration: mink's ``Configuration`` (its ``data.qpos``, shape (nq,)).
            dt: Integration timestep [s]; must be the certified one.

        Returns:
            ``Constraint(G, h)``, ``G`` (2 n, nv), ``h`` (2 n,).
        """
        G, h = self._rows(configuration, dt)
        return Constraint(G=G, h=h)
