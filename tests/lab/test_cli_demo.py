"""``viability demo ik``: the table, its JSON, the figure, exit codes."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from click.testing import CliRunner

from viability.cli.main import cli
from viability.io import example_robots

pytest.importorskip("pink")
pytest.importorskip("mink")
pytestmark = pytest.mark.skipif("panda.urdf" not in example_robots(),
                                reason="example-robot-data is not installed")

KEYS = {"stack", "limits", "infeasible_steps", "max_violation", "rms_error", "step_median_s"}


def test_quick_json_has_nine_runs_and_viability_never_fails(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    res = CliRunner().invoke(cli, ["demo", "ik", "--quick", "--json", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.stderr
    doc = json.loads(res.stdout)
    runs = {(r["stack"], r["limits"]): r for r in doc["runs"]}
    assert sorted(runs) == sorted((s, v) for s in ("qp", "pink", "mink")
                                  for v in ("own", "box", "viability"))
    assert all(KEYS <= set(r) for r in doc["runs"])
    assert all(r["max_violation"] >= 0.0 and r["limit_clearance"] >= 0.0 for r in doc["runs"])
    for stack in ("qp", "pink", "mink"):
        ours, box = runs[stack, "viability"], runs[stack, "box"]
        assert ours["infeasible_steps"] == 0 and ours["max_violation"] == 0.0
        assert ours["limit_clearance"] > 0.0 and box["limit_clearance"] == 0.0
        assert box["infeasible_steps"] > 0 and box["max_violation"] > 0.1
        assert ours["rms_error"] < box["rms_error"]
    assert json.loads((tmp_path / "ik_demo.json").read_text()) == doc
    assert (tmp_path / "ik_demo.png").stat().st_size > 50_000


def test_table_lists_every_run() -> None:
    res = CliRunner().invoke(cli, ["demo", "ik", "--quick"])
    assert res.exit_code == 0
    rows = [line.split() for line in res.stdout.splitlines()[3:]]
    assert [r[:2] for r in rows] == [[s, v] for s in ("qp", "pink", "mink")
                                     for v in ("own", "box", "viability")]
    assert "running pink / box" in res.stderr


def test_an_out_path_that_is_a_file_is_one_line_exit_2(tmp_path: Path) -> None:
    f = tmp_path / "f"
    f.write_text("")
    res = CliRunner().invoke(cli, ["demo", "ik", "--quick", "--out", str(f)])
    assert res.exit_code == 2
    assert res.stderr.count("\n") == 1 and res.stderr.startswith("Error: ")


def test_demo_is_listed_in_the_help() -> None:
    res = CliRunner().invoke(cli, ["--help"])
    assert "demo" in res.stdout and "qp, pink and mink" in res.stdout


def test_a_stack_whose_package_is_missing_is_skipped_with_the_install_line(
        monkeypatch: pytest.MonkeyPatch) -> None:
    import importlib.util

    from viability.lab.demos import ik as ik_demo

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "mink" else real(name, *a))
    demo = ik_demo.run_demo(quick=True, stacks=("qp", "mink"))
    assert {r.stack for r in demo.runs} == {"qp"}
    assert demo.skipped == {"mink": "needs mink: pip install 'viability[mink]'"}
    assert ik_demo.format_table(demo).endswith("skipped mink: needs mink: pip install "
                                               "'viability[mink]'")


def test_the_range_panel_reports_no_negative_excursion(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    from viability.cli.demo import plot_ik_demo, range_note
    from viability.lab.demos import ik as ik_demo

    demo = ik_demo.run_demo(quick=True, stacks=("qp",))
    words = plot_ik_demo(demo, tmp_path / "ik.png")
    assert words[0] == "viability: every arm joint in its range"
    note = words[1]
    assert note.startswith("largest excursion past a limit: 0 (none passed)\n"
                           "closest approach to a limit: ")
    assert not re.search(r"(^|[\s:(])[-−]\d", note), note
    ours = next(r for r in demo.runs if r.limits == "viability")
    clear = ours.limit_clearance()
    assert (ours.position_excess() == 0).all() and (clear >= 0).all() and clear.min() > 0
    span = ours.limits_hi[0] - ours.limits_lo[0]
    assert f"{(clear / span).min():.2e} of the range (joint4)" in note
    box = next(r for r in demo.runs if r.limits == "box")
    past = float(box.position_excess().max())
    assert past > 0 and box.limit_clearance().min() == 0.0
    assert range_note(box).startswith("largest excursion past a limit:\n")
    assert float(range_note(box).split("\n")[1].split()[0]) > 0
    assert box.metrics()["limit_clearance"] == 0.0 and ours.metrics()["limit_clearance"] > 0
