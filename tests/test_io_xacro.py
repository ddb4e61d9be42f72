"""xacro: both namespaces, the UR ROS 2 description as shipped, one-line errors with the fix."""

import json
import math
import sys
from importlib import resources
from pathlib import Path

import pytest
from click.testing import CliRunner

from viability.cli.main import cli
from viability.errors import DescriptionError
from viability.io import describe_robot, read_urdf

pytest.importorskip("xacrodoc")

UR = Path(str(resources.files("viability") / "data" / "ur_description"))
UR_XACRO = UR / "urdf" / "ur.urdf.xacro"
UR_YAML = UR / "config" / "ur10" / "joint_limits.yaml"
UR_ARGS = {"name": "ur", "ur_type": "ur10"}
UR_JOINTS = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
             "wrist_2_joint", "wrist_3_joint")


def test_ur_ros2_xacro_expands_with_its_args_and_reads_the_degrees_yaml() -> None:
    model = read_urdf(UR_XACRO, UR_ARGS)
    assert (model.format, model.name, model.names) == ("xacro", "ur", UR_JOINTS)
    assert [j.upper for j in model.joints] == pytest.approx([2 * math.pi] * 2 + [math.pi]
                                                           + [2 * math.pi] * 3)
    assert [j.velocity for j in model.joints] == pytest.approx([2 * math.pi / 3] * 2
                                                              + [math.pi] * 4)
    assert [j.effort for j in model.joints] == [330.0, 330.0, 150.0, 56.0, 56.0, 56.0]
    assert model.skipped == {"base_joint": "fixed joint",
                             "base_link-base_link_inertia": "fixed joint",
                             "wrist_3-flange": "fixed joint"}


def test_ur_ros2_yaml_with_has_acceleration_limits_false_needs_and_takes_a_default() -> None:
    desc = describe_robot(UR_XACRO, UR_YAML, default_acceleration=3.0, xacro_args=UR_ARGS)
    assert [j.a_max for j in desc.joints] == [3.0] * 6
    assert dict(desc.joints[2].sources) == {"position": str(UR_YAML), "velocity": str(UR_YAML),
                                           "acceleration": "default"}
    assert desc.joints[0].effort == 330.0


def test_xacro_argument_without_value_is_one_line_with_the_flag() -> None:
    with pytest.raises(DescriptionError) as e:
        read_urdf(UR_XACRO)
    assert str(e.value) == (f"{UR_XACRO}: xacro argument 'name' has no value; give it with "
                            "--xacro-arg name=VALUE (xacro_args={'name': VALUE})")


def test_wrong_ur_type_reports_the_first_line_of_xacros_error() -> None:
    with pytest.raises(DescriptionError) as e:
        read_urdf(UR_XACRO, {"name": "ur"})  # the original's default ur_type is "ur5x"
    assert str(e.value).startswith(f"{UR_XACRO}: xacro expansion failed: [Errno 2] No such "
                                   "file or directory: ")
    assert "config/ur5x/" in str(e.value) and "\n" not in str(e.value)


def _arm(tmp_path: Path, ns: str) -> Path:
    pkg = tmp_path / "arm_pkg" / "urdf"
    pkg.mkdir(parents=True)
    (pkg / "joint.xacro").write_text(
        f'<robot xmlns:xacro="{ns}"><xacro:macro name="j" params="n v">'
        '<joint name="${n}" type="revolute"><parent link="a"/><child link="b"/>'
        '<limit lower="${-pi/2}" upper="${pi/2}" velocity="${v}" effort="1"/></joint>'
        '</xacro:macro></robot>', encoding="utf-8")
    top = tmp_path / "top" / "r.urdf.xacro"
    top.parent.mkdir()
    top.write_text(f'<robot name="r" xmlns:xacro="{ns}">'
                   '<xacro:include filename="$(find arm_pkg)/urdf/joint.xacro"/>'
                   '<xacro:j n="j1" v="2"/></robot>', encoding="utf-8")
    return top


@pytest.mark.parametrize("ns", ["http://www.ros.org/wiki/xacro", "http://wiki.ros.org/xacro"])
def test_a_missing_package_is_one_line_and_package_gives_its_folder(tmp_path: Path,
                                                                    ns: str) -> None:
    top = _arm(tmp_path, ns)
    with pytest.raises(DescriptionError) as e:
        read_urdf(top)
    assert str(e.value) == (f"{top}: xacro cannot find package 'arm_pkg' ($(find arm_pkg)); "
                            "give its folder with --package arm_pkg=DIR (packages={'arm_pkg': "
                            "DIR})")
    model = read_urdf(top, packages={"arm_pkg": tmp_path / "arm_pkg"})
    assert model.names == ("j1",) and model.joint("j1").upper == pytest.approx(math.pi / 2)


def test_a_package_folder_that_does_not_exist_is_named(tmp_path: Path) -> None:
    with pytest.raises(DescriptionError, match=r"^package 'p': folder not found: /nowhere$"):
        read_urdf(_arm(tmp_path, "http://wiki.ros.org/xacro"), packages={"p": "/nowhere"})


def test_without_xacrodoc_the_error_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "xacrodoc", None)
    with pytest.raises(DescriptionError) as e:
        read_urdf(UR_XACRO, UR_ARGS)
    assert str(e.value) == (f"{UR_XACRO}: is a xacro file; expanding it needs xacrodoc: pip "
                            "install 'viability[xacro]' (or expand it yourself: xacro FILE > "
                            "robot.urdf)")


def test_cli_reads_the_ur_ros2_xacro_and_yaml_as_shipped() -> None:
    res = CliRunner().invoke(cli, ["robot", "--urdf", str(UR_XACRO), "--xacro-arg", "name=ur",
                                   "ur_type=ur10", "--limits", str(UR_YAML),
                                   "-H", "4", "--default-acceleration", "3", "--json"])
    assert res.exit_code == 0, res.stderr
    doc = json.loads(res.stdout)
    assert doc["names"] == list(UR_JOINTS) and doc["certified"]
    assert doc["joints"][2]["limits"]["q_max"] == pytest.approx(math.pi)
    res = CliRunner().invoke(cli, ["robot", "--urdf", str(UR_XACRO), "--xacro-arg", "ur10",
                                   "-H", "4"])
    assert (res.exit_code, res.stderr) == (2, "Error: Invalid value for '--xacro-arg': "
                                              "expected NAME=VALUE, got 'ur10'\n")
