"""``viability demo ik`` (the Panda in three IK stacks) and ``viability demo rl`` (many robots).

``viability demo rl``: thousands of simulated arms driven by a random or adversarial policy,
their actions made legal by the certified batch filter and by the clipping baselines
(:mod:`viability.lab.demos.rl`); exit 0 when the filter had no violation and no step outside
the certified sets, 1 otherwise, 2 bad input.

``viability demo ik``: the Panda driven into joint 4's limit and back, in three IK stacks.

For each stack — an acceleration-level QP, pink, mink — three limit variants side by side:
the stack's own limits, the one-step boxes of Eqs. 4–6, and ``viability``'s certified sets
(:mod:`viability.lab.demos.ik` describes the setting). Prints a table (or ``--json``); with
``--out DIR`` also writes ``DIR/ik_demo.json`` and the figure ``DIR/ik_demo.png`` (joint 4's
position against its limits, joint 4 in the phase plane with its set, every arm joint within
its range). A stack whose package is missing is skipped with the line to install it.

Exit status: 0 when every ``viability`` run had no infeasible step and no limit violation,
1 otherwise, 2 bad input (or no example-robot-data).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import click
import numpy as np

from viability.cli.options import emit_json, prepare_out_dir

__all__ = ["demo", "ik", "plot_ik_demo", "plot_rl_demo", "range_note", "rl"]

#: Violations at most this [rad] count as none (round-off of the position update).
NO_VIOLATION = 1e-9

_STYLE = {"reference": dict(color="0.6", lw=2.2, label="reference"),
          "own": dict(color="tab:purple", ls="-.", lw=1.4, label="own limits"),
          "box": dict(color="tab:orange", ls="--", lw=1.4, label="box (Eqs. 4-6)"),
          "viability": dict(color="tab:green", ls="-", lw=1.6, label="viability")}
_TITLE = {"qp": "acceleration-level QP", "pink": "pink", "mink": "mink"}


@click.group()
def demo() -> None:
    """Runnable demos of viability inside other stacks."""


@demo.command()
@click.option("--quick", is_flag=True, help="The short run (2.4 s of motion instead of 6.4 s).")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object instead of the table.")
@click.option("--out", "out", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Also write ik_demo.json and the figure ik_demo.png (plot extra) here.")
@click.pass_context
def ik(ctx: click.Context, quick: bool, as_json: bool, out: Path | None) -> None:
    """The Panda driven into joint 4's limit and back: qp, pink and mink, three limits each.

    Table: infeasible steps, worst overshoot of the position limits at and between samples,
    worst excess over the acceleration limits, RMS tracking error, median step time.
    """
    from viability.lab.demos.ik import format_table, run_demo

    if out is not None:
        prepare_out_dir(out)
    result = run_demo(quick=quick, progress=None if as_json else
                      (lambda m: click.echo(f"running {m}", err=True)))
    data = result.to_dict()
    if out is not None:
        (out / "ik_demo.json").write_text(json.dumps(data, indent=2, allow_nan=False) + "\n")
        plot_ik_demo(result, out / "ik_demo.png")
    if as_json:
        emit_json(data)
    else:
        click.echo(format_table(result))
        if out is not None:
            click.echo(f"wrote {out / 'ik_demo.json'} and {out / 'ik_demo.png'}")
    ours = [r for r in data["runs"] if r["limits"] == "viability"]
    ok = bool(ours) and all(r["infeasible_steps"] == 0 and r["max_violation"] <= NO_VIOLATION
                            for r in ours)
    ctx.exit(0 if ok else 1)


def plot_ik_demo(result: Any, path: Path) -> list[str]:
    """Draw the demo's figure: per stack, joint 4 over time, in the phase plane, all joints.

    Args:
        result: A :class:`viability.lab.demos.ik.IKDemo`.
        path: Output PNG.

    Returns:
        The words of the bottom panels (title, then note, per stack).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from viability.lab.demos.ik import JOINTS, LIMITED, SCHEME, panda_constraints
    from viability.lab.demos.ik import STACKS as ORDER

    stacks = [s for s in ORDER if any(r.stack == s for r in result.runs)]
    fig, axes = plt.subplots(3, len(stacks), figsize=(5.2 * len(stacks), 11), squeeze=False)
    j = JOINTS.index(LIMITED)
    words: list[str] = []
    try:
        for col, stack in enumerate(stacks):
            runs = {r.limits: r for r in result.runs if r.stack == stack}
            joint = panda_constraints(SCHEME[stack]).joints[j]
            _positions(axes[0, col], runs, j, f"{_TITLE[stack]}: {LIMITED}")
            _phase(axes[1, col], runs, j, joint, SCHEME[stack])
            words += _ranges(axes[2, col], runs.get("viability"), JOINTS)
        handles, labels = axes[0, 0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize="small")
        fig.tight_layout(rect=(0, 0.03, 1, 1))
        fig.savefig(path, dpi=110)
    finally:
        plt.close(fig)
    return words


def _positions(ax: Any, runs: dict[str, Any], j: int, title: str) -> None:
    any_run = next(iter(runs.values()))
    ax.plot(any_run.t, any_run.q_ref[:, j], **_STYLE["reference"])
    for name, run in runs.items():
        ax.plot(run.t, run.q[:, j], **_STYLE[name])
    for q in (any_run.limits_lo[0, j], any_run.limits_hi[0, j]):
        ax.axhline(q, color="black", lw=0.9)
    ax.set(title=title, xlabel="t [s]", ylabel="q [rad]")
    ax.grid(True, alpha=0.3)


def _phase(ax: Any, runs: dict[str, Any], j: int, joint: Any, scheme: str) -> None:
    from viability.plots import plot_joint_sets

    lim = joint.spec.limits()
    plot_joint_sets(ax, lim, sides=(), eq8=False, legend=False,
                    polygons={f"certified set ({scheme} scheme)": joint.viable_set})
    for name, run in runs.items():
        ax.plot(run.q[:, j], run.v[:, j], **_STYLE[name])
    for q in (lim.q_min, lim.q_max):
        ax.axvline(q, color="black", lw=0.9)
    ax.set(title=f"phase plane, {scheme} integration")
    ax.set_xlim(lim.q_min - 0.25, lim.q_max + 0.25)
    ax.set_ylim(1.15 * lim.v_min, 1.15 * lim.v_max)
    ax.legend(fontsize="x-small", loc="lower left")


def range_note(run: Any) -> str:
    """How far the run's arm joints went past their position limits, or how close they came.

    Both as fractions of each joint's range, at and between samples; the excursion is never
    negative (0 when no limit was passed), and the closest approach is stated apart.

    Args:
        run: A :class:`viability.lab.demos.ik.IKRun`.

    Returns:
        Two lines: the largest excursion past a limit (``0 (none passed)`` when none) and,
        when none was passed, the closest approach to one, naming the joint.
    """
    from viability.lab.demos.ik import JOINTS

    span = run.limits_hi[0] - run.limits_lo[0]
    past = run.position_excess() / span
    if float(past.max()) > 0.0:
        j = int(np.argmax(past))
        return (f"largest excursion past a limit:\n{past[j]:.2e} of the range "
                f"({JOINTS[j].replace('panda_', '')})")
    clear = run.limit_clearance() / span
    j = int(np.argmin(clear))
    return (f"largest excursion past a limit: 0 (none passed)\nclosest approach to a limit: "
            f"{clear[j]:.2e} of the range ({JOINTS[j].replace('panda_', '')})")


def _ranges(ax: Any, run: Any, names: tuple[str, ...]) -> list[str]:
    """Every arm joint's position over its range; returns the panel's title and note."""
    if run is None:
        ax.set_axis_off()
        return []
    lo, hi = run.limits_lo[0], run.limits_hi[0]
    frac = (run.q - lo) / (hi - lo)
    for i, name in enumerate(names):
        ax.plot(run.t, frac[:, i], lw=1.0, label=name.replace("panda_", ""))
    ax.axhline(0.0, color="black", lw=0.9)
    ax.axhline(1.0, color="black", lw=0.9)
    inside = float(run.position_excess().max()) == 0.0
    title = ("viability: every arm joint in its range" if inside else
             "viability: arm joints against their ranges")
    ax.set(title=title, xlabel="t [s]", ylabel="(q - q_min) / (q_max - q_min)",
           ylim=(-0.08, 1.08))
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="x-small", ncol=4, loc="lower right")
    note = range_note(run)
    ax.text(0.01, 0.17, note, transform=ax.transAxes, fontsize="x-small", va="bottom",
            bbox={"facecolor": "white", "alpha": 0.85, "lw": 0})
    return [title, note]


@demo.command()
@click.option("--envs", type=click.IntRange(min=1), default=4096, show_default=True,
              help="Parallel environments N.")
@click.option("--steps", type=click.IntRange(min=1), default=1000, show_default=True,
              help="Steps K of T = 8 ms.")
@click.option("--robot", type=click.Choice(["panda", "ur10"]), default="panda",
              show_default=True, help="The arm (panda: example-robot-data; ur10: shipped).")
@click.option("--policy", type=click.Choice(["random", "adversarial"]), default="adversarial",
              show_default=True, help="Random held commands, or full command at the nearest "
              "limit.")
@click.option("--action", type=click.Choice(["acceleration", "velocity", "position_delta"]),
              default="acceleration", show_default=True, help="What the policy commands.")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="Seed of the starts and the policy's draws (the same for every filter).")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object instead of the table.")
@click.option("--plot", "plot", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Also draw the figure (PNG; the plot extra, matplotlib) to this file.")
@click.pass_context
def rl(ctx: click.Context, envs: int, steps: int, robot: str, policy: str, action: str,
       seed: int, as_json: bool, plot: Path | None) -> None:
    """N arms for K steps under a policy that ignores the limits: filter against clipping.

    Filters: viability (the certified box), clip (the action to its range), box (the one-step
    box of the next sample), clamp (clip, then the state clamped to its ranges). Table:
    joint-steps that broke a limit, environments hit, joint-steps outside the certified set,
    mean action change, median filter step time.
    """
    from viability.cli.options import InputError
    from viability.lab.demos.rl import format_table, run_demo

    if plot is not None:
        try:
            import matplotlib  # noqa: F401
        except ImportError as e:
            raise InputError("--plot needs matplotlib: pip install 'viability[plot]'") from e
        if not plot.parent.is_dir():
            raise InputError(f"--plot: the folder {str(plot.parent)!r} does not exist")
    from viability.errors import DescriptionError

    try:
        result = run_demo(envs=envs, steps=steps, robot=robot, policy=policy, action=action,
                          seed=seed, progress=None if as_json else
                          (lambda m: click.echo(f"running {m}", err=True)))
    except DescriptionError as e:  # the Panda without example-robot-data
        raise InputError(f"--robot {robot}: {e}") from e
    if plot is not None:
        plot_rl_demo(result, plot)
    if as_json:
        emit_json(result.to_dict())
    else:
        click.echo(format_table(result))
        if plot is not None:
            click.echo(f"wrote {plot}")
    ours = [r for r in result.runs if r.filter == "viability"]
    ok = bool(ours) and all(r.violations == 0 and r.outside_steps == 0 for r in ours)
    ctx.exit(0 if ok else 1)


_RL_STYLE = {"viability": dict(color="tab:green", lw=1.6),
             "clip": dict(color="tab:red", ls="--", lw=1.2),
             "box": dict(color="tab:orange", ls="-.", lw=1.2),
             "clamp": dict(color="tab:purple", ls=":", lw=1.4)}


def plot_rl_demo(result: Any, path: Path) -> None:
    """Draw ``demo rl``'s figure: one joint of environment 0 under each filter; the counts.

    Args:
        result: A :class:`viability.lab.demos.rl.RLDemo`.
        path: Output PNG.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from viability.lab.demos.rl import PERIOD, TRACE_JOINT

    j = TRACE_JOINT[result.robot]
    lim = result.limits
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.6))
    try:
        t = PERIOD * np.arange(result.steps + 1)
        for r in result.runs:
            axes[0].plot(t, r.trace_q, label=r.filter, **_RL_STYLE[r.filter])
            axes[1].plot(r.trace_q, r.trace_v, label=r.filter, **_RL_STYLE[r.filter])
        for q in (lim.q_min[j], lim.q_max[j]):
            axes[0].axhline(q, color="black", lw=0.9)
            axes[1].axvline(q, color="black", lw=0.9)
        for v in (lim.v_min[j], lim.v_max[j]):
            axes[1].axhline(v, color="black", lw=0.9)
        span, vspan = lim.q_max[j] - lim.q_min[j], lim.v_max[j] - lim.v_min[j]
        axes[0].set_ylim(lim.q_min[j] - 0.4 * span, lim.q_max[j] + 0.4 * span)
        axes[1].set_xlim(lim.q_min[j] - 0.4 * span, lim.q_max[j] + 0.4 * span)
        axes[1].set_ylim(lim.v_min[j] - 0.4 * vspan, lim.v_max[j] + 0.4 * vspan)
        name = result.joints[j]
        axes[0].set(title=f"{name} of environment 0, {result.policy} policy", xlabel="t [s]",
                    ylabel="q [rad]")
        axes[1].set(title="phase plane", xlabel="q [rad]", ylabel="q̇ [rad/s]")
        names = [r.filter for r in result.runs]
        counts = [r.violations for r in result.runs]
        outside = [r.outside_steps for r in result.runs]
        x = np.arange(len(names))
        axes[2].bar(x - 0.2, np.maximum(counts, 0.5), 0.4, label="violations", color="tab:red")
        axes[2].bar(x + 0.2, np.maximum(outside, 0.5), 0.4, label="outside the set",
                    color="tab:gray")
        for i, (c, o) in enumerate(zip(counts, outside, strict=True)):
            axes[2].text(i - 0.2, max(c, 0.5), _short(c), ha="center", va="bottom",
                         fontsize="x-small")
            axes[2].text(i + 0.2, max(o, 0.5), _short(o), ha="center", va="bottom",
                         fontsize="x-small")
        axes[2].set_yscale("log")
        axes[2].set_xticks(x, names)
        axes[2].set(title=f"joint-steps of {result.envs:,} environments x {result.steps:,} "
                    f"steps", ylabel="joint-steps")
        for ax in axes:
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize="x-small")
        fig.tight_layout()
        fig.savefig(path, dpi=110)
    finally:
        plt.close(fig)


def _short(count: int) -> str:
    """``26597945`` -> ``"26.6 M"``; small counts as they are."""
    for scale, unit in ((1e9, "G"), (1e6, "M"), (1e3, "k")):
        if count >= scale:
            return f"{count / scale:.3g} {unit}"
    return str(count)
