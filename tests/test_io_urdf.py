"""URDF <limit> reading: joint types, asymmetric limits, skipped joints, malformed files."""

from pathlib import Path

import pytest

from viability.errors import DescriptionError
from viability.io import example_path, parse_urdf, read_urdf
from viability.io.urdf import URDFJoint


def robot(*joints: str, name: str = "r") -> str:
    return f'<?xml version="1.0"?>\n<robot name="{name}">\n' + "\n".join(joints) + "\n</robot>"


def joint(name: str, jtype: str, limit: str | None = None, extra: str = "") -> str:
    lim = "" if limit is None else f"<limit {limit}/>"
    return (f'<joint name="{name}" type="{jtype}"><parent link="a"/><child link="b"/>'
            f"{lim}{extra}</joint>")


def write(tmp_path: Path, text: str, name: str = "robot.urdf") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def test_revolute_limits_keep_their_asymmetric_values(tmp_path: Path) -> None:
    p = write(tmp_path, robot(joint("j1", "revolute", 'lower="-1.5" upper="2.25" '
                                    'velocity="3.5" effort="12"')))
    model = read_urdf(p)
    assert model.joints == (URDFJoint("j1", "revolute", -1.5, 2.25, 3.5, 12.0),)
    assert model.source == str(p)


def test_prismatic_joint_is_bounded_like_a_revolute_one() -> None:
    j = parse_urdf(robot(joint("slide", "prismatic",
                               'lower="0.0" upper="0.4" velocity="0.2" effort="100"'))).joint(
        "slide")
    assert (j.type, j.lower, j.upper, j.velocity, j.bounded) == ("prismatic", 0.0, 0.4, 0.2, True)


def test_continuous_joint_has_no_position_limits_even_if_written() -> None:
    j = parse_urdf(robot(joint("wheel", "continuous",
                               'lower="-1" upper="1" velocity="4" effort="1"'))).joint("wheel")
    assert (j.lower, j.upper, j.velocity, j.bounded) == (None, None, 4.0, False)


def test_continuous_joint_without_limit_element_has_no_velocity_either() -> None:
    j = parse_urdf(robot(joint("wheel", "continuous"))).joint("wheel")
    assert (j.lower, j.upper, j.velocity) == (None, None, None)


def test_fixed_floating_and_planar_joints_are_skipped_with_the_reason() -> None:
    model = parse_urdf(robot(joint("tool", "fixed"), joint("base", "floating"),
                             joint("plane", "planar"),
                             joint("j1", "revolute", 'lower="-1" upper="1" velocity="1"')))
    assert model.names == ("j1",)
    assert model.skipped == {"tool": "fixed joint", "base": "floating joint",
                             "plane": "planar joint"}
    assert model.has_joint("tool") and not model.has_joint("nope")


def test_mimic_joint_is_skipped_naming_the_joint_it_follows() -> None:
    model = parse_urdf(robot(
        joint("finger", "prismatic", 'lower="0" upper="0.04" velocity="0.1"'),
        joint("finger2", "prismatic", 'lower="0" upper="0.04" velocity="0.1"',
              '<mimic joint="finger" multiplier="1"/>')))
    assert model.names == ("finger",)
    assert model.skipped == {"finger2": "mimics 'finger'"}
    with pytest.raises(DescriptionError, match=r"^<string>: no actuated joint named "
                                               r"'finger2' \(mimics 'finger'\)$"):
        model.joint("finger2")


def test_joints_keep_document_order_and_transmission_references_are_ignored() -> None:
    trans = ('<transmission name="t"><joint name="j1"><hardwareInterface>x'
             "</hardwareInterface></joint></transmission>")
    model = parse_urdf(robot(joint("b", "revolute", 'lower="-1" upper="1" velocity="1"'),
                             trans,
                             joint("a", "continuous", 'velocity="2"')))
    assert model.names == ("b", "a")


def test_missing_velocity_attribute_is_left_for_the_yaml() -> None:
    j = parse_urdf(robot(joint("j", "revolute", 'lower="-1" upper="1"'))).joint("j")
    assert j.velocity is None and j.effort is None


def test_revolute_joint_without_limit_element_is_kept_as_written_for_the_merge() -> None:
    j = parse_urdf(robot(joint("elbow", "revolute"))).joint("elbow")
    assert (j.lower, j.upper, j.velocity, j.has_limit) == (None, None, None, False)


def test_missing_lower_and_upper_are_kept_absent_not_judged_at_parse_time() -> None:
    j = parse_urdf(robot(joint("j", "revolute", 'velocity="0"'))).joint("j")
    assert (j.lower, j.upper, j.velocity, j.has_limit) == (None, None, 0.0, True)


@pytest.mark.parametrize("raw", ["fast", "nan", "inf"])
def test_a_limit_that_is_not_a_finite_number_is_an_error(raw: str) -> None:
    with pytest.raises(DescriptionError) as e:
        parse_urdf(robot(joint("j", "revolute", f'lower="-1" upper="1" velocity="{raw}"')))
    assert str(e.value) == (f'<string>: joint \'j\': <limit velocity="{raw}"> must be a '
                            "finite number")


def test_malformed_xml_is_one_error_naming_the_file_and_position(tmp_path: Path) -> None:
    p = write(tmp_path, "<robot name='r'><joint name='j' type='revolute'></robot>")
    with pytest.raises(DescriptionError) as e:
        read_urdf(p)
    assert str(e.value).startswith(f"{p}: malformed XML: mismatched tag: line 1")
    assert "\n" not in str(e.value)


def test_missing_file_is_an_error_naming_it(tmp_path: Path) -> None:
    with pytest.raises(DescriptionError) as e:
        read_urdf(tmp_path / "none.urdf")
    assert str(e.value) == f"URDF file not found: {tmp_path / 'none.urdf'}"


def test_a_directory_is_not_a_urdf_file(tmp_path: Path) -> None:
    with pytest.raises(DescriptionError, match=r"^URDF file not found: "):
        read_urdf(tmp_path)


def test_root_other_than_robot_is_rejected() -> None:
    with pytest.raises(DescriptionError) as e:
        parse_urdf("<sdf version='1.6'><model/></sdf>", "m.sdf")
    assert str(e.value) == "m.sdf: not a URDF: the root element is <sdf>, expected <robot>"


def test_unknown_joint_type_and_missing_name_are_rejected() -> None:
    with pytest.raises(DescriptionError) as e:
        parse_urdf(robot(joint("j", "ball")))
    assert str(e.value) == ("<string>: joint 'j' has type 'ball'; expected one of revolute, "
                            "prismatic, continuous, fixed, floating, planar")
    with pytest.raises(DescriptionError, match=r"^<string>: a <joint> has no name attribute$"):
        parse_urdf(robot('<joint type="fixed"/>'))


def test_a_joint_defined_twice_is_rejected() -> None:
    with pytest.raises(DescriptionError, match=r"^<string>: joint 'j' is defined twice$"):
        parse_urdf(robot(joint("j", "fixed"), joint("j", "fixed")))


def test_shipped_ur10_has_the_paper_limits_and_a_fixed_tool_joint() -> None:
    model = read_urdf(example_path("ur10"))
    assert model.name == "ur10"
    assert model.names == ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                           "wrist_1_joint", "wrist_2_joint", "wrist_3_joint")
    assert [(j.lower, j.upper) for j in model.joints] == [(-3.0, 3.0)] * 6  # Eq. 31
    assert [j.velocity for j in model.joints] == [2.0, 2.0, 3.0, 3.0, 3.0, 3.0]  # Eq. 32
    assert model.skipped == {"wrist_3_link-tool0_fixed_joint": "fixed joint"}


@pytest.mark.parametrize("ns", ["http://www.ros.org/wiki/xacro", "http://wiki.ros.org/xacro"])
def test_xacro_text_in_either_namespace_is_rejected_with_the_fix(ns: str) -> None:
    text = f'<robot name="r" xmlns:xacro="{ns}"><xacro:property name="v" value="1"/></robot>'
    with pytest.raises(DescriptionError) as e:
        parse_urdf(text, "r.urdf.xacro")
    assert str(e.value) == ("r.urdf.xacro: this is a xacro file; expand it first "
                            "(xacro FILE > robot.urdf)")
