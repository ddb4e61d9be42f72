"""One joint's limits: each quantity from its first source, as ros2_control merges them.

Precedence, first match wins (a ``joint_limits.yaml`` over the description, as ros2_control
does; within the description, the tighter of ``<limit>`` and the ``<ros2_control>`` command
interface's ``min``/``max``):

* position — YAML ``min/max_position``; URDF ``lower``/``upper`` ∩ the ``position``
  interface's ``[min, max]``. With ``position_limits="soft"``, the soft range (YAML
  ``soft_*_limit``, else ``<safety_controller>``, per side) clipped inside that hard range;
* velocity — YAML; URDF ``velocity`` (> 0) and the ``velocity`` interface, the tighter
  (an interface's ``min``/``max`` count as the symmetric ``min(|min|, max)``, as ros2_control
  takes them; likewise for acceleration and effort); ``default_velocity``;
* acceleration — YAML; URDF ``<limit acceleration>`` ∩ the ``acceleration`` interface; torque
  limits; ``default_acceleration``;
* deceleration — YAML ``max_deceleration``; URDF ``<limit deceleration>``. ros2_control bounds
  ``|q̈|`` by the acceleration limit while speeding up and by the deceleration limit while
  slowing down; the sets here carry one bound per direction, so the joint gets
  ``min(a, d)`` both ways — a subset of what the limits admit, so every certificate holds
  for the real limits too (a per-joint note says so);
* jerk — YAML ``max_jerk``; URDF ``<limit jerk>`` (kept on the spec for the trajectory check;
  the second-order sets do not use it, so it is also reported ``ignored``);
* effort — YAML ``max_effort``; URDF ``effort`` and the ``effort`` interface, the tighter (kept
  on the spec; used only to derive accelerations from torques, else reported ``ignored``).

Every key read but not used is listed in :attr:`~viability.io.JointSpec.ignored`. A joint that
cannot be constrained gets the reason instead (a string), which :mod:`viability.io.describe`
turns into a skip or a problem.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from viability.io.defaults import lookup_default
from viability.io.moveit import IGNORED_KEYS, SOFT_KEYS, LimitOverride
from viability.io.spec import JointSpec
from viability.io.urdf import URDFJoint, URDFModel
from viability.limits import deceleration_bounds

#: The start of the reason of a joint without a velocity limit (an MJCF's are problems).
NO_VELOCITY = "has no velocity limit"
#: How the position range is chosen: the hard limits, or the soft ones inside them.
POSITION_LIMITS: tuple[str, ...] = ("hard", "soft")
#: ``<ros2_control>`` command interfaces whose ``min``/``max`` bound a quantity used here.
INTERFACES: tuple[str, ...] = ("position", "velocity", "acceleration", "effort")
#: The YAML keys of the effort limit (used only to derive accelerations from torques).
EFFORT_KEYS: tuple[str, ...] = ("has_effort_limits", "max_effort")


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
    decel: tuple[float, str] | None = None
    jerk: tuple[float, float] | None = None
    hard: tuple[float, float] | None = None
    ignored: tuple[str, ...] = ()
    effort_keys: tuple[str, ...] = ()


def _attr(val: float | None) -> str:
    return "absent" if val is None else f'"{val:g}"'


def _tighter(lo: float | None, hi: float | None,
             iface: tuple[float | None, float | None]) -> tuple[float | None, float | None]:
    """``[lo, hi]`` intersected with an interface's ``(min, max)`` (None: no bound)."""
    ilo, ihi = iface
    return (ilo if lo is None else lo if ilo is None else max(lo, ilo),
            ihi if hi is None else hi if ihi is None else min(hi, ihi))


def _position(j: URDFJoint, o: LimitOverride, src: str,
              ysrc: str) -> tuple[float | None, float | None, str] | str:
    """``(q_min, q_max, origin)`` of the hard range, or why the joint has no range."""
    if o.position_limits_off or not j.bounded:
        if not j.bounded and (o.q_min is not None or o.q_max is not None):
            return (f"is continuous in {src}, so min_position/max_position of {ysrc} cannot "
                    f"apply (declare it revolute to bound it)")
        return None, None, ysrc if o.position_limits_off else src
    u_lo, u_hi = _tighter(j.lower, j.upper, j.interface("position"))
    lower = o.q_min if o.q_min is not None else u_lo
    upper = o.q_max if o.q_max is not None else u_hi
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
    speeds = [v for v in (j.velocity, _symmetric(j.interface("velocity"))) if v is not None]
    if speeds and min(speeds) > 0:
        return -min(speeds), min(speeds), src
    found = lookup_default(defaults, j.name)
    if found is not None:
        return -found[0], found[0], found[1]
    fix = "give max_velocity in a joint_limits.yaml or --default-velocity"
    if not j.has_limit:
        return f"has no <limit> element, so no velocity limit (a passive joint?); {fix}"
    if j.velocity is None:
        return f"{NO_VELOCITY}; {fix}"
    return f'has velocity="{j.velocity:g}": it may not move; {fix}'


def _urdf_soft(j: URDFJoint, o: LimitOverride) -> tuple[float | None, float | None]:
    """The ``<safety_controller>`` soft limits the YAML leaves in place, per side."""
    yaml_off = "has_soft_limits" in o.keys and o.soft_lower is None and o.soft_upper is None
    if yaml_off:
        return None, None
    return (None if o.soft_lower is not None else j.safety_value("soft_lower_limit"),
            None if o.soft_upper is not None else j.safety_value("soft_upper_limit"))


def _soft(j: URDFJoint, o: LimitOverride, src: str, ysrc: str, lo: float, hi: float,
          ) -> tuple[float, float, str] | str:
    """The soft range clipped inside the hard ``[lo, hi]``, or why it is empty."""
    u_lo, u_hi = _urdf_soft(j, o)
    given = [(o.soft_lower, ysrc) if o.soft_lower is not None else (u_lo, src),
             (o.soft_upper, ysrc) if o.soft_upper is not None else (u_hi, src)]
    if given[0][0] is None and given[1][0] is None:
        return lo, hi, ""
    s_lo = lo if given[0][0] is None else max(lo, given[0][0])
    s_hi = hi if given[1][0] is None else min(hi, given[1][0])
    if not s_lo < s_hi:
        return (f"has an empty soft range: [{s_lo:g}, {s_hi:g}] inside the hard range "
                f"[{lo:g}, {hi:g}] (use the hard limits: position_limits='hard')")
    origin = " + ".join(dict.fromkeys(w for v, w in given if v is not None))
    return s_lo, s_hi, f"soft limits ({origin})"


def _ignored(j: URDFJoint, o: LimitOverride, soft_used: bool) -> tuple[str, ...]:
    """The keys and attributes read for the joint that its set does not use."""
    unused = set(IGNORED_KEYS) | (set() if soft_used else set(SOFT_KEYS))
    out = [k for k in o.keys if k in unused]
    if j.jerk is not None:
        out.append("<limit jerk>")
    used = dict(zip(("soft_lower_limit", "soft_upper_limit"), _urdf_soft(j, o), strict=True))
    out += [f"<safety_controller {k}>" for k, _ in j.safety
            if not soft_used or used.get(k) is None]
    out += [f"<ros2_control {name} min/max>" for name, _, _ in j.interfaces
            if name not in INTERFACES]
    out += [f'<ros2_control {name + " " if name else ""}limits enable="false">'
            for name in j.limiter_off]
    return tuple(out)


def _effort_keys(j: URDFJoint, o: LimitOverride) -> tuple[str, ...]:
    """What gave the joint an effort limit: used only by ``accel_from_torque``."""
    out = [k for k in o.keys if k in EFFORT_KEYS]
    if j.effort is not None:
        out.append("<limit effort>")
    if j.interface("effort") != (None, None):
        out.append("<ros2_control effort min/max>")
    return tuple(out)


def kinematic(j: URDFJoint, o: LimitOverride, src: str, ysrc: str,
              default_v: Sequence[tuple[str, float]],
              position_limits: str = "hard") -> Kinematic | str:
    """A joint's position and velocity limits and effort, or why it cannot be constrained."""
    pos = _position(j, o, src, ysrc)
    if isinstance(pos, str):
        return pos
    hard = None
    if position_limits == "soft" and pos[0] is not None and pos[1] is not None:
        soft = _soft(j, o, src, ysrc, pos[0], pos[1])
        if isinstance(soft, str):
            return soft
        if soft[2]:
            hard, pos = (pos[0], pos[1]), soft
    vel = _velocity(j, o, src, ysrc, default_v)
    if isinstance(vel, str):
        return vel
    where = {"position": pos[2], "velocity": vel[2]}
    efforts = [e for e in (j.effort, _symmetric(j.interface("effort"))) if e is not None]
    effort = o.effort if o.effort is not None else min(efforts, default=None)
    decel = ((o.d_max, ysrc) if o.d_max is not None else
             (j.deceleration, src) if j.deceleration is not None and j.deceleration > 0 else None)
    jerk = ((o.j_min, o.j_max) if o.j_min is not None and o.j_max is not None else
            (-j.jerk, j.jerk) if j.jerk is not None and j.jerk > 0 else None)
    return Kinematic(j, pos[0], pos[1], vel[1], vel[0], where,
                     effort if effort is not None and effort > 0 else None, decel, jerk, hard,
                     _ignored(j, o, hard is not None), _effort_keys(j, o))


def joint_spec(k: Kinematic, a: tuple[float, float, str],
               torque: bool = False) -> JointSpec:
    """The merged joint, from its kinematic limits and ``(a_min, a_max, origin)``.

    A deceleration limit ``d`` makes the bounds ``max(a_min, -d)``, ``min(a_max, d)``
    (:func:`viability.limits.deceleration_bounds`). ``torque``: accelerations were derived
    from the effort limits (``accel_from_torque``); without it the effort keys are reported
    ``ignored``.
    """
    where = {**k.where, "acceleration": a[2]}
    keys = ["position", "velocity", "acceleration"] if k.q_min is not None else ["velocity",
                                                                                 "acceleration"]
    notes = []
    if k.hard is not None:
        notes.append(f"position: the soft range [{k.q_min:g}, {k.q_max:g}] inside the hard "
                     f"range [{k.hard[0]:g}, {k.hard[1]:g}]")
    a_min, a_max, given = a[0], a[1], None
    if k.decel is not None:
        d, origin = k.decel
        where["deceleration"] = origin
        keys.append("deceleration")
        a_min, a_max = deceleration_bounds(a_min, a_max, d)
        if (a_min, a_max) != (a[0], a[1]):
            given = (a[0], a[1])
        notes.append(f"deceleration {d:g} (from {origin}): the set uses min(acceleration, "
                     f"deceleration) both ways, [{a_min:g}, {a_max:g}] (conservative: "
                     f"the limits admit [{a[0]:g}, {a[1]:g}] speeding up, {d:g} slowing down)")
    return JointSpec(name=k.joint.name, type=k.joint.type, q_min=k.q_min, q_max=k.q_max,
                     v_min=k.v_min, v_max=k.v_max, a_min=a_min, a_max=a_max,
                     sources=tuple((q, where[q]) for q in keys), effort=k.effort,
                     deceleration=None if k.decel is None else k.decel[0],
                     a_given=given, jerk=k.jerk, hard=k.hard,
                     ignored=k.ignored if torque else (*k.ignored, *k.effort_keys),
                     notes=tuple(notes))


def _symmetric(iface: tuple[float | None, float | None]) -> float | None:
    """An interface's ``min``/``max`` as one symmetric bound ``min(|min|, max)``, or None.

    ros2_control takes the velocity, acceleration and effort interfaces' bounds this way.
    """
    given = [abs(x) for x in iface if x is not None]
    return min(given) if given else None


def _urdf_acceleration(j: URDFJoint) -> tuple[float, float] | None:
    """``<limit acceleration>`` and the ``acceleration`` interface, the tighter; or None."""
    found = [a for a in (j.acceleration, _symmetric(j.interface("acceleration")))
             if a is not None]
    return (-min(found), min(found)) if found and min(found) > 0 else None


def accelerations(kin: Sequence[Kinematic], overrides: Mapping[str, LimitOverride],
                   defaults: Sequence[tuple[str, float]], ysrc: str, model: URDFModel,
                   from_torque: bool, options: Mapping[str, Any] | None,
                   problem: Any) -> tuple[dict[str, tuple[float, float, str]], Any]:
    """Acceleration limits per joint name: YAML, description, torque, then defaults."""
    out: dict[str, tuple[float, float, str]] = {}
    for k in kin:
        o = overrides.get(k.joint.name)
        if o is not None and o.a_max is not None and o.a_min is not None:
            out[k.joint.name] = (o.a_min, o.a_max, ysrc)
        elif (ua := _urdf_acceleration(k.joint)) is not None:
            out[k.joint.name] = (ua[0], ua[1], model.source)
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
