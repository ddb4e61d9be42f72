"""``viability bench``: the benchmarks (tables, or one JSON object with --json), the page.

``viability bench [--quick] [--only PART]... [--json] [--out FILE.json] [--no-progress]``
runs the benchmarks and prints the tables (or the JSON); with ``--out`` it also writes the
results file (:mod:`viability.lab.bench.results`), which names the machine, the start and end of
the run (UTC), the load average at both and the command. A progress bar on stderr (one step
per part, its elapsed time redrawn every second while a part runs) shows the run is alive;
``--no-progress`` hides it.

``viability bench --markdown RESULTS.json [--out PAGE.md]`` runs nothing: it renders the
performance page of a results file (:func:`viability.lab.bench.markdown.render_markdown`) to
``PAGE.md`` or stdout.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import click

from viability.cli.options import InputError, emit_json, prepare_out_file
from viability.lab.bench.runner import PARTS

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


def _command(quick: bool, only: tuple[str, ...], as_json: bool, no_progress: bool,
             out: Path | None) -> list[str]:
    """The command line of a run, rebuilt from its options (recorded in the results)."""
    return ["viability", "bench", *(["--quick"] if quick else []),
            *(arg for part in only for arg in ("--only", part)),
            *(["--json"] if as_json else []), *(["--no-progress"] if no_progress else []),
            *(["--out", str(out)] if out is not None else [])]


def _render(results: Path, out: Path | None) -> None:
    """``--markdown``: render the page of ``results`` to ``out`` (or stdout)."""
    from viability.lab.bench.markdown import render_markdown
    from viability.lab.bench.results import ResultsError, read_results

    try:
        page = render_markdown(read_results(results))
    except ResultsError as e:
        raise click.BadParameter(str(e), param_hint="'--markdown'") from e
    except (KeyError, TypeError, ValueError, IndexError, AttributeError) as e:
        what = f"missing key {e}" if isinstance(e, KeyError) else str(e)
        raise click.BadParameter(f"cannot render {results}: {what}",
                                 param_hint="'--markdown'") from e
    if out is None:
        click.echo(page, nl=False)
        return
    try:
        out.write_text(page, encoding="utf-8")
    except OSError as e:
        raise InputError(f"cannot write {out}: {e.strerror or e}") from e


@click.command()
@click.option("--json", "as_json", is_flag=True,
              help="Print the results as one JSON object instead of the tables.")
@click.option("--quick", is_flag=True,
              help="Fewer steps and repeats, and no jerk part; the results record it.")
@click.option("--only", "only", multiple=True, type=click.Choice(PARTS),
              help="Run only this part (repeatable).")
@click.option("--no-progress", is_flag=True, help="Do not draw the progress bar.")
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path), default=None,
              metavar="FILE",
              help="Also write the results file (JSON) here; with --markdown, the page.")
@click.option("--markdown", "markdown", default=None, metavar="RESULTS.json",
              type=click.Path(exists=True, dir_okay=False, path_type=Path),
              help="Run nothing: render the performance page (Markdown) of this results "
                   "file, to --out or stdout.")
def bench(as_json: bool, quick: bool, only: tuple[str, ...], no_progress: bool,
          out: Path | None, markdown: Path | None) -> None:
    """Benchmarks against the baselines, or the performance page of a results file.

    The baselines: SLSQP, OSQP, cvxpy, the exact NMPC, the full-preview optimum, Ruckig and
    klimits. Every result names the machine, the run's start and end (UTC), the load average
    at both and the command.
    """
    if markdown is not None:
        for flag, given in (("--quick", quick), ("--only", bool(only)), ("--json", as_json)):
            if given:
                raise click.UsageError(f"{flag} cannot be used with --markdown, which runs "
                                       "nothing and only renders a results file")
        if out is not None:
            prepare_out_file(out)
        _render(markdown, out)
        return
    from viability.lab.bench import available_parts, format_report, run_benchmarks
    from viability.lab.bench.results import json_ready, write_results

    if out is not None:
        prepare_out_file(out)
    parts = tuple(p for p in PARTS if p in only) if only else available_parts(quick)
    with progress_bar(parts, disable=no_progress) as done:
        result = run_benchmarks(quick=quick, parts=parts if only else None, done=done,
                                command=_command(quick, only, as_json, no_progress, out))
    result = json_ready(result)
    failed: OSError | None = None
    if out is not None:
        try:
            write_results(result, out)
        except OSError as e:  # print the results all the same: the run is not lost
            failed = e
    if as_json:
        emit_json(result)
    else:
        click.echo(format_report(result))
    if failed is not None:
        raise InputError(f"cannot write {out}: {failed.strerror or failed}")
