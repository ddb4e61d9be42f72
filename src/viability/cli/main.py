"""Entry point of the ``viability`` command: a click group whose commands load lazily.

Each command lives in its own module of :mod:`viability.cli` and is imported only when run,
so ``viability polygon`` never imports matplotlib or osqp. Bad input exits with status 2 and
one line naming the parameter (click's usage errors are cut to their ``Error:`` line, without
the usage and help hint); a :class:`~viability.errors.ViabilityError` raised inside a command
is reported the same way.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
from typing import Any, NoReturn

try:
    import click
except ImportError:  # pragma: no cover - exercised only without the cli extra
    click = None  # type: ignore[assignment]

__all__ = ["COMMANDS", "main"]

#: Command name -> (module, attribute, one-line help).
COMMANDS: dict[str, tuple[str, str, str]] = {
    "polygon": ("viability.cli.polygon", "polygon", "Optimal viable polygon of one joint."),
    "polytope": ("viability.cli.polytope", "polytope",
                 "Certified viable polytope of one jerk-limited joint."),
    "tables": ("viability.cli.tables", "tables", "The paper's Tables 1-2, ours beside theirs."),
    "verify": ("viability.cli.verify", "verify", "Certify a polygon for a sampling period."),
    "robot": ("viability.cli.robot", "robot", "Certified constraints for every joint of a URDF."),
    "check-trajectory": ("viability.cli.trajectory", "check_trajectory_command",
                         "Every limit excess of a JointTrajectory, between samples too."),
    "plot": ("viability.cli.plot", "plot", "Draw the viable sets of one joint to a PNG."),
    "reproduce": ("viability.cli.reproduce", "reproduce",
                  "Reproduce the paper's experiments (report, JSON, figures)."),
    "bench": ("viability.cli.bench", "bench", "Benchmarks against the baselines."),
    "campaign": ("viability.cli.campaign", "campaign",
                 "Closed-loop fuzz campaign of the guarantee (limits, faults)."),
    "demo": ("viability.cli.demo", "demo", "Demos: 'demo ik', the Panda in qp, pink and mink; "
                                           "'demo rl', thousands of arms."),
}


if click is not None:
    #: Raised by click >= 8.2 for a bare ``viability``: its message is the whole help text.
    _NO_ARGS_HELP: tuple[type[Exception], ...] = tuple(
        e for e in (getattr(click.exceptions, "NoArgsIsHelpError", None),) if e is not None)

    class LazyGroup(click.Group):
        """A group that imports a command's module only when the command is used."""

        def list_commands(self, ctx: click.Context) -> list[str]:
            return [name for name, (mod, _, _) in COMMANDS.items() if _module_exists(mod)]

        def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
            if cmd_name not in COMMANDS:
                return None
            mod, attr, _ = COMMANDS[cmd_name]
            if not _module_exists(mod):
                return None
            cmd = getattr(importlib.import_module(mod), attr)
            return cmd if isinstance(cmd, click.Command) else None

        def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
            rows = [(name, COMMANDS[name][2]) for name in self.list_commands(ctx)]
            with formatter.section("Commands"):
                formatter.write_dl(rows)

        def make_context(self, info_name: str | None, args: list[str],
                         parent: click.Context | None = None, **extra: Any) -> click.Context:
            try:
                return super().make_context(info_name, args, parent=parent, **extra)
            except _NO_ARGS_HELP:
                raise  # click prints the help itself
            except click.UsageError as e:
                _fail(e.format_message(), e.exit_code)

        def invoke(self, ctx: click.Context) -> Any:
            from viability.errors import ViabilityError

            try:
                return super().invoke(ctx)
            except click.UsageError as e:
                _fail(e.format_message(), e.exit_code)
            except ViabilityError as e:
                _fail(str(e), 2)

    @click.group(cls=LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
    @click.version_option(package_name="viability")
    def cli() -> None:
        """Certified viable joint-limit constraints for MPC and QP controllers."""


def _fail(message: str, code: int) -> NoReturn:
    """Print ``Error: message`` as the one line of a usage error and exit with ``code``."""
    click.echo(f"Error: {message}", err=True)
    raise click.exceptions.Exit(code)


def _module_exists(mod: str) -> bool:
    return importlib.util.find_spec(mod) is not None


def main(argv: list[str] | None = None) -> None:
    """Run the CLI (``argv`` defaults to ``sys.argv[1:]``)."""
    if click is None:
        sys.stderr.write("viability: the CLI needs the 'cli' extra: pip install 'viability[cli]'\n")
        raise SystemExit(2)
    cli.main(args=argv, prog_name="viability")


if __name__ == "__main__":  # pragma: no cover
    main()
