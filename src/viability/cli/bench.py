"""``viability bench``: the benchmarks (tables, or one JSON object with --json).

A progress bar on stderr (one step per part, its elapsed time redrawn every second while a
part runs) shows the run is alive; ``--no-progress`` hides it.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import click

from viability.cli.options import emit_json

__all__ = ["REFRESH_S", "bench", "progress_bar"]

#: Seconds between two redraws of the progress bar while a part runs.
REFRESH_S = 1.0


@contextmanager
def progress_bar(parts: tuple[str, ...], disable: bool = False) -> Iterator[Callable[[str], None]]:
    """A tqdm bar over ``parts``, redrawn every :data:`REFRESH_S` so its clock keeps running.

    Args:
        parts: The parts, in run order; the bar names the one running.
        disable: Draw nothing.

    Yields:
        A function to call with each part's name when it is done.
    """
    from tqdm import tqdm

    stop = threading.Event()
    with tqdm(total=len(parts), desc="bench", unit="part", disable=disable,
              postfix=parts[0] if parts else None) as bar:
        ticker = threading.Thread(target=lambda: _redraw(bar, stop), daemon=True)
        ticker.start()

        def done(_part: str) -> None:
            bar.update(1)
            if bar.n < len(parts):
                bar.set_postfix_str(parts[bar.n])

        try:
            yield done
        finally:
            stop.set()
            ticker.join()


def _redraw(bar: Any, stop: threading.Event) -> None:
    while not stop.wait(REFRESH_S):
        bar.refresh()


@click.command()
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
@click.option("--quick", is_flag=True, help="Fewer repeats: finishes in under a minute.")
@click.option("--only", "only", multiple=True,
              type=click.Choice(["polygon", "mpc", "scaling", "quality", "onestep"]),
              help="Run only this part (repeatable).")
@click.option("--no-progress", is_flag=True, help="Do not draw the progress bar.")
def bench(as_json: bool, quick: bool, only: tuple[str, ...], no_progress: bool) -> None:
    """Benchmarks against the baselines (SLSQP, cvxpy, OSQP, exact NMPC, full preview)."""
    from viability.bench import PARTS, available_parts, format_report, run_benchmarks

    parts = tuple(p for p in PARTS if p in only) if only else available_parts()
    with progress_bar(parts, disable=no_progress) as done:
        result = run_benchmarks(quick=quick, parts=parts, done=done)
    if as_json:
        emit_json(result)
    else:
        click.echo(format_report(result))
