"""Where each constrained joint sits in a stack's own configuration and tangent vectors.

:class:`~viability.io.RobotConstraints` stack the joints as ``x = (q_1…q_n, q̇_1…q̇_n)`` in
document order; pink (pinocchio) and mink (MuJoCo) index their configuration ``q`` (``nq``)
and tangent vector ``v`` / step ``Δq`` (``nv``) their own way. A :class:`JointLayout` records,
by joint *name*, the index of each constrained joint in both:

* :func:`pinocchio_layout` — pinocchio's ``idx_q`` / ``idx_v``, from
  :func:`~viability.io.pinocchio.pinocchio_constraints` (depth-first model order, continuous
  joints with ``q = (cos θ, sin θ)``: no position index, their velocity band needs none;
  mimic, locked and free-flyer joints carry no rows);
* :func:`mujoco_layout` — MuJoCo's ``jnt_qposadr`` / ``jnt_dofadr`` (hinge and slide joints;
  an unlimited hinge is a continuous joint whose ``qpos`` is the angle; joints tied by an
  ``<equality>`` are skipped by :mod:`viability.io.mjcf` and carry no rows).

Nothing is guessed: a name the model lacks, or a joint that is not one-dimensional, is an
:class:`~viability.integrations.errors.IntegrationError` listing the names on both sides.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from viability._validate import check_reals
from viability.errors import DescriptionError
from viability.integrations.errors import IntegrationError
from viability.io import RobotConstraints
from viability.io.export import check_names
from viability.io.pinocchio import pinocchio_constraints

__all__ = ["JointLayout", "check_velocity", "mujoco_joint_names", "mujoco_layout",
           "pinocchio_layout"]

#: MuJoCo ``mjtJoint`` values: free, ball, slide, hinge.
_MJ_TYPES = {0: "free", 1: "ball", 2: "slide", 3: "hinge"}


@dataclass(frozen=True)
class JointLayout:
    """Indices of ``n`` constrained joints in a stack's ``q`` (nq,) and ``v`` (nv,).

    Attributes:
        names: Joint names, in the order of the constraints' joints, shape (n,).
        q_index: Index of each joint's position in ``q``, shape (n,); ``-1`` for a joint whose
            rows do not use it (a continuous joint: its set is a velocity band).
        v_index: Index of each joint's velocity in ``v`` (and of its step in ``Δq = v dt``),
            shape (n,), all distinct.
        nq: Size of the stack's configuration vector.
        nv: Size of its tangent vector.
    """

    names: tuple[str, ...]
    q_index: NDArray[np.intp]
    v_index: NDArray[np.intp]
    nq: int
    nv: int

    def __post_init__(self) -> None:
        qi = np.array(self.q_index, dtype=np.intp).reshape(-1)
        vi = np.array(self.v_index, dtype=np.intp).reshape(-1)
        n = len(self.names)
        if qi.shape != (n,) or vi.shape != (n,):
            raise IntegrationError(f"q_index and v_index must have shape ({n},) (one per "
                                   f"name), got {qi.shape} and {vi.shape}")
        if np.any((qi < -1) | (qi >= self.nq)) or np.any((vi < 0) | (vi >= self.nv)):
            raise IntegrationError(f"indices must lie in q (nq={self.nq}) and v "
                                   f"(nv={self.nv}), got q_index={qi.tolist()}, "
                                   f"v_index={vi.tolist()}")
        if len(set(vi.tolist())) != n:
            raise IntegrationError(f"v_index must be distinct, got {vi.tolist()}")
        for name, arr in (("q_index", qi), ("v_index", vi)):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @property
    def n(self) -> int:
        """Number of constrained joints."""
        return len(self.names)


def _names(constraints: Any) -> tuple[str, ...]:
    if not isinstance(constraints, RobotConstraints):
        raise IntegrationError(f"constraints must be a RobotConstraints (robot_constraints(), "
                               f"or the limit's from_files), got {type(constraints).__name__}")
    if constraints.n == 0:
        why = "; ".join(f"{k}: {v}" for k, v in constraints.description.skipped.items())
        raise IntegrationError(f"constraints hold no joint (every movable joint was skipped"
                               f"{': ' + why if why else ''})")
    return constraints.names


def pinocchio_layout(constraints: RobotConstraints, model: Any) -> JointLayout:
    """The layout of ``constraints``' joints in a ``pinocchio.Model`` (pink's vectors).

    Args:
        constraints: Certified constraints naming joints of ``model``.
        model: The pinocchio model pink's ``Configuration`` holds (any base, any order).

    Returns:
        ``q_index`` from ``idx_q`` (``-1`` for a continuous joint), ``v_index`` from ``idx_v``.

    Raises:
        IntegrationError: A name the model lacks (both sides listed), a joint that is not
            one-dimensional in ``v``, or a continuous joint with a position row.
    """
    names = _names(constraints)
    try:
        pc = pinocchio_constraints(constraints, model)
    except DescriptionError as e:
        raise IntegrationError(str(e)) from e
    q_index = [q if nq == 1 else -1 for q, nq in zip(pc.idx_q, pc.nq_joint, strict=True)]
    return JointLayout(names=names, q_index=np.array(q_index, dtype=np.intp),
                       v_index=np.array(pc.idx_v, dtype=np.intp), nq=int(model.nq),
                       nv=int(model.nv))


def mujoco_joint_names(model: Any) -> tuple[str, ...]:
    """The joint names of a ``mujoco.MjModel``, in joint-id order."""
    return tuple(str(model.joint(i).name) for i in range(int(model.njnt)))


def mujoco_layout(constraints: RobotConstraints, model: Any) -> JointLayout:
    """The layout of ``constraints``' joints in a ``mujoco.MjModel`` (mink's vectors).

    Args:
        constraints: Certified constraints naming hinge or slide joints of ``model``.
        model: The MuJoCo model mink's ``Configuration`` holds.

    Returns:
        ``q_index`` from ``jnt_qposadr``, ``v_index`` from ``jnt_dofadr``.

    Raises:
        IntegrationError: A name the model lacks (both sides listed), or a ball or free
            joint.
    """
    names = _names(constraints)
    available = mujoco_joint_names(model)
    try:
        ids = check_names(names, available, "MuJoCo model")
    except DescriptionError as e:
        raise IntegrationError(str(e)) from e
    for name, jid in zip(names, ids, strict=True):
        kind = _MJ_TYPES.get(int(model.jnt_type[jid]), "unknown")
        if kind not in ("hinge", "slide"):
            raise IntegrationError(f"joint {name!r} is a {kind} joint in the MuJoCo model; "
                                   f"only hinge and slide joints can carry rows")
    return JointLayout(names=names, q_index=np.asarray(model.jnt_qposadr[ids], dtype=np.intp),
                       v_index=np.asarray(model.jnt_dofadr[ids], dtype=np.intp),
                       nq=int(model.nq), nv=int(model.nv))


def check_velocity(velocity: Any, nv: int, what: str = "velocity", *,
                   finite: bool = True) -> NDArray[np.float64]:
    """``velocity`` as a float array of shape (nv,), else an IntegrationError.

    With ``finite`` (the default) its entries must be finite too; without, NaN and ±inf pass
    (a failed solve, for :meth:`~viability.integrations.step.VelocityStep.project`).
    """
    arr = np.array(check_reals(what, velocity, f"an array of numbers of shape ({nv},)",
                               IntegrationError))
    if arr.shape != (nv,) or (finite and not np.isfinite(arr).all()):
        raise IntegrationError(f"{what} must be a finite array of shape ({nv},) (the "
                               f"tangent velocity), got shape {arr.shape}"
                               + ("" if arr.shape != (nv,) else " with non-finite entries"))
    return arr
