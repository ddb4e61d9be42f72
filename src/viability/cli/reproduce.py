"""``viability reproduce``: the paper's experiments, report, JSON and figures in one command."""

from __future__ import annotations

import time
from pathlib import Path

import click

__all__ = ["reproduce"]


@click.command()
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path),
              default=Path("out"), show_default=True, help="Output directory.")
@click.option("--quick", is_flag=True, help="Skip the sensitivity re-runs (f and joint lag).")
@click.option("--no-progress", is_flag=True, help="Do not draw the progress bar.")
def reproduce(out_dir: Path, quick: bool, no_progress: bool) -> None:
    """Run Sections 4-5 of the paper; write report.md, results.json and PNG figures."""
    from tqdm import tqdm

    from viability.cli.options import prepare_out_dir
    from viability.lab.paper.report import build_report, report_steps

    prepare_out_dir(out_dir)
    t0 = time.perf_counter()
    with tqdm(total=report_steps(quick), desc="reproduce", unit="step",
              disable=no_progress) as bar:
        def tick(label: str) -> None:
            bar.set_postfix_str(label)
            bar.update(1)

        try:
            data = build_report(out_dir, quick=quick, progress=tick)
        except OSError as e:
            raise click.BadParameter(f"cannot write in {out_dir}: {e.strerror or e}",
                                     param_hint="'--out'") from e
    held = [c for c in data["claims"] if c["kind"] == "claim"]
    ok = sum(c["holds"] for c in held)
    click.echo(f"{ok}/{len(held)} claims of the paper hold; report in {out_dir / 'report.md'} "
               f"({time.perf_counter() - t0:.1f} s)")
