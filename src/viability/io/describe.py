"""Merge a robot description, a ``joint_limits.yaml``, a selection and defaults, per joint.

:func:`describe_robot` reads the description (URDF, xacro or MJCF), applies the YAML's
overrides and the selection (``joints=``, ``exclude=``) *before* it judges any joint, then
decides for every movable joint one of three things:

* **constrained**: it has a position range (or is continuous, or the YAML says
  ``has_position_limits: false``), a velocity limit > 0 and an acceleration limit;
* **skipped, with the reason** (kept in :attr:`RobotDescription.skipped`, printed by the
  CLI, written in the JSON's ``skipped``): a joint that cannot be constrained from what the
  files say — a passive joint (no ``<limit>``, or an MJCF joint no actuator drives), a
  revolute or prismatic joint without a range, ``velocity="0"`` or none. A robot is never
  refused for such joints: if all its movable joints are skipped, the description has no
  joint (and the constraints no row), the reasons say why; only a file with no movable
  joint at all is an error;
* **a problem**: a joint that lacks an *acceleration* limit (no description format carries
  one), a joint named exactly in ``joints=`` that would be skipped, any skip when
  ``strict=True``, or a bad value. All problems are reported together, in one
  :class:`JointProblems` error, one line per kind, each naming the file and the fix.

Where each limit comes from, first match wins: position — YAML, description; velocity — YAML,
description (> 0), ``default_velocity``; acceleration — YAML, torque limits
(``accel_from_torque``, :mod:`viability.io.torque`), ``default_acceleration``.

Per-joint defaults are ``PATTERN=VALUE`` pairs (:func:`parse_defaults`): the first pattern
(an exact name or an :mod:`fnmatch` glob) that matches a joint gives its value, so put
specific patterns first (``panda_finger*=1 *=10``); a bare number means ``*=VALUE``.
"""

from __future__ import annotations

import fnmatch
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from viability.errors import DescriptionError
from viability.io.moveit import LimitOverride, read_joint_limits_yaml
from viability.io.urdf import URDFJoint, URDFModel, read_urdf
from viability.limits import FIELDS, JointLimits, RobotLimits

__all__ = [
    "Defaults",
    "JointProblems",
    "JointSpec",
    "RobotDescription",
    "describe_robot",
    "parse_defaults",
    "read_description",
]

#: Per-joint defaults: a number for every joint, ``{pattern: value}`` or ``(pattern, value)``
#: pairs, or strings ``"PATTERN=VALUE"`` / ``"VALUE"``; None for no default.
Defaults = float | Mapping[str, float] | Sequence[tuple[str, float] | str] | None

_NO_VELOCITY = "has no velocity limit"
_VELOCITY_FIX = ("fix: give max_velocity in a joint_limits.yaml, or a default "
                 "(--default-velocity V or PATTERN=V; default_velocity=)")
_ACCEL_FIX = ("fix: give max_acceleration in a joint_limits.yaml, or a default "
              "(--default-acceleration A or PATTERN=A; default_acceleration=), or derive them "
              "from torque limits (--accel-from-torque)")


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


# ---------------------------------------------------------------------------------------------
# Patterns and defaults.


def _number(what: str, raw: Any) -> float:
    try:
        val = float(raw)
    except (TypeError, ValueError):
        val = math.nan
    if isinstance(raw, bool) or not math.isfinite(val) or val <= 0:
        raise DescriptionError(f"{what} must be a finite number > 0, got {raw!r}")
    return val


def _pair(what: str, item: tuple[str, float] | str) -> tuple[str, float]:
    if isinstance(item, str):
        pattern, sep, raw = item.rpartition("=")
        label = f"{what} for {pattern.strip()!r}" if sep else what
        return (pattern.strip() if sep else "*"), _number(label, raw.strip())
    name, val = item
    return str(name), _number(f"{what} for {name!r}", val)


def parse_defaults(what: str, value: Defaults) -> tuple[tuple[str, float], ...]:
    """Normalise per-joint defaults to ``(pattern, value)`` pairs, in order.

    Args:
        what: Parameter name for error messages (``"default_acceleration"``).
        value: See :data:`Defaults`; strings may hold several comma-separated items.

    Returns:
        ``(pattern, value)`` pairs; the first that matches a joint applies.

    Examples:
        >>> parse_defaults("default_acceleration", ["panda_finger*=1", "10"])
        (('panda_finger*', 1.0), ('*', 10.0))
    """
    if value is None:
        return ()
    if isinstance(value, bool):
        raise DescriptionError(f"{what} must be a finite number > 0, got {value!r}")
    if isinstance(value, int | float):
        return (("*", _number(what, value)),)
    if isinstance(value, str):
        value = [value]
    if isinstance(value, Mapping):
        items: Iterable[tuple[str, float] | str] = list(value.items())
    else:
        items = [p for v in value for p in (v.split(",") if isinstance(v, str) else [v])]
    return tuple(_pair(what, item) for item in items if item != "")


def _lookup(pairs: Sequence[tuple[str, float]], name: str) -> tuple[float, str] | None:
    for pattern, val in pairs:
        if fnmatch.fnmatchcase(name, pattern):
            return val, "default" if pattern == "*" else f"default {pattern}"
    return None


def match_names(patterns: Sequence[str], names: Sequence[str], what: str,
                source: str) -> list[str]:
    """The names matched by exact names or :mod:`fnmatch` globs, in the order of ``names``.

    Raises:
        DescriptionError: A pattern matches no name (the message lists every name).
    """
    missing = [p for p in patterns if not any(fnmatch.fnmatchcase(n, p) for n in names)]
    if missing:
        raise DescriptionError(f"{source}: {what} {', '.join(map(repr, missing))} match no "
                               f"joint; the joints are {', '.join(names) or '(none)'}")
    return [n for n in names if any(fnmatch.fnmatchcase(n, p) for p in patterns)]


# ---------------------------------------------------------------------------------------------
# One joint: position and velocity (or why it cannot be constrained).


@dataclass(frozen=True)
class _Kinematic:
    """Position and velocity limits of a joint that can be constrained, before acceleration."""

    joint: URDFJoint
    q_min: float | None
    q_max: float | None
    v_max: float
    v_min: float
    where: dict[str, str]
    effort: float | None


def _attr(val: float | None) -> str:
    return "absent" if val is None else f'"{val:g}"'


def _position(j: URDFJoint, o: LimitOverride, src: str,
              ysrc: str) -> tuple[float | None, float | None, str] | str:
    """``(q_min, q_max, origin)``, or why the joint has no range."""
    if o.position_limits_off or not j.bounded:
        if not j.bounded and (o.q_min is not None or o.q_max is not None):
            return (f"is continuous in {src}, so min_position/max_position of {ysrc} cannot "
                    f"apply (declare it revolute to bound it)")
        return None, None, ysrc if o.position_limits_off else src
    lower = o.q_min if o.q_min is not None else j.lower
    upper = o.q_max if o.q_max is not None else j.upper
    if not j.has_limit and (lower is None or upper is None):
        return (f"is {j.type} without <limit> and not continuous: no position range (a passive "
                f"joint?)")
    lo, hi = lower or 0.0, upper or 0.0
    if not lo < hi:
        return (f"has no position range: lower={_attr(lower)}, upper={_attr(upper)} (a "
                f"{j.type} joint needs lower < upper; give min_position/max_position in a "
                f"joint_limits.yaml)")
    yaml_pos = o.q_min is not None or o.q_max is not None
    return lo, hi, ysrc if yaml_pos else src


def _velocity(j: URDFJoint, o: LimitOverride, src: str, ysrc: str,
              defaults: Sequence[tuple[str, float]]) -> tuple[float, float, str] | str:
    """``(v_min, v_max, origin)``, or why the joint has no velocity limit."""
    if o.v_max is not None and o.v_min is not None:
        return o.v_min, o.v_max, ysrc
    if j.velocity is not None and j.velocity > 0:
        return -j.velocity, j.velocity, src
    found = _lookup(defaults, j.name)
    if found is not None:
        return -found[0], found[0], found[1]
    fix = "give max_velocity in a joint_limits.yaml or --default-velocity"
    if not j.has_limit:
        return f"has no <limit> element, so no velocity limit (a passive joint?); {fix}"
    if j.velocity is None:
        return f"{_NO_VELOCITY}; {fix}"
    return f'has velocity="{j.velocity:g}": it may not move; {fix}'


def _kinematic(j: URDFJoint, o: LimitOverride, src: str, ysrc: str,
               default_v: Sequence[tuple[str, float]]) -> _Kinematic | str:
    pos = _position(j, o, src, ysrc)
    if isinstance(pos, str):
        return pos
    vel = _velocity(j, o, src, ysrc, default_v)
    if isinstance(vel, str):
        return vel
    where = {"position": pos[2], "velocity": vel[2]}
    effort = o.effort if o.effort is not None else j.effort
    return _Kinematic(j, pos[0], pos[1], vel[1], vel[0], where,
                      effort if effort is not None and effort > 0 else None)


def _spec(k: _Kinematic, a: tuple[float, float, str]) -> JointSpec:
    where = {**k.where, "acceleration": a[2]}
    keys = ("position", "velocity", "acceleration") if k.q_min is not None else ("velocity",
                                                                                 "acceleration")
    return JointSpec(name=k.joint.name, type=k.joint.type, q_min=k.q_min, q_max=k.q_max,
                     v_min=k.v_min, v_max=k.v_max, a_min=a[0], a_max=a[1],
                     sources=tuple((q, where[q]) for q in keys), effort=k.effort)


# ---------------------------------------------------------------------------------------------
# The whole robot.


def read_description(path: str | Path | URDFModel, xacro_args: Mapping[str, str] | None = None,
                     packages: Mapping[str, str | Path] | None = None) -> URDFModel:
    """Read a URDF, xacro or MJCF file (an MJCF's root is ``<mujoco>``).

    Args:
        path: The file, or an already parsed model (returned as is).
        xacro_args: xacro arguments (``name:=value``), for a xacro file.
        packages: ROS package name -> folder, for a xacro file's ``$(find pkg)``.

    Returns:
        The movable joints as written, and the skipped ones.
    """
    if isinstance(path, URDFModel):
        return path
    p = Path(path)
    if p.suffix.lower() == ".xml" or p.name.endswith(".mjcf"):
        from viability.io.mjcf import read_mjcf

        return read_mjcf(p)
    return read_urdf(p, xacro_args, packages)


def _overrides(limits: str | Path | Mapping[str, LimitOverride] | None,
               ) -> tuple[str | None, Mapping[str, LimitOverride]]:
    if isinstance(limits, str | Path):
        return str(limits), read_joint_limits_yaml(limits)
    if limits is not None:
        return "joint limits", limits
    return None, {}


def _selection(model: URDFModel, joints: Sequence[str] | None, exclude: Sequence[str] | None,
               skipped: dict[str, str]) -> tuple[list[URDFJoint], set[str]]:
    names = list(model.names)
    chosen = set(names if joints is None else
                 match_names(joints, names, "joints=", model.source))
    dropped = set(match_names(exclude, names, "exclude=", model.source) if exclude else ())
    for n in names:
        if n not in chosen:
            skipped[n] = "not selected (joints=)"
        elif n in dropped:
            skipped[n] = "excluded (exclude=)"
    explicit = {p for p in joints or () if p in names}
    return [j for j in model.joints if j.name in chosen and j.name not in dropped], explicit


def _problem_message(src: str, ysrc: str | None, kinds: dict[str, list[str]]) -> str:
    lines = []
    for kind, fmt, fix in (("velocity", "MJCF", _VELOCITY_FIX), ("acceleration", "a URDF",
                                                                   _ACCEL_FIX)):
        names = kinds.pop(kind, [])
        if names:
            where = (f"{ysrc} gives no max_{kind}" if ysrc else
                     f"{fmt} has none and no joint_limits.yaml was given")
            count = f"{len(names)} joint{'s' if len(names) > 1 else ''}"
            lines.append(f"{src}: {count} without {'a' if kind == 'velocity' else 'an'} "
                         f"{kind} limit ({where}): {', '.join(map(repr, names))}; {fix}")
    lines += [line for msgs in kinds.values() for line in msgs]
    return "\n".join(lines)


def describe_robot(urdf: str | Path | URDFModel,
                   limits: str | Path | Mapping[str, LimitOverride] | None = None,
                   default_acceleration: Defaults = None, *,
                   default_velocity: Defaults = None, joints: Sequence[str] | None = None,
                   exclude: Sequence[str] | None = None, strict: bool = False,
                   accel_from_torque: bool = False,
                   xacro_args: Mapping[str, str] | None = None,
                   packages: Mapping[str, str | Path] | None = None,
                   torque_options: Mapping[str, Any] | None = None) -> RobotDescription:
    """Merge a description's limits with a ``joint_limits.yaml``, a selection and defaults.

    Args:
        urdf: URDF, xacro or MJCF file, or a parsed :class:`~viability.io.URDFModel`.
        limits: ``joint_limits.yaml`` path, or overrides from
            :func:`~viability.io.parse_joint_limits_yaml`, or None.
        default_acceleration: ``±`` this [rad/s²] for joints without an acceleration limit,
            per joint pattern (:func:`parse_defaults`); None makes such a joint a problem.
        default_velocity: ``±`` this [rad/s] for joints whose description and YAML give no
            velocity limit > 0 (:func:`parse_defaults`).
        joints: Names or globs of the joints to constrain (default: every movable joint);
            a joint named exactly here that cannot be constrained is a problem, not a skip.
        exclude: Names or globs of joints not to constrain.
        strict: Make every joint that would be skipped for a missing limit a problem.
        accel_from_torque: Derive accelerations from effort limits and inertias
            (:func:`~viability.io.torque.torque_accelerations`; URDF or xacro only) for the
            joints the YAML gives none.
        xacro_args: xacro arguments, for a xacro file.
        packages: ROS package name -> folder, for a xacro file's ``$(find pkg)``.
        torque_options: Keyword arguments of :func:`~viability.io.torque.torque_accelerations`
            (``samples``, ``margin``, ``seed``).

    Returns:
        The merged description (joints in document order).

    Raises:
        JointProblems: Every joint without an acceleration limit, every explicitly selected
            or (``strict``) skipped joint, every YAML entry naming a joint the description
            lacks — all at once.
        DescriptionError: Unreadable or malformed files, a pattern matching no joint, no
            joint left to constrain.
    """
    model = read_description(urdf, xacro_args, packages)
    src = model.source
    default_a = parse_defaults("default_acceleration", default_acceleration)
    default_v = parse_defaults("default_velocity", default_velocity)
    yaml_src, overrides = _overrides(limits)
    ysrc = str(yaml_src)
    kinds: dict[str, list[str]] = {}
    problems: list[tuple[str, str]] = []

    def problem(kind: str, joint: str, msg: str) -> None:
        kinds.setdefault(kind, []).append(msg)
        problems.append((joint, msg))

    for name in overrides:
        if not model.has_joint(name):
            problem("yaml", name, f"{yaml_src}: joint {name!r} is not in {src}; its joints are "
                                  f"{', '.join(model.names)}")
    skipped = dict(model.skipped)
    selected, explicit = _selection(model, joints, exclude, skipped)
    kin: list[_Kinematic] = []
    for j in selected:
        k = _kinematic(j, overrides.get(j.name) or LimitOverride(j.name), src, ysrc, default_v)
        if isinstance(k, _Kinematic):
            kin.append(k)
        elif model.format == "mjcf" and k.startswith(_NO_VELOCITY):
            problem("velocity", j.name, j.name)
        elif strict or j.name in explicit:
            problem("skip", j.name, f"{src}: joint {j.name!r} {k}")
        else:
            skipped[j.name] = k
    accel, torque = _accelerations(kin, overrides, default_a, ysrc, model, accel_from_torque,
                                   torque_options, problem)
    if problems:
        raise JointProblems(_problem_message(src, yaml_src, kinds), problems)
    if not model.joints:
        why = "; ".join(f"{n}: {r}" for n, r in skipped.items()) or "it declares no joint"
        raise DescriptionError(f"{src}: no revolute, prismatic or continuous joint to "
                               f"constrain ({why})")
    specs = tuple(_spec(k, accel[k.joint.name]) for k in kin)
    return RobotDescription(name=model.name, joints=specs, skipped=skipped, urdf=src,
                            limits_file=yaml_src, model=model, torque=torque)


def _accelerations(kin: Sequence[_Kinematic], overrides: Mapping[str, LimitOverride],
                   defaults: Sequence[tuple[str, float]], ysrc: str, model: URDFModel,
                   from_torque: bool, options: Mapping[str, Any] | None,
                   problem: Any) -> tuple[dict[str, tuple[float, float, str]], Any]:
    """Acceleration limits per joint name: YAML, then torque, then defaults."""
    out: dict[str, tuple[float, float, str]] = {}
    for k in kin:
        o = overrides.get(k.joint.name)
        if o is not None and o.a_max is not None and o.a_min is not None:
            out[k.joint.name] = (o.a_min, o.a_max, ysrc)
    torque = None
    if from_torque and kin:
        from viability.io.torque import torque_accelerations

        fixed = {n: max(-a[0], a[1]) for n, a in out.items()}
        torque = torque_accelerations(model, [k.joint.name for k in kin],
                                      [(k.q_min, k.q_max) for k in kin],
                                      [max(-k.v_min, k.v_max) for k in kin],
                                      [k.effort for k in kin], fixed, **dict(options or {}))
        for name, a in zip(torque.names, torque.a_max, strict=True):
            out.setdefault(name, (-float(a), float(a), "torque"))
    for k in kin:
        found = _lookup(defaults, k.joint.name)
        if k.joint.name not in out and found is not None:
            out[k.joint.name] = (-found[0], found[0], found[1])
        elif k.joint.name not in out:
            problem("acceleration", k.joint.name, k.joint.name)
    return out, torque
