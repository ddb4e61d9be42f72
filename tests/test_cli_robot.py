"""``viability robot``: summary, JSON, NPZ, exit codes and exact one-line errors."""

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import viability.io.robot as io_robot
from viability.cli.main import cli
from viability.io import example_path, load_npz
from viability.sets import optimal_polygon

ARM = ('<joint name="{n}" type="revolute"><parent link="a"/><child link="b"/>'
       '<limit lower="-1" upper="1.5" velocity="{v}" effort="1"/></joint>')
WHEEL = ('<joint name="wheel" type="continuous"><parent link="b"/><child link="c"/>'
         '<limit velocity="4" effort="1"/></joint>')


def run(*args: str) -> tuple[int, str, str]:
    res = CliRunner().invoke(cli, ["robot", *args])
    return res.exit_code, res.stdout, res.stderr


def write(tmp_path: Path, name: str, text: str) -> str:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return str(p)


def test_example_summary_lists_every_joint_certified() -> None:
    code, out, err = run("--example", "ur10", "--sides", "4")
    assert (code, err) == (0, "")
    assert out.startswith("robot ur10 (example ur10: ur10.urdf + ur10_joint_limits.yaml)\n"
                          "6 joints, h = 4 edges per bound, certified for sampling period "
                          "T = 0.008 s\n")
    rows = [line.split() for line in out.splitlines() if line.split()[:1] != []
            and line.split()[0].endswith("_joint") and not line.startswith("skipped")]
    assert [r[0] for r in rows] == ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                                    "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]
    assert [r[5] for r in rows] == ["2]", "2]", "3]", "3]", "3]", "3]"]  # Eq. 32
    for r in rows:
        assert r[1:5] == ["revolute", "[-3,", "3]", r[4]] and r[6:8] == ["[-3,", "3]"]
        assert (r[8], r[10]) == ("10", "yes") and 0.9 < float(r[9]) < 1.0
    assert "skipped wrist_3_link-tool0_fixed_joint: fixed joint" in out
    assert out.rstrip().endswith("A 60 x 12, 96 non-zeros\n6 of 6 joints certified viable")


def test_urdf_and_limits_files_give_the_same_constraints_as_the_example() -> None:
    code, out, _ = run("--urdf", str(example_path("ur10")), "--limits",
                       str(example_path("ur10", "limits")), "-H", "3", "--json")
    _, ex, _ = run("--example", "ur10", "-H", "3", "--json")
    assert code == 0
    a, b = json.loads(out), json.loads(ex)
    assert a["A"] == b["A"] and a["b"] == b["b"]


def test_json_holds_stacked_rows_and_per_joint_rows_in_stacked_order() -> None:
    code, out, _ = run("--example", "ur10", "-H", "3", "--json")
    assert code == 0
    doc = json.loads(out)
    A, b = np.array(doc["A"]), np.array(doc["b"])
    assert A.shape == (48, 12) and b.shape == (48,)
    start = 0
    for i, j in enumerate(doc["joints"]):
        assert set(j) >= {"name", "limits", "A", "b", "certificate"}
        m = len(j["b"])
        np.testing.assert_array_equal(A[start:start + m][:, [i, 6 + i]], j["A"])
        np.testing.assert_array_equal(b[start:start + m], j["b"])
        assert j["limits"]["a_max"] == 3.0 and j["certificate"]["viable"] is True
        start += m
    assert start == 48 and doc["state_order"] == "q_1..q_n, qd_1..qd_n"


def test_npz_is_written_and_loads_back(tmp_path: Path) -> None:
    target = tmp_path / "ur10.npz"
    code, out, _ = run("--example", "ur10", "-H", "4", "--npz", str(target))
    assert code == 0 and out.rstrip().endswith(f"wrote {target}")
    back = load_npz(target)
    assert back.A.shape == (60, 12) and back.certified is True


def test_continuous_flag_certifies_the_optimal_polygons_in_continuous_time() -> None:
    code, out, _ = run("--example", "ur10", "-H", "4", "--continuous", "--json")
    doc = json.loads(out)
    assert code == 0 and doc["period"] is None
    assert {j["certificate"]["mode"] for j in doc["joints"]} == {"continuous"}


def test_continuous_joint_is_shown_as_a_velocity_band(tmp_path: Path) -> None:
    urdf = write(tmp_path, "r.urdf", "<robot name='r'>" + ARM.format(n="arm", v=1) + WHEEL
                 + "</robot>")
    code, out, _ = run("--urdf", urdf, "-H", "3", "--default-acceleration", "2")
    assert code == 0
    wheel = next(line for line in out.splitlines() if line.startswith("wheel "))
    assert wheel.split()[:6] == ["wheel", "continuous", "none", "[-4,", "4]", "[-2,"]
    assert " band " in wheel and "yes" in wheel
    assert "2 of 2 joints certified viable" in out


def test_an_uncertified_joint_exits_1_and_prints_the_witness(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # A reduced-speed joint with a strong drive: the continuous-time polygon is not viable
    # at T = 8 ms. Swap the sampled construction for it so the certificate must reject it.
    monkeypatch.setattr(io_robot, "sampled_unchecked",
                        lambda lim, h, T, *_: optimal_polygon(lim, h))
    urdf = write(tmp_path, "slow.urdf", "<robot name='s'>" + ARM.format(n="slow", v=0.05)
                 + "</robot>")
    code, out, _ = run("--urdf", urdf, "-H", "4", "--default-acceleration", "20")
    assert code == 1
    assert "    witness: vertex 0 (q = 1.5, qd = " in out  # on q_max: no room for round-off
    assert out.rstrip().endswith("0 of 1 joints certified viable -- NOT all certified")


@pytest.mark.parametrize(("args", "message"), [
    ((), "Error: give exactly one of --urdf FILE or --example NAME"),
    (("--example", "ur10", "--urdf", "x.urdf"),
     "Error: give exactly one of --urdf FILE or --example NAME"),
    (("--example", "ur10", "--json", "--npz", "x.npz"),
     "Error: --json and --npz cannot be used together"),
    (("--example", "ur10", "--period", "0"),
     "Error: Invalid value for '--period': period must be a finite number > 0, got 0.0"),
    (("--example", "ur10", "--default-acceleration", "-1"),
     "Error: Invalid value for '--default-acceleration': default_acceleration must be a "
     "finite number > 0, got '-1'"),
])
def test_usage_errors_exit_2(args: tuple[str, ...], message: str) -> None:
    code, out, err = run("-H", "3", *args)
    assert code == 2 and out == ""
    assert err.rstrip().splitlines()[-1] == message


def test_missing_urdf_is_one_line_exit_2() -> None:
    code, out, err = run("--urdf", "no/such.urdf", "-H", "3")
    assert (code, out, err) == (2, "", "Error: URDF file not found: no/such.urdf\n")


def test_an_example_name_given_as_urdf_points_to_the_example_option() -> None:
    code, _, err = run("--urdf", "ur10", "-H", "3")
    assert (code, err) == (2, "Error: URDF file not found: ur10 (for the shipped example, "
                              "use --example ur10)\n")


def test_missing_limits_file_is_one_line_exit_2() -> None:
    code, _, err = run("--example", "ur10", "--limits", "no.yaml", "-H", "3")
    assert (code, err) == (2, "Error: joint limits file not found: no.yaml\n")


def test_malformed_xml_is_one_line_naming_the_file(tmp_path: Path) -> None:
    urdf = write(tmp_path, "bad.urdf", "<robot><joint name='j'></robot>")
    code, out, err = run("--urdf", urdf, "-H", "3")
    assert code == 2 and out == ""
    assert err.startswith(f"Error: {urdf}: malformed XML: mismatched tag: line 1")
    assert err.count("\n") == 1 and "Traceback" not in err


def test_malformed_yaml_is_one_line_naming_the_file(tmp_path: Path) -> None:
    y = write(tmp_path, "bad.yaml", "joint_limits: [\n")
    code, _, err = run("--example", "ur10", "--limits", y, "-H", "3", "--default-acceleration", "3")
    assert code == 2 and err.startswith(f"Error: {y}: malformed YAML: ")
    assert err.count("\n") == 1


def test_yaml_joint_the_urdf_lacks_is_named(tmp_path: Path) -> None:
    y = write(tmp_path, "l.yaml", "joint_limits:\n  gripper_joint: {max_acceleration: 1}\n")
    code, _, err = run("--example", "ur10", "--limits", y, "-H", "3", "--default-acceleration", "3")
    assert (code, err) == (2, f"Error: {y}: joint 'gripper_joint' is not in "
                              f"{example_path('ur10')}; its joints are shoulder_pan_joint, "
                              "shoulder_lift_joint, elbow_joint, wrist_1_joint, "
                              "wrist_2_joint, wrist_3_joint\n")


def test_joint_without_acceleration_limit_is_named_and_a_default_fixes_it() -> None:
    urdf = str(example_path("ur10"))
    code, _, err = run("--urdf", urdf, "-H", "3")
    assert code == 2 and err.count("\n") == 1
    assert err.startswith(f"Error: {urdf}: 6 joints without an acceleration limit (a URDF has "
                          "none and no joint_limits.yaml was given): 'shoulder_pan_joint', ")
    code, out, _ = run("--urdf", urdf, "-H", "3", "--default-acceleration", "3")
    assert code == 0 and "6 of 6 joints certified viable" in out


def test_unwritable_npz_target_is_one_line_exit_2(tmp_path: Path) -> None:
    code, _, err = run("--example", "ur10", "-H", "3", "--npz", str(tmp_path / "no" / "x.npz"))
    assert code == 2 and err.startswith(f"Error: cannot write {tmp_path / 'no' / 'x.npz'}: ")


QUIRKY = ('<robot name="q">' + ARM.format(n="arm", v="2") + ARM.format(n="still", v="0")
          + '<joint name="caster" type="continuous"><parent link="a"/><child link="b"/></joint>'
          + ARM.format(n="finger_a", v="1") + ARM.format(n="finger_b", v="1") + "</robot>")


def test_greedy_per_joint_defaults_first_match_wins(tmp_path: Path) -> None:
    u = write(tmp_path, "q.urdf", QUIRKY)
    code, out, err = run("--urdf", u, "-H", "3", "--default-acceleration", "finger*=1", "*=10",
                         "--json")
    assert (code, err) == (0, "")
    doc = json.loads(out)
    assert [(j["name"], j["limits"]["a_max"]) for j in doc["joints"]] == [
        ("arm", 10.0), ("finger_a", 1.0), ("finger_b", 1.0)]
    assert doc["skipped"] == {
        "still": 'has velocity="0": it may not move; give max_velocity in a joint_limits.yaml '
                 "or --default-velocity",
        "caster": "has no <limit> element, so no velocity limit (a passive joint?); give "
                  "max_velocity in a joint_limits.yaml or --default-velocity"}


def test_joints_exclude_and_default_velocity_from_the_command_line(tmp_path: Path) -> None:
    u = write(tmp_path, "q.urdf", QUIRKY)
    code, out, _ = run("--urdf", u, "-H", "3", "--default-acceleration", "5", "--joints",
                       "finger*", "caster", "--exclude", "finger_b", "--default-velocity", "3",
                       "--json")
    assert code == 0
    doc = json.loads(out)
    assert doc["names"] == ["caster", "finger_a"]
    assert doc["joints"][0]["set"] == "velocity_band"
    assert doc["joints"][0]["sources"] == {"velocity": "default", "acceleration": "default"}
    assert doc["skipped"]["finger_b"] == "excluded (exclude=)"
    assert doc["skipped"]["arm"] == "not selected (joints=)"


def test_strict_lists_every_skipped_joint_in_one_error(tmp_path: Path) -> None:
    u = write(tmp_path, "q.urdf", QUIRKY)
    code, _, err = run("--urdf", u, "-H", "3", "--default-acceleration", "5", "--strict")
    assert code == 2
    assert err == (f"Error: {u}: joint 'still' has velocity=\"0\": it may not move; give "
                   "max_velocity in a joint_limits.yaml or --default-velocity\n"
                   f"{u}: joint 'caster' has no <limit> element, so no velocity limit (a "
                   "passive joint?); give max_velocity in a joint_limits.yaml or "
                   "--default-velocity\n")


def test_a_joints_pattern_matching_nothing_is_named_with_the_joints(tmp_path: Path) -> None:
    u = write(tmp_path, "q.urdf", QUIRKY)
    code, _, err = run("--urdf", u, "-H", "3", "--default-acceleration", "5", "--joints", "hand*")
    assert (code, err) == (2, f"Error: {u}: joints= 'hand*' match no joint; the joints are "
                              "arm, still, caster, finger_a, finger_b\n")


def test_a_robot_whose_movable_joints_are_all_skipped_gives_no_row_and_says_why(
        tmp_path: Path) -> None:
    u = write(tmp_path, "s.urdf", '<robot name="s">' + ARM.format(n="still", v="0")
              + "</robot>")
    code, out, _ = run("--urdf", u, "-H", "3", "--default-acceleration", "5", "--json")
    doc = json.loads(out)
    assert (code, doc["n"], doc["A"], doc["certified"]) == (0, 0, [], True)
    assert list(doc["skipped"]) == ["still"]
    code, out, _ = run("--urdf", u, "-H", "3", "--default-acceleration", "5")
    assert "no joint constrained: every movable joint was skipped (reasons above)" in out
