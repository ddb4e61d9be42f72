"""``viability plot``: the viable sets of one joint, drawn to a PNG (or any matplotlib format)."""

from __future__ import annotations

from pathlib import Path

import click

from viability.cli.options import joint_limit_options, limits_from_options, prepare_out_file
from viability.sets.polygon import MAX_SIDES

__all__ = ["plot"]


@click.command()
@joint_limit_options
@click.option("--sides", "-H", type=click.IntRange(2, MAX_SIDES), multiple=True,
              default=(3, 4), show_default=True, help="Polygon edges per bound h (repeatable).")
@click.option("--quarter", is_flag=True, help="Zoom on the first-quarter detail (Figs. 3-4).")
@click.option("--no-maximal", is_flag=True, help="Do not draw the maximal set (Eq. 7).")
@click.option("--no-eq8", is_flag=True, help="Do not draw the linear set (Eq. 8).")
@click.option("--out", "out", type=click.Path(dir_okay=False, path_type=Path), required=True,
              help="Output file; its suffix picks the format (.png, .pdf, .svg, ...), none "
                   "means PNG. It is written exactly where given.")
def plot(q_max: float, q_min: float | None, v_max: float, v_min: float | None, a_max: float,
         a_min: float | None, sides: tuple[int, ...], quarter: bool, no_maximal: bool,
         no_eq8: bool, out: Path) -> None:
    """Draw the maximal, Eq. 8 and optimal polygon sets of one joint in the (q, qd) plane."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from viability.plots import plot_joint_sets

    lim = limits_from_options(q_max, q_min, v_max, v_min, a_max, a_min)
    fmt = _format(out)
    prepare_out_file(out)
    fig, ax = plt.subplots(figsize=(8.5, 5))
    try:
        plot_joint_sets(ax, lim, sides=sides, maximal=not no_maximal, eq8=not no_eq8,
                        quarter=quarter)
        ax.set_title(f"viable sets, q in [{lim.q_min:g}, {lim.q_max:g}] rad, "
                     f"qd in [{lim.v_min:g}, {lim.v_max:g}] rad/s, "
                     f"qdd in [{lim.a_min:g}, {lim.a_max:g}] rad/s^2", fontsize="medium")
        fig.tight_layout()
        fig.savefig(out, dpi=110, format=fmt)
    except OSError as e:
        raise click.BadParameter(f"cannot write {out}: {e.strerror or e}",
                                 param_hint="'--out'") from e
    finally:
        plt.close(fig)
    click.echo(f"wrote {out} ({fmt.upper()})")


def _format(out: Path) -> str:
    """The image format of ``out``: its suffix, PNG without one; a usage error if unknown."""
    from matplotlib.backend_bases import FigureCanvasBase

    fmt = out.suffix[1:].lower() or "png"
    known = FigureCanvasBase.get_supported_filetypes()
    if fmt not in known:
        raise click.BadParameter(f"unsupported format '.{fmt}' of {out}; use one of "
                                 f"{', '.join('.' + k for k in sorted(known))}",
                                 param_hint="'--out'")
    return fmt
