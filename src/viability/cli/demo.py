"""``viability demo ik``: the Panda driven into joint 4's limit and back, in three IK stacks.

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

__all__ = ["demo", "ik", "plot_ik_demo", "range_note"]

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
