"""``viability campaign``: the fuzz campaign as a command, its options, output and exit status."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from viability.cli.main import cli
from viability.lab.campaign import KINDS, Outcome, mpc_campaign, run_campaign
from viability.lab.campaign import summary as summary_mod

SMALL = ["--steps", "20", "--seed", "5", "--workers", "1"]


@pytest.fixture(autouse=True)
def cheap_cases(monkeypatch: pytest.MonkeyPatch) -> None:
    """Cases that build in milliseconds: these tests are about the command, not the draw.

    The draw over the whole supported range (tests/lab/test_closed_loop_fuzz.py) builds
    polygons of up to 50 sides; here every case is a short polygon on robot-like limits,
    still drawn from the case's own stream (so the command and the library agree).
    """
    from viability.lab.campaign import runs
    from viability.lab.campaign.cases import FAULTS, REFERENCES, Case
    from viability.limits import JointLimits

    def limits(rng: np.random.Generator) -> JointLimits:
        return JointLimits.symmetric(float(rng.uniform(0.5, 2.0)), float(rng.uniform(0.5, 2.0)),
                                     float(rng.uniform(2.0, 20.0)))

    def case(rng: np.random.Generator, faults: bool = True) -> Case:
        return Case(limits=limits(rng), period=float(rng.uniform(1e-3, 1e-2)),
                    sides=int(rng.integers(2, 7)), integration=str(rng.choice(
                        ["acceleration", "velocity"])), reference=str(rng.choice(REFERENCES)),
                    fault=str(rng.choice(FAULTS)) if faults else "none",
                    seed=int(rng.integers(0, 2**31)))

    monkeypatch.setattr(runs, "draw_case", case)
    monkeypatch.setattr(runs, "draw_limits", limits)


def run(*args: str) -> tuple[int, str, str]:
    res = CliRunner().invoke(cli, list(args))
    assert res.exception is None or isinstance(res.exception, SystemExit), res.exception
    return res.exit_code, res.stdout, res.stderr


#: What varies with the machine's speed (timings, and the messages that quote them).
TIMED = ("wall_time_s", "refusal_max_s", "build_max_s", "refusal_messages", "slow_refusals")


def counts(part: dict[str, object]) -> dict[str, object]:
    return {k: v for k, v in part.items() if k not in TIMED}


#: The first line of a part, whatever its counts.
LINE = re.compile(r"(one_step|mpc): (\d+) runs, \d+ steps, (\d+) violating steps \(max [^)]+\), "
                  r"(\d+) empty intervals inside, (\d+) steps outside the certified set, (\d+) "
                  r"exceptions, \d+ refused at construction \(\d+ s\)")


def test_runs_is_one_campaign_of_the_one_step_recipe_or_with_mpc_of_the_mpc() -> None:
    code, out, err = run("campaign", "--runs", "2", *SMALL)
    assert err == ""
    first = LINE.fullmatch(out.splitlines()[0])
    assert first is not None and first.group(1, 2) == ("one_step", "2"), out
    assert code == (0 if set(first.group(3, 4, 5, 6)) == {"0"} else 1)
    assert all(line.startswith("  ") for line in out.splitlines()[1:])  # the breakdowns
    code, out, _ = run("campaign", "--runs", "1", "--mpc", *SMALL)
    assert code in (0, 1) and out.startswith("mpc: 1 runs, ")


def test_json_prints_the_outcomes_of_the_library_campaign() -> None:
    code, out, err = run("campaign", "--json", "--one-step-runs", "2", "--mpc-runs", "1", *SMALL)
    assert err == ""
    doc = json.loads(out)
    assert code == (0 if summary_mod.is_clean(doc) else 1)
    assert (doc["steps_per_run"], doc["seed"]) == (20, 5)
    assert counts(doc["one_step"]) == counts(run_campaign(2, 20, 5, 1, kind="onestep").to_dict())
    assert counts(doc["mpc"]) == counts(mpc_campaign(1, 20, 5, 1).to_dict())
    assert doc["mpc"]["wall_time_s"] >= 0.0


def test_json_with_a_file_writes_it_and_prints_the_lines(tmp_path: Path) -> None:
    path = tmp_path / "sub" / "campaign.json"
    code, out, _ = run("campaign", "--runs", "3", *SMALL, "--json", str(path))
    assert code == 0 and out.startswith("one_step: 3 runs")
    doc = json.loads(path.read_text())
    assert list(doc) == ["steps_per_run", "seed", "one_step"] and doc["one_step"]["runs"] == 3


def test_a_runs_count_of_zero_skips_that_campaign() -> None:
    code, out, _ = run("campaign", "--one-step-runs", "0", "--mpc-runs", "1", *SMALL)
    assert code in (0, 1) and out.startswith("mpc: 1 runs") and "one_step" not in out


@pytest.mark.parametrize(("args", "line"), [
    (["--runs", "-1"], "Error: Invalid value for '--runs': -1 is not in the range x>=1.\n"),
    (["--runs", "0"], "Error: Invalid value for '--runs': 0 is not in the range x>=1.\n"),
    (["--one-step-runs", "0", "--mpc-runs", "0"], "Error: Invalid value for '--one-step-runs' / "
     "'--mpc-runs': no runs to run: give at least one campaign a count >= 1\n"),
    (["--mpc", "--mpc-runs", "0"], "Error: Invalid value for '--mpc-runs': no runs to run: give "
     "at least one campaign a count >= 1\n"),
    (["--steps", "0"], "Error: Invalid value for '--steps': 0 is not in the range x>=1.\n"),
    (["--workers", "0"], "Error: Invalid value for '--workers': 0 is not in the range x>=1.\n"),
    (["--seed", "-3"], "Error: Invalid value for '--seed': -3 is not in the range x>=0.\n"),
    (["--runs", "3", "--mpc-runs", "2"], "Error: Invalid value for '--runs': counts the runs of "
     "one campaign and cannot be combined with --one-step-runs or --mpc-runs\n"),
    (["--mpc", "--one-step-runs", "2"], "Error: Invalid value for '--one-step-runs': cannot be "
     "combined with --mpc, which runs only the MPC campaign\n"),
])
def test_bad_input_is_one_line_naming_the_parameter(args: list[str], line: str) -> None:
    assert run("campaign", *args) == (2, "", line)


def test_a_json_file_that_cannot_be_written_is_refused_before_running(tmp_path: Path) -> None:
    a_file = tmp_path / "FILE"
    a_file.write_text("not a directory")
    code, out, err = run("campaign", "--runs", "1", "--json", str(a_file / "x.json"))
    assert (code, out) == (2, "")
    assert err == (f"Error: Invalid value for '--json': cannot create directory {a_file}: "
                   f"{a_file} is a file\n")


def test_exit_status_1_when_a_count_that_must_be_0_is_not(monkeypatch: pytest.MonkeyPatch) -> None:
    def broken(runs: int, steps: int, seed: int, workers: int, kind: str) -> Outcome:
        return Outcome(runs=runs, steps=runs * steps, violation_steps=1, max_violation=1e-9)

    monkeypatch.setattr(summary_mod, "run_campaign", broken)
    code, out, _ = run("campaign", "--runs", "2", *SMALL)
    assert code == 1 and "1 violating steps (max 1e-09)" in out


def test_the_library_takes_a_kind() -> None:
    assert KINDS == ("onestep", "mpc")
    with pytest.raises(ValueError, match="kind must be one of 'onestep', 'mpc', got 'nmpc'"):
        run_campaign(1, 1, kind="nmpc")


@pytest.mark.slow  # two Python processes; the command itself is tested above in-process
def test_python_m_runs_the_same_command(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.undo()  # the real draw in both processes
    args = ["--runs", "2", "--mpc", "--steps", "10", "--seed", "4", "--workers", "1"]
    module = subprocess.run([sys.executable, "-m", "viability.lab.campaign", *args, "--json"],
                            capture_output=True, text=True)
    code, out, _ = run("campaign", *args, "--json")
    assert code == module.returncode == (0 if summary_mod.is_clean(json.loads(out)) else 1)
    assert counts(json.loads(module.stdout)["mpc"]) == counts(json.loads(out)["mpc"])
    bad = subprocess.run([sys.executable, "-m", "viability.lab.campaign", "--runs", "x"],
                         capture_output=True, text=True)
    assert (bad.returncode, bad.stdout) == (2, "")
    assert bad.stderr.startswith("Error: Invalid value for '--runs': 'x' is not a valid integer")
    assert len(bad.stderr.splitlines()) == 1  # click's wording of it varies between versions
