r"""Certified joint limits inside other IK stacks: pink (pinocchio) and mink (MuJoCo).

Which integration scheme each stack uses, and so which sets to certify
(:mod:`viability.certify.scheme`; ``integration=`` everywhere a period appears, ``viability
robot|polygon|verify --integration``):

=========================================  ===============  ================================
stack                                      step variable    ``integration=``
=========================================  ===============  ================================
MPC of the paper (Eq. 34), TSID,           acceleration     ``"acceleration"``:
acceleration-level QP-IK                   ``u``            ``q⁺ = q + T q̇ + T²/2 u``, the
(:class:`~viability.certify.StepBounds`                     position checked *between*
``.acceleration_box``)                                      samples too
pink (``pink.solve_ik``), mink             displacement     ``"velocity"``: ``v⁺ = q̇ + T u``,
(``mink.solve_ik``), any velocity-level    ``Δq = v⁺ dt``   ``q⁺ = q + T v⁺`` (semi-implicit
QP-IK (``StepBounds.velocity_box``)                         Euler; affine between samples)
=========================================  ===============  ================================

* :mod:`viability.integrations.pink` — ``ViabilityLimit``, a ``pink.limits.Limit``
  (``pip install 'viability[pink]'``);
* :mod:`viability.integrations.mink` — ``ViabilityLimit``, a ``mink.Limit``
  (``pip install 'viability[mink]'``);
* :mod:`viability.integrations.step` — :class:`VelocityStep`, the stack-independent logic both
  wrap: the held velocity, the rows on ``Δq``, the braking of a joint outside its set;
* :mod:`viability.integrations.limit` — :class:`StepLimit`, what both limits share
  (``from_files``, ``set_last_integration``, ``reset``, ``velocity_box``, ``project``);
* :mod:`viability.integrations.layout` — :class:`JointLayout`: each constrained joint's index
  in a stack's ``q`` and ``v``, by name (pinocchio ``idx_q``/``idx_v``, MuJoCo
  ``jnt_qposadr``/``jnt_dofadr``);
* :mod:`viability.integrations.constraints` — velocity-scheme constraints from files or from
  a model's own limits;
* :mod:`viability.integrations.gym` — gymnasium action wrappers (one environment or a vector
  of them) that clip a policy's actions to the certified boxes
  (``pip install 'viability[gym]'``).

Importing this package imports neither pink, mink nor gymnasium; each stack's module does.
"""

from viability.integrations.constraints import (
    constraints_from_specs,
    joint_spec,
    velocity_constraints,
)
from viability.integrations.errors import IntegrationError, MissingExtraError, StaleVelocityError
from viability.integrations.layout import JointLayout, mujoco_layout, pinocchio_layout
from viability.integrations.limit import StepLimit
from viability.integrations.step import VelocityStep, step_limits

__all__ = [
    "IntegrationError",
    "JointLayout",
    "MissingExtraError",
    "StaleVelocityError",
    "StepLimit",
    "VelocityStep",
    "constraints_from_specs",
    "joint_spec",
    "mujoco_layout",
    "pinocchio_layout",
    "step_limits",
    "velocity_constraints",
]
