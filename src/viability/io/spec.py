"""The result of :func:`~viability.io.describe_robot`: merged joints, and the problems error."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from viability.errors import DescriptionError
from viability.io.urdf import URDFModel
from viability.limits import FIELDS, JointLimits, RobotLimits

__all__ = ["JointProblems", "JointSpec", "RobotDescription"]


class JointProblems(DescriptionError):
    """Every joint that could not be constrained as asked, reported at once.

    Attributes:
        problems: ``(joint, message)`` pairs, in document order.
    """

    def __init__(self, message: str, problems: Sequence[tuple[str, str]]) -> None:
        super().__init__(message)
        self.problems = tuple(problems)


@dataclass(frozen=True)
class JointSpec:
    """The limits of one joint after merging the description, YAML and defaults.

    Attributes:
        name: Joint name.
        type: ``"revolute"``, ``"prismatic"`` or ``"continuous"``.
        q_min: Lower position limit [rad] or [m]; None for an unbounded joint.
        q_max: Upper position limit [rad] or [m]; None for an unbounded joint.
        v_min: Lower velocity limit [rad/s], < 0.
        v_max: Upper velocity limit [rad/s], > 0.
        a_min: Lower acceleration limit [rad/s²], < 0.
        a_max: Upper acceleration limit [rad/s²], > 0.
        sources: ``(quantity, origin)`` pairs: where the position, velocity and acceleration
            came from (a file path, ``"default"``, ``"default PATTERN"`` or ``"torque"``).
        effort: Effort limit [N m] or [N] (YAML ``max_effort``, else the description's), or
            None.
        deceleration: ros2_control's deceleration limit ``d`` [rad/s²] (``|q̈| <= d`` while
            slowing down), or None. When given, ``a_min``/``a_max`` are already
            ``max(a_min, -d)``/``min(a_max, d)``, which the sets use both ways.
        a_given: The acceleration limits as given (speeding up) [rad/s²], when the
            deceleration limit tightened ``a_min``/``a_max``; else None.
        jerk: ``(j_min, j_max)`` [rad/s³] as given (YAML ``max_jerk`` or URDF
            ``<limit jerk>``), or None; used by the trajectory check, not by the sets.
        hard: The hard position range ``(q_min, q_max)`` when ``q_min``/``q_max`` are the soft
            range inside it; else None.
        ignored: Keys and attributes read for the joint that its set does not use.
        notes: How a limit was used, in words (the deceleration and soft-range choices).
    """

    name: str
    type: str
    q_min: float | None
    q_max: float | None
    v_min: float
    v_max: float
    a_min: float
    a_max: float
    sources: tuple[tuple[str, str], ...] = ()
    effort: float | None = None
    deceleration: float | None = None
    a_given: tuple[float, float] | None = None
    jerk: tuple[float, float] | None = None
    hard: tuple[float, float] | None = None
    ignored: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()

    @property
    def acceleration(self) -> tuple[float, float]:
        """``(a_min, a_max)`` while speeding up [rad/s²]: as given, before any deceleration."""
        return self.a_given if self.a_given is not None else (self.a_min, self.a_max)

    @property
    def bounded(self) -> bool:
        """Whether the joint has position limits."""
        return self.q_min is not None and self.q_max is not None

    def limits(self) -> JointLimits:
        """The limits as :class:`~viability.limits.JointLimits` (bounded joints only)."""
        if self.q_min is None or self.q_max is None:
            raise DescriptionError(f"joint {self.name!r} is continuous: it has no position "
                                   f"limits to put in a JointLimits")
        return JointLimits(q_min=self.q_min, q_max=self.q_max, v_min=self.v_min,
                           v_max=self.v_max, a_min=self.a_min, a_max=self.a_max, name=self.name)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready limits in :data:`~viability.limits.FIELDS` order (None for no limit)."""
        out: dict[str, Any] = {f: getattr(self, f) for f in FIELDS}
        out.update(name=self.name, effort=self.effort)
        if self.deceleration is not None:
            out["deceleration"] = self.deceleration
        if self.jerk is not None:
            out["j_min"], out["j_max"] = self.jerk
        if self.hard is not None:
            out["hard_q_min"], out["hard_q_max"] = self.hard
        return out


@dataclass(frozen=True)
class RobotDescription:
    """The constrained joints of a robot with merged limits.

    Attributes:
        name: Robot name from the description.
        joints: Per-joint limits, in document order (or as reordered).
        skipped: Joint name -> reason, for every joint that gets no constraints.
        urdf: Description path (or ``"<string>"``).
        limits_file: ``joint_limits.yaml`` path, or None.
        model: The parsed description (for pinocchio or torque limits), or None.
        torque: The torque-limit derivation (:class:`~viability.io.torque.TorqueBound`) when
            accelerations came from it, else None.
    """

    name: str
    joints: tuple[JointSpec, ...]
    skipped: dict[str, str] = field(default_factory=dict)
    urdf: str = ""
    limits_file: str | None = None
    model: URDFModel | None = field(default=None, compare=False, repr=False)
    torque: Any = field(default=None, compare=False, repr=False)

    @property
    def names(self) -> tuple[str, ...]:
        """Joint names in stacked order."""
        return tuple(j.name for j in self.joints)

    def robot_limits(self) -> RobotLimits:
        """All joints as :class:`~viability.limits.RobotLimits` (none may be continuous)."""
        return RobotLimits.from_joints([j.limits() for j in self.joints])
