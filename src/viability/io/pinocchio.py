"""The stacked rows in a pinocchio model's own ``q`` / ``v`` layout (the ``torque`` extra).

:class:`~viability.io.RobotConstraints` stacks ``x = (q_1…q_n, q̇_1…q̇_n)`` in document order
(URDF or MJCF). Pinocchio orders joints depth-first through the kinematic tree, its ``q`` has
``nq`` entries and its ``v`` has ``nv``: a continuous joint has two entries in ``q``
(``cos θ, sin θ``) and one in ``v``, a free-flyer seven and six, a mimic joint (``mimic=True``
when building) none. Handing pinocchio's ``q`` to the stacked rows would silently mix joints.
:func:`pinocchio_constraints` maps every row by joint *name* onto the model::

    A_q @ q + A_v @ v <= b        # q: shape (nq,), v: shape (nv,), pinocchio's own vectors

* a revolute or prismatic joint (``nq = nv = 1``): its position coefficient goes to column
  ``idx_q`` of ``A_q``, its velocity coefficient to column ``idx_v`` of ``A_v``;
* a continuous joint (``nq = 2``, ``nv = 1``): its set is the velocity band, whose rows have
  no position coefficient, so they go to ``A_v[:, idx_v]`` only and both of its ``q``
  columns (``cos``, ``sin``) stay zero — a position row would be meaningless on them;
* every joint the constraints do not name (free-flyer, locked, mimic, skipped, unselected)
  keeps zero columns: it is left free.

A name the model lacks is an error listing the names on both sides; nothing is guessed.
:func:`pinocchio_order` gives the constrained names in the model's order, for
``RobotConstraints.reorder`` (``viability robot --order pinocchio``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from viability.errors import DescriptionError
from viability.io.export import check_names
from viability.io.urdf import URDFModel

__all__ = ["TORQUE_EXTRA", "PinocchioConstraints", "build_model", "model_joint_names",
           "pinocchio_constraints", "pinocchio_order"]

#: The install line printed when pinocchio is missing.
TORQUE_EXTRA = "pip install 'viability[torque]'"


def _pinocchio(what: str) -> Any:
    try:
        import pinocchio
    except ImportError as e:
        raise DescriptionError(f"{what} needs pinocchio: {TORQUE_EXTRA}") from e
    return pinocchio


def build_model(model: URDFModel) -> Any:
    """A fixed-base ``pinocchio.Model`` from the URDF (or expanded xacro) text of ``model``.

    Raises:
        DescriptionError: The description is not a URDF, pinocchio is missing, or pinocchio
            rejects the text.
    """
    pin = _pinocchio(f"{model.source}: a pinocchio model")
    if model.format == "mjcf" or model.text is None:
        raise DescriptionError(f"{model.source}: a pinocchio model needs a URDF or xacro file, "
                               f"got {model.format}")
    try:
        return pin.buildModelFromXML(model.text)
    except (ValueError, RuntimeError) as e:
        raise DescriptionError(f"{model.source}: pinocchio cannot read it: {e}") from e


def model_joint_names(model: Any) -> tuple[str, ...]:
    """The joint names of a pinocchio model, ``universe`` left out, in model order."""
    return tuple(str(n) for n in list(model.names)[1:])


def pinocchio_order(names: Sequence[str], model: Any) -> tuple[str, ...]:
    """``names`` sorted by the joints' ``idx_v`` in ``model`` (unknown names: an error)."""
    check_names(names, model_joint_names(model), "pinocchio model")
    return tuple(sorted(names, key=lambda n: int(model.joints[model.getJointId(n)].idx_v)))


@dataclass(frozen=True, eq=False)
class PinocchioConstraints:
    """``A_q q + A_v v <= b`` on a pinocchio model's own ``q`` (nq,) and ``v`` (nv,).

    Attributes:
        A_q: Shape (m, nq); zero columns for continuous joints' ``cos``/``sin`` and for every
            joint without rows.
        A_v: Shape (m, nv).
        b: Shape (m,).
        names: Constrained joint names, in the order of the rows.
        rows: ``rows[i]`` is the slice of rows of ``names[i]``.
        idx_q: ``idx_q[i]``: the first ``q`` index of ``names[i]`` in the model.
        idx_v: ``idx_v[i]``: the ``v`` index of ``names[i]``.
        nq_joint: ``nq`` of each joint (2 for a continuous joint).
    """

    A_q: NDArray[np.float64]
    A_v: NDArray[np.float64]
    b: NDArray[np.float64]
    names: tuple[str, ...]
    rows: tuple[slice, ...]
    idx_q: tuple[int, ...]
    idx_v: tuple[int, ...]
    nq_joint: tuple[int, ...]

    def __post_init__(self) -> None:
        for name in ("A_q", "A_v", "b"):
            getattr(self, name).setflags(write=False)

    @property
    def A(self) -> NDArray[np.float64]:
        """``[A_q, A_v]``, shape (m, nq + nv), on ``x = (q, v)``."""
        return np.hstack([self.A_q, self.A_v])

    def margin(self, q: ArrayLike, v: ArrayLike) -> float:
        """``max(A_q q + A_v v - b)`` for pinocchio vectors ``q`` (nq,) and ``v`` (nv,)."""
        q_, v_ = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
        if q_.shape != (self.A_q.shape[1],) or v_.shape != (self.A_v.shape[1],):
            raise DescriptionError(f"q must have shape ({self.A_q.shape[1]},) and v shape "
                                   f"({self.A_v.shape[1]},), got {q_.shape} and {v_.shape}")
        return float(np.max(self.A_q @ q_ + self.A_v @ v_ - self.b))

    def contains(self, q: ArrayLike, v: ArrayLike, tol: float = 1e-9) -> bool:
        """Whether ``(q, v)`` satisfies every row."""
        return self.margin(q, v) <= tol


def _block(constraints: Any, i: int) -> NDArray[np.float64]:
    A = constraints.A
    r, n = constraints.rows[i], A.shape[1] // 2
    sub = A[r][:, [i, n + i]]
    return np.asarray(sub.toarray() if sp.issparse(sub) else sub, dtype=float)


def pinocchio_constraints(constraints: Any, model: Any) -> PinocchioConstraints:
    """Map stacked constraints onto a pinocchio model's ``q`` / ``v`` by joint name.

    Args:
        constraints: A :class:`~viability.io.RobotConstraints` or
            :class:`~viability.io.ExportedConstraints` (``names``, ``rows``, ``A`` (m, 2 n),
            ``b`` (m,)).
        model: A ``pinocchio.Model`` holding every constrained joint (any base, any order).

    Returns:
        The rows on ``(q, v)`` of ``model``; row order unchanged.

    Raises:
        DescriptionError: A name the model lacks (both sides listed), a joint that is not
            one-dimensional in ``v`` (free-flyer, spherical, mimic), or a continuous joint
            with a position row.
    """
    names = tuple(constraints.names)
    check_names(names, model_joint_names(model), "pinocchio model")
    b = np.array(constraints.b, dtype=float)
    A_q, A_v = np.zeros((b.size, model.nq)), np.zeros((b.size, model.nv))
    idx_q, idx_v, nqs = [], [], []
    for i, name in enumerate(names):
        joint = model.joints[model.getJointId(name)]
        block, r = _block(constraints, i), constraints.rows[i]
        if joint.nv != 1 or joint.nq not in (1, 2):
            raise DescriptionError(f"joint {name!r} has nq={joint.nq}, nv={joint.nv} in the "
                                   f"pinocchio model ({joint.shortname()}); only 1-dof joints "
                                   f"can carry rows")
        if joint.nq == 2 and np.any(block[:, 0] != 0.0):
            raise DescriptionError(f"joint {name!r} is continuous in the pinocchio model (q "
                                   f"holds cos, sin) but its rows act on its position")
        if joint.nq == 1:
            A_q[r, joint.idx_q] = block[:, 0]
        A_v[r, joint.idx_v] = block[:, 1]
        idx_q.append(int(joint.idx_q))
        idx_v.append(int(joint.idx_v))
        nqs.append(int(joint.nq))
    return PinocchioConstraints(A_q=A_q, A_v=A_v, b=b, names=names,
                                rows=tuple(constraints.rows), idx_q=tuple(idx_q),
                                idx_v=tuple(idx_v), nq_joint=tuple(nqs))
