"""Accelerations from torque limits: realisable everywhere sampled, checked against rnea."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from viability.errors import DescriptionError
from viability.io import (
    describe_robot,
    example_robots,
    parse_joint_limits_yaml,
    parse_urdf,
    robot_constraints,
)
from viability.io.torque import torque_accelerations

pin = pytest.importorskip("pinocchio")
URDFS = example_robots()
pytestmark = pytest.mark.skipif("ur10_robot.urdf" not in URDFS,
                                reason="example-robot-data is not installed")
FAST = {"samples": 512, "check": 64}


@pytest.fixture(scope="module")
def ur10():
    return describe_robot(URDFS["ur10_robot.urdf"], accel_from_torque=True, torque_options=FAST)


@pytest.fixture(scope="module")
def panda():
    return describe_robot(URDFS["panda.urdf"], accel_from_torque=True, torque_options=FAST)


def test_ur10_torque_limits_realise_the_papers_three_rad_per_s2(ur10) -> None:
    t = ur10.torque
    assert t.names == ur10.names and all(dict(j.sources)["acceleration"] == "torque"
                                         for j in ur10.joints)
    assert np.all(t.a_max >= 3.0)  # the paper's +-3 rad/s^2 on every joint is inside the box
    assert t.a_max[1] == pytest.approx(3.35, abs=0.05)  # shoulder lift: gravity-bound
    assert t.check_ratio <= 1.0 / (1.0 + t.margin) + 0.01 and t.convergence < t.margin
    np.testing.assert_array_less(t.M_bar @ t.a_max + t.b_bar, t.effort * (1 + 1e-9))


def test_panda_torque_bounds_are_far_below_moveits_accelerations(panda) -> None:
    moveit = np.array([15, 7.5, 10, 12.5, 15, 20, 20])
    a = panda.torque.a_max[:7]
    assert np.all(a[:6] < moveit[:6])  # MoveIt's values are not torque-feasible everywhere
    assert a[6] > moveit[6]  # the light last link is limited by its 12 N m much less
    assert a[1] < 0.5  # joint 2: gravity + full-speed terms take ~93 % of its 87 N m
    assert panda.torque.b_bar[1] / 87.0 == pytest.approx(0.93, abs=0.02)


def _rnea_ratio(desc, q_unit: np.ndarray, v_unit: np.ndarray, signs: np.ndarray) -> float:
    model = pin.buildModelFromXML(desc.model.text)
    lock = [model.getJointId(n) for n in list(model.names)[1:] if n not in desc.names]
    if lock:
        model = pin.buildReducedModel(model, lock, pin.neutral(model))
    data = model.createData()
    ids = [model.getJointId(n) for n in desc.names]
    q, v, a = pin.neutral(model), np.zeros(model.nv), np.zeros(model.nv)
    for k, (jid, spec) in enumerate(zip(ids, desc.joints, strict=True)):
        joint = model.joints[jid]
        q[joint.idx_q] = spec.q_min + q_unit[k] * (spec.q_max - spec.q_min)
        v[joint.idx_v] = (2 * v_unit[k] - 1) * spec.v_max
        a[joint.idx_v] = signs[k] * desc.torque.a_max[k]
    tau = pin.rnea(model, data, q, v, a)
    return float(max(abs(tau[model.joints[j].idx_v]) / s.effort
                     for j, s in zip(ids, desc.joints, strict=True)))


@settings(max_examples=30, deadline=None)
@given(data=st.data())
def test_every_corner_acceleration_needs_at_most_the_effort_limit_by_rnea(ur10, panda,
                                                                         data) -> None:
    """Independent oracle: pinocchio.rnea at random (q, q̇) and a vertex of the box."""
    for desc in (ur10, panda):
        n = len(desc.names)
        unit = st.lists(st.floats(0, 1), min_size=n, max_size=n).map(np.array)
        signs = st.lists(st.sampled_from([-1.0, 1.0]), min_size=n, max_size=n).map(np.array)
        assert _rnea_ratio(desc, data.draw(unit), data.draw(unit), data.draw(signs)) <= 1.0


def test_yaml_accelerations_are_kept_and_the_others_fit_around_them(tmp_path) -> None:
    lim = parse_joint_limits_yaml("joint_limits:\n  shoulder_pan_joint: {max_acceleration: 1}\n")
    desc = describe_robot(URDFS["ur10_robot.urdf"], lim, accel_from_torque=True,
                          torque_options=FAST)
    assert desc.joints[0].a_max == 1.0 and dict(desc.joints[0].sources)["acceleration"] == (
        "joint limits")
    t = desc.torque
    np.testing.assert_array_less(t.M_bar @ t.a_max + t.b_bar, t.effort * (1 + 1e-9))


def test_cli_accel_from_torque_writes_the_limits_and_the_derivation(tmp_path) -> None:
    import json

    from click.testing import CliRunner

    from viability.cli.main import cli

    res = CliRunner().invoke(cli, ["robot", "--urdf", str(URDFS["ur10_robot.urdf"]), "-H", "4",
                                   "--accel-from-torque", "--torque-samples", "256", "--json"])
    assert res.exit_code == 0, res.stderr
    doc = json.loads(res.stdout)
    assert [j["limits"]["a_max"] for j in doc["joints"]] == doc["torque"]["a_max"]
    assert doc["torque"]["guarantee"].startswith("sampled, not guaranteed: ")
    assert doc["certified"]


def test_a_joint_without_effort_is_named_with_the_fix() -> None:
    model = parse_urdf('<robot name="r"><link name="a"/><link name="b"><inertial><mass '
                       'value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/>'
                       '</inertial></link><joint name="j" type="revolute"><parent link="a"/>'
                       '<child link="b"/><limit lower="-1" upper="1" velocity="1"/></joint>'
                       '</robot>', "r.urdf")
    with pytest.raises(DescriptionError) as e:
        robot_constraints(model, accel_from_torque=True)
    assert str(e.value) == ("r.urdf: accelerations from torque limits need an effort limit on "
                            "every constrained joint; none for 'j' (give max_effort in a "
                            "joint_limits.yaml, or exclude them)")


def test_an_effort_below_gravity_is_an_error_naming_joint_and_torques() -> None:
    model = parse_urdf('<robot name="r"><link name="a"/><link name="b"><inertial><origin '
                       'xyz="1 0 0"/><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" '
                       'ixy="0" ixz="0" iyz="0"/></inertial></link><joint name="j" '
                       'type="revolute"><axis xyz="0 1 0"/><parent link="a"/><child link="b"/>'
                       '<limit lower="-1" upper="1" velocity="1" effort="5"/></joint></robot>',
                       "r.urdf")
    with pytest.raises(DescriptionError) as e:
        torque_accelerations(model, ["j"], [(-1.0, 1.0)], [1.0], [5.0], samples=64)
    assert str(e.value).startswith("effort limits cannot hold gravity and velocity terms over "
                                   "the joint box at full speed for 'j' (effort 5, needed ")


def test_a_urdf_without_inertias_is_named_instead_of_dividing_by_zero() -> None:
    from viability.io import example_path

    with pytest.raises(DescriptionError) as e:
        describe_robot(example_path("ur10"), accel_from_torque=True, torque_options=FAST)
    assert str(e.value) == (f"{example_path('ur10')}: 'shoulder_pan_joint', "
                            "'shoulder_lift_joint', 'elbow_joint', 'wrist_1_joint', "
                            "'wrist_2_joint', 'wrist_3_joint' move no inertia (no <inertial> on "
                            "the links they carry), so torque limits bound no acceleration; "
                            "give max_acceleration in a joint_limits.yaml or a default instead")
