"""Run one ``viability robot`` command line over many robot descriptions and tabulate it.

:func:`survey` runs :data:`COMMAND` (the same command line for every file) on every URDF of
the installed ``example-robot-data`` package (the ``robots`` extra) through a *runner* — the
real CLI, :func:`viability.cli.robot.invoke`, which this layer does not import — and
:func:`format_table` prints a markdown table: robot, joints constrained, joints skipped and
why, certified, what happened (exit status, or the error line). An exception other than the
CLI's own exit is counted as a traceback. ``python -m viability.cli.robot`` prints the table
(the files: :func:`viability.io.example_robot_urdfs`).
"""

from __future__ import annotations

import json
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

__all__ = ["COMMAND", "Runner", "SurveyRow", "format_table", "run_one", "survey"]

#: The command line run on every file (``{urdf}`` is replaced by the file).
COMMAND: tuple[str, ...] = ("robot", "--urdf", "{urdf}", "--sides", "4", "--period", "0.008",
                            "--default-acceleration", "10", "--json")

#: Runs CLI arguments: ``(exit status, stdout, stderr, exception escaped or None)``.
Runner = Callable[[Sequence[str]], tuple[int, str, str, BaseException | None]]


@dataclass(frozen=True)
class SurveyRow:
    """What one command did on one file.

    Attributes:
        path: The description file.
        exit_code: The CLI's exit status (0 certified, 1 not all certified, 2 bad input).
        constrained: Joints that got rows.
        skipped: Reason -> count, for joints skipped other than fixed joints.
        fixed: Fixed, floating and planar joints skipped.
        certified: Whether every constrained joint was certified.
        error: The error line (exit 2), or the traceback's last line.
        traceback: Whether an exception escaped the CLI.
    """

    path: str
    exit_code: int
    constrained: int
    skipped: dict[str, int]
    fixed: int
    certified: bool
    error: str
    traceback: bool

    @property
    def robot(self) -> str:
        """File name without ``.urdf``."""
        return Path(self.path).name.removesuffix(".urdf")


_FIX = {'velocity="0"': "--default-velocity V (or max_velocity in --limits)",
        "no velocity": "--default-velocity V (or max_velocity in --limits)",
        "no <limit> (passive)": "--default-velocity V, if it is actuated",
        "no range": "min_position/max_position in --limits"}


def _kind(reason: str) -> str:
    for key, label in (("mimics", "mimic"), ('velocity="0"', 'velocity="0"'),
                       ("no <limit> element", "no <limit> (passive)"),
                       ("without <limit>", "no <limit> (passive)"),
                       ("no position range", "no range"), ("no velocity limit", "no velocity")):
        if key in reason:
            return label
    return reason


def run_one(path: Path, run: Runner, command: Sequence[str] = COMMAND) -> SurveyRow:
    """Run ``command`` on ``path`` through ``run`` and summarise the outcome."""
    args = [a.replace("{urdf}", str(path)) for a in command]
    code, stdout, stderr, exc = run(args)
    doc = json.loads(stdout) if code in (0, 1) and "--json" in args else {}
    skipped = doc.get("skipped", {})
    structural = ("fixed joint", "floating joint", "planar joint")
    kinds = Counter(_kind(r) for r in skipped.values() if r not in structural)
    error = (stderr.strip().splitlines() or [""])[-1] if code == 2 else ""
    if exc is not None:
        error = f"{type(exc).__name__}: {exc}"
    return SurveyRow(path=str(path), exit_code=int(code), constrained=int(doc.get("n", 0)),
                     skipped=dict(kinds), fixed=sum(r in structural for r in skipped.values()),
                     certified=bool(doc.get("certified", False)), error=error,
                     traceback=exc is not None)


def survey(paths: Sequence[Path], run: Runner,
           command: Sequence[str] = COMMAND) -> list[SurveyRow]:
    """:func:`run_one` on every path."""
    return [run_one(p, run, command) for p in paths]


def format_table(rows: Sequence[SurveyRow]) -> str:
    """A markdown table of the rows and a closing tally line."""
    out = ["| robot | constrained | skipped (not fixed) | certified | outcome | flags needed "
           "| to constrain the skipped joints too |", "|---|---:|---|---|---|---|---|"]
    for r in rows:
        skipped = ", ".join(f"{k} x{v}" for k, v in sorted(r.skipped.items())) or "-"
        outcome = ("ok" if r.exit_code == 0 else "NOT certified" if r.exit_code == 1 else
                   r.error.removeprefix("Error: ").replace(r.path, Path(r.path).name))
        fixes = sorted({_FIX[k] for k in r.skipped if k in _FIX})
        out.append(f"| {r.robot} | {r.constrained} | {skipped} | "
                   f"{'yes' if r.certified else 'no'} | {outcome} | "
                   f"{'none' if r.exit_code == 0 else '-'} | {'; '.join(fixes) or '-'} |")
    movable = [r for r in rows if r.constrained or "no revolute" not in r.error]
    ok = sum(r.certified for r in rows)
    out.append(f"\n{ok} of {len(movable)} files with a movable joint certified; "
               f"{len(rows) - len(movable)} without one refused; "
               f"{sum(r.traceback for r in rows)} tracebacks; {len(rows)} files")
    return "\n".join(out)
