"""Limit overrides from a MoveIt ``joint_limits.yaml``, parsed with :func:`yaml.safe_load`.

The file holds a mapping ``joint_limits: {joint_name: {key: value}}`` (at the top level, or
under ``robot_description_planning`` as in MoveIt 2 parameter files). Per joint, the keys
read are MoveIt's, with MoveIt's meaning (a value given here replaces the URDF's):

=========================== ==============================================================
``max_velocity``            speed limit, ``-max_velocity <= q̇ <= max_velocity`` [rad/s]
``has_velocity_limits``     ``false`` drops this file's velocity limit (the URDF's stays)
``max_acceleration``        ``-max_acceleration <= q̈ <= max_acceleration`` [rad/s²]
``has_acceleration_limits`` ``false`` means the joint has no acceleration limit here
``min_position``,           position limits replacing the URDF's ``lower``/``upper``
``max_position``            (revolute and prismatic joints only)
``has_position_limits``     ``true`` or absent: the position keys apply; ``false`` makes the
                            joint unbounded in position, as in MoveIt: it gets the velocity
                            band of a continuous joint
``max_effort``              effort limit [N m] or [N] (``has_effort_limits: false`` drops it),
                            used only to derive accelerations (:mod:`viability.io.torque`)
=========================== ==============================================================

As in MoveIt, giving ``max_velocity`` / ``max_acceleration`` without the matching ``has_*``
flag turns the limit on, and ``has_*: true`` without the value is an error. Two extra keys,
not MoveIt's, carry asymmetric limits: ``min_velocity`` (< 0) and ``min_acceleration``
(< 0); each needs its ``max_*``. The jerk keys (``has_jerk_limits``, ``max_jerk``
[rad/s³], by the same rules) are read into :attr:`LimitOverride.j_min` / ``j_max`` for the
jerk-limited sets (:class:`~viability.limits.JerkLimits`); the second-order sets do not use
them. ``angle_wraparound`` is accepted and ignored, as are
top-level keys other than ``joint_limits`` (``default_velocity_scaling_factor`` scales
planned motions, not the robot's limits, so it is not applied). Any other per-joint key is
an error, so that a misspelt key is not silently dropped.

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
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from viability.errors import DescriptionError
from viability.limits import JerkLimits, JointLimits

__all__ = ["KNOWN_KEYS", "LimitOverride", "parse_joint_limits_yaml", "read_joint_limits_yaml"]

_USED = ("has_position_limits", "min_position", "max_position", "has_velocity_limits",
         "max_velocity", "min_velocity", "has_acceleration_limits", "max_acceleration",
         "min_acceleration", "has_effort_limits", "max_effort", "has_jerk_limits", "max_jerk")
_IGNORED = ("angle_wraparound",)
#: Per-joint keys accepted in ``joint_limits.yaml``.
KNOWN_KEYS: tuple[str, ...] = _USED + _IGNORED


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
    off = _value(src, joint, entry, "has_position_limits", bool) is False
    q_min = None if off else _value(src, joint, entry, "min_position", float)
    q_max = None if off else _value(src, joint, entry, "max_position", float)
    if q_min is not None and q_max is not None and not q_min < q_max:
        raise DescriptionError(f"{src}: joint {joint!r}: min_position must be < max_position, "
                               f"got {q_min!r} and {q_max!r}")
    return LimitOverride(name=joint, q_min=q_min, q_max=q_max, v_min=v_min, v_max=v_max,
                         a_min=a_min, a_max=a_max, position_limits_off=off, effort=effort,
                         j_min=j_min, j_max=j_max)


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
        DescriptionError: Malformed YAML, no ``joint_limits`` mapping, or a bad entry.
    """
    yaml = _yaml(source)
    try:
        doc = yaml.load(text, Loader=_loader(yaml))
    except yaml.YAMLError as e:
        first = str(e).replace("\n", " ")
        raise DescriptionError(f"{source}: malformed YAML: {first}") from e
    if isinstance(doc, dict) and "joint_limits" not in doc:
        doc = doc.get("robot_description_planning", doc)
    table = doc.get("joint_limits") if isinstance(doc, dict) else None
    if not isinstance(table, dict):
        raise DescriptionError(f"{source}: expected a top-level 'joint_limits' mapping of "
                               f"joint names to limits")
    return {str(name): _override(source, str(name), entry) for name, entry in table.items()}


def read_joint_limits_yaml(path: str | Path) -> dict[str, LimitOverride]:
    """Read a ``joint_limits.yaml`` file (see :func:`parse_joint_limits_yaml`).

    Raises:
        DescriptionError: The file is missing or unreadable, or parsing fails.
    """
    p = Path(path)
    if not p.is_file():
        raise DescriptionError(f"joint limits file not found: {p}")
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise DescriptionError(f"{p}: cannot read joint limits: {e}") from e
    return parse_joint_limits_yaml(text, str(p))
