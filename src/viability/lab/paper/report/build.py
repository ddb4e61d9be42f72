"""Build the report: run everything, draw the figures, write ``report.md`` and ``results.json``."""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from viability.lab.paper import accel_fraction_scan, run_all
from viability.lab.paper.experiments import evaluate_claims
from viability.lab.paper.report.captions import figure_captions
from viability.lab.paper.report.data import (
    F_SCAN,
    SENSITIVITY_F,
    SENSITIVITY_LAG,
    certification,
    results_data,
    sensitivity,
)
from viability.lab.paper.report.figures import polygon_figures, run_figures
from viability.lab.paper.report.markdown import render_markdown
from viability.lab.paper.tables import compute_tables
from viability.lab.paper.trajectory import DEFAULT_ACCEL_FRACTION

__all__ = ["build_report", "report_steps"]


def report_steps(quick: bool) -> int:
    """Number of progress ticks :func:`build_report` emits."""
    return 12 + (0 if quick else len(SENSITIVITY_F) + len(SENSITIVITY_LAG))


def build_report(out_dir: str | Path, quick: bool = False,
                 progress: Callable[[str], None] | None = None,
                 f: float = DEFAULT_ACCEL_FRACTION, lag: float = 0.0) -> dict[str, Any]:
    """Run the experiments and write ``report.md``, ``results.json`` and the figures.

    Args:
        out_dir: Output directory (created if missing).
        quick: Skip the sensitivity sections (f and joint-lag re-runs).
        progress: Called with a short label after each piece of work
            (:func:`report_steps` calls in all).
        f: Acceleration fraction of the trapezoid.
        lag: Joint velocity-tracking lag [s] of the main runs.

    Returns:
        The data written to ``results.json``.
    """
    t0 = time.perf_counter()
    started = datetime.now(UTC).strftime("%Y-%m-%d %H:%M:%S UTC")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    tick = progress or (lambda _label: None)
    tables = compute_tables()
    tick("tables")
    polygon_figures(out)
    tick("figs 3-4")
    polygons = certification()
    tick("certificates")
    results = run_all(f=f, lag=lag, progress=tick)
    claims = evaluate_claims(results)
    scan = accel_fraction_scan(list(F_SCAN))
    tick("claims")
    sens = {} if quick else sensitivity(f, lag, tick)
    words = run_figures(out, results)
    tick("figures")
    data = results_data(results, started=started, f=f, lag=lag, quick=quick, claims=claims,
                        tables=tables, scan=scan, polygons=polygons, sens=sens, words=words)
    data["figure_captions"] = figure_captions(data)
    data["wall_time_s"] = time.perf_counter() - t0
    _write(out, data)
    tick("written")
    return data


def _write(out: Path, data: dict[str, Any]) -> None:
    """``report.md`` and ``results.json`` (strict JSON) of ``data`` into ``out``."""
    (out / "report.md").write_text(render_markdown(data), encoding="utf-8")
    (out / "results.json").write_text(json.dumps(data, indent=2, allow_nan=False),
                                      encoding="utf-8")
