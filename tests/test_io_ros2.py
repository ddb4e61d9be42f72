"""ROS 2 robots as they are configured: ros2_control and MoveIt 2 limit files, URDF's ROS 2 parts.

Every key of ros2_control's joint-limits schema is read; what the sets use shows in the merged
limits, what they do not is reported as ``ignored``; a deceleration limit tightens the
acceleration bound both ways (conservative); the soft range is a choice.
"""

from __future__ import annotations

import json
import math
from importlib import resources
from pathlib import Path
from typing import Any

import pytest
from click.testing import CliRunner

from viability.cli.main import cli
from viability.errors import DescriptionError
from viability.io import describe_robot, example_robots, parse_urdf, read_urdf, robot_constraints
from viability.io.describe import JointProblems
from viability.io.merge import EFFORT_KEYS
from viability.io.moveit import IGNORED_KEYS, ROS2_KEYS, SOFT_KEYS, parse_joint_limits_yaml

yaml = pytest.importorskip("yaml")

ENTRY = {"has_velocity_limits": True, "max_velocity": 1.5}


def shaped(table: dict[str, Any], shape: str) -> str:
    """``joint_limits: table`` in one of the shapes ROS 2 files take."""
    body: dict[str, Any] = {"joint_limits": table}
    doc = {"plain": body,
           "moveit2": {"robot_description_planning": body},
           "ros2": {"/**": {"ros__parameters": body}},
           "node": {"controller_manager": {"ros__parameters": body}},
           "params": {"ros__parameters": body},
           "move_group": {"move_group": {"ros__parameters": {"robot_description_planning":
                                                              body}}}}[shape]
    return str(yaml.safe_dump(doc, sort_keys=False))


@pytest.mark.parametrize("shape", ["plain", "moveit2", "ros2", "node", "params", "move_group"])
def test_every_ros2_shape_reads_the_same_table(shape: str) -> None:
    got = parse_joint_limits_yaml(shaped({"j": ENTRY, "k": ENTRY}, shape), "l.yaml")
    assert list(got) == ["j", "k"] and got["k"].v_max == 1.5


def test_a_parameter_file_with_other_nodes_finds_the_one_with_joint_limits() -> None:
    text = ("/**:\n  ros__parameters:\n    update_rate: 100\n"
            "joint_trajectory_controller:\n  ros__parameters:\n    joints: [j]\n"
            "limits_node:\n  ros__parameters:\n    joint_limits:\n      j: {max_velocity: 2.0}\n")
    assert parse_joint_limits_yaml(text)["j"].v_max == 2.0


def test_joint_limits_for_two_nodes_are_refused_by_name() -> None:
    text = "".join(f"{n}:\n  ros__parameters:\n    joint_limits:\n      j: {{max_velocity: 1}}\n"
                   for n in ("a", "b"))
    with pytest.raises(DescriptionError) as e:
        parse_joint_limits_yaml(text, "l.yaml")
    assert str(e.value) == ("l.yaml: joint_limits are given for several nodes (a, b); keep one "
                            "per file")


def test_a_file_without_joint_limits_under_ros__parameters_keeps_the_message() -> None:
    with pytest.raises(DescriptionError, match="expected a top-level 'joint_limits' mapping"):
        parse_joint_limits_yaml("/**:\n  ros__parameters:\n    update_rate: 100\n", "l.yaml")


FULL = {"has_position_limits": True, "min_position": -1.0, "max_position": 1.2,
        "has_velocity_limits": True, "max_velocity": 1.5,
        "has_acceleration_limits": True, "max_acceleration": 6.0,
        "has_deceleration_limits": True, "max_deceleration": 4.0,
        "has_jerk_limits": True, "max_jerk": 100.0,
        "has_effort_limits": True, "max_effort": 20.0, "angle_wraparound": False,
        "has_soft_limits": True, "k_position": 10.0, "k_velocity": 1.0,
        "soft_lower_limit": -0.8, "soft_upper_limit": 0.9}

URDF = """<robot name="r">
  <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
    <limit lower="-2" upper="2" velocity="3" effort="50"/></joint>
</robot>"""


def test_the_schema_is_ros2_controls_and_the_full_entry_uses_every_key() -> None:
    assert set(FULL) == set(ROS2_KEYS) and len(ROS2_KEYS) == 19
    for mode, soft in (("hard", (-1.0, 1.2)), ("soft", (-0.8, 0.9))):
        desc = describe_robot(parse_urdf(URDF), parse_joint_limits_yaml(shaped({"j": FULL},
                                                                               "ros2")),
                              position_limits=mode)
        s = desc.joints[0]
        assert (s.q_min, s.q_max) == soft
        assert (s.v_min, s.v_max, s.a_min, s.a_max) == (-1.5, 1.5, -4.0, 4.0)
        assert (s.deceleration, s.a_given, s.jerk, s.effort) == (4.0, (-6.0, 6.0),
                                                                (-100.0, 100.0), 20.0)
        unused = [k for k in FULL if k in IGNORED_KEYS or (mode == "hard" and k in SOFT_KEYS)]
        effort = ["has_effort_limits", "max_effort", "<limit effort>"]  # no torque: unused
        assert list(s.ignored) == unused + effort
        assert s.hard == (None if mode == "hard" else (-1.0, 1.2))


def test_deceleration_tightens_the_sets_and_every_certificate_holds() -> None:
    loose = robot_constraints(parse_urdf(URDF), parse_joint_limits_yaml(
        "joint_limits:\n  j: {max_acceleration: 6.0}\n"), sides=3)
    tight = robot_constraints(parse_urdf(URDF), parse_joint_limits_yaml(
        "joint_limits:\n  j: {max_acceleration: 6.0, max_deceleration: 4.0}\n"), sides=3)
    assert tight.certified and loose.certified
    assert (tight.joints[0].spec.a_min, tight.joints[0].spec.a_max) == (-4.0, 4.0)
    assert tight.joints[0].viable_set.area < loose.joints[0].viable_set.area
    doc = tight.to_dict()
    (note,) = doc["joints"][0]["notes"]
    assert note.startswith("deceleration 4 (from joint limits): the set uses min(acceleration, "
                           "deceleration) both ways, [-4, 4]")
    assert doc["joints"][0]["sources"]["deceleration"] == "joint limits"
    assert doc["ignored"] == {"j": ["<limit effort>"]}  # effort serves only the torque option
    # A deceleration above the acceleration limit leaves the bound alone (min(a, d) = a).
    wide = describe_robot(parse_urdf(URDF), parse_joint_limits_yaml(
        "joint_limits:\n  j: {max_acceleration: 3.0, max_deceleration: 9.0}\n")).joints[0]
    assert (wide.a_min, wide.a_max, wide.a_given) == (-3.0, 3.0, None)


@pytest.mark.parametrize(("body", "message"), [
    ("has_deceleration_limits: true", "has_deceleration_limits is true but max_deceleration is "
                                      "missing"),
    ("max_deceleration: -2", "max_deceleration must be > 0, got -2.0"),
    ("has_soft_limits: true", "has_soft_limits is true but soft_lower_limit and soft_upper_limit "
                              "are missing"),
    ("soft_lower_limit: 1\nsoft_upper_limit: 0", "soft_lower_limit must be < soft_upper_limit, "
                                                 "got 1.0 and 0.0"),
    ("k_position: fast", "k_position must be a finite number, got 'fast'"),
    ("has_soft_limits: maybe", "has_soft_limits must be true or false, got 'maybe'"),
])
def test_bad_ros2_values_name_the_key(body: str, message: str) -> None:
    text = "joint_limits:\n  j:\n" + "".join(f"    {line}\n" for line in body.splitlines())
    with pytest.raises(DescriptionError) as e:
        parse_joint_limits_yaml(text, "l.yaml")
    assert str(e.value) == f"l.yaml: joint 'j': {message}"


def test_a_typo_is_still_an_unknown_key() -> None:
    with pytest.raises(DescriptionError, match="unknown key 'max_decelaration'"):
        parse_joint_limits_yaml("joint_limits:\n  j: {max_decelaration: 3}\n", "l.yaml")


ROS2_URDF = """<robot name="r2">
  <joint name="a" type="revolute"><parent link="l0"/><child link="l1"/>
    <limit lower="-2" upper="2" velocity="3" effort="10" acceleration="5" deceleration="4"
           jerk="100"/>
    <safety_controller soft_lower_limit="-1.5" soft_upper_limit="1.8" k_position="20"
                       k_velocity="1"/></joint>
  <joint name="b" type="revolute"><parent link="l1"/><child link="l2"/>
    <limit lower="-2" upper="2" velocity="3" effort="10"/></joint>
  <joint name="c" type="continuous"><parent link="l2"/><child link="l3"/>
    <limit velocity="2" effort="10"/></joint>
  <ros2_control name="sys" type="system">
    <joint name="b">
      <command_interface name="position">
        <param name="min">-1</param><param name="max">1.5</param>
      </command_interface>
      <command_interface name="velocity">
        <param name="min">-2.5</param><param name="max">2.5</param>
      </command_interface>
      <command_interface name="acceleration"><param name="max">6</param></command_interface>
      <command_interface name="effort"><param name="max">8</param></command_interface>
      <state_interface name="position"/>
    </joint>
    <joint name="c">
      <command_interface name="velocity"><param name="max">1.5</param></command_interface>
      <command_interface name="current"><param name="max">3</param></command_interface>
    </joint>
  </ros2_control>
</robot>"""


def test_urdf_ros2_attributes_safety_controller_and_ros2_control_bounds_are_read() -> None:
    m = parse_urdf(ROS2_URDF)
    a, b, c = m.joints
    assert (a.acceleration, a.deceleration, a.jerk) == (5.0, 4.0, 100.0)
    assert a.safety == (("soft_lower_limit", -1.5), ("soft_upper_limit", 1.8),
                        ("k_position", 20.0), ("k_velocity", 1.0))
    assert b.interfaces == (("position", -1.0, 1.5), ("velocity", -2.5, 2.5),
                            ("acceleration", None, 6.0), ("effort", None, 8.0))
    assert c.interface("current") == (None, 3.0) and c.interface("position") == (None, None)
    d = {j.name: j for j in describe_robot(m, default_acceleration=1.0).joints}
    # The tighter of <limit> and the interface; URDF acceleration and deceleration used.
    assert (d["a"].a_min, d["a"].a_max, d["a"].deceleration) == (-4.0, 4.0, 4.0)
    assert (d["b"].q_min, d["b"].q_max, d["b"].v_max, d["b"].a_min, d["b"].effort) == (
        -1.0, 1.5, 2.5, -6.0, 8.0)
    assert (d["c"].v_min, d["c"].v_max) == (-1.5, 1.5)
    assert d["a"].ignored == ("<limit jerk>", "<safety_controller soft_lower_limit>",
                              "<safety_controller soft_upper_limit>",
                              "<safety_controller k_position>",
                              "<safety_controller k_velocity>", "<limit effort>")
    assert d["b"].ignored == ("<limit effort>", "<ros2_control effort min/max>")
    assert d["c"].ignored == ("<ros2_control current min/max>", "<limit effort>")
    soft = {j.name: j for j in describe_robot(m, default_acceleration=1.0,
                                              position_limits="soft").joints}
    assert (soft["a"].q_min, soft["a"].q_max, soft["a"].hard) == (-1.5, 1.8, (-2.0, 2.0))
    assert dict(soft["a"].sources)["position"] == "soft limits (<string>)"
    assert soft["b"].hard is None  # no soft limits: the hard range


LIMITER_OFF_URDF = """<robot name="r3">
  <joint name="a" type="revolute"><parent link="l0"/><child link="l1"/>
    <limit lower="-2" upper="2" velocity="3"/></joint>
  <joint name="b" type="revolute"><parent link="l1"/><child link="l2"/>
    <limit lower="-2" upper="2" velocity="3"/></joint>
  <ros2_control name="sys" type="system">
    <joint name="a">
      <limits enable="false"/>
      <command_interface name="position">
        <param name="min">-1</param><param name="max">1.5</param>
      </command_interface>
      <command_interface name="velocity"><limits enable="false"/></command_interface>
    </joint>
    <joint name="b">
      <limits enable="true"/>
      <command_interface name="position"><limits enable="False"/></command_interface>
    </joint>
  </ros2_control>
</robot>"""


def test_a_disabled_ros2_control_limiter_is_reported_and_the_limits_still_apply() -> None:
    """``<limits enable="false"/>`` turns ros2_control's clamping off, not the joint's limits."""
    m = parse_urdf(LIMITER_OFF_URDF)
    a, b = m.joints
    assert (a.limiter_off, b.limiter_off) == (("", "velocity"), ("position",))
    d = {j.name: j for j in describe_robot(m, default_acceleration=1.0).joints}
    assert (d["a"].q_min, d["a"].q_max, d["a"].v_max) == (-1.0, 1.5, 3.0)  # still bounded
    assert d["a"].ignored == ('<ros2_control limits enable="false">',
                              '<ros2_control velocity limits enable="false">')
    assert d["b"].ignored == ('<ros2_control position limits enable="false">',)


def test_yaml_wins_over_the_urdf_as_in_ros2_control() -> None:
    lim = parse_joint_limits_yaml(shaped({"a": {"min_position": -0.5, "max_position": 0.5,
                                                "max_velocity": 1.0, "max_acceleration": 2.0,
                                                "max_deceleration": 1.0, "soft_lower_limit":
                                                -0.2},
                                          "b": {"max_velocity": 9.0}}, "ros2"), "l.yaml")
    d = {j.name: j for j in describe_robot(parse_urdf(ROS2_URDF), lim, default_acceleration=1.0,
                                           position_limits="soft").joints}
    # Soft: the YAML's lower side over the URDF's, the URDF's upper side clipped at 0.5.
    assert (d["a"].q_min, d["a"].q_max, d["a"].v_max, d["a"].a_max) == (-0.2, 0.5, 1.0, 1.0)
    assert dict(d["a"].sources)["position"] == "soft limits (joint limits + <string>)"
    assert d["a"].ignored == ("<limit jerk>", "<safety_controller soft_lower_limit>",
                              "<safety_controller k_position>",
                              "<safety_controller k_velocity>", "<limit effort>")
    assert d["b"].v_max == 9.0 and dict(d["b"].sources)["velocity"] == "joint limits"


def test_an_empty_soft_range_is_a_problem_naming_the_joint() -> None:
    lim = parse_joint_limits_yaml("joint_limits:\n  j: {max_acceleration: 2, soft_lower_limit: "
                                  "2.5}\n", "l.yaml")
    with pytest.raises(JointProblems) as e:
        describe_robot(parse_urdf(URDF), lim, joints=["j"], position_limits="soft")
    assert "joint 'j' has an empty soft range: [2.5, 2] inside the hard range [-2, 2]" in str(
        e.value)
    with pytest.raises(DescriptionError, match="position_limits must be one of hard, soft, got "
                                               "'medium'"):
        describe_robot(parse_urdf(URDF), lim, position_limits="medium")


def test_cli_position_limits_and_ignored_in_the_json(tmp_path: Path) -> None:
    (tmp_path / "r.urdf").write_text(ROS2_URDF, encoding="utf-8")
    args = ["robot", "--urdf", str(tmp_path / "r.urdf"), "-H", "3", "--default-acceleration",
            "3", "--json"]
    hard = json.loads(CliRunner().invoke(cli, args).output)
    soft = json.loads(CliRunner().invoke(cli, [*args, "--position-limits", "soft"]).output)
    assert hard["ignored"]["a"][:3] == ["<limit jerk>", "<safety_controller soft_lower_limit>",
                                        "<safety_controller soft_upper_limit>"]
    assert soft["ignored"]["a"] == ["<limit jerk>", "<safety_controller k_position>",
                                    "<safety_controller k_velocity>", "<limit effort>"]
    assert hard["ignored"]["c"] == soft["ignored"]["c"] == ["<ros2_control current min/max>",
                                                            "<limit effort>"]
    assert hard["ignored"]["b"] == ["<limit effort>", "<ros2_control effort min/max>"]
    a_hard, a_soft = hard["joints"][0], soft["joints"][0]
    assert (a_hard["limits"]["q_min"], a_soft["limits"]["q_min"]) == (-2.0, -1.5)
    assert a_soft["limits"]["hard_q_max"] == 2.0 and soft["certified"] is True
    assert a_soft["notes"][0] == ("position: the soft range [-1.5, 1.8] inside the hard range "
                                  "[-2, 2]")
    text = CliRunner().invoke(cli, args[:-1]).output
    assert "ignored c (read, not used): <ros2_control current min/max>, <limit effort>" in text
    bad = CliRunner().invoke(cli, [*args, "--position-limits", "medium"])
    assert bad.exit_code == 2 and "--position-limits" in bad.output


# ---------------------------------------------------------------------------------------------
# example-robot-data's arms, configured the ROS 2 way, and the UR ROS 2 description.

ARMS = ("panda.urdf", "ur3_robot.urdf", "ur5_robot.urdf", "ur10_robot.urdf", "kinova.urdf",
        "xarm7.urdf", "z1.urdf", "so100.urdf", "so101.urdf")


def ros2_table(path: Path) -> dict[str, dict[str, Any]]:
    """A joint_limits entry with every schema key for each joint of the URDF."""
    table = {}
    for j in read_urdf(path).joints:
        entry: dict[str, Any] = dict(FULL)
        if j.bounded and j.lower is not None and j.upper is not None and j.lower < j.upper:
            lo, hi, span = j.lower, j.upper, j.upper - j.lower
            entry.update(min_position=lo + 0.05 * span, max_position=hi - 0.05 * span,
                         soft_lower_limit=lo + 0.1 * span, soft_upper_limit=hi - 0.1 * span)
        else:
            entry.update(has_position_limits=False)
            for k in ("min_position", "max_position"):
                entry.pop(k)
        entry["max_velocity"] = 0.9 * (j.velocity or 1.0) or 1.0
        table[j.name] = entry
    return table


@pytest.mark.parametrize("arm", ARMS)
@pytest.mark.parametrize("shape", ["ros2", "moveit2"])
def test_example_robot_data_arms_load_with_every_key_accounted_for(
        tmp_path: Path, arm: str, shape: str) -> None:
    robots = example_robots()
    if arm not in robots:
        pytest.skip("example-robot-data is not installed (pip install 'viability[robots]')")
    table = ros2_table(robots[arm])
    path = tmp_path / "joint_limits.yaml"
    path.write_text(shaped(table, shape), encoding="utf-8")
    for mode in ("hard", "soft"):
        rc = robot_constraints(robots[arm], path, sides=3, position_limits=mode)
        assert rc.certified and rc.names == tuple(table)
        doc = rc.to_dict()
        for j, spec in zip(doc["joints"], rc.description.joints, strict=True):
            entry = table[j["name"]]
            # Used keys show in the limits and sources, the others in "ignored": all 19.
            lim, src = j["limits"], j["sources"]
            assert (lim["v_max"], lim["a_max"], lim["deceleration"], lim["effort"]) == (
                entry["max_velocity"], 4.0, 4.0, 20.0)
            assert (lim["j_min"], lim["j_max"]) == (-100.0, 100.0)
            assert src["velocity"] == src["acceleration"] == src["deceleration"] == str(path)
            if entry["has_position_limits"]:
                lo, hi = (("soft_lower_limit", "soft_upper_limit") if mode == "soft"
                          else ("min_position", "max_position"))
                assert (lim["q_min"], lim["q_max"]) == (pytest.approx(entry[lo]),
                                                        pytest.approx(entry[hi]))
            else:
                assert lim["q_min"] is None and j["set"] == "velocity_band"
            unused = [k for k in entry if k in IGNORED_KEYS or (
                k in SOFT_KEYS and (mode == "hard" or not entry["has_position_limits"]))]
            assert list(spec.ignored) == doc["ignored"][j["name"]]
            effort = [k for k in entry if k in EFFORT_KEYS]  # no torque option: unused
            assert [k for k in spec.ignored if not k.startswith("<")] == unused + effort
            # The URDF's own extras: its soft limits and gains (the YAML's win), its effort.
            urdf = read_urdf(robots[arm]).joint(j["name"])
            assert [k for k in spec.ignored if k.startswith("<")] == [
                f"<safety_controller {k}>" for k, _ in urdf.safety] + (
                ["<limit effort>"] if urdf.effort is not None else [])
            assert len(entry) == len(ROS2_KEYS) - 2 * (not entry["has_position_limits"])


def test_the_ur_ros2_description_loads_with_its_yaml_in_the_ros2_parameter_shape(
        tmp_path: Path) -> None:
    pytest.importorskip("xacrodoc")
    ur = Path(str(resources.files("viability") / "data" / "ur_description"))
    shipped = ur / "config" / "ur10" / "joint_limits.yaml"
    text = shipped.read_text(encoding="utf-8")
    wrapped = "/**:\n  ros__parameters:\n" + "".join(
        f"    {line}\n" if line.strip() else "\n" for line in text.splitlines()
        if not line.lstrip().startswith("#"))
    path = tmp_path / "joint_limits.yaml"
    path.write_text(wrapped, encoding="utf-8")
    args = {"name": "ur", "ur_type": "ur10"}
    a = robot_constraints(ur / "urdf" / "ur.urdf.xacro", shipped, sides=3,
                          default_acceleration=3.0, xacro_args=args)
    b = robot_constraints(ur / "urdf" / "ur.urdf.xacro", path, sides=3,
                          default_acceleration=3.0, xacro_args=args)
    assert a.certified and b.certified and a.names == b.names and len(b.names) == 6
    assert [j.spec.q_max for j in b.joints] == pytest.approx([2 * math.pi] * 2 + [math.pi]
                                                            + [2 * math.pi] * 3)
    assert (a.A != b.A).nnz == 0
    # With its safety limits on, the description's <safety_controller> gives the soft range.
    soft = robot_constraints(ur / "urdf" / "ur.urdf.xacro", None, sides=3,
                             default_acceleration=3.0, position_limits="soft",
                             xacro_args={**args, "safety_limits": "true"})
    assert soft.certified
    s = soft.joints[2].spec
    assert (s.q_min, s.q_max, s.hard) == (pytest.approx(-math.pi + 0.15),
                                          pytest.approx(math.pi - 0.15),
                                          (pytest.approx(-math.pi), pytest.approx(math.pi)))
    assert s.ignored == ("<safety_controller k_position>", "<safety_controller k_velocity>",
                         "<limit effort>")
