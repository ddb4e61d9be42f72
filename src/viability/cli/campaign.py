"""``viability campaign``: the closed-loop fuzz campaign of the guarantee.

``viability campaign`` runs the long campaign (10,000 one-step runs and 1,000 MPC runs of 500
steps, seed 2026, two processes: :mod:`viability.lab.campaign`) and prints one line per
campaign; ``--runs N`` (N >= 1) runs one campaign of N runs (the one-step recipe, or the MPC
with ``--mpc``); ``--one-step-runs``/``--mpc-runs`` set each campaign's runs (0 skips it; not
both).
``--batched [R]`` runs the one-step loops through the batch filter
(:mod:`viability.lab.campaign.batched`), R loops per case (default 8; the runs then count
loops). ``--json`` prints one JSON object instead; ``--json FILE`` writes it to FILE and prints the
lines. ``python -m viability.lab.campaign`` is the same command.

Exit status: 0 when every count that must be 0 is (violations, empty intervals inside a
certified set, steps outside it, exceptions, warnings), 1 otherwise, 2 bad input.
"""

from __future__ import annotations

import json
from pathlib import Path

import click

from viability.cli.options import InputError, emit_json, prepare_out_file

__all__ = ["campaign"]


def _runs(runs: int | None, mpc: bool, one_step_runs: int | None,
          mpc_runs: int | None) -> dict[str, int]:
    """Kind -> runs, from the options (see the module docstring)."""
    from viability.lab.campaign.summary import DEFAULT_RUNS

    if runs is not None and (one_step_runs is not None or mpc_runs is not None):
        raise click.BadParameter("counts the runs of one campaign and cannot be combined "
                                 "with --one-step-runs or --mpc-runs", param_hint="'--runs'")
    if mpc and one_step_runs is not None:
        raise click.BadParameter("cannot be combined with --mpc, which runs only the MPC campaign",
                                 param_hint="'--one-step-runs'")
    if mpc:
        kinds = {"mpc": next(n for n in (runs, mpc_runs, DEFAULT_RUNS["mpc"]) if n is not None)}
    elif runs is not None:
        kinds = {"onestep": runs}
    else:
        kinds = {"onestep": DEFAULT_RUNS["onestep"] if one_step_runs is None else one_step_runs,
                 "mpc": DEFAULT_RUNS["mpc"] if mpc_runs is None else mpc_runs}
    if not any(kinds.values()):
        raise click.BadParameter("no runs to run: give at least one campaign a count >= 1",
                                 param_hint="'--mpc-runs'" if mpc else
                                 "'--one-step-runs' / '--mpc-runs'")
    return kinds


@click.command()
@click.option("--runs", type=click.IntRange(min=1), default=None, metavar="N",
              help="Run one campaign of N runs: the one-step recipe's, or the MPC's with --mpc.")
@click.option("--mpc", is_flag=True, help="Run only the MPC campaign (--runs or --mpc-runs runs).")
@click.option("--one-step-runs", type=click.IntRange(min=0), default=None, metavar="N",
              help="Runs of the one-step recipe (default 10000; 0 skips it).")
@click.option("--mpc-runs", type=click.IntRange(min=0), default=None, metavar="N",
              help="Runs of the MPC (default 1000; 0 skips it).")
@click.option("--steps", type=click.IntRange(min=1), default=500, show_default=True, metavar="K",
              help="Steps per run.")
@click.option("--seed", type=click.IntRange(min=0), default=2026, show_default=True, metavar="S",
              help="Master seed (a campaign is reproducible for a seed and a --workers).")
@click.option("--workers", type=click.IntRange(min=1), default=2, show_default=True, metavar="W",
              help="Processes (1 runs in this one).")
@click.option("--batched", "batched", type=click.IntRange(min=1), is_flag=False, flag_value=8,
              default=None, metavar="[R]", help="Run the one-step loops through the batch "
              "filter (BatchStepBounds), R loops per case (default 8).")
@click.option("--json", "json_out", is_flag=False, flag_value="-", default=None,
              metavar="[FILE]", help="Print one JSON object instead of the lines; with FILE, "
              "write it there and print the lines.")
@click.pass_context
def campaign(ctx: click.Context, runs: int | None, mpc: bool, one_step_runs: int | None,
             mpc_runs: int | None, steps: int, seed: int, workers: int,
             batched: int | None, json_out: str | None) -> None:
    """Random closed loops that push at the limits, with faults, each step checked exactly.

    One-step runs: safe_input on a saturated-PD or bang-bang wish, faults in the wish. MPC
    runs: two joints, every position mode, both backends, faults in the solver. Each prints
    its runs, steps, violations (at and between samples), empty intervals inside a certified
    set, steps outside it, exceptions and refusals at construction.
    """
    from viability.lab.campaign.summary import campaign_report, is_clean, summary_lines

    kinds = _runs(runs, mpc, one_step_runs, mpc_runs)
    if batched is not None and not kinds.get("onestep"):
        raise click.BadParameter("batches the one-step runs: give them a count >= 1 (not "
                                 "--mpc)", param_hint="'--batched'")
    path = None if json_out in (None, "-") else prepare_out_file(Path(str(json_out)), "--json")
    quiet = json_out == "-"
    report = campaign_report(kinds, steps, seed, workers, done=None if quiet else (
        lambda name, part: click.echo("\n".join(summary_lines(name, part)))),
        batch=batched or 0)
    if path is not None:
        try:
            path.write_text(json.dumps(report, indent=1), encoding="utf-8")
        except OSError as e:
            raise InputError(f"cannot write {path}: {e.strerror or e}") from e
    if quiet:
        emit_json(report)
    ctx.exit(0 if is_clean(report) else 1)
