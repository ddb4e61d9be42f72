"""``--integration`` on ``robot``, ``polygon`` and ``verify``: the scheme is certified, carried
through a polygon file, and refused where it means nothing (one line, exit 2)."""

from __future__ import annotations

import json
from pathlib import Path

from click.testing import CliRunner

from viability.cli.main import cli

SLOW = ["--q-max", "1", "--v-max", "0.05", "--a-max", "20"]  # reduced speed: schemes differ


def run(*args: str) -> tuple[int, str, str]:
    res = CliRunner().invoke(cli, list(args))
    assert res.exception is None or isinstance(res.exception, SystemExit), res.exception
    return res.exit_code, res.stdout, res.stderr


def test_robot_certifies_every_joint_for_the_velocity_scheme() -> None:
    code, out, err = run("robot", "--example", "ur10", "--sides", "4", "--integration",
                         "velocity", "--json")
    assert (code, err) == (0, "")
    doc = json.loads(out)
    assert {j["certificate"]["integration"] for j in doc["joints"]} == {"velocity"}
    code, out, _ = run("robot", "--example", "ur10", "--sides", "4", "--integration",
                       "velocity")
    assert code == 0 and "T = 0.008 s, velocity integration (q+ = q + T v+" in out


def test_a_velocity_polygon_file_is_verified_for_its_own_scheme(tmp_path: Path) -> None:
    code, out, _ = run("polygon", *SLOW, "--sides", "4", "--period", "0.008",
                       "--integration", "velocity", "--json")
    assert code == 0 and json.loads(out)["integration"] == "velocity"
    path = tmp_path / "p.json"
    path.write_text(out)
    code, out, _ = run("verify", "--from", str(path), "--json")
    assert code == 0 and json.loads(out)["integration"] == "velocity"
    code, out, _ = run("verify", "--from", str(path), "--integration", "acceleration")
    assert code == 1 and "NOT VIABLE for sampling period T = 0.008 s, acceleration" in out


def test_verify_sampled_builds_the_polygon_of_the_scheme_asked() -> None:
    for scheme in ("acceleration", "velocity"):
        code, out, _ = run("verify", *SLOW, "--sides", "4", "--period", "0.008", "--sampled",
                           "--integration", scheme, "--json")
        assert code == 0 and json.loads(out)["integration"] == scheme


def test_integration_without_a_period_is_one_line_exit_2(tmp_path: Path) -> None:
    assert run("polygon", *SLOW, "--sides", "4", "--integration", "velocity") == (
        2, "", "Error: --integration needs --period (it says how a sampled controller "
               "integrates)\n")
    line = ("Error: --integration applies to a sampling period; it cannot be used with "
            "--continuous\n")
    assert run("verify", *SLOW, "--sides", "4", "--continuous", "--integration",
               "velocity") == (2, "", line)
    assert run("robot", "--example", "ur10", "--sides", "4", "--continuous",
               "--integration", "velocity") == (2, "", line)
    code, _, err = run("robot", "--example", "ur10", "--sides", "4", "--integration", "euler")
    assert code == 2 and err.startswith("Error: Invalid value for '--integration': 'euler' "
                                        "is not one of 'acceleration', 'velocity'")
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"A": [[1, 0], [0, 1], [-1, 0], [0, -1]], "b": [1, 1, 1, 1],
                               "integration": "euler"}))
    assert run("verify", "--from", str(bad), *SLOW) == (
        2, "", f"Error: --from {bad}: integration must be one of acceleration, velocity or "
               "null, got 'euler'\n")
