"""``viability bench``: a progress bar on stderr while the parts run, stdout left clean."""

from __future__ import annotations

import json
import time
from typing import Any

import pytest
from click.testing import CliRunner

import viability.bench as bench_pkg
from viability.bench import runner
from viability.cli import bench as bench_cli
from viability.cli.main import cli


def fake_benchmarks(quick: bool = False, parts: tuple[str, ...] = (), progress: Any = None,
                    done: Any = None, **_: Any) -> dict[str, Any]:
    for part in parts:
        time.sleep(0.12)  # long enough for a few redraws at REFRESH_S = 0.02
        if done is not None:
            done(part)
    return {"parts": list(parts)}


@pytest.fixture
def fake(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(bench_pkg, "run_benchmarks", fake_benchmarks)
    monkeypatch.setattr(bench_cli, "REFRESH_S", 0.02)


def test_bench_draws_a_progress_bar_that_names_the_running_part(fake: None) -> None:
    res = CliRunner().invoke(cli, ["bench", "--json"])
    assert res.exit_code == 0, res.output
    parts = list(runner.available_parts())
    assert json.loads(res.stdout) == {"parts": parts}
    assert parts[:4] == ["polygon", "mpc", "scaling", "quality"]
    frames = [f for f in res.stderr.replace("\r", "\n").splitlines() if f.strip()]
    assert frames[-1].startswith("bench: 100%") and f"{len(parts)}/{len(parts)}" in frames[-1]
    during_mpc = [f for f in frames if f"1/{len(parts)}" in f and f.rstrip().endswith("mpc]")]
    assert len(during_mpc) >= 2  # redrawn while the part runs, not only when it ends


def test_bench_no_progress_draws_nothing(fake: None) -> None:
    res = CliRunner().invoke(cli, ["bench", "--only", "polygon", "--no-progress", "--json"])
    assert res.exit_code == 0 and res.stderr == ""


def test_run_benchmarks_calls_done_after_each_part(monkeypatch: pytest.MonkeyPatch) -> None:
    seen: list[tuple[str, str]] = []
    monkeypatch.setattr(runner, "_RUNNERS", {"polygon": lambda s: {"ran": s.quick},
                                             "mpc": lambda s: {"ran": s.quick}})
    out = runner.run_benchmarks(quick=True, parts=("polygon", "mpc"),
                                progress=lambda m: seen.append(("start", m)),
                                done=lambda p: seen.append(("done", p)))
    assert seen == [("start", "bench: polygon ..."), ("done", "polygon"),
                    ("start", "bench: mpc ..."), ("done", "mpc")]
    assert out["polygon"] == {"ran": True}


def test_every_part_runs_by_default_and_jerk_only_in_a_full_run() -> None:
    assert runner.available_parts() == runner.PARTS
    assert runner.available_parts(quick=True) == tuple(p for p in runner.PARTS if p != "jerk")
    assert {"onestep", "jerk"} <= set(runner.PARTS)


def test_run_benchmarks_rejects_an_unknown_part() -> None:
    with pytest.raises(ValueError, match=r"^parts must be among polygon, mpc, scaling, "
                                         r"quality, onestep, jerk, got nmpc$"):
        runner.run_benchmarks(parts=("nmpc",))
