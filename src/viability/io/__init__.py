"""Robot descriptions in, solver-ready constraints out.

* :mod:`viability.io.urdf` — joint limits from a URDF's ``<limit>`` elements;
  :mod:`viability.io.xacro` expands xacro (``xacro`` extra), :mod:`viability.io.mjcf` reads
  MuJoCo XML (``mjcf`` extra).
* :mod:`viability.io.moveit` — acceleration limits and overrides from ``joint_limits.yaml``
  (MoveIt, MoveIt 2 and ros2_control shapes, every key of ros2_control's schema);
  :mod:`viability.io.merge` — the ROS 2 precedence, deceleration and soft range.
* :mod:`viability.io.describe` — merging, selection, per-joint defaults, skipped joints and
  every problem at once.
* :mod:`viability.io.torque` — acceleration limits from effort limits and inertias
  (``torque`` extra, pinocchio).
* :mod:`viability.io.robot` — :func:`robot_constraints`: certified ``A x <= b`` for a robot.
* :mod:`viability.io.pinocchio` — the rows in a pinocchio model's own ``q`` / ``v`` layout.
* :mod:`viability.io.export` — numpy, JSON and NPZ (documented schema, loads back), and
  hand-offs to qpsolvers, cvxpy and CasADi (each imported only when its helper is called).
* :mod:`viability.io.trajectory` — a ``JointTrajectory`` from ``ros2 topic echo`` YAML, JSON
  or CSV; :mod:`viability.io.trajectory_check` — every limit excess of it, exactly, as the
  JointTrajectoryController interpolates it.
* :mod:`viability.io.examples` — :func:`example_robots`, the URDFs of ``example-robot-data``
  (``robots`` extra); :func:`example_path`, the robot shipped in this package.

This layer sits beside :mod:`viability.certify`: it uses limits, sets and certify only. A
continuous joint's :class:`~viability.sets.VelocityBand` and its
:class:`~viability.certify.BandCertificate`, and the :class:`~viability.errors.DescriptionError`
every reader raises, live on those floors.

Examples:
    >>> from viability.io import example_path, robot_constraints, to_qpsolvers
    >>> rc = robot_constraints(example_path("ur10"), example_path("ur10", "limits"), sides=3)
    >>> G, h = to_qpsolvers(rc)
    >>> G.shape, h.shape, rc.names[0]
    ((48, 12), (48,), 'shoulder_pan_joint')
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from viability._deprecation import moved_names
from viability.errors import DescriptionError as _DescriptionError
from viability.io.describe import (
    JointProblems,
    JointSpec,
    RobotDescription,
    describe_robot,
    read_description,
)
from viability.io.examples import example_robot_urdfs, example_robots
from viability.io.export import (
    ExportedConstraints,
    as_arrays,
    load_json,
    load_npz,
    save_json,
    save_npz,
    to_casadi,
    to_cvxpy,
    to_qpsolvers,
)
from viability.io.moveit import LimitOverride, parse_joint_limits_yaml, read_joint_limits_yaml
from viability.io.robot import JointConstraints, RobotConstraints, robot_constraints
from viability.io.trajectory import JointTrajectory, parse_trajectory, read_trajectory
from viability.io.trajectory_check import (
    TrajectoryLimits,
    TrajectoryReport,
    check_trajectory,
)
from viability.io.urdf import URDFJoint, URDFModel, parse_urdf, read_urdf

__all__ = [
    "EXAMPLES",
    "ExportedConstraints",
    "JointConstraints",
    "JointProblems",
    "JointSpec",
    "JointTrajectory",
    "LimitOverride",
    "RobotConstraints",
    "RobotDescription",
    "TrajectoryLimits",
    "TrajectoryReport",
    "URDFJoint",
    "URDFModel",
    "as_arrays",
    "check_trajectory",
    "describe_robot",
    "example_path",
    "example_robot_urdfs",
    "example_robots",
    "load_json",
    "load_npz",
    "parse_joint_limits_yaml",
    "parse_trajectory",
    "parse_urdf",
    "read_description",
    "read_joint_limits_yaml",
    "read_trajectory",
    "read_urdf",
    "robot_constraints",
    "save_json",
    "save_npz",
    "to_casadi",
    "to_cvxpy",
    "to_qpsolvers",
]

#: Names that left the package's API (re-exports of other floors, internal steps): still
#: importable from here for one release, with a DeprecationWarning naming their home.
__getattr__ = moved_names(__name__, {
    "BandCertificate": "viability.certify",
    "DescriptionError": "viability.errors",
    "VelocityBand": "viability.sets",
    "build_constraints": "viability.io.robot",
    "certify_band": "viability.certify",
    "parse_defaults": "viability.io.describe",
})

#: Example robots shipped in ``viability/data``: name -> (URDF file, joint_limits.yaml file).
EXAMPLES: dict[str, tuple[str, str]] = {"ur10": ("ur10.urdf", "ur10_joint_limits.yaml")}


def example_path(name: str = "ur10", kind: str = "urdf") -> Path:
    """Path of a shipped example robot's file.

    Args:
        name: Example name, a key of :data:`EXAMPLES` (``"ur10"``: the paper's Eqs. 31–32
            limits on a UR10-like chain, accelerations ±3 rad/s² in its YAML).
        kind: ``"urdf"`` or ``"limits"`` (the ``joint_limits.yaml``).

    Returns:
        The file's path inside the installed package.

    Examples:
        >>> example_path("ur10").name, example_path("ur10", "limits").name
        ('ur10.urdf', 'ur10_joint_limits.yaml')
    """
    if name not in EXAMPLES:
        raise _DescriptionError(f"example must be one of {', '.join(EXAMPLES)}, got {name!r}")
    if kind not in ("urdf", "limits"):
        raise _DescriptionError(f"kind must be 'urdf' or 'limits', got {kind!r}")
    fname = EXAMPLES[name][0 if kind == "urdf" else 1]
    return Path(str(resources.files("viability").joinpath("data", fname)))
