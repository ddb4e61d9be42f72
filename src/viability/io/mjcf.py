"""Joints, ranges and actuator limits from MuJoCo XML (MJCF), compiled by :mod:`mujoco`.

The file is compiled with ``mujoco.MjModel.from_xml_path`` (the ``mjcf`` extra), so default
classes, ``<include>``, ``autolimits`` and ``compiler angle="degree"`` are applied exactly as
MuJoCo applies them; ranges come out in radians and metres. Joints are read in the model's
``qpos`` order:

* ``hinge`` joints become ``revolute`` (``limited``, with ``range``) or ``continuous``
  (unlimited); ``slide`` joints become ``prismatic`` (an unlimited one has no range and is
  skipped with that reason). ``ball`` and ``free`` joints are skipped.
* A joint no actuator drives — directly (``joint=``) or through a fixed tendon
  (``tendon=``) — is passive and skipped with that reason. A joint that an ``<equality
  joint>`` ties to another (``joint1`` follows ``joint2``) is skipped like a URDF mimic joint.
* Effort [N m] or [N]: the joint's ``actuatorfrcrange``, else its actuator's ``forcerange``,
  else ``|gear| * ctrlrange`` of a ``motor`` (fixed gain, no bias) actuator.

MJCF has no velocity or acceleration limits: they come from a ``joint_limits.yaml`` or the
defaults (``default_velocity``, ``default_acceleration``), as for a URDF, and every joint left
without one is listed in one error.

:func:`mujoco_from_urdf` goes the other way for a robot that has only a URDF: MuJoCo compiles
it into an ``MjModel`` (for mink, say) with the same joints, ranges and inertias.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

from viability.errors import DescriptionError
from viability.io.urdf import URDFJoint, URDFModel

__all__ = ["MJCF_EXTRA", "mujoco_from_urdf", "read_mjcf"]

#: The install line printed when :mod:`mujoco` is missing.
MJCF_EXTRA = "pip install 'viability[mjcf]'"

_TYPES = {0: "free", 1: "ball", 2: "prismatic", 3: "revolute"}


def _mujoco(path: Path) -> Any:
    try:
        import mujoco
    except ImportError as e:
        raise DescriptionError(f"{path}: reading MJCF needs mujoco: {MJCF_EXTRA}") from e
    return mujoco


def _actuated(mj: Any, m: Any) -> dict[int, float | None]:
    """Joint id -> effort limit (or None), for every joint an actuator drives."""
    out: dict[int, float | None] = {}
    for a in range(m.nu):
        trn, target = int(m.actuator_trntype[a]), int(m.actuator_trnid[a, 0])
        if trn == int(mj.mjtTrn.mjTRN_TENDON):
            start, num = int(m.tendon_adr[target]), int(m.tendon_num[target])
            for w in range(start, start + num):
                if int(m.wrap_type[w]) == int(mj.mjtWrap.mjWRAP_JOINT):
                    out.setdefault(int(m.wrap_objid[w]), None)
            continue
        if trn != int(mj.mjtTrn.mjTRN_JOINT):
            continue
        effort = None
        if m.actuator_forcelimited[a]:
            effort = float(max(abs(m.actuator_forcerange[a]).max(), 0.0))
        elif (m.actuator_ctrllimited[a] and int(m.actuator_gaintype[a]) == 0
              and int(m.actuator_biastype[a]) == 0):
            effort = float(abs(m.actuator_gear[a, 0]) * abs(m.actuator_ctrlrange[a]).max())
        out[target] = effort
    return out


def read_mjcf(path: str | Path) -> URDFModel:
    """Read the joints of an MJCF file (see the module docstring).

    Args:
        path: MuJoCo XML file.

    Returns:
        The movable, actuated joints (``format == "mjcf"``) and the skipped ones.

    Raises:
        DescriptionError: The file is missing, mujoco is not installed, or MuJoCo cannot
            compile it (its message, one line).
    """
    p = Path(path)
    if not p.is_file():
        raise DescriptionError(f"MJCF file not found: {p}")
    mj = _mujoco(p)
    try:
        m = mj.MjModel.from_xml_path(str(p))
    except ValueError as e:
        first = str(e).strip().splitlines()[0] if str(e).strip() else "compile error"
        raise DescriptionError(f"{p}: MuJoCo cannot compile it: {first}") from e
    actuated = _actuated(mj, m)
    coupled = {int(m.eq_obj1id[e]): int(m.eq_obj2id[e]) for e in range(m.neq)
               if int(m.eq_type[e]) == int(mj.mjtEq.mjEQ_JOINT) and int(m.eq_obj2id[e]) >= 0}
    joints: list[URDFJoint] = []
    skipped: dict[str, str] = {}
    for j in range(m.njnt):
        name = mj.mj_id2name(m, mj.mjtObj.mjOBJ_JOINT, j) or f"joint{j}"
        jtype = _TYPES[int(m.jnt_type[j])]
        if jtype in ("free", "ball"):
            skipped[name] = f"{jtype} joint"
        elif j in coupled:
            other = mj.mj_id2name(m, mj.mjtObj.mjOBJ_JOINT, coupled[j])
            skipped[name] = f"follows {other!r} through an <equality joint>"
        elif j not in actuated:
            skipped[name] = "is passive: no actuator drives it"
        else:
            joints.append(_joint(m, j, name, jtype, actuated[j]))
    model_name = bytes(m.names).split(b"\0", 1)[0].decode()  # names[0] is <mujoco model>
    return URDFModel(name=model_name, source=str(p), joints=tuple(joints), skipped=skipped,
                     format="mjcf")


def _joint(m: Any, j: int, name: str, jtype: str, effort: float | None) -> URDFJoint:
    if m.jnt_actfrclimited[j]:
        effort = float(abs(m.jnt_actfrcrange[j]).max())
    limited = bool(m.jnt_limited[j])
    if jtype == "revolute" and not limited:
        return URDFJoint(name, "continuous", None, None, None, effort)
    lo, hi = (float(m.jnt_range[j, 0]), float(m.jnt_range[j, 1])) if limited else (None, None)
    return URDFJoint(name, jtype, lo, hi, None, effort)


def mujoco_from_urdf(urdf: str | Path, meshes: bool = False) -> Any:
    """Compile a URDF into a ``mujoco.MjModel`` (the ``mjcf`` extra).

    MuJoCo reads the URDF's joints, ranges, inertias and ``<mimic>`` joints (as equalities).
    Visual and collision meshes are dropped unless ``meshes``: a URDF's ``package://`` meshes
    are rarely where MuJoCo looks for assets. Static bodies are kept (``fusestatic="false"``),
    so every link of the URDF is a body of the model.

    Args:
        urdf: The URDF file.
        meshes: Keep the ``<visual>`` and ``<collision>`` elements.

    Returns:
        The compiled model.

    Raises:
        DescriptionError: The file is missing or unreadable, mujoco is not installed, or
            MuJoCo cannot compile it (its message, one line).

    Examples:
        The Panda of ``example-robot-data`` (the ``robots`` extra), as ``docs/ik.md`` runs it:

        >>> from viability.io import example_robots
        >>> model = mujoco_from_urdf(example_robots()["panda.urdf"])  # doctest: +SKIP
        >>> model.njnt  # seven arm joints, two fingers  # doctest: +SKIP
        9
    """
    p = Path(urdf)
    if not p.is_file():
        raise DescriptionError(f"URDF file not found: {p}")
    mj = _mujoco(p)
    try:
        root = ET.parse(p).getroot()
    except ET.ParseError as e:
        raise DescriptionError(f"{p}: not well-formed XML: {e}") from e
    if not meshes:
        for link in root.iter("link"):
            for tag in ("visual", "collision"):
                for elem in link.findall(tag):
                    link.remove(elem)
    ET.SubElement(ET.SubElement(root, "mujoco"), "compiler", fusestatic="false")
    try:
        return mj.MjModel.from_xml_string(ET.tostring(root, encoding="unicode"))
    except ValueError as e:
        first = str(e).strip().splitlines()[0] if str(e).strip() else "compile error"
        raise DescriptionError(f"{p}: MuJoCo cannot compile it: {first}") from e
