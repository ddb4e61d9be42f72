"""Joint limits from a URDF's ``<limit>`` elements, parsed with :mod:`xml.etree.ElementTree`.

What is read, per ``<joint>`` in document order, *as written*: nothing about a joint's limits
is judged here, so that a ``joint_limits.yaml``, a selection (``joints=``, ``exclude=``) or a
default can still complete or drop it before it is validated (in
:func:`~viability.io.describe_robot`, which reports every problem at once):

* ``revolute`` and ``prismatic`` joints: ``<limit lower upper velocity effort>`` — positions
  [rad] or [m], speed [rad/s] or [m/s], effort [N m] or [N]. Each attribute is kept as None
  when absent (the URDF spec's default for ``lower``/``upper`` is 0, so a joint missing both
  has no range unless a YAML gives one). ``velocity`` is a symmetric bound ``|q̇| <= velocity``.
* ``continuous`` joints: no position limit (``lower``/``upper`` are ignored, as in URDF);
  ``velocity`` and ``effort`` as above.
* ``fixed`` joints have no state and are skipped. ``floating`` and ``planar`` joints have
  no scalar ``<limit>`` and are skipped too.
* ``<mimic>`` joints are skipped: their position is ``multiplier * q_other + offset``, set by
  the joint they mimic, so they are not independent variables of a controller (list the
  mimicked joint's limits instead). Each skipped joint is reported in
  :attr:`URDFModel.skipped` with the reason.

A xacro file (namespace ``http://www.ros.org/wiki/xacro`` or ``http://wiki.ros.org/xacro``,
or a name ending in ``.xacro``) is expanded by :func:`~viability.io.xacro.expand_xacro` when
the ``xacro`` extra is installed. The ROS 2 additions are read too, as written, for
:mod:`viability.io.merge` to use or report (see the ROS 2 page of the documentation):

* ``<limit acceleration deceleration jerk>`` [rad/s², rad/s², rad/s³] (ros2_control's URDF
  extension; each kept as None when absent);
* ``<safety_controller soft_lower_limit soft_upper_limit k_position k_velocity>``;
* the ``<ros2_control>`` tags' ``<joint><command_interface name="position|velocity|
  acceleration|effort"><param name="min|max">`` bounds (:attr:`URDFJoint.interfaces`);
* ``<limits enable="false"/>`` in such a ``<joint>`` or one of its ``<command_interface>``
  (:attr:`URDFJoint.limiter_off`): it turns ros2_control's joint limiter off there (the
  commands are no longer clamped); the limits still describe the joint, so the sets keep
  them and the tag is reported ``ignored``.

Plain URDF has no acceleration limits: see :mod:`viability.io.moveit` and
:mod:`viability.io.torque`.

Examples:
    >>> model = parse_urdf('''<robot name="r">
    ...   <joint name="j1" type="revolute"><parent link="a"/><child link="b"/>
    ...     <limit lower="-1.5" upper="2.0" velocity="3.0" effort="10"/></joint>
    ...   <joint name="tool" type="fixed"><parent link="b"/><child link="c"/></joint>
    ... </robot>''')
    >>> model.names, model.joint("j1").upper, model.skipped
    (('j1',), 2.0, {'tool': 'fixed joint'})
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path

from viability.errors import DescriptionError
from viability.io._files import read_text

__all__ = ["BOUNDED_TYPES", "JOINT_TYPES", "LIMIT_ATTRIBUTES", "SAFETY_ATTRIBUTES",
           "XACRO_NAMESPACES", "URDFJoint", "URDFModel",
           "is_xacro", "parse_urdf", "read_urdf"]

#: Joint types that have position limits.
BOUNDED_TYPES: tuple[str, ...] = ("revolute", "prismatic")
#: ``<limit>`` attributes read (the last three are ros2_control's extension of URDF).
LIMIT_ATTRIBUTES: tuple[str, ...] = ("lower", "upper", "velocity", "effort", "acceleration",
                                     "deceleration", "jerk")
#: ``<safety_controller>`` attributes read.
SAFETY_ATTRIBUTES: tuple[str, ...] = ("soft_lower_limit", "soft_upper_limit", "k_position",
                                      "k_velocity")
#: Every joint type of the URDF spec.
JOINT_TYPES: tuple[str, ...] = ("revolute", "prismatic", "continuous", "fixed", "floating",
                                "planar")
#: The two namespaces xacro files declare (ROS 1 ``www.ros.org/wiki``, ROS 2 ``wiki.ros.org``).
XACRO_NAMESPACES: tuple[str, ...] = ("http://www.ros.org/wiki/xacro", "http://wiki.ros.org/xacro")


@dataclass(frozen=True)
class URDFJoint:
    """One movable joint's ``<limit>`` as written in the description (not validated).

    Attributes:
        name: Joint name.
        type: ``"revolute"``, ``"prismatic"`` or ``"continuous"``.
        lower: ``lower`` as written [rad] or [m]; None when absent or for a continuous joint.
        upper: ``upper`` as written [rad] or [m]; None when absent or for a continuous joint.
        velocity: Symmetric speed limit [rad/s] or [m/s] as written (possibly 0), or None.
        effort: Effort limit [N m] or [N], or None when not given.
        has_limit: Whether the joint has a ``<limit>`` element at all.
        acceleration: ``<limit acceleration>`` [rad/s²] (ros2_control's extension), or None.
        deceleration: ``<limit deceleration>`` [rad/s²], or None.
        jerk: ``<limit jerk>`` [rad/s³], or None.
        safety: ``<safety_controller>`` attributes as written (``soft_lower_limit``,
            ``soft_upper_limit``, ``k_position``, ``k_velocity``), in that order; empty
            without the element.
        interfaces: ``(interface, min, max)`` per ``<command_interface>`` of the joint in a
            ``<ros2_control>`` tag that gives a ``min`` or ``max`` param (None where absent).
        limiter_off: Where a ``<ros2_control>`` tag says ``<limits enable="false"/>`` for the
            joint: ``""`` for the whole joint, else the command interface's name.
    """

    name: str
    type: str
    lower: float | None
    upper: float | None
    velocity: float | None
    effort: float | None = None
    has_limit: bool = True
    acceleration: float | None = None
    deceleration: float | None = None
    jerk: float | None = None
    safety: tuple[tuple[str, float], ...] = ()
    interfaces: tuple[tuple[str, float | None, float | None], ...] = ()
    limiter_off: tuple[str, ...] = ()

    def safety_value(self, key: str) -> float | None:
        """The ``<safety_controller>`` attribute ``key``, or None when not written."""
        return dict(self.safety).get(key)

    def interface(self, name: str) -> tuple[float | None, float | None]:
        """``(min, max)`` of the ``<ros2_control>`` command interface ``name`` (Nones if none)."""
        for iface, lo, hi in self.interfaces:
            if iface == name:
                return lo, hi
        return None, None

    @property
    def bounded(self) -> bool:
        """Whether the joint type has position limits (revolute or prismatic)."""
        return self.type in BOUNDED_TYPES


@dataclass(frozen=True)
class URDFModel:
    """The movable joints of a robot description, in document order.

    Attributes:
        name: The ``<robot name>`` (or the MJCF ``<mujoco model>``).
        source: File path (or ``"<string>"``) used in error messages.
        joints: Revolute, prismatic and continuous joints that are not mimic joints.
        skipped: Joint name -> reason, for every other joint (fixed, mimic, floating, planar).
        format: ``"urdf"``, ``"xacro"`` or ``"mjcf"``.
        text: The URDF document (xacro expanded), for pinocchio; None for MJCF.
    """

    name: str
    source: str
    joints: tuple[URDFJoint, ...]
    skipped: dict[str, str] = field(default_factory=dict)
    format: str = "urdf"
    text: str | None = field(default=None, repr=False, compare=False)

    @property
    def names(self) -> tuple[str, ...]:
        """Names of :attr:`joints`, in order."""
        return tuple(j.name for j in self.joints)

    def joint(self, name: str) -> URDFJoint:
        """The movable joint called ``name``; raises :class:`DescriptionError` if absent."""
        for j in self.joints:
            if j.name == name:
                return j
        why = f" ({self.skipped[name]})" if name in self.skipped else ""
        raise DescriptionError(f"{self.source}: no actuated joint named {name!r}{why}")

    def has_joint(self, name: str) -> bool:
        """Whether the description declares a joint ``name`` (movable or skipped)."""
        return name in self.names or name in self.skipped


def _number(source: str, joint: str, limit: ET.Element, attr: str) -> float | None:
    raw = limit.get(attr)
    return _finite(source, joint, raw, f"<{limit.tag} {attr}=\"{raw}\">")


def _finite(source: str, joint: str, raw: str | None, what: str) -> float | None:
    if raw is None:
        return None
    try:
        val = float(raw)
    except ValueError:
        val = math.nan
    if not math.isfinite(val):
        raise DescriptionError(f"{source}: joint {joint!r}: {what} must be a finite number")
    return val


def _joint(source: str, elem: ET.Element) -> URDFJoint | str:
    """The joint's limits as written, or the reason it is skipped."""
    name, jtype = elem.get("name"), elem.get("type")
    if not name:
        raise DescriptionError(f"{source}: a <joint> has no name attribute")
    if jtype not in JOINT_TYPES:
        raise DescriptionError(f"{source}: joint {name!r} has type {jtype!r}; expected one of "
                               f"{', '.join(JOINT_TYPES)}")
    mimic = elem.find("mimic")
    if jtype in ("fixed", "floating", "planar"):
        return f"{jtype} joint"
    if mimic is not None:
        return f"mimics {mimic.get('joint')!r}"
    limit = elem.find("limit")
    if limit is None:
        return URDFJoint(name=name, type=jtype, lower=None, upper=None, velocity=None,
                         has_limit=False)
    vals = {a: _number(source, name, limit, a) for a in LIMIT_ATTRIBUTES}
    bounded = jtype in BOUNDED_TYPES
    safety = elem.find("safety_controller")
    found = [] if safety is None else [(k, _number(source, name, safety, k))
                                       for k in SAFETY_ATTRIBUTES]
    return URDFJoint(name=name, type=jtype, lower=vals["lower"] if bounded else None,
                     upper=vals["upper"] if bounded else None, velocity=vals["velocity"],
                     effort=vals["effort"], acceleration=vals["acceleration"],
                     deceleration=vals["deceleration"], jerk=vals["jerk"],
                     safety=tuple((k, v) for k, v in found if v is not None))


def _interfaces(source: str, root: ET.Element,
                ) -> dict[str, list[tuple[str, float | None, float | None]]]:
    """Joint name -> ``(interface, min, max)`` from every ``<ros2_control>`` tag's joints."""
    out: dict[str, list[tuple[str, float | None, float | None]]] = {}
    for joint in root.findall("ros2_control/joint"):
        name = str(joint.get("name"))
        for iface in joint.findall("command_interface"):
            params = {str(p.get("name")): p.text for p in iface.findall("param")}
            kind = str(iface.get("name"))
            lo, hi = (_finite(source, name, (params[k] or "").strip(),
                              f'<command_interface name="{kind}"> param {k} '
                              f'"{(params[k] or "").strip()}"') if k in params else None
                      for k in ("min", "max"))
            if lo is not None or hi is not None:
                out.setdefault(name, []).append((kind, lo, hi))
    return out


def _limiter_off(root: ET.Element) -> dict[str, list[str]]:
    """Joint name -> where ``<limits enable="false"/>`` turns the limiter off (``""``: all)."""
    out: dict[str, list[str]] = {}
    for joint in root.findall("ros2_control/joint"):
        name = str(joint.get("name"))
        where = [("", joint)] + [(str(i.get("name")), i)
                                 for i in joint.findall("command_interface")]
        for iface, elem in where:
            if any(str(t.get("enable", "")).strip().lower() == "false"
                   for t in elem.findall("limits")):
                out.setdefault(name, []).append(iface)
    return out


def is_xacro(root: ET.Element) -> bool:
    """Whether a parsed document uses xacro elements (either xacro namespace)."""
    prefixes = tuple("{" + ns + "}" for ns in XACRO_NAMESPACES)
    return any(str(e.tag).startswith(prefixes) for e in root.iter())


def _model(root: ET.Element, source: str, text: str, fmt: str = "urdf") -> URDFModel:
    if root.tag != "robot":
        raise DescriptionError(f"{source}: not a URDF: the root element is <{root.tag}>, "
                               f"expected <robot>")
    if is_xacro(root):
        raise DescriptionError(f"{source}: this is a xacro file; expand it first "
                               f"(xacro FILE > robot.urdf)")
    joints: list[URDFJoint] = []
    skipped: dict[str, str] = {}
    seen: set[str] = set()
    for elem in root.findall("joint"):  # direct children: not <transmission><joint>
        item = _joint(source, elem)
        name = item.name if isinstance(item, URDFJoint) else str(elem.get("name"))
        if name in seen:
            raise DescriptionError(f"{source}: joint {name!r} is defined twice")
        seen.add(name)
        if isinstance(item, URDFJoint):
            joints.append(item)
        else:
            skipped[name] = item
    bounds, off = _interfaces(source, root), _limiter_off(root)
    joints = [replace(j, interfaces=tuple(bounds.get(j.name, ())),
                      limiter_off=tuple(off.get(j.name, ()))) for j in joints]
    return URDFModel(name=root.get("name", ""), source=source, joints=tuple(joints),
                     skipped=skipped, format=fmt, text=text)


def _parse(text: str, source: str) -> ET.Element:
    try:
        return ET.fromstring(text)
    except ET.ParseError as e:
        raise DescriptionError(f"{source}: malformed XML: {e}") from e


def parse_urdf(text: str, source: str = "<string>") -> URDFModel:
    """Parse URDF XML text (e.g. a ``robot_description`` parameter).

    Args:
        text: The URDF document (xacro must be expanded: see :func:`read_urdf`).
        source: Name used in error messages.

    Returns:
        The movable joints and the skipped ones.

    Raises:
        DescriptionError: Malformed XML, a root other than ``<robot>``, a xacro document, a
            ``<limit>`` attribute that is not a finite number, a joint defined twice.
    """
    return _model(_parse(text, source), source, text)


def read_urdf(path: str | Path, xacro_args: Mapping[str, str] | None = None,
              packages: Mapping[str, str | Path] | None = None) -> URDFModel:
    """Read a URDF file, expanding it first if it is a xacro file.

    Args:
        path: ``.urdf`` or ``.urdf.xacro`` file.
        xacro_args: xacro arguments (``name:=value`` on xacro's command line), e.g.
            ``{"ur_type": "ur10"}``; used only for a xacro file.
        packages: ROS package name -> folder, for ``$(find pkg)`` a xacro file uses (packages
            above the file, with a ``package.xml``, are found without this).

    Returns:
        The movable joints and the skipped ones (:attr:`URDFModel.format` says which).

    Raises:
        DescriptionError: The file is missing or unreadable, xacro expansion fails (or the
            ``xacro`` extra is missing), or :func:`parse_urdf` fails.
    """
    p, text = read_text(path, "URDF file", "URDF")
    root = _parse(text, str(p))
    if p.name.endswith(".xacro") or is_xacro(root):
        from viability.io.xacro import expand_xacro

        text = expand_xacro(p, xacro_args, packages)
        return _model(_parse(text, str(p)), str(p), text, "xacro")
    return _model(root, str(p), text)
