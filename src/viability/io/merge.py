"""One joint's limits: position, velocity, then acceleration, each from its first source.

Position — YAML, description; velocity — YAML, description (> 0), ``default_velocity``;
acceleration — YAML, torque limits, ``default_acceleration``. A joint that cannot be
constrained gets the reason instead (a string), which :mod:`viability.io.describe` turns
into a skip or a problem.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from viability.io.defaults import lookup_default
from viability.io.moveit import LimitOverride
from viability.io.spec import JointSpec
from viability.io.urdf import URDFJoint, URDFModel

#: The start of the reason of a joint without a velocity limit (an MJCF's are problems).
NO_VELOCITY = "has no velocity limit"


@dataclass(frozen=True)
class Kinematic:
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
    found = lookup_default(defaults, j.name)
    if found is not None:
        return -found[0], found[0], found[1]
    fix = "give max_velocity in a joint_limits.yaml or --default-velocity"
    if not j.has_limit:
        return f"has no <limit> element, so no velocity limit (a passive joint?); {fix}"
    if j.velocity is None:
        return f"{NO_VELOCITY}; {fix}"
    return f'has velocity="{j.velocity:g}": it may not move; {fix}'


def kinematic(j: URDFJoint, o: LimitOverride, src: str, ysrc: str,
               default_v: Sequence[tuple[str, float]]) -> Kinematic | str:
    """A joint's position and velocity limits and effort, or why it cannot be constrained."""
    pos = _position(j, o, src, ysrc)
    if isinstance(pos, str):
        return pos
    vel = _velocity(j, o, src, ysrc, default_v)
    if isinstance(vel, str):
        return vel
    where = {"position": pos[2], "velocity": vel[2]}
    effort = o.effort if o.effort is not None else j.effort
    return Kinematic(j, pos[0], pos[1], vel[1], vel[0], where,
                      effort if effort is not None and effort > 0 else None)


def joint_spec(k: Kinematic, a: tuple[float, float, str]) -> JointSpec:
    """The merged joint, from its kinematic limits and ``(a_min, a_max, origin)``."""
    where = {**k.where, "acceleration": a[2]}
    keys = ("position", "velocity", "acceleration") if k.q_min is not None else ("velocity",
                                                                                 "acceleration")
    return JointSpec(name=k.joint.name, type=k.joint.type, q_min=k.q_min, q_max=k.q_max,
                     v_min=k.v_min, v_max=k.v_max, a_min=a[0], a_max=a[1],
                     sources=tuple((q, where[q]) for q in keys), effort=k.effort)



def accelerations(kin: Sequence[Kinematic], overrides: Mapping[str, LimitOverride],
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
        found = lookup_default(defaults, k.joint.name)
        if k.joint.name not in out and found is not None:
            out[k.joint.name] = (-found[0], found[0], found[1])
        elif k.joint.name not in out:
            problem("acceleration", k.joint.name, k.joint.name)
    return out, torque
