"""``viability check-trajectory``: every limit excess of a joint trajectory, between samples too.

Reads a ``trajectory_msgs/JointTrajectory`` (YAML as ``ros2 topic echo`` prints it, JSON, or
CSV: :mod:`viability.io.trajectory`) and the robot's limits (``--urdf`` and an optional
``--limits joint_limits.yaml``, merged as :func:`~viability.io.describe_robot` does), and
checks the trajectory as the JointTrajectoryController interpolates it
(:mod:`viability.io.trajectory_check`).

Exit status: 0 clean, 1 some finding, 2 bad input (one line naming the file, field or value).
"""

from __future__ import annotations

import click

from viability.cli.options import emit_json
from viability.cli.robot import _defaults, _greedy, _pairs
from viability.io.describe import describe_robot
from viability.io.merge import POSITION_LIMITS
from viability.io.trajectory import read_trajectory
from viability.io.trajectory_check import TrajectoryReport, check_trajectory

__all__ = ["check_trajectory_command", "format_report"]

_UNITS = {"position": "rad", "velocity": "rad/s", "acceleration": "rad/s^2",
          "deceleration": "rad/s^2", "jerk": "rad/s^3", "not_viable": "rad"}


def format_report(report: TrajectoryReport, label: str) -> str:
    """The human-readable report: one line per finding, then the verdict."""
    kinds = ", ".join(f"{n} {m}" for m, n in report.to_dict()["interpolation"].items())
    lines = [f"{label}: {len(report.joints)} joints, {len(report.interpolation)} segments "
             f"({kinds or 'one point'}), {report.duration:g} s"]
    for f in report.findings:
        span = f"{f.start:.6g} s" if f.start == f.end else f"{f.start:.6g}-{f.end:.6g} s"
        what = "stops beyond" if f.kind == "not_viable" else "exceeds"
        lines.append(f"  {f.joint} {f.kind} over {span}: worst {f.value:.6g} at {f.time:.6g} s "
                     f"{what} {f.limit:g} by {f.amount:.3g} {_UNITS[f.kind]}")
    lines.append("clean: no limit is exceeded" if report.clean else
                 f"{len(report.findings)} finding{'s' if len(report.findings) > 1 else ''}")
    return "\n".join(lines)


@click.command("check-trajectory")
@click.argument("trajectory", metavar="FILE", type=str)
@click.option("--urdf", "urdf", type=str, required=True, metavar="URDF",
              help="URDF or xacro file of the robot.")
@click.option("--limits", "limits", type=str, default=None, metavar="YAML",
              help="joint_limits.yaml (MoveIt or ros2_control shape); it wins over the URDF.")
@click.option("--format", "fmt", type=click.Choice(["yaml", "json", "csv"]), default=None,
              help="The file's format  [default: from its suffix, else its content].")
@click.option("--position-limits", type=click.Choice(POSITION_LIMITS), default="hard",
              show_default=True, help="Check against the hard position limits or the soft range.")
@_greedy("--default-acceleration", metavar="[PATTERN=]A",
         help="+-A [rad/s^2] for joints without an acceleration limit.")
@_greedy("--default-velocity", metavar="[PATTERN=]V",
         help="+-V [rad/s] for joints without a velocity limit > 0.")
@_greedy("--xacro-arg", "xacro_args", metavar="NAME=VALUE", help="xacro arguments.")
@_greedy("--package", "packages", metavar="NAME=DIR",
         help="Folder of a ROS package a xacro file finds with $(find NAME).")
@click.option("--tol", type=click.FloatRange(0), default=1e-9, show_default=True,
              help="Relative tolerance: an excess counts above tol * max(1, |limit|).")
@click.option("--json", "as_json", is_flag=True,
              help='Print {"clean", "findings": [{"joint", "time", "kind", "amount", '
                   '"limit", ...}], ...}.')
@click.pass_context
def check_trajectory_command(ctx: click.Context, trajectory: str, urdf: str, limits: str | None,
                             fmt: str | None, position_limits: str,
                             default_acceleration: tuple[str, ...],
                             default_velocity: tuple[str, ...], xacro_args: tuple[str, ...],
                             packages: tuple[str, ...], tol: float, as_json: bool) -> None:
    """Check a JointTrajectory (YAML, JSON or CSV) against a robot's limits, exactly.

    Interpolated as ros2_controllers' JointTrajectoryController does (positions: linear;
    with velocities: cubic; with accelerations: quintic), every position, velocity,
    acceleration, deceleration and jerk excess, and every state from which the joint could
    no longer stop inside its position limits (not_viable), is reported with its joint,
    time and amount. Exit status: 0 clean, 1 findings, 2 bad input.
    """
    traj = read_trajectory(trajectory, fmt)
    desc = describe_robot(
        urdf, limits, _defaults("--default-acceleration", default_acceleration),
        default_velocity=_defaults("--default-velocity", default_velocity),
        joints=list(traj.joint_names), xacro_args=_pairs("'--xacro-arg'", xacro_args),
        packages=_pairs("'--package'", packages), position_limits=position_limits)
    report = check_trajectory(traj, desc, tol=tol)
    if as_json:
        emit_json(report.to_dict())
    else:
        click.echo(format_report(report, trajectory))
    ctx.exit(0 if report.clean else 1)
