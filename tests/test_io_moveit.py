"""MoveIt joint_limits.yaml reading: MoveIt's keys and meaning, extensions, bad files."""

import math
import sys
from importlib import resources
from pathlib import Path

import pytest

from viability.errors import DescriptionError
from viability.io import LimitOverride, example_path, read_joint_limits_yaml
from viability.io.moveit import parse_joint_limits_yaml
from viability.limits import JerkLimits


def entry(body: str, joint: str = "j") -> dict[str, LimitOverride]:
    lines = "\n".join(f"    {line}" for line in body.strip().splitlines())
    return parse_joint_limits_yaml(f"joint_limits:\n  {joint}:\n{lines}\n", "lim.yaml")


def error(body: str) -> str:
    with pytest.raises(DescriptionError) as e:
        entry(body)
    return str(e.value)


def test_velocity_and_acceleration_limits_are_symmetric_by_default() -> None:
    o = entry("has_velocity_limits: true\nmax_velocity: 2.5\n"
              "has_acceleration_limits: true\nmax_acceleration: 4")["j"]
    assert o == LimitOverride("j", v_min=-2.5, v_max=2.5, a_min=-4.0, a_max=4.0)


def test_a_value_without_its_flag_turns_the_limit_on_as_in_moveit() -> None:
    o = entry("max_velocity: 1.0\nmax_acceleration: 2.0")["j"]
    assert (o.v_max, o.a_max) == (1.0, 2.0)


def test_flag_false_drops_the_limit_even_with_a_value_as_in_the_moveit_template() -> None:
    o = entry("has_velocity_limits: false\nmax_velocity: 2.0\n"
              "has_acceleration_limits: false\nmax_acceleration: 0")["j"]
    assert (o.v_min, o.v_max, o.a_min, o.a_max) == (None, None, None, None)


def test_position_keys_override_and_may_be_asymmetric() -> None:
    o = entry("min_position: -1.0\nmax_position: 2.5")["j"]
    assert (o.q_min, o.q_max, o.position_limits_off) == (-1.0, 2.5, False)


def test_has_position_limits_false_is_recorded_and_drops_the_position_keys() -> None:
    o = entry("has_position_limits: false\nmin_position: -1.0")["j"]
    assert (o.q_min, o.position_limits_off) == (None, True)


def test_min_velocity_and_min_acceleration_carry_asymmetric_limits() -> None:
    o = entry("max_velocity: 2.0\nmin_velocity: -1.0\nmax_acceleration: 3\n"
              "min_acceleration: -6")["j"]
    assert (o.v_min, o.v_max, o.a_min, o.a_max) == (-1.0, 2.0, -6.0, 3.0)


def test_jerk_keys_and_scaling_factors_are_ignored_and_effort_is_kept() -> None:
    doc = ("default_velocity_scaling_factor: 0.1\njoint_limits:\n  j:\n"
           "    has_jerk_limits: false\n    max_jerk: 0\n    has_effort_limits: true\n"
           "    max_effort: 10\n  k: {has_effort_limits: false, max_effort: 3}\n")
    got = parse_joint_limits_yaml(doc)
    assert got["j"] == LimitOverride("j", effort=10.0) and got["k"] == LimitOverride("k")


def test_ros2_degrees_and_radians_tags_give_radians() -> None:
    doc = ("joint_limits:\n  j:\n    max_position: !degrees  360.0\n"
           "    min_position: !degrees -180.0\n    max_velocity: !radians 2\n")
    got = parse_joint_limits_yaml(doc)["j"]
    assert (got.q_min, got.q_max, got.v_max) == (-math.pi, 2 * math.pi, 2.0)
    with pytest.raises(DescriptionError, match=r"^<string>: malformed YAML: !degrees needs a "
                                               r"number, got 'x'"):
        parse_joint_limits_yaml("joint_limits:\n  j: {max_position: !degrees x}\n")


def test_the_shipped_ur_ros2_joint_limits_yaml_reads_as_shipped() -> None:
    path = resources.files("viability") / "data/ur_description/config/ur10/joint_limits.yaml"
    got = read_joint_limits_yaml(str(path))
    assert list(got) == ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                         "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]
    assert [o.q_max for o in got.values()] == pytest.approx([2 * math.pi] * 2 + [math.pi]
                                                            + [2 * math.pi] * 3)
    assert [o.v_max for o in got.values()] == pytest.approx([2 * math.pi / 3] * 2
                                                            + [math.pi] * 4)
    assert [o.a_max for o in got.values()] == [None] * 6
    assert [o.effort for o in got.values()] == [330.0, 330.0, 150.0, 56.0, 56.0, 56.0]


def test_missing_pyyaml_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "yaml", None)
    with pytest.raises(DescriptionError) as e:
        parse_joint_limits_yaml("joint_limits: {}", "l.yaml")
    assert str(e.value) == ("l.yaml: reading a joint_limits.yaml needs PyYAML: pip install "
                            "'viability[io]'")


def test_yaml_anchors_and_moveit2_nesting_are_understood() -> None:
    doc = ("vmax: &v 1.5\nrobot_description_planning:\n  joint_limits:\n    a:\n"
           "      max_velocity: *v\n    b:\n      max_velocity: *v\n")
    got = parse_joint_limits_yaml(doc)
    assert list(got) == ["a", "b"] and got["b"].v_max == 1.5


@pytest.mark.parametrize(("body", "message"), [
    ("has_acceleration_limits: true",
     "lim.yaml: joint 'j': has_acceleration_limits is true but max_acceleration is missing"),
    ("min_velocity: -1",
     "lim.yaml: joint 'j': min_velocity is given but max_velocity is missing"),
    ("has_acceleration_limits: true\nmax_acceleration: 0",
     "lim.yaml: joint 'j': max_acceleration must be > 0, got 0.0 "
     "(or set has_acceleration_limits: false)"),
    ("max_velocity: -2",
     "lim.yaml: joint 'j': max_velocity must be > 0, got -2.0"),
    ("max_velocity: 2\nmin_velocity: 0.5",
     "lim.yaml: joint 'j': min_velocity must be < 0, got 0.5"),
    ("has_velocity_limits: yes please",
     "lim.yaml: joint 'j': has_velocity_limits must be true or false, got 'yes please'"),
    ("max_acceleration: fast",
     "lim.yaml: joint 'j': max_acceleration must be a finite number, got 'fast'"),
    ("max_acceleration: .inf",
     "lim.yaml: joint 'j': max_acceleration must be a finite number, got inf"),
    ("max_velocity: true",
     "lim.yaml: joint 'j': max_velocity must be a finite number, got True"),
    ("min_position: 2\nmax_position: 1",
     "lim.yaml: joint 'j': min_position must be < max_position, got 2.0 and 1.0"),
])
def test_bad_entries_name_the_file_the_joint_and_the_key(body: str, message: str) -> None:
    assert error(body) == message


def test_a_misspelt_key_is_an_error_not_silently_ignored() -> None:
    assert error("max_accleration: 3").startswith(
        "lim.yaml: joint 'j': unknown key 'max_accleration'; known keys are "
        "has_position_limits, min_position")


def test_an_entry_that_is_not_a_mapping_is_rejected() -> None:
    with pytest.raises(DescriptionError) as e:
        parse_joint_limits_yaml("joint_limits:\n  j: 3\n", "lim.yaml")
    assert str(e.value) == "lim.yaml: joint 'j': expected a mapping of limit keys, got 3"


@pytest.mark.parametrize("text", ["", "42\n", "limits: {}\n", "joint_limits: [a, b]\n"])
def test_a_file_without_a_joint_limits_mapping_is_rejected(text: str) -> None:
    with pytest.raises(DescriptionError) as e:
        parse_joint_limits_yaml(text, "lim.yaml")
    assert str(e.value) == ("lim.yaml: expected a top-level 'joint_limits' mapping of joint "
                            "names to limits")


def test_malformed_yaml_is_one_line_naming_the_file(tmp_path: Path) -> None:
    p = tmp_path / "bad.yaml"
    p.write_text("joint_limits:\n  j: {max_velocity: 1\n", encoding="utf-8")
    with pytest.raises(DescriptionError) as e:
        read_joint_limits_yaml(p)
    assert str(e.value).startswith(f"{p}: malformed YAML: ")
    assert "\n" not in str(e.value)


def test_missing_yaml_file_is_an_error_naming_it(tmp_path: Path) -> None:
    with pytest.raises(DescriptionError) as e:
        read_joint_limits_yaml(tmp_path / "nope.yaml")
    assert str(e.value) == f"joint limits file not found: {tmp_path / 'nope.yaml'}"


def test_shipped_ur10_yaml_gives_the_paper_accelerations() -> None:
    got = read_joint_limits_yaml(example_path("ur10", "limits"))
    assert [o.a_max for o in got.values()] == [3.0] * 6
    assert [o.v_max for o in got.values()] == [2.0, 2.0, 3.0, 3.0, 3.0, 3.0]


def test_moveit_yaml_max_jerk_is_read_into_the_limits() -> None:
    pytest.importorskip("yaml")
    from viability.io.moveit import parse_joint_limits_yaml

    text = """
joint_limits:
  panda_joint1:
    has_velocity_limits: true
    max_velocity: 2.175
    has_acceleration_limits: true
    max_acceleration: 15.0
    has_jerk_limits: true
    max_jerk: 7500.0
  panda_joint2:
    has_jerk_limits: false
    max_jerk: 3750.0
"""
    lim = parse_joint_limits_yaml(text)
    assert (lim["panda_joint1"].j_min, lim["panda_joint1"].j_max) == (-7500.0, 7500.0)
    assert lim["panda_joint2"].j_max is None
    jl = lim["panda_joint1"].jerk_limits(JerkLimits.symmetric(2.9, 2.175, 15.0, 1.0).joint)
    assert jl is not None and (jl.j_min, jl.j_max, jl.a_max) == (-7500.0, 7500.0, 15.0)
    assert lim["panda_joint2"].jerk_limits(jl.joint) is None
    with pytest.raises(Exception, match="max_jerk must be > 0"):
        parse_joint_limits_yaml("joint_limits:\n  j:\n    max_jerk: -1.0\n")
