"""``viability demo rl``: the filter keeps every robot legal, the clipping baselines do not."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from viability.cli.main import cli
from viability.io import example_robots
from viability.lab.demos.rl import FILTERS, KINDS, run_demo

RUN_KEYS = {"filter", "violations", "outside_steps", "mean_action_change", "step_s"}
panda = pytest.mark.skipif("panda.urdf" not in example_robots(),
                           reason="example-robot-data is not installed")


@pytest.mark.parametrize("robot", [pytest.param("panda", marks=panda), "ur10"])
@pytest.mark.parametrize("action", ["acceleration", "velocity", "position_delta"])
def test_adversarial_filter_never_violates_and_every_clip_does(robot: str, action: str) -> None:
    demo = run_demo(envs=24, steps=150, robot=robot, policy="adversarial", action=action)
    runs = {r.filter: r for r in demo.runs}
    assert tuple(runs) == FILTERS
    ours = runs["viability"]
    assert ours.violations == 0 and ours.outside_steps == 0 and ours.envs_violating == 0
    assert all(v == 0.0 for v in ours.max_excess.values())
    assert ours.mean_action_change > 0.0  # the policy overdrives: the filter had work to do
    for name in ("clip", "box", "clamp"):
        r = runs[name]
        assert r.violations > 0 and r.outside_steps > 0, name
        assert sum(r.violations_by.values()) >= r.violations
        assert r.envs_violating > 12, name  # adversarial: most environments are pushed out
    # The trace starts in the same state under every filter (the same seed).
    assert len({float(r.trace_q[0]) for r in demo.runs}) == 1


def test_random_policy_same_actions_same_start_and_zero_violations() -> None:
    demo = run_demo(envs=16, steps=120, robot="ur10", policy="random")
    runs = {r.filter: r for r in demo.runs}
    assert runs["viability"].violations == 0 and runs["viability"].outside_steps == 0
    assert runs["clip"].violations > 0
    # clip and clamp see the same wishes and apply the same actions until a clamp acts.
    assert runs["clip"].mean_action_change == pytest.approx(runs["clamp"].mean_action_change,
                                                            rel=0.5)
    np.testing.assert_array_equal(runs["clip"].trace_q[:2], runs["clamp"].trace_q[:2])


def test_bad_arguments_name_the_parameter() -> None:
    for kwargs, word in (({"envs": 0}, "envs"), ({"steps": -1}, "steps"),
                         ({"robot": "kuka"}, "robot"), ({"policy": "greedy"}, "policy"),
                         ({"action": "torque"}, "action"), ({"filters": ("nope",)}, "filters")):
        with pytest.raises(ValueError, match=word):
            run_demo(**kwargs)  # type: ignore[arg-type]


def test_cli_json_shape_and_exit_zero() -> None:
    res = CliRunner().invoke(cli, ["demo", "rl", "--envs", "8", "--steps", "150", "--robot",
                                   "ur10", "--json", "--seed", "3"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    assert [r["filter"] for r in doc["runs"]] == list(FILTERS)
    for r in doc["runs"]:
        assert RUN_KEYS <= set(r)
        assert set(r["violations_by"]) == set(KINDS)
        assert isinstance(r["violations"], int) and r["step_s"] > 0.0
    assert doc["envs"] == 8 and doc["steps"] == 150 and doc["seed"] == 3
    assert doc["joint_steps"] == 8 * 150 * 6
    assert {"machine", "date", "robot", "policy", "sim"} <= set(doc)
    assert doc["runs"][0]["violations"] == 0 and doc["runs"][1]["violations"] > 0


def test_cli_table_and_plot(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    out = tmp_path / "rl.png"
    res = CliRunner().invoke(cli, ["demo", "rl", "--envs", "4", "--steps", "30", "--robot",
                                   "ur10", "--plot", str(out)])
    assert res.exit_code == 0, res.output
    assert "viability" in res.stdout and "clamp" in res.stdout
    assert out.stat().st_size > 10_000


@pytest.mark.parametrize("args, word", [
    (["--envs", "0"], "--envs"), (["--steps", "x"], "--steps"), (["--robot", "kuka"], "--robot"),
    (["--policy", "greedy"], "--policy"), (["--seed", "-1"], "--seed"),
    (["--action", "torque"], "--action"),
    (["--plot", "/no/such/folder/rl.png"], "--plot")])
def test_cli_bad_input_exits_2(args: list[str], word: str) -> None:
    res = CliRunner().invoke(cli, ["demo", "rl", "--steps", "2", "--envs", "2", *args])
    assert res.exit_code == 2, res.output
    assert word in res.output
