"""A campaign as ``viability campaign`` runs it: each kind's runs, timed, in one JSON object.

:func:`campaign_report` runs the one-step and the MPC campaigns (each when it has runs) and
gathers their outcomes (:meth:`~viability.lab.campaign.runs.Outcome.to_dict`, plus
``wall_time_s``) under ``one_step`` and ``mpc``, beside ``steps_per_run`` and ``seed``;
:func:`summary_lines` says what a part saw in words and :func:`is_clean` whether every count
that must be 0 is.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from typing import Any

from viability.lab.campaign.runs import MUST_BE_ZERO, SLOW_REFUSAL_S, run_campaign

__all__ = ["DEFAULT_RUNS", "PART", "campaign_report", "is_clean", "summary_lines"]

#: Runs of the long campaign, per kind (``python -m viability.lab.campaign`` with no option).
DEFAULT_RUNS: dict[str, int] = {"onestep": 10_000, "mpc": 1_000}
#: The report's key of each kind's part.
PART: dict[str, str] = {"onestep": "one_step", "mpc": "mpc"}
#: The counts of a part that must be 0.
_MUST_BE_ZERO = MUST_BE_ZERO


def campaign_report(runs: Mapping[str, int], steps: int, seed: int, workers: int,
                    done: Callable[[str, dict[str, Any]], None] | None = None,
                    batch: int = 0) -> dict[str, Any]:
    """Run each kind's campaign of ``runs[kind]`` runs (none when 0), in the order given.

    Args:
        runs: Kind (``"onestep"``, ``"mpc"``) -> runs.
        steps: Steps per run.
        seed: Master seed of every kind.
        workers: Processes.
        done: Called with each part's key and its entry once it has run.
        batch: ``R >= 1`` runs the one-step part batched, ``R`` loops per case
            (:mod:`~viability.lab.campaign.batched`); its entry then has ``"batched":
            {"replicas": R, "skipped": 0}``.

    Returns:
        ``{"steps_per_run", "seed", "one_step"?, "mpc"?}``, each part an outcome's counts and
        ``wall_time_s``.
    """
    report: dict[str, Any] = {"steps_per_run": steps, "seed": seed}
    for kind, count in runs.items():
        if count <= 0:
            continue
        t0 = time.perf_counter()
        b = batch if kind == "onestep" else 0
        extra: dict[str, Any] = {"batch": b} if b else {}
        out = run_campaign(count, steps, seed, workers, kind=kind, **extra)
        report[PART[kind]] = {**out.to_dict(), "wall_time_s": time.perf_counter() - t0}
        if b:
            report[PART[kind]]["batched"] = {"replicas": b, "skipped": 0}
        if done is not None:
            done(PART[kind], report[PART[kind]])
    return report


def summary_lines(name: str, part: dict[str, Any]) -> list[str]:
    """What one part of :func:`campaign_report` saw: one line, then one per breakdown.

    The first line has every count; then, when there are any, the runs that ran per mode,
    the violating steps and the steps outside the set per label, the runs with a
    deceleration limit, the slow refusals, the
    MPC's fallbacks without faults and the warnings.
    """
    reps = part.get("batched", {}).get("replicas", 0)
    how = f" (batched, {reps} loop{'s' if reps > 1 else ''} per case)" if reps else ""
    lines = [f"{name}{how}: {part['runs']} runs, {part['steps']} steps, {part['violation_steps']} "
             f"violating steps (max {part['max_violation']:.3g}), {part['empty_inside']} empty "
             f"intervals inside, {part['left_set']} steps outside the certified set, "
             f"{part['exceptions']} exceptions, {part['refused']} refused at construction "
             f"({part['wall_time_s']:.0f} s)"]
    if part["ran"]:
        modes: dict[str, int] = {}
        for key, count in part["ran"].items():
            modes[key.split("/")[0]] = modes.get(key.split("/")[0], 0) + count
        lines.append("  runs that ran, per mode: " + ", ".join(
            f"{k} {v}" for k, v in sorted(modes.items())))
    if part.get("violations_by"):
        lines.append("  violating steps, per label: " + ", ".join(
            f"{k} {v}" for k, v in sorted(part["violations_by"].items())))
    if part.get("left_by"):
        lines.append("  steps outside the certified set, per label: " + ", ".join(
            f"{k} {v}" for k, v in sorted(part["left_by"].items())))
    if part.get("decel_runs"):
        lines.append(f"  with a deceleration limit d != a: {part['decel_runs']} runs, "
                     f"{part['decel_steps']} steps, {part['decel_violation_steps']} violating "
                     f"steps (a speeding up, d slowing down)")
    if part.get("slow_refusals"):
        lines.append(f"  {part['slow_refusals']} refusals took more than {SLOW_REFUSAL_S:g} s "
                     f"(slowest {part['refusal_max_s']:.1f} s)")
    if part.get("joint_steps"):
        share = part["fallback_steps"] / part["joint_steps"]
        lines.append(f"  fallbacks without faults (viable modes): {part['fallback_steps']} of "
                     f"{part['joint_steps']} joint-steps ({share:.2%})" + "".join(
                         f", {k} {v}" for k, v in sorted(part["fallbacks_by"].items())))
        for solver, steps in sorted(part.get("backend_steps", {}).items()):
            fb = part.get("backend_fallbacks", {}).get(solver, 0)
            lines.append(f"    {solver}: {fb} of {steps} joint-steps ({fb / steps:.2%})")
    if part.get("warnings"):
        lines.append(f"  {part['warnings']} warnings")
    return lines


def is_clean(report: dict[str, Any]) -> bool:
    """Whether every count that must be 0 is, in every part of ``report``."""
    return all(report[p][k] == 0 for p in PART.values() if p in report for k in _MUST_BE_ZERO)
