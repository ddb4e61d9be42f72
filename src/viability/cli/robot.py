"""``viability robot``: certified viable constraints for every joint of a robot description.

Reads ``--urdf FILE`` (URDF, xacro or MJCF; or the shipped ``--example ur10``) and an optional
MoveIt or ros2_control ``--limits joint_limits.yaml``, selects joints (``--joints``,
``--exclude``), fills missing limits (``--default-acceleration``, ``--default-velocity``,
``--accel-from-torque``), takes the hard or soft position range (``--position-limits``), builds
each joint's polygon for ``--sides H`` (a velocity band for a continuous joint),
certifies it for the sampling period (``--period``, default 8 ms, or ``--continuous``) and the
controller's integration scheme (``--integration``: ``acceleration``, constant acceleration per
period, for an MPC or an acceleration-level QP; ``velocity``, ``q⁺ = q + T v⁺``, for pink and
mink), and
prints a per-joint table (skipped joints with the reason), the stacked JSON (``--json``) or
writes an NPZ archive (``--npz FILE``); see :mod:`viability.io.export` for both schemas.

Exit status: 0 every joint certified, 1 some joint not certified (the table says which),
2 bad input (one line naming the file or joint).
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import click

from viability.certify import INTEGRATIONS
from viability.cli.options import check_period, period_option
from viability.errors import DescriptionError
from viability.io import EXAMPLES, RobotConstraints, example_path, robot_constraints
from viability.io.describe import parse_defaults
from viability.io.export import save_json, save_npz
from viability.io.merge import POSITION_LIMITS
from viability.sets import MAX_SIDES

__all__ = ["robot"]

_F = Callable[..., Any]


def _interval(lo: float | None, hi: float | None) -> str:
    if lo is None or hi is None:
        return "none"
    return f"[{lo:g}, {hi:g}]"


def format_summary(rc: RobotConstraints, label: str | None = None) -> str:
    """The human-readable report of ``viability robot``: one table row per joint.

    Args:
        rc: The certified constraints.
        label: What to call the input files (default: their paths).
    """
    d = rc.description
    what = ("continuous time (Nagumo)" if rc.period is None
            else f"sampling period T = {rc.period:g} s")
    if rc.integration == "velocity":
        what += ", velocity integration (q+ = q + T v+, as pink and mink)"
    src = label or (d.urdf + (f" + {d.limits_file}" if d.limits_file else ""))
    lines = [f"robot {d.name or '?'} ({src})",
             f"{rc.n} joints, h = {rc.sides} edges per bound, certified for {what}", ""]
    lines += _joint_table(rc)
    lines += _notes(rc)
    return "\n".join(lines)


def _joint_table(rc: RobotConstraints) -> list[str]:
    """The table's header and one row per joint (with its witness, if any)."""
    head = (f"{'joint':<20} {'type':<10} {'q':>10} {'qd':>10} {'qdd':>10} {'rows':>4} "
            f"{'area/max':>8} {'certified':>9} {'margin':>8}")
    lines = [head, "-" * len(head)]
    for j in rc.joints:
        s = j.spec
        ratio = f"{j.area_ratio:8.4f}" if s.bounded else f"{'band':>8}"
        lines.append(f"{s.name:<20} {s.type:<10} {_interval(s.q_min, s.q_max):>10} "
                     f"{_interval(s.v_min, s.v_max):>10} {_interval(s.a_min, s.a_max):>10} "
                     f"{j.A.shape[0]:>4} {ratio} {'yes' if j.certified else 'NO':>9} "
                     f"{j.certificate.worst_margin:8.3g}")
        witness = j.certificate.witness
        if witness is not None:
            lines.append(f"    witness: {getattr(witness, 'reason', witness)}")
    return lines


def _notes(rc: RobotConstraints) -> list[str]:
    """What follows the table: units, torque, skipped joints, the stack and the verdict."""
    d = rc.description
    lines = ["", "units: rad, rad/s, rad/s^2 (m for prismatic); area/max: area over the "
             "maximal set's (Eq. 7);", "margin: worst admissible-acceleration interval "
             "width over the checked vertices [rad/s^2]"]
    if any(not j.spec.bounded for j in rc.joints):
        lines.append("band: a continuous joint's viable set is its velocity band "
                     "(rows on qd only), which is its maximal viable set")
    if d.torque is not None:
        t = d.torque
        lines.append(f"accelerations from torque limits ({t.samples} configurations, margin "
                     f"{t.margin:g}; envelope growth over the second half {t.convergence:.3g}, "
                     f"worst torque ratio on fresh samples {t.check_ratio:.3g}): "
                     f"{t.guarantee}")
    for j in rc.joints:
        lines += [f"note {j.name}: {note}" for note in j.spec.notes]
        if j.spec.ignored:
            lines.append(f"ignored {j.name} (read, not used): {', '.join(j.spec.ignored)}")
    for name, why in d.skipped.items():
        lines.append(f"skipped {name}: {why}")
    m, k = rc.A.shape
    lines.append(f"stacked A x <= b on x = (q_1..q_{rc.n}, qd_1..qd_{rc.n}): A {m} x {k}, "
                 f"{rc.A.nnz} non-zeros")
    if rc.n == 0:
        lines.append("no joint constrained: every movable joint was skipped (reasons above); "
                     "the constraints have no row")
    n_ok = sum(j.certified for j in rc.joints)
    lines.append(f"{n_ok} of {rc.n} joints certified viable" +
                 ("" if rc.certified else " -- NOT all certified"))
    return lines


class _Greedy(click.Option):
    """A ``multiple`` option that also takes the words after it: ``--joints a 'b*' --json``."""

    def add_to_parser(self, parser: Any, ctx: click.Context) -> None:
        super().add_to_parser(parser, ctx)
        opt = getattr(parser, "_long_opt", {}).get(self.opts[0])
        if opt is None:  # pragma: no cover - a click without the private parser table
            return
        previous = opt.process

        def process(value: Any, state: Any) -> None:
            previous(value, state)
            while state.rargs and not state.rargs[0].startswith("-"):
                previous(state.rargs.pop(0), state)

        opt.process = process


def _pairs(option: str, items: tuple[str, ...]) -> dict[str, str]:
    out = {}
    for item in items:
        key, sep, val = item.partition("=")
        if not sep or not key:
            raise click.BadParameter(f"expected NAME=VALUE, got {item!r}", param_hint=option)
        out[key] = val
    return out


def _greedy(*names: str, **kw: Any) -> Callable[[_F], _F]:
    return click.option(*names, cls=_Greedy, multiple=True, **kw)


@click.command()
@click.option("--urdf", "--mjcf", "urdf", type=str, default=None, metavar="FILE",
              help="URDF, xacro (.urdf.xacro, needs the xacro extra) or MJCF (.xml, needs the "
                   "mjcf extra) file.")
@click.option("--example", type=click.Choice(sorted(EXAMPLES)), default=None,
              help="Use a shipped example robot (its URDF and joint_limits.yaml) instead.")
@click.option("--limits", "limits", type=str, default=None, metavar="YAML",
              help="MoveIt joint_limits.yaml: accelerations and overrides (!degrees allowed).")
@click.option("--sides", "-H", type=click.IntRange(2, MAX_SIDES), required=True,
              help="Edges per bound h of each joint's polygon (h = 2 is Eq. 8).")
@period_option(0.008, "Sampling period T [s] to certify for.")
@click.option("--continuous", is_flag=True,
              help="Certify in continuous time (Nagumo) instead of for a period.")
@click.option("--integration", type=click.Choice(INTEGRATIONS), default=None,
              help="How the controller integrates: acceleration (constant per period: MPC, "
                   "acceleration-level QP) or velocity (q+ = q + T v+: pink, mink)  "
                   "[default: acceleration].")
@_greedy("--default-acceleration", metavar="[PATTERN=]A",
         help="+-A [rad/s^2] for joints without an acceleration limit; several "
              "PATTERN=A (name or glob), the first match wins: 'panda_finger*=1' '*=10'.")
@_greedy("--default-velocity", metavar="[PATTERN=]V",
         help="+-V [rad/s] for joints without a velocity limit > 0 (MJCF has none).")
@click.option("--accel-from-torque", is_flag=True,
              help="Derive accelerations from effort limits and inertias (pinocchio, the torque "
                   "extra): every acceleration of the box realisable (sampled over q).")
@click.option("--torque-samples", type=click.IntRange(2), default=16384, show_default=True,
              help="Configurations sampled for --accel-from-torque.")
@click.option("--torque-margin", type=click.FloatRange(0), default=0.1, show_default=True,
              help="Relative margin on the sampled torque envelopes.")
@_greedy("--joints", metavar="PATTERN", help="Constrain only these joints (names or globs).")
@_greedy("--exclude", metavar="PATTERN", help="Do not constrain these joints (names or globs).")
@click.option("--strict", is_flag=True,
              help="Make a joint that would be skipped for a missing limit an error.")
@click.option("--position-limits", type=click.Choice(POSITION_LIMITS), default="hard",
              show_default=True, help="Build the sets on the hard position limits, or on the "
              "soft range (soft_lower/upper_limit, <safety_controller>) inside them.")
@click.option("--order", type=click.Choice(["urdf", "pinocchio"]), default="urdf",
              show_default=True, help="Joint order of the rows: the file's, or pinocchio's "
              "model order (needs the torque extra).")
@_greedy("--xacro-arg", "xacro_args", metavar="NAME=VALUE",
         help="xacro arguments (name:=value), e.g. --xacro-arg name=ur ur_type=ur10.")
@_greedy("--package", "packages", metavar="NAME=DIR",
         help="Folder of a ROS package a xacro file finds with $(find NAME).")
@click.option("--json", "as_json", is_flag=True, help="Print the stacked constraints as JSON.")
@click.option("--npz", "npz", type=str, default=None, metavar="FILE",
              help="Write the stacked constraints to an NPZ archive.")
@click.pass_context
def robot(ctx: click.Context, urdf: str | None, example: str | None, limits: str | None,
          sides: int, period: float, continuous: bool, integration: str | None,
          default_acceleration: tuple[str, ...],
          default_velocity: tuple[str, ...], accel_from_torque: bool, torque_samples: int,
          torque_margin: float, joints: tuple[str, ...], exclude: tuple[str, ...],
          strict: bool, position_limits: str, order: str, xacro_args: tuple[str, ...],
          packages: tuple[str, ...], as_json: bool, npz: str | None) -> None:
    """Certified viable constraints A x <= b for every joint of a URDF, xacro or MJCF.

    x = (q_1..q_n, qd_1..qd_n), joints in file order (or --order pinocchio); a continuous
    joint gets rows on its qd only (its viable set is the velocity band). Joints that cannot
    be constrained (passive, no range, zero velocity) are skipped with the reason. Exit
    status: 0 every joint certified, 1 some joint not certified, 2 bad input.
    """
    _check_usage(urdf, example, as_json, npz, period, continuous, integration)
    urdf, limits, label = _inputs(urdf, example, limits)
    rc = robot_constraints(
        urdf, limits, sides=sides, period=None if continuous else period,
        integration=integration or "acceleration",
        default_acceleration=_defaults("--default-acceleration", default_acceleration),
        default_velocity=_defaults("--default-velocity", default_velocity),
        joints=list(joints) or None, exclude=list(exclude) or None, strict=strict,
        accel_from_torque=accel_from_torque, xacro_args=_pairs("'--xacro-arg'", xacro_args),
        packages=_pairs("'--package'", packages),
        torque_options={"samples": torque_samples, "margin": torque_margin},
        position_limits=position_limits)
    if order == "pinocchio":
        from viability.io.pinocchio import build_model, pinocchio_order

        assert rc.description.model is not None
        rc = rc.reorder(pinocchio_order(rc.names, build_model(rc.description.model)))
    _report(rc, as_json, npz, label)
    ctx.exit(0 if rc.certified else 1)


def _check_usage(urdf: str | None, example: str | None, as_json: bool, npz: str | None,
                 period: float, continuous: bool, integration: str | None) -> None:
    """Raise a usage error for options that cannot go together, or a bad period."""
    if (urdf is None) == (example is None):
        raise click.UsageError("give exactly one of --urdf FILE or --example NAME")
    if as_json and npz is not None:
        raise click.UsageError("--json and --npz cannot be used together")
    if not continuous:
        check_period(period)
    if continuous and integration is not None:
        raise click.UsageError("--integration applies to a sampling period; it cannot be used "
                               "with --continuous")


def _inputs(urdf: str | None, example: str | None,
            limits: str | None) -> tuple[str, str | None, str | None]:
    """``(urdf, limits, label)``: the shipped example's files, or the given ones."""
    label = None
    if example is not None:
        urdf = str(example_path(example))
        label = f"example {example}: {EXAMPLES[example][0]}"
        if limits is None:
            limits = str(example_path(example, "limits"))
            label += f" + {EXAMPLES[example][1]}"
        else:
            label += f" + {limits}"
    assert urdf is not None
    if urdf in EXAMPLES and not Path(urdf).exists():
        raise DescriptionError(f"URDF file not found: {urdf} (for the shipped example, use "
                               f"--example {urdf})")
    return urdf, limits, label


def _report(rc: RobotConstraints, as_json: bool, npz: str | None, label: str | None) -> None:
    """Print the JSON, or write the NPZ (if asked) and print the table."""
    if as_json:
        click.echo(save_json(rc))
    else:
        if npz is not None:
            try:
                save_npz(rc, npz)
            except OSError as e:
                raise DescriptionError(f"cannot write {npz}: {e.strerror or e}") from e
        click.echo(format_summary(rc, label))
        if npz is not None:
            click.echo(f"wrote {npz}")


def _defaults(option: str, items: tuple[str, ...]) -> tuple[tuple[str, float], ...] | None:
    try:
        return parse_defaults(option.lstrip("-").replace("-", "_"), list(items)) or None
    except DescriptionError as e:
        raise click.BadParameter(str(e), param_hint=f"'{option}'") from e


def invoke(args: Sequence[str]) -> tuple[int, str, str, BaseException | None]:
    """Run ``viability ARGS`` in this process: exit status, stdout, stderr, escaped exception.

    The runner of :func:`viability.lab.survey.survey`.
    """
    from click.testing import CliRunner

    from viability.cli.main import cli

    res = CliRunner().invoke(cli, list(args))
    exc = res.exception if not isinstance(res.exception, SystemExit | None) else None
    return int(res.exit_code), res.stdout, res.stderr, exc


def survey_main(argv: Sequence[str] | None = None) -> int:
    """Print the survey table for every example-robot-data URDF (or the files given).

    ``python -m viability.cli.robot [FILE...]``: runs
    :data:`viability.lab.survey.COMMAND` on each file.
    """
    from viability.io import example_robot_urdfs
    from viability.lab.survey import format_table, survey

    args = list(sys.argv[1:] if argv is None else argv)
    paths = [Path(a) for a in args] or example_robot_urdfs()
    click.echo(format_table(survey(paths, invoke)))
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(survey_main())
