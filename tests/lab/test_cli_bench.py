"""``viability bench``: the progress bar, the results file, the page, its errors, its words."""

from __future__ import annotations

import json
import re
import time
from pathlib import Path
from typing import Any

import pytest
from click.testing import CliRunner

import viability.lab.bench as bench_pkg
from viability.cli import bench as bench_cli
from viability.cli.main import cli
from viability.lab.bench import runner
from viability.lab.bench.markdown import render_markdown
from viability.lab.bench.results import read_results

from .bench_parts import batch_part, realtime_part

ROOT = Path(__file__).parents[2]
#: The recorded results file and the page rendered from it.
RESULTS, PAGE = ROOT / "docs" / "data" / "bench.json", ROOT / "docs" / "performance.md"
#: Words of the project's issue tracker, which nothing a user reads may hold.
TRACKER_WORDS = re.compile(r"\bissues?\s*#?\d|moonshot|the issue's|targets \(issue",
                           re.IGNORECASE)

calls: list[dict[str, Any]] = []


def fake_benchmarks(quick: bool = False, parts: tuple[str, ...] | None = None,
                    progress: Any = None, done: Any = None, **kw: Any) -> dict[str, Any]:
    parts = runner.available_parts(quick) if parts is None else parts
    calls.append({"quick": quick, "parts": parts, **kw})
    for part in parts:
        time.sleep(0.12)  # long enough for a few redraws at REFRESH_S = 0.02
        if done is not None:
            done(part)
    return {"parts": list(parts), "inf": float("inf")}


@pytest.fixture
def fake(monkeypatch: pytest.MonkeyPatch) -> None:
    calls.clear()
    monkeypatch.setattr(bench_pkg, "run_benchmarks", fake_benchmarks)
    monkeypatch.setattr(bench_cli, "REFRESH_S", 0.02)


def test_bench_draws_a_progress_bar_that_names_the_running_part(fake: None) -> None:
    res = CliRunner().invoke(cli, ["bench", "--json"])
    assert res.exit_code == 0, res.output
    parts = list(runner.available_parts())
    assert json.loads(res.stdout) == {"parts": parts, "inf": None,
                                      "non_finite": ["inf = inf"]}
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
                                         r"quality, onestep, batch, realtime, jerk, got nmpc$"):
        runner.run_benchmarks(parts=("nmpc",))


def test_quick_runs_every_part_but_jerk_and_only_picks_parts(fake: None) -> None:
    res = CliRunner().invoke(cli, ["bench", "--quick", "--json", "--no-progress"])
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["parts"] == list(runner.available_parts(quick=True))
    assert calls[-1]["parts"] == runner.available_parts(quick=True) and calls[-1]["quick"]
    res = CliRunner().invoke(cli, ["bench", "--only", "jerk", "--only", "polygon", "--json",
                                   "--no-progress"])
    assert res.exit_code == 0, res.output
    assert calls[-1]["parts"] == ("polygon", "jerk")  # run order, not the order given


def test_out_writes_the_results_file_and_records_the_command(fake: None,
                                                               tmp_path: Path) -> None:
    out = tmp_path / "sub" / "bench.json"
    res = CliRunner().invoke(cli, ["bench", "--quick", "--only", "mpc", "--json",
                                   "--no-progress", "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert calls[-1]["command"] == ["viability", "bench", "--quick", "--only", "mpc", "--json",
                                    "--no-progress", "--out", str(out)]
    text = out.read_text(encoding="utf-8")
    assert text.endswith("\n") and "Infinity" not in text
    assert json.loads(text) == json.loads(res.stdout) == {
        "parts": ["mpc"], "inf": None, "non_finite": ["inf = inf"]}


def _recorded(monkeypatch: pytest.MonkeyPatch) -> dict[str, Any]:
    """``run_benchmarks`` replaced by the recorded results file (every part, real numbers)."""
    data = read_results(RESULTS)
    monkeypatch.setattr(bench_pkg, "run_benchmarks", lambda **_: json.loads(json.dumps(data)))
    return data


def test_bench_text_names_the_machine_run_and_load_and_no_tracker_words(
        monkeypatch: pytest.MonkeyPatch) -> None:
    data = _recorded(monkeypatch)
    res = CliRunner().invoke(cli, ["bench", "--no-progress"])
    assert res.exit_code == 0, res.output
    text = res.stdout
    m = data["machine"]
    assert text.startswith(f"machine: {m['cpu']}, {m['cores']} cores")
    assert m["started_utc"] in text and m["ended_utc"] in text
    assert f"at end {m['load_average_end']}" in text
    assert "Targets:" in text
    assert TRACKER_WORDS.search(text) is None, TRACKER_WORDS.search(text)
    assert TRACKER_WORDS.search("Targets (issue 10):") is not None  # the check can fail


def test_help_texts_hold_no_tracker_words_and_no_unmeasured_duration() -> None:
    res = CliRunner().invoke(cli, ["bench", "--help"])
    assert res.exit_code == 0
    assert TRACKER_WORDS.search(res.stdout) is None
    assert "minute" not in res.stdout and "Fewer steps and repeats" in res.stdout


def test_no_tracker_words_in_the_bench_package_scripts_or_page() -> None:
    files = [*sorted((ROOT / "src" / "viability" / "bench").glob("*.py")),
             *sorted((ROOT / "src" / "viability" / "lab" / "bench").rglob("*.py")),
             *sorted((ROOT / "benchmarks").glob("*.py")), ROOT / "src" / "viability" / "cli" /
             "bench.py", PAGE]
    hits = [(f.name, m.group(0)) for f in files
            for m in TRACKER_WORDS.finditer(f.read_text(encoding="utf-8"))]
    assert hits == []


def test_batch_and_realtime_sections_render_skip_or_fail_without_tracker_words() -> None:
    bare: dict[str, Any] = {"machine": {"cpu": "X", "cores": 2}, "seconds": {}}
    page = render_markdown(bare)
    assert "## Batch" not in page and "## Real-time" not in page
    full = {**bare, "batch": batch_part(), "realtime": realtime_part(jerk=True)}
    page = render_markdown(full)
    for title in ("## Batch safety filter", "## Real-time: the compiled MPC step",
                  "## Real-time: the compiled one-step bounds",
                  "## Real-time: the compiled jerk MPC\n\n`JerkMPC`"):
        assert title in page, title
    assert page.index("## Batch") < page.index("## Real-time") < page.index("## Where we lose")
    assert TRACKER_WORDS.search(page) is None, TRACKER_WORDS.search(page)
    failed = {**bare, "batch": {"error": "batch needs numpy"},
              "realtime": {"error": "realtime needs numba"}}
    page = render_markdown(failed)
    assert "## Batch safety filter\n\nNot measured in this run: batch needs numpy" in page
    assert "## Real-time: the compiled MPC step\n\nNot measured in this run: realtime" in page
    assert "## Where we lose" not in page


def test_markdown_renders_the_results_file_to_stdout_or_out(tmp_path: Path) -> None:
    expected = render_markdown(read_results(RESULTS))
    res = CliRunner().invoke(cli, ["bench", "--markdown", str(RESULTS)])
    assert res.exit_code == 0, res.output
    assert res.stdout == expected
    page = tmp_path / "new" / "page.md"
    res = CliRunner().invoke(cli, ["bench", "--markdown", str(RESULTS), "--out", str(page)])
    assert res.exit_code == 0 and res.stdout == ""
    assert page.read_text(encoding="utf-8") == expected


def _error(*args: str) -> str:
    res = CliRunner().invoke(cli, ["bench", *args])
    assert res.exit_code == 2, res.output
    assert res.exception is None or isinstance(res.exception, SystemExit), res.exception
    lines = res.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("Error: "), res.stderr
    return lines[0]


@pytest.fixture
def minimal(tmp_path: Path) -> Path:
    """The smallest results file: a machine block, no part."""
    path = tmp_path / "minimal.json"
    path.write_text(json.dumps({"machine": {"cpu": "X", "cores": 2}, "seconds": {}}),
                    encoding="utf-8")
    return path


@pytest.mark.parametrize("flag", [["--quick"], ["--only", "mpc"], ["--json"]])
def test_markdown_with_a_run_option_is_one_line_naming_it(flag: list[str], minimal: Path,
                                                          fake: None) -> None:
    line = _error("--markdown", str(minimal), *flag)
    assert flag[0] in line and "--markdown" in line
    assert calls == []


def test_bad_results_files_are_one_line_naming_markdown(tmp_path: Path) -> None:
    assert "'--markdown'" in _error("--markdown", str(tmp_path / "missing.json"))
    bad = tmp_path / "bad.json"
    bad.write_text("{not json", encoding="utf-8")
    assert "'--markdown'" in _error("--markdown", str(bad)) and "is not JSON" in _error(
        "--markdown", str(bad))
    bad.write_text("[1, 2]", encoding="utf-8")
    assert "not a results file" in _error("--markdown", str(bad))
    bad.write_text(json.dumps({"machine": {}, "seconds": {}, "polygon": {"rows": []}}),
                   encoding="utf-8")
    line = _error("--markdown", str(bad))
    assert "'--markdown'" in line and "cannot render" in line and "baseline" in line


def test_out_that_cannot_be_written_is_one_line_naming_out(fake: None, tmp_path: Path,
                                                          minimal: Path) -> None:
    (tmp_path / "file").write_text("", encoding="utf-8")
    line = _error("--json", "--no-progress", "--out", str(tmp_path / "file" / "bench.json"))
    assert "'--out'" in line and "is a file" in line
    assert calls == []  # refused before running anything
    assert "'--out'" in _error("--markdown", str(minimal), "--out", str(tmp_path))
    assert "'--out'" in _error("--markdown", str(minimal), "--out",
                               str(tmp_path / "file" / "page.md"))
