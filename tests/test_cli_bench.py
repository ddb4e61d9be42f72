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
    assert json.loads(res.stdout) == {"parts": ["polygon", "mpc", "nmpc", "scaling"]}
    frames = [f for f in res.stderr.replace("\r", "\n").splitlines() if f.strip()]
    assert frames[-1].startswith("bench: 100%") and "4/4" in frames[-1]
    during_mpc = [f for f in frames if "1/4" in f and f.rstrip().endswith("mpc]")]
    assert len(during_mpc) >= 2  # redrawn while the part runs, not only when it ends


def test_bench_no_progress_draws_nothing(fake: None) -> None:
    res = CliRunner().invoke(cli, ["bench", "--only", "polygon", "--no-progress", "--json"])
    assert res.exit_code == 0 and res.stderr == ""


def test_run_benchmarks_calls_done_after_each_part(monkeypatch: pytest.MonkeyPatch) -> None:
    seen: list[tuple[str, str]] = []
    monkeypatch.setattr(runner, "_RUNNERS", {"polygon": lambda quick: {"ran": quick},
                                             "mpc": lambda quick: {"ran": quick}})
    out = runner.run_benchmarks(quick=True, parts=("polygon", "mpc"),
                                progress=lambda m: seen.append(("start", m)),
                                done=lambda p: seen.append(("done", p)))
    assert seen == [("start", "bench: polygon ..."), ("done", "polygon"),
                    ("start", "bench: mpc ..."), ("done", "mpc")]
    assert out["polygon"] == {"ran": True}
