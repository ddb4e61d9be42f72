"""MJCF: joints, ranges and actuator limits compiled by MuJoCo; velocities from YAML/defaults."""

import json
import sys
from importlib import resources
from pathlib import Path

import pytest
from click.testing import CliRunner

from viability.cli.main import cli
from viability.errors import DescriptionError
from viability.io import JointProblems, URDFJoint, robot_constraints
from viability.io.mjcf import read_mjcf

pytest.importorskip("mujoco")

ARM = Path(str(resources.files("viability") / "data" / "mjcf" / "panda_arm.xml"))


def test_mjcf_joints_ranges_and_efforts_come_from_the_compiled_model() -> None:
    model = read_mjcf(ARM)
    assert (model.name, model.format) == ("panda_arm", "mjcf")
    assert model.joints == (
        URDFJoint("joint1", "revolute", -2.8973, 2.8973, None, 87.0),
        URDFJoint("joint2", "revolute", -1.7628, 1.7628, None, 87.0),
        URDFJoint("joint3", "revolute", -2.8973, 2.8973, None, 87.0),
        URDFJoint("wrist_roll", "continuous", None, None, None, 12.0),  # motor: gear * ctrl
        URDFJoint("finger_joint2", "prismatic", 0.0, 0.04, None, None))  # through a tendon
    assert model.skipped == {
        "cable_guide_hinge": "is passive: no actuator drives it",
        "finger_joint1": "follows 'finger_joint2' through an <equality joint>"}


def test_every_joint_without_a_velocity_limit_is_listed_at_once() -> None:
    with pytest.raises(JointProblems) as e:
        robot_constraints(ARM, default_acceleration=5.0)
    assert str(e.value) == (
        f"{ARM}: 5 joints without a velocity limit (MJCF has none and no joint_limits.yaml was "
        "given): 'joint1', 'joint2', 'joint3', 'wrist_roll', 'finger_joint2'; fix: give "
        "max_velocity in a joint_limits.yaml, or a default (--default-velocity V or "
        "PATTERN=V; default_velocity=)")


def test_yaml_and_per_joint_defaults_complete_an_mjcf_into_certified_constraints(
        tmp_path: Path) -> None:
    y = tmp_path / "lim.yaml"
    y.write_text("joint_limits:\n  joint1: {max_velocity: 2.175, max_acceleration: 15}\n",
                 encoding="utf-8")
    rc = robot_constraints(ARM, y, default_velocity=["finger*=0.2", "2.6"],
                           default_acceleration=["finger*=1", "10"])
    assert rc.certified and rc.names[0] == "joint1"
    assert [(j.spec.v_max, j.spec.a_max) for j in rc.joints] == [
        (2.175, 15.0), (2.6, 10.0), (2.6, 10.0), (2.6, 10.0), (0.2, 1.0)]
    assert rc.joints[3].spec.type == "continuous" and rc.joints[3].A[:, 0].tolist() == [0, 0]


def test_mjcf_through_the_cli_with_the_mjcf_alias() -> None:
    res = CliRunner().invoke(cli, ["robot", "--mjcf", str(ARM), "-H", "3", "--default-velocity",
                                   "2", "--default-acceleration", "10", "--json"])
    assert res.exit_code == 0, res.stderr
    doc = json.loads(res.stdout)
    assert doc["n"] == 5 and doc["skipped"]["cable_guide_hinge"] == ("is passive: no actuator "
                                                                      "drives it")


def test_a_model_mujoco_rejects_is_one_line_naming_the_file(tmp_path: Path) -> None:
    bad = tmp_path / "bad.xml"
    bad.write_text('<mujoco><worldbody><body><joint type="spin"/></body></worldbody></mujoco>',
                   encoding="utf-8")
    with pytest.raises(DescriptionError) as e:
        read_mjcf(bad)
    assert str(e.value).startswith(f"{bad}: MuJoCo cannot compile it: ")
    assert "\n" not in str(e.value)
    with pytest.raises(DescriptionError, match=r"^MJCF file not found: /none\.xml$"):
        read_mjcf("/none.xml")


def test_without_mujoco_the_error_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "mujoco", None)
    with pytest.raises(DescriptionError) as e:
        read_mjcf(ARM)
    assert str(e.value) == f"{ARM}: reading MJCF needs mujoco: pip install 'viability[mjcf]'"


def test_a_urdf_compiles_into_a_mujoco_model_with_its_joints_ranges_and_mimic() -> None:
    import mujoco

    from viability.io import example_robots, read_urdf
    from viability.io.mjcf import mujoco_from_urdf

    panda = example_robots().get("panda.urdf")
    if panda is None:
        pytest.skip("example-robot-data is not installed")
    model = mujoco_from_urdf(panda)
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(model.njnt)]
    urdf = read_urdf(panda)
    assert names == [*(j.name for j in urdf.joints), "panda_finger_joint2"]  # and its mimic
    assert "mimics" in urdf.skipped["panda_finger_joint2"]
    assert [tuple(r) for r in model.jnt_range[:-1]] == [(j.lower, j.upper) for j in urdf.joints]
    assert (model.neq, model.ngeom) == (1, 0)  # the finger's <mimic>; the meshes dropped
    with pytest.raises(DescriptionError, match=r"MuJoCo cannot compile it: .*link0\.stl"):
        mujoco_from_urdf(panda, meshes=True)  # package:// meshes are not MuJoCo assets


def test_mujoco_from_urdf_fails_with_one_line_naming_the_file(tmp_path: Path) -> None:
    from viability.io import example_path
    from viability.io.mjcf import mujoco_from_urdf

    with pytest.raises(DescriptionError, match="URDF file not found"):
        mujoco_from_urdf(tmp_path / "none.urdf")
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'>")
    with pytest.raises(DescriptionError, match=r"bad\.urdf: not well-formed XML"):
        mujoco_from_urdf(bad)
    with pytest.raises(DescriptionError) as info:  # the shipped UR10 has no inertias
        mujoco_from_urdf(example_path("ur10"))
    assert "MuJoCo cannot compile it: Error: mass and inertia" in str(info.value)
    assert "\n" not in str(info.value)
