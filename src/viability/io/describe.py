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
description (> 0), ``default_velocity``; acceleration — YAML, description (ros2_control's
``<limit acceleration>``), torque limits (``accel_from_torque``, :mod:`viability.io.torque`),
``default_acceleration``; a deceleration limit tightens the acceleration limits (see
:mod:`viability.io.merge`, which also gives the ROS 2 details and the soft range).

Per-joint defaults are ``PATTERN=VALUE`` pairs (:func:`parse_defaults`): the first pattern
(an exact name or an :mod:`fnmatch` glob) that matches a joint gives its value, so put
specific patterns first (``panda_finger*=1 *=10``); a bare number means ``*=VALUE``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from viability.errors import DescriptionError
from viability.io.defaults import Defaults, match_names, parse_defaults
from viability.io.merge import (
    NO_VELOCITY,
    POSITION_LIMITS,
    Kinematic,
    accelerations,
    joint_spec,
    kinematic,
)
from viability.io.moveit import LimitOverride, read_joint_limits_yaml
from viability.io.spec import JointProblems, JointSpec, RobotDescription
from viability.io.urdf import URDFJoint, URDFModel, read_urdf

__all__ = [
    "Defaults",
    "JointProblems",
    "JointSpec",
    "RobotDescription",
    "describe_robot",
    "parse_defaults",
    "read_description",
]

_VELOCITY_FIX = ("fix: give max_velocity in a joint_limits.yaml, or a default "
                 "(--default-velocity V or PATTERN=V; default_velocity=)")
_ACCEL_FIX = ("fix: give max_acceleration in a joint_limits.yaml, or a default "
              "(--default-acceleration A or PATTERN=A; default_acceleration=), or derive them "
              "from torque limits (--accel-from-torque)")


class _Problems:
    """Problems as they are found: messages by kind (for the error's text) and per joint."""

    def __init__(self) -> None:
        self.kinds: dict[str, list[str]] = {}
        self.items: list[tuple[str, str]] = []

    def __call__(self, kind: str, joint: str, msg: str) -> None:
        self.kinds.setdefault(kind, []).append(msg)
        self.items.append((joint, msg))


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
                   torque_options: Mapping[str, Any] | None = None,
                   position_limits: str = "hard") -> RobotDescription:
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
        position_limits: ``"hard"`` (the position limits) or ``"soft"``: the soft range
            (YAML ``soft_lower_limit``/``soft_upper_limit``, else the URDF's
            ``<safety_controller>``) clipped inside the hard range, for joints that have one.

    Returns:
        The merged description (joints in document order).

    Raises:
        JointProblems: Every joint without an acceleration limit, every explicitly selected
            or (``strict``) skipped joint, every YAML entry naming a joint the description
            lacks — all at once.
        DescriptionError: Unreadable or malformed files, a pattern matching no joint, no
            joint left to constrain.
    """
    if position_limits not in POSITION_LIMITS:
        raise DescriptionError(f"position_limits must be one of {', '.join(POSITION_LIMITS)}, "
                               f"got {position_limits!r}")
    model = read_description(urdf, xacro_args, packages)
    default_a = parse_defaults("default_acceleration", default_acceleration)
    default_v = parse_defaults("default_velocity", default_velocity)
    yaml_src, overrides = _overrides(limits)
    ysrc = str(yaml_src)
    problems = _Problems()
    _unknown_overrides(model, overrides, yaml_src, problems)
    skipped = dict(model.skipped)
    selected, explicit = _selection(model, joints, exclude, skipped)
    kin = [k for j in selected
           if (k := _judge(model, j, overrides, ysrc, default_v, strict or j.name in explicit,
                           skipped, problems, position_limits)) is not None]
    accel, torque = accelerations(kin, overrides, default_a, ysrc, model, accel_from_torque,
                                  torque_options, problems)
    if problems.items:
        raise JointProblems(_problem_message(model.source, yaml_src, problems.kinds),
                            problems.items)
    if not model.joints:
        why = "; ".join(f"{n}: {r}" for n, r in skipped.items()) or "it declares no joint"
        raise DescriptionError(f"{model.source}: no revolute, prismatic or continuous joint to "
                               f"constrain ({why})")
    specs = tuple(joint_spec(k, accel[k.joint.name], accel_from_torque) for k in kin)
    return RobotDescription(name=model.name, joints=specs, skipped=skipped, urdf=model.source,
                            limits_file=yaml_src, model=model, torque=torque)


def _unknown_overrides(model: URDFModel, overrides: Mapping[str, LimitOverride],
                       yaml_src: str | None, problem: _Problems) -> None:
    """A problem for every YAML entry naming a joint the description lacks."""
    for name in overrides:
        if not model.has_joint(name):
            problem("yaml", name, f"{yaml_src}: joint {name!r} is not in {model.source}; its "
                                  f"joints are {', '.join(model.names)}")


def _judge(model: URDFModel, j: URDFJoint, overrides: Mapping[str, LimitOverride], ysrc: str,
           default_v: Sequence[tuple[str, float]], must: bool, skipped: dict[str, str],
           problem: _Problems, position_limits: str = "hard") -> Kinematic | None:
    """One selected joint's kinematic limits, or None after recording its skip or problem.

    ``must``: the joint may not be skipped (``strict``, or named exactly in ``joints=``).
    """
    src = model.source
    k = kinematic(j, overrides.get(j.name) or LimitOverride(j.name), src, ysrc, default_v,
                  position_limits)
    if isinstance(k, Kinematic):
        return k
    if model.format == "mjcf" and k.startswith(NO_VELOCITY):
        problem("velocity", j.name, j.name)
    elif must:
        problem("skip", j.name, f"{src}: joint {j.name!r} {k}")
    else:
        skipped[j.name] = k
    return None
