"""``viability verify --from``: strict reading, the file's limits and numbering, true margins."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from viability.cli import verify as verify_mod
from viability.cli.main import cli
from viability.limits import JointLimits
from viability.sets import ConvexPolygon, optimal_polygon

UNIT = ["--q-max", "1", "--v-max", "1", "--a-max", "1"]
BOX = {"A": [[1, 0], [0, 1], [-1, 0], [0, -1]], "b": [1, 1, 1, 1]}


def run(*args: str) -> tuple[int, str, str]:
    res = CliRunner().invoke(cli, list(args))
    assert res.exception is None or isinstance(res.exception, SystemExit), res.exception
    return res.exit_code, res.stdout, res.stderr


def write(tmp_path: Path, content: object, name: str = "p.json") -> Path:
    path = tmp_path / name
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content if isinstance(content, str) else json.dumps(content))
    return path


def polygon_file(tmp_path: Path, *args: str) -> Path:
    code, out, _ = run("polygon", *args, "--json")
    assert code == 0
    return write(tmp_path, out)


@pytest.mark.parametrize(("content", "message"), [
    (b"\x89PNG\r\n\x1a\n\x00\x00", "not UTF-8 text (binary or UTF-16 data); JSON files must be "
                                   "UTF-8"),
    (json.dumps(BOX).encode("utf-16"), "not UTF-8 text (binary or UTF-16 data); JSON files must "
                                       "be UTF-8"),
    (b"{\"A\": \xe9}", "not UTF-8 text (byte 0xe9 at offset 6); JSON files must be UTF-8"),
    ("[" * 100_000, "not valid JSON (nested too deeply)"),
    ({"A": BOX["A"], "b": [[1], [1], [1], [1]]},
     "A must have shape (m, 2) with m >= 3 and b shape (m,), got A (4, 2) and b (4, 1)"),
    ({"A": [["1", 0], [0, 1], [-1, 0], [0, -1]], "b": [1, 1, 1, 1]},
     "A must be an array of numbers"),
    ({"A": BOX["A"], "b": [True, 1, 1, 1]}, "b must be an array of numbers"),
    ({"A": BOX["A"], "b": [1, 1, 1, None]}, "b must be an array of numbers"),
    ({"A": [[1, 0], [0, 1], [-1, 0], [0]], "b": [1, 1, 1, 1]},
     "A must be a rectangular array, got rows of different lengths"),
    ('{"A": [[1, 0], [0, 1], [-1, 0], [0, -1]], "b": [1e400, 1, 1, 1]}',
     "b must hold finite numbers only"),
    ({**BOX, "vertices": [[1, 1], [-1, 1], [-1, -1], [1, -2]]},
     "vertices do not match A x <= b (expected its vertices counter-clockwise, as 'viability "
     "polygon --json' writes them)"),
    ({**BOX, "limits": {"q_min": -1, "q_max": 1, "v_min": -1, "v_max": "1", "a_min": -1,
                        "a_max": 1}},
     "limits must be an object of finite numbers q_min, q_max, v_min, v_max, a_min, a_max; bad "
     "or missing: v_max"),
    ({**BOX, "limits": {"q_min": 2, "q_max": 1, "v_min": -1, "v_max": 1, "a_min": -1,
                        "a_max": 1}},
     "limits: q_min must be < q_max, got q_min=2.0, q_max=1.0"),
    ({**BOX, "period": 0}, "period must be a number > 0 or null, got 0"),
])
def test_a_malformed_file_is_one_line_and_exit_2(tmp_path: Path, content: object,
                                                 message: str) -> None:
    path = write(tmp_path, content)
    assert run("verify", "--from", str(path), *UNIT) == (2, "", f"Error: --from {path}: "
                                                                f"{message}\n")


def test_a_huge_file_is_refused_before_it_is_parsed(tmp_path: Path,
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(verify_mod, "MAX_FILE_BYTES", 2**20)
    path = write(tmp_path, " " * (2**20 + 1))
    assert run("verify", "--from", str(path), *UNIT) == (
        2, "", f"Error: --from {path}: larger than 1 MiB, not a polygon file\n")


def test_a_utf8_byte_order_mark_is_accepted(tmp_path: Path) -> None:
    path = write(tmp_path, b"\xef\xbb\xbf" + json.dumps(BOX).encode())
    assert run("verify", "--from", str(path), *UNIT)[0] == 1  # read, and not viable


def test_the_files_limits_and_period_are_used_without_flags(tmp_path: Path) -> None:
    path = polygon_file(tmp_path, "--q-max", "1", "--v-max", "0.05", "--a-max", "20",
                        "--sides", "6", "--period", "0.05")
    code, out, _ = run("verify", "--from", str(path), "--json")
    assert code == 0
    data = json.loads(out)
    assert data["limits"] == {"q_min": -1.0, "q_max": 1.0, "v_min": -0.05, "v_max": 0.05,
                              "a_min": -20.0, "a_max": 20.0}
    assert data["period"] == 0.05 and data["viable"] is True


def test_flags_override_the_files_limits_field_by_field(tmp_path: Path) -> None:
    path = polygon_file(tmp_path, "--q-min", "-0.5", "--q-max", "1.5", "--v-max", "2",
                        "--a-max", "3", "--sides", "3", "--period", "0.02")
    code, out, _ = run("verify", "--from", str(path), "--q-max", "2", "--a-min", "-5",
                       "--period", "0.01", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["limits"] == {"q_min": -0.5, "q_max": 2.0, "v_min": -2.0, "v_max": 2.0,
                              "a_min": -5.0, "a_max": 3.0}
    assert data["period"] == 0.01


def test_a_flag_that_breaks_the_files_limits_names_the_flag(tmp_path: Path) -> None:
    path = polygon_file(tmp_path, *UNIT, "--sides", "3")
    assert run("verify", "--from", str(path), "--q-min", "2") == (
        2, "", "Error: Invalid value for '--q-min': q_min must be < q_max, got q_min=2.0, "
               "q_max=1.0\n")


def test_a_file_without_limits_needs_the_flags(tmp_path: Path) -> None:
    path = write(tmp_path, BOX)
    assert run("verify", "--from", str(path)) == (
        2, "", "Error: Missing option '--q-max', '--v-max', '--a-max' (the file has no "
               "limits).\n")


def test_vertices_are_numbered_as_in_the_file(tmp_path: Path) -> None:
    slow = ["--q-min", "-0.5", "--q-max", "1.5", "--v-min", "-0.05", "--v-max", "0.08",
            "--a-min", "-20", "--a-max", "10"]  # asymmetric: no two vertices tie
    path = polygon_file(tmp_path, *slow, "--sides", "4", "--period", "0.001")
    file_vertices = json.loads(path.read_text())["vertices"]
    back = ConvexPolygon.from_halfplanes(*(json.loads(path.read_text())[k] for k in "Ab"))
    assert not np.allclose(back.vertices, file_vertices)  # the raw parse numbers them otherwise
    code, out, _ = run("verify", "--from", str(path), "--period", "0.05", "--json")
    assert code == 1  # built for 1 ms, it fails at 50 ms
    data = json.loads(out)
    k = data["worst_vertex"]
    np.testing.assert_allclose(data["vertices"], file_vertices, atol=1e-12)
    # (the state checked is that vertex moved out by the round-off allowance, ~1e-9)
    np.testing.assert_allclose(data["witness"]["state"], file_vertices[k], atol=1e-8)
    assert f"at vertex {k} " in data["witness"]["reason"]
    # ... the same vertex as the one verify --sides reports for the same polygon
    again = run("verify", *slow, "--sides", "4", "--period", "0.05", "--json")[1]
    assert json.loads(again)["worst_vertex"] == k


def test_without_vertices_vertex_0_starts_the_edge_of_the_first_row(tmp_path: Path) -> None:
    path = write(tmp_path, {"A": [[0, 1], [-1, 0], [0, -1], [1, 0]], "b": [1, 1, 1, 1]})
    code, out, _ = run("verify", "--from", str(path), *UNIT, "--json")
    assert code == 1
    assert json.loads(out)["vertices"] == [[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]]


def test_a_box_polygon_reports_minus_inf_where_its_witness_says_inf(tmp_path: Path) -> None:
    path = write(tmp_path, BOX)
    code, out, _ = run("verify", "--from", str(path), *UNIT, "--tol", "0")
    assert code == 1
    lines = out.splitlines()
    assert lines[3] == "  worst margin: -inf rad/s^2 at vertex 1 (q = 1 rad, qd = 1 rad/s)"
    assert lines[5].endswith("require u <= -inf rad/s^2")
    data = json.loads(run("verify", "--from", str(path), *UNIT, "--tol", "0", "--json")[1])
    assert data["worst_margin"] is None and data["margins"][1] is None


def test_an_exactly_viable_polygon_on_the_limits_is_not_certified_and_says_why(
        tmp_path: Path) -> None:
    lim = ["--q-max", "3.14", "--v-max", "2.16", "--a-max", "6"]
    path = write(tmp_path, {k: v for k, v in optimal_polygon(
        JointLimits.symmetric(3.14, 2.16, 6.0), 4).to_dict().items() if k in ("A", "b")})
    code, out, _ = run("verify", "--from", str(path), *lim)
    assert code == 1
    assert out.splitlines()[-1].startswith("  exactly viable (--tol 0), but with no room for "
                                          "round-off")
    assert run("verify", "--from", str(path), *lim, "--tol", "0")[0] == 0
    assert run("verify", *lim, "--sides", "4")[0] == 0  # ours: built inside the limits
