"""Limit overrides from a ``joint_limits.yaml`` (MoveIt or ros2_control), parsed with PyYAML.

The file holds a mapping ``joint_limits: {joint_name: {key: value}}``: at the top level; under
``robot_description_planning`` (MoveIt 2 parameter files); or in the ROS 2 parameter shape
``NODE: {ros__parameters: {joint_limits: ...}}``, where ``NODE`` is ``/**`` or a node name
(the ``ros__parameters`` level may also come alone, and ``robot_description_planning`` may sit
inside it). Per joint, every key of ros2_control's joint-limits schema is read, with its meaning
(a value given here replaces the URDF's):

=========================== ==============================================================
``max_velocity``            speed limit, ``-max_velocity <= q̇ <= max_velocity`` [rad/s]
``has_velocity_limits``     ``false`` drops this file's velocity limit (the URDF's stays)
``max_acceleration``        ``-max_acceleration <= q̈ <= max_acceleration`` [rad/s²]
``has_acceleration_limits`` ``false`` means the joint has no acceleration limit here
``max_deceleration``        ``|q̈| <= max_deceleration`` while slowing down [rad/s²]
                            (``has_deceleration_limits`` as for acceleration); the sets use
                            ``min(max_acceleration, max_deceleration)`` both ways, which is
                            conservative (:mod:`viability.io.merge`)
``min_position``,           position limits replacing the URDF's ``lower``/``upper``
``max_position``            (revolute and prismatic joints only)
``has_position_limits``     ``true`` or absent: the position keys apply; ``false`` makes the
                            joint unbounded in position, as in MoveIt: it gets the velocity
                            band of a continuous joint
``max_effort``              effort limit [N m] or [N] (``has_effort_limits: false`` drops it),
                            used only to derive accelerations (:mod:`viability.io.torque`);
                            otherwise reported ``ignored``
``soft_lower_limit``,       the soft position range (``has_soft_limits: false`` drops it);
``soft_upper_limit``        used when the position limits are asked ``"soft"``
``has_jerk_limits``,        read into :attr:`LimitOverride.j_min` / ``j_max`` for the jerk
``max_jerk``                sets and the trajectory check; the second-order sets do not use it
``k_position``,             soft-limit gains of ros2_control's limiter: read, checked, not
``k_velocity``,             used; ``angle_wraparound`` likewise
``angle_wraparound``
=========================== ==============================================================

What a key that is read but not used becomes is reported per joint (the ``ignored`` of
``viability robot --json``), never dropped in silence: see :data:`IGNORED_KEYS`.

As in MoveIt, giving ``max_velocity`` / ``max_acceleration`` without the matching ``has_*``
flag turns the limit on, and ``has_*: true`` without the value is an error (the same holds for
deceleration, jerk and the soft limits). Two extra keys, not MoveIt's, carry asymmetric
limits: ``min_velocity`` (< 0) and ``min_acceleration`` (< 0); each needs its ``max_*``.
Top-level keys other than ``joint_limits`` are ignored (``default_velocity_scaling_factor``
scales planned motions, not the robot's limits, so it is not applied). Any other per-joint key
is an error, so that a misspelt key is not silently dropped.

Values may carry the ``!degrees`` / ``!radians`` tags of ROS 2 description packages
(``max_position: !degrees 360.0`` is 2π), as xacro's ``load_yaml`` reads them. Reading YAML
needs PyYAML (the ``io`` extra); without it the error names the extra.

Examples:
    >>> lim = parse_joint_limits_yaml('''
    ... joint_limits:
    ...   elbow:
    ...     has_acceleration_limits: true
    ...     max_acceleration: 3.0
    ... ''')
    >>> lim["elbow"].a_min, lim["elbow"].a_max, lim["elbow"].v_max
    (-3.0, 3.0, None)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from viability.errors import DescriptionError
from viability.io._files import read_text
from viability.limits import JerkLimits, JointLimits

__all__ = ["IGNORED_KEYS", "KNOWN_KEYS", "ROS2_KEYS", "SOFT_KEYS", "LimitOverride",
           "parse_joint_limits_yaml", "read_joint_limits_yaml"]

#: ros2_control's joint-limits schema, every key (``joint_limits_rosparam.hpp``).
ROS2_KEYS: tuple[str, ...] = (
    "has_position_limits", "min_position", "max_position", "has_velocity_limits",
    "max_velocity", "has_acceleration_limits", "max_acceleration", "has_deceleration_limits",
    "max_deceleration", "has_jerk_limits", "max_jerk", "has_effort_limits", "max_effort",
    "angle_wraparound", "has_soft_limits", "k_position", "k_velocity", "soft_lower_limit",
    "soft_upper_limit")
#: Keys the viable sets never use (read and checked, reported as ``ignored``).
IGNORED_KEYS: tuple[str, ...] = ("angle_wraparound", "k_position", "k_velocity",
                                 "has_jerk_limits", "max_jerk")
#: Keys used only when the position limits are asked ``"soft"`` (else reported ``ignored``).
SOFT_KEYS: tuple[str, ...] = ("has_soft_limits", "soft_lower_limit", "soft_upper_limit")
#: Per-joint keys accepted in ``joint_limits.yaml``: ros2_control's, and our two ``min_*``.
KNOWN_KEYS: tuple[str, ...] = (*ROS2_KEYS, "min_velocity", "min_acceleration")


@dataclass(frozen=True)
class LimitOverride:
    """One joint's entry of ``joint_limits.yaml``; None means "not given here".

    Attributes:
        name: Joint name.
        q_min: ``min_position`` [rad] or [m].
        q_max: ``max_position`` [rad] or [m].
        v_min: ``min_velocity``, else ``-max_velocity`` [rad/s].
        v_max: ``max_velocity`` [rad/s].
        a_min: ``min_acceleration``, else ``-max_acceleration`` [rad/s²].
        a_max: ``max_acceleration`` [rad/s²].
        position_limits_off: True when the file says ``has_position_limits: false``.
        effort: ``max_effort`` [N m] or [N].
        j_min: ``-max_jerk`` [rad/s³].
        j_max: ``max_jerk`` [rad/s³].
        d_max: ``max_deceleration`` [rad/s²], > 0.
        soft_lower: ``soft_lower_limit`` [rad] or [m].
        soft_upper: ``soft_upper_limit`` [rad] or [m].
        keys: The keys the entry gives, in file order (for the ``ignored`` report).
    """

    name: str
    q_min: float | None = None
    q_max: float | None = None
    v_min: float | None = None
    v_max: float | None = None
    a_min: float | None = None
    a_max: float | None = None
    position_limits_off: bool = False
    effort: float | None = None
    j_min: float | None = None
    j_max: float | None = None
    d_max: float | None = None
    soft_lower: float | None = None
    soft_upper: float | None = None
    keys: tuple[str, ...] = field(default=(), compare=False)

    def jerk_limits(self, joint: JointLimits) -> JerkLimits | None:
        """``joint``'s limits with this entry's jerk limits, or None when it gives none.

        Examples:
            >>> o = LimitOverride(name="j1", j_min=-7500.0, j_max=7500.0)
            >>> o.jerk_limits(JointLimits.symmetric(2.9, 2.175, 15.0)).j_max
            7500.0
        """
        if self.j_max is None or self.j_min is None:
            return None
        return JerkLimits.from_joint(joint, j_max=self.j_max, j_min=self.j_min)


def _value(src: str, joint: str, entry: dict[str, Any], key: str, kind: type) -> Any:
    val = entry.get(key)
    if val is None:
        return None
    if kind is bool:
        if not isinstance(val, bool):
            raise DescriptionError(f"{src}: joint {joint!r}: {key} must be true or false, "
                                   f"got {val!r}")
        return val
    if isinstance(val, bool) or not isinstance(val, int | float) or not math.isfinite(val):
        raise DescriptionError(f"{src}: joint {joint!r}: {key} must be a finite number, "
                               f"got {val!r}")
    return float(val)


def _pair(src: str, joint: str, entry: dict[str, Any],
          what: str) -> tuple[float | None, float | None]:
    """``(min, max)`` of ``velocity`` or ``acceleration`` by MoveIt's rules."""
    on = _value(src, joint, entry, f"has_{what}_limits", bool)
    hi = _value(src, joint, entry, f"max_{what}", float)
    lo = _value(src, joint, entry, f"min_{what}", float)
    if on is False:
        return None, None
    if hi is None:
        if on or lo is not None:
            given = f"has_{what}_limits is true" if on else f"min_{what} is given"
            raise DescriptionError(f"{src}: joint {joint!r}: {given} but max_{what} is "
                                   f"missing")
        return None, None
    if hi <= 0:
        raise DescriptionError(f"{src}: joint {joint!r}: max_{what} must be > 0, got {hi!r}"
                               + (f" (or set has_{what}_limits: false)" if hi == 0 else ""))
    if lo is not None and lo >= 0:
        raise DescriptionError(f"{src}: joint {joint!r}: min_{what} must be < 0, got {lo!r}")
    return (-hi if lo is None else lo), hi


def _override(src: str, joint: str, entry: Any) -> LimitOverride:
    if not isinstance(entry, dict):
        raise DescriptionError(f"{src}: joint {joint!r}: expected a mapping of limit keys, "
                               f"got {entry!r}")
    unknown = sorted(str(k) for k in entry if k not in KNOWN_KEYS)
    if unknown:
        raise DescriptionError(f"{src}: joint {joint!r}: unknown key {unknown[0]!r}; known "
                               f"keys are {', '.join(KNOWN_KEYS)}")
    v_min, v_max = _pair(src, joint, entry, "velocity")
    a_min, a_max = _pair(src, joint, entry, "acceleration")
    j_min, j_max = _pair(src, joint, entry, "jerk")
    effort_on = _value(src, joint, entry, "has_effort_limits", bool) is not False
    effort = _value(src, joint, entry, "max_effort", float) if effort_on else None
    if effort is not None and effort <= 0:
        raise DescriptionError(f"{src}: joint {joint!r}: max_effort must be > 0, got {effort!r}")
    d_max = _pair(src, joint, entry, "deceleration")[1]
    soft = _soft(src, joint, entry)
    off = _value(src, joint, entry, "has_position_limits", bool) is False
    q_min = None if off else _value(src, joint, entry, "min_position", float)
    q_max = None if off else _value(src, joint, entry, "max_position", float)
    if q_min is not None and q_max is not None and not q_min < q_max:
        raise DescriptionError(f"{src}: joint {joint!r}: min_position must be < max_position, "
                               f"got {q_min!r} and {q_max!r}")
    return LimitOverride(name=joint, q_min=q_min, q_max=q_max, v_min=v_min, v_max=v_max,
                         a_min=a_min, a_max=a_max, position_limits_off=off, effort=effort,
                         j_min=j_min, j_max=j_max, d_max=d_max, soft_lower=soft[0],
                         soft_upper=soft[1], keys=tuple(str(k) for k in entry))


def _soft(src: str, joint: str, entry: dict[str, Any]) -> tuple[float | None, float | None]:
    """``(soft_lower_limit, soft_upper_limit)``; the gains are checked, not kept."""
    on = _value(src, joint, entry, "has_soft_limits", bool)
    lo, hi = (_value(src, joint, entry, k, float) for k in ("soft_lower_limit",
                                                             "soft_upper_limit"))
    for gain in ("k_position", "k_velocity"):
        _value(src, joint, entry, gain, float)
    if on is False:
        return None, None
    if on and lo is None and hi is None:
        raise DescriptionError(f"{src}: joint {joint!r}: has_soft_limits is true but "
                               f"soft_lower_limit and soft_upper_limit are missing")
    if lo is not None and hi is not None and not lo < hi:
        raise DescriptionError(f"{src}: joint {joint!r}: soft_lower_limit must be < "
                               f"soft_upper_limit, got {lo!r} and {hi!r}")
    return lo, hi


def _table(doc: Any, source: str) -> Any:
    """The ``joint_limits`` mapping, under the MoveIt 2 or ROS 2 parameter levels if any."""
    node = doc
    for _ in range(4):  # NODE, ros__parameters, robot_description_planning, joint_limits
        if not isinstance(node, dict):
            return None
        if "joint_limits" in node:
            return node["joint_limits"]
        inner = [k for k in ("ros__parameters", "robot_description_planning") if k in node]
        if inner:
            node = node[inner[0]]
            continue
        nodes = [k for k, v in node.items() if isinstance(v, dict) and "ros__parameters" in v
                 and _table(v, source) is not None]
        if len(nodes) > 1:
            raise DescriptionError(f"{source}: joint_limits are given for several nodes "
                                   f"({', '.join(map(str, nodes))}); keep one per file")
        node = node[nodes[0]] if nodes else None
    return None


def _yaml(source: str) -> Any:
    try:
        import yaml
    except ImportError as e:
        raise DescriptionError(f"{source}: reading a joint_limits.yaml needs PyYAML: pip install "
                               f"'viability[io]'") from e
    return yaml


def _loader(yaml: Any) -> Any:
    """A safe loader that also reads ``!degrees x`` and ``!radians x`` (both give radians)."""

    class Loader(yaml.SafeLoader):  # type: ignore[misc,name-defined]
        pass

    def angle(scale: float) -> Any:
        def construct(loader: Any, node: Any) -> float:
            raw = loader.construct_scalar(node)
            try:
                return float(raw) * scale
            except ValueError as e:
                raise yaml.constructor.ConstructorError(
                    None, None, f"{node.tag} needs a number, got {raw!r}", node.start_mark) from e
        return construct

    Loader.add_constructor("!degrees", angle(math.pi / 180.0))
    Loader.add_constructor("!radians", angle(1.0))
    return Loader


def parse_joint_limits_yaml(text: str, source: str = "<string>") -> dict[str, LimitOverride]:
    """Parse the text of a ``joint_limits.yaml``.

    Args:
        text: YAML document.
        source: Name used in error messages.

    Returns:
        Joint name -> its overrides, in file order.

    Raises:
        DescriptionError: Malformed YAML, no ``joint_limits`` mapping (or one for several
            nodes), or a bad entry.
    """
    yaml = _yaml(source)
    try:
        doc = yaml.load(text, Loader=_loader(yaml))
    except yaml.YAMLError as e:
        first = str(e).replace("\n", " ")
        raise DescriptionError(f"{source}: malformed YAML: {first}") from e
    table = _table(doc, source)
    if not isinstance(table, dict):
        raise DescriptionError(f"{source}: expected a top-level 'joint_limits' mapping of "
                               f"joint names to limits")
    return {str(name): _override(source, str(name), entry) for name, entry in table.items()}


def read_joint_limits_yaml(path: str | Path) -> dict[str, LimitOverride]:
    """Read a ``joint_limits.yaml`` file (see :func:`parse_joint_limits_yaml`).

    Raises:
        DescriptionError: The file is missing or unreadable, or parsing fails.
    """
    p, text = read_text(path, "joint limits file", "joint limits")
    return parse_joint_limits_yaml(text, str(p))
