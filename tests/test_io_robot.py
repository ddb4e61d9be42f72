"""robot_constraints: merging URDF + YAML + defaults, per-joint sets, certificates, stacking."""

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.strategies import joint_limits
from viability.certify import certify_band, certify_polygon, sampled_polygon
from viability.errors import DescriptionError
from viability.io import (
    JointProblems,
    describe_robot,
    example_path,
    parse_joint_limits_yaml,
    parse_urdf,
    robot_constraints,
)
from viability.io.describe import parse_defaults
from viability.limits import JointLimits, RobotLimits
from viability.paper import ur10_limits
from viability.sets import MaximalSet, VelocityBand, optimal_polygon

UR10 = example_path("ur10")
UR10_YAML = example_path("ur10", "limits")


def urdf(*joints: str) -> str:
    return '<robot name="t">' + "".join(joints) + "</robot>"


def revolute(name: str, lower: float, upper: float, velocity: float | None,
             jtype: str = "revolute") -> str:
    vel = "" if velocity is None else f' velocity="{velocity}"'
    return (f'<joint name="{name}" type="{jtype}"><parent link="a"/><child link="b"/>'
            f'<limit lower="{lower}" upper="{upper}"{vel} effort="1"/></joint>')


def continuous(name: str, velocity: float) -> str:
    return (f'<joint name="{name}" type="continuous"><parent link="a"/><child link="b"/>'
            f'<limit velocity="{velocity}" effort="1"/></joint>')


def yaml_(**joints: str) -> dict:
    body = "".join(f"  {j}:\n" + "".join(f"    {line}\n" for line in spec.split(";"))
                   for j, spec in joints.items())
    return parse_joint_limits_yaml("joint_limits:\n" + body, "lim.yaml")


def test_ur10_example_gives_six_certified_joints_stacked_on_q_then_qd() -> None:
    rc = robot_constraints(UR10, UR10_YAML, sides=4, period=0.008)
    assert rc.names == tuple(j.name for j in rc.joints) and rc.n == 6
    assert rc.certified and all(j.certificate.period == 0.008 for j in rc.joints)
    A = rc.dense()
    for i, (jc, rows) in enumerate(zip(rc.joints, rc.rows, strict=True)):
        others = np.delete(A[rows], [i, 6 + i], axis=1)
        assert np.all(others == 0.0)
        np.testing.assert_array_equal(A[rows][:, [i, 6 + i]], jc.A)
        np.testing.assert_array_equal(rc.b[rows], jc.b)
    assert A.shape == (sum(jc.A.shape[0] for jc in rc.joints), 12)
    assert bool(rc.contains(np.zeros(12)))


def test_ur10_example_limits_are_the_papers_eqs_31_32() -> None:
    desc = describe_robot(UR10, UR10_YAML)
    paper = ur10_limits()
    np.testing.assert_array_equal(desc.robot_limits().as_array(), paper.as_array())


def test_bounded_joint_set_is_the_sampled_polygon_and_its_own_certificate() -> None:
    rc = robot_constraints(UR10, UR10_YAML, sides=5, period=0.004)
    jc = rc.joints[2]
    lim = jc.spec.limits()
    expected = sampled_polygon(lim, 5, 0.004)
    np.testing.assert_allclose(jc.A, expected.A)
    assert certify_polygon(jc.viable_set, lim, 0.004).viable  # type: ignore[arg-type]
    assert jc.area_ratio == pytest.approx(expected.area / MaximalSet(lim).area)


def test_period_none_uses_the_optimal_polygon_certified_in_continuous_time() -> None:
    rc = robot_constraints(UR10, UR10_YAML, sides=4, period=None)
    jc = rc.joints[0]
    np.testing.assert_array_equal(jc.A, optimal_polygon(jc.spec.limits(), 4).A)
    assert rc.certified and rc.period is None
    assert jc.certificate.to_dict()["mode"] == "continuous"


def test_asymmetric_urdf_limits_pass_through_to_the_polygon() -> None:
    model = parse_urdf(urdf(revolute("j", -0.5, 2.0, 1.5)))
    rc = robot_constraints(model, yaml_(j="max_acceleration: 4;min_acceleration: -2"), sides=3)
    spec = rc.joints[0].spec
    assert spec.limits() == JointLimits(q_min=-0.5, q_max=2.0, v_min=-1.5, v_max=1.5,
                                        a_min=-2.0, a_max=4.0)
    v = rc.joints[0].viable_set.vertices  # type: ignore[union-attr]
    assert v[:, 0].min() == pytest.approx(-0.5) and v[:, 0].max() == pytest.approx(2.0)
    assert rc.certified


def test_yaml_velocity_and_position_override_the_urdf_and_sources_say_so() -> None:
    model = parse_urdf(urdf(revolute("j", -3.0, 3.0, 2.0)))
    spec = describe_robot(model, yaml_(j="max_velocity: 0.5;max_acceleration: 3;"
                                          "min_position: -1")).joints[0]
    assert (spec.q_min, spec.q_max, spec.v_min, spec.v_max) == (-1.0, 3.0, -0.5, 0.5)
    assert dict(spec.sources) == {"position": "joint limits", "velocity": "joint limits",
                                  "acceleration": "joint limits"}


def test_default_acceleration_fills_only_joints_the_yaml_leaves_open() -> None:
    model = parse_urdf(urdf(revolute("a", -1, 1, 1), revolute("b", -1, 1, 1)))
    desc = describe_robot(model, yaml_(a="max_acceleration: 7"), default_acceleration=2.0)
    assert [(j.a_min, j.a_max) for j in desc.joints] == [(-7.0, 7.0), (-2.0, 2.0)]
    assert dict(desc.joints[1].sources)["acceleration"] == "default"
    assert dict(desc.joints[0].sources)["velocity"] == "<string>"


def test_prismatic_joint_is_constrained_like_a_revolute_one() -> None:
    model = parse_urdf(urdf(revolute("slide", 0.0, 0.4, 0.2, jtype="prismatic")))
    rc = robot_constraints(model, default_acceleration=1.0, sides=4)
    assert rc.joints[0].spec.type == "prismatic" and rc.certified
    assert rc.joints[0].A.shape == (10, 2)


def test_continuous_joint_gets_velocity_rows_only_and_is_certified() -> None:
    model = parse_urdf(urdf(revolute("arm", -2, 2, 1), continuous("wheel", 4.0)))
    for period in (0.008, None):
        rc = robot_constraints(model, default_acceleration=3.0, sides=3, period=period)
        band = rc.joints[1]
        assert isinstance(band.viable_set, VelocityBand)
        assert band.A.tolist() == [[0.0, 1.0], [0.0, -1.0]]
        np.testing.assert_allclose(band.b, [4.0, 4.0], rtol=1e-7)  # 4 ε_v inside the limits
        assert np.all(band.b < 4.0) == (period is not None)  # (continuous time: exact)
        A = rc.dense()[rc.rows[1]]
        assert np.all(A[:, 1] == 0.0) and A[:, 3].tolist() == [1.0, -1.0]
        assert band.certified and band.area_ratio == 1.0 and rc.certified
    far = np.array([0.0, 1e6, 0.0, 3.99])  # any position of the wheel is fine
    assert bool(rc.contains(far)) and not bool(rc.contains(far + np.array([0, 0, 0, 0.02])))


def test_continuous_joint_has_no_joint_limits_object() -> None:
    desc = describe_robot(parse_urdf(urdf(continuous("w", 1.0))), default_acceleration=1.0)
    assert desc.joints[0].to_dict()["q_min"] is None
    with pytest.raises(DescriptionError, match=r"^joint 'w' is continuous: it has no position "
                                               r"limits to put in a JointLimits$"):
        desc.robot_limits()


@settings(max_examples=40, deadline=None)
@given(v_max=st.floats(0.01, 10.0), v_min=st.floats(-10.0, -0.01), a_max=st.floats(0.1, 50),
       a_min=st.floats(-50, -0.1), period=st.one_of(st.none(), st.floats(1e-4, 0.1)),
       frac=st.floats(0.0, 1.0))
def test_velocity_band_keeps_every_state_with_an_admissible_acceleration(
        v_max: float, v_min: float, a_max: float, a_min: float, period: float | None,
        frac: float) -> None:
    band = VelocityBand(v_min, v_max)
    cert = certify_band(band, a_min, a_max, period)
    assert cert.viable and cert.worst_margin > 0
    v = v_min + frac * (v_max - v_min)  # any state of the band: u = 0 keeps it there
    T = period or 1.0
    assert bool(band.contains([123.0, v])) and bool(band.contains([123.0 + v * T, v]))
    if period is not None:  # the certified interval at q̇_max is exactly the discrete one
        assert cert.lo[0] == pytest.approx(max(a_min, (v_min - v_max) / period))
        assert cert.hi[0] == pytest.approx(0.0, abs=1e-12)


def test_band_certificate_without_an_admissible_acceleration_names_the_line() -> None:
    cert = certify_band(VelocityBand(-1.0, 1.0), 0.5, 3.0, None)  # u >= 0.5 cannot stop at qd_max
    assert not cert and cert.witness == "no admissible acceleration on the line qd = qd_max"
    assert cert.to_dict() == {"viable": False, "worst_margin": -0.5, "vertices_checked": 2,
                              "witness": "no admissible acceleration on the line qd = qd_max",
                              "worst_vertex": 0, "mode": "continuous", "period": None,
                              "in_maximal": True, "margins": [-0.5, 2.5],
                              "integration": "acceleration", "tolerance": {"q": 0.0, "v": 0.0}}


def test_band_and_polygon_certificates_serialise_with_the_same_keys_in_the_same_order() -> None:
    lim = JointLimits.symmetric(q=2.0, v=1.0, a=3.0)
    for period in (None, 0.008):
        poly = certify_polygon(optimal_polygon(lim, 3), lim, period).to_dict()
        band = certify_band(VelocityBand(-1.0, 1.0), -3.0, 3.0, period).to_dict()
        assert list(band) == list(poly) and band["mode"] == poly["mode"]


def test_moved_names_are_still_reachable_from_viability_io() -> None:
    import viability.io as vio
    from viability.certify import BandCertificate
    from viability.errors import LimitsError

    with pytest.deprecated_call():  # re-exports of other floors: old paths, one release
        moved = (vio.VelocityBand, vio.certify_band, vio.BandCertificate, vio.DescriptionError)
    assert moved == (VelocityBand, certify_band, BandCertificate, DescriptionError)
    assert issubclass(DescriptionError, LimitsError)


def test_stacked_robot_matrix_stores_no_zeros_and_equals_the_generic_stack() -> None:
    from viability.sets import stack

    model = parse_urdf(urdf(revolute("arm", -2, 2, 1), continuous("wheel", 4.0)))
    rc = robot_constraints(model, default_acceleration=3.0, sides=3)
    generic = stack(rc.polygons, rc.names)
    assert np.all(rc.A.data != 0.0) and rc.A.nnz == np.count_nonzero(generic.dense())
    np.testing.assert_array_equal(rc.dense(), generic.dense())
    np.testing.assert_array_equal(rc.b, generic.b)
    assert rc.rows == generic.rows


ACCEL_FIX = ("fix: give max_acceleration in a joint_limits.yaml, or a default "
             "(--default-acceleration A or PATTERN=A; default_acceleration=), or derive them "
             "from torque limits (--accel-from-torque)")


def test_yaml_joint_missing_from_the_urdf_is_reported_with_the_other_problems(
        tmp_path: Path) -> None:
    y = tmp_path / "lim.yaml"
    y.write_text("joint_limits:\n  elbow_joint: {max_acceleration: 3}\n  gripper: "
                 "{max_acceleration: 1}\n", encoding="utf-8")
    with pytest.raises(JointProblems) as e:
        robot_constraints(UR10, y, joints=["elbow_joint"])
    assert str(e.value) == (f"{y}: joint 'gripper' is not in {UR10}; its joints are "
                            "shoulder_pan_joint, shoulder_lift_joint, elbow_joint, "
                            "wrist_1_joint, wrist_2_joint, wrist_3_joint")
    assert e.value.problems[0][0] == "gripper"


def test_yaml_may_name_a_skipped_joint_of_the_urdf() -> None:
    ov = yaml_(**{"wrist_3_link-tool0_fixed_joint": "max_velocity: 1"})
    assert describe_robot(UR10, ov, default_acceleration=3.0).names[0] == "shoulder_pan_joint"


def test_every_joint_without_acceleration_limit_is_listed_in_one_error(tmp_path: Path) -> None:
    with pytest.raises(JointProblems) as e:
        robot_constraints(UR10)
    assert str(e.value) == (
        f"{UR10}: 6 joints without an acceleration limit (a URDF has none and no "
        "joint_limits.yaml was given): 'shoulder_pan_joint', 'shoulder_lift_joint', "
        "'elbow_joint', 'wrist_1_joint', 'wrist_2_joint', 'wrist_3_joint'; " + ACCEL_FIX)
    assert [j for j, _ in e.value.problems] == list(describe_robot(UR10, UR10_YAML).names)
    y = tmp_path / "lim.yaml"
    y.write_text("joint_limits:\n  a: {max_acceleration: 1}\n"
                 "  b: {has_acceleration_limits: false, max_acceleration: 0}\n", encoding="utf-8")
    model = parse_urdf(urdf(revolute("a", -1, 1, 1), revolute("b", -1, 1, 1)))
    with pytest.raises(JointProblems) as e:
        describe_robot(model, y)
    assert str(e.value) == (f"<string>: 1 joint without an acceleration limit ({y} gives no "
                            f"max_acceleration): 'b'; " + ACCEL_FIX)


def test_joints_that_cannot_be_constrained_are_skipped_with_the_reason() -> None:
    model = parse_urdf(urdf(
        revolute("ok", -1, 1, 1), revolute("still", -1, 1, 0.0), revolute("free", -1, 1, None),
        '<joint name="nolim" type="revolute"><parent link="a"/><child link="b"/></joint>',
        '<joint name="caster" type="continuous"><parent link="a"/><child link="b"/></joint>',
        '<joint name="norange" type="revolute"><parent link="a"/><child link="b"/>'
        '<limit velocity="1" effort="1"/></joint>'), "r.urdf")
    desc = describe_robot(model, default_acceleration=1.0)
    fix = "give max_velocity in a joint_limits.yaml or --default-velocity"
    assert desc.names == ("ok",)
    assert desc.skipped == {
        "still": f'has velocity="0": it may not move; {fix}',
        "free": f"has no velocity limit; {fix}",
        "nolim": "is revolute without <limit> and not continuous: no position range (a "
                 "passive joint?)",
        "caster": f"has no <limit> element, so no velocity limit (a passive joint?); {fix}",
        "norange": "has no position range: lower=absent, upper=absent (a revolute joint needs "
                   "lower < upper; give min_position/max_position in a joint_limits.yaml)"}


def test_yaml_and_defaults_rescue_joints_before_they_are_judged() -> None:
    model = parse_urdf(urdf(
        revolute("still", -1, 1, 0.0),
        '<joint name="norange" type="revolute"><parent link="a"/><child link="b"/>'
        '<limit velocity="1" effort="1"/></joint>'), "r.urdf")
    desc = describe_robot(model, yaml_(norange="min_position: -2;max_position: 2"),
                          default_acceleration=1.0, default_velocity=["still=0.5"])
    assert [(j.name, j.q_min, j.q_max, j.v_max) for j in desc.joints] == [
        ("still", -1.0, 1.0, 0.5), ("norange", -2.0, 2.0, 1.0)]
    assert dict(desc.joints[0].sources)["velocity"] == "default still"


def test_strict_or_explicit_selection_turns_skips_into_one_error_listing_all() -> None:
    model = parse_urdf(urdf(revolute("a", -1, 1, 0.0), revolute("b", -1, 1, None),
                            revolute("c", -1, 1, 1)), "r.urdf")
    fix = "give max_velocity in a joint_limits.yaml or --default-velocity"
    with pytest.raises(JointProblems) as e:
        describe_robot(model, default_acceleration=1.0, strict=True)
    assert str(e.value) == (f"r.urdf: joint 'a' has velocity=\"0\": it may not move; {fix}\n"
                            f"r.urdf: joint 'b' has no velocity limit; {fix}")
    with pytest.raises(JointProblems) as e:
        describe_robot(model, default_acceleration=1.0, joints=["a", "c"])
    assert [j for j, _ in e.value.problems] == ["a"]
    assert describe_robot(model, default_acceleration=1.0, joints=["?"]).names == ("c",)


def test_yaml_position_limits_on_a_continuous_joint_make_it_a_problem() -> None:
    model = parse_urdf(urdf(continuous("w", 1.0)), "r.urdf")
    with pytest.raises(JointProblems) as e:
        describe_robot(model, yaml_(w="max_position: 1;max_acceleration: 1"), strict=True)
    assert str(e.value) == ("r.urdf: joint 'w' is continuous in r.urdf, so min_position/"
                            "max_position of joint limits cannot apply (declare it revolute "
                            "to bound it)")


def test_has_position_limits_false_makes_a_revolute_joint_a_velocity_band() -> None:
    model = parse_urdf(urdf(revolute("j", -1, 1, 1)), "r.urdf")
    rc = robot_constraints(model, yaml_(j="has_position_limits: false"),
                           default_acceleration=1)
    assert rc.joints[0].spec.type == "revolute" and not rc.joints[0].spec.bounded
    assert isinstance(rc.joints[0].viable_set, VelocityBand) and rc.certified
    assert dict(rc.joints[0].spec.sources) == {"velocity": "r.urdf", "acceleration": "default"}


def test_yaml_position_that_empties_the_range_is_skipped_naming_the_values() -> None:
    desc = describe_robot(parse_urdf(urdf(revolute("j", -1, 1, 1), revolute("k", -1, 1, 1))),
                          yaml_(j="min_position: 1.5"), default_acceleration=1.0)
    assert desc.skipped["j"].startswith('has no position range: lower="1.5", upper="1" ')


def test_robot_with_only_fixed_joints_is_rejected_with_the_reasons() -> None:
    model = parse_urdf('<robot name="r"><joint name="f" type="fixed"/></robot>', "r.urdf")
    with pytest.raises(DescriptionError, match=r"^r\.urdf: no revolute, prismatic or continuous "
                                               r"joint to constrain \(f: fixed joint\)$"):
        describe_robot(model)


def test_selection_and_exclusion_take_names_and_globs_and_reject_unknown_ones() -> None:
    desc = describe_robot(UR10, UR10_YAML, joints=["wrist_*", "elbow_joint"],
                          exclude=["wrist_3*"])
    assert desc.names == ("elbow_joint", "wrist_1_joint", "wrist_2_joint")
    assert desc.skipped["wrist_3_joint"] == "excluded (exclude=)"
    assert desc.skipped["shoulder_pan_joint"] == "not selected (joints=)"
    with pytest.raises(DescriptionError) as e:
        describe_robot(UR10, UR10_YAML, exclude=["wrist4*", "hand"])
    assert str(e.value) == (f"{UR10}: exclude= 'wrist4*', 'hand' match no joint; the joints "
                            "are shoulder_pan_joint, shoulder_lift_joint, elbow_joint, "
                            "wrist_1_joint, wrist_2_joint, wrist_3_joint")


def test_per_joint_default_accelerations_first_matching_pattern_wins() -> None:
    desc = describe_robot(UR10, default_acceleration=["wrist_*=8", "*=2", "elbow_joint=5"])
    assert [j.a_max for j in desc.joints] == [2.0, 2.0, 2.0, 8.0, 8.0, 8.0]
    assert dict(desc.joints[3].sources)["acceleration"] == "default wrist_*"
    assert parse_defaults("d", {"a*": 1, "b": 2.5}) == (("a*", 1.0), ("b", 2.5))
    assert parse_defaults("d", "x=1,3") == (("x", 1.0), ("*", 3.0))
    with pytest.raises(DescriptionError, match=r"^d for 'x' must be a finite number > 0, got "
                                               r"'fast'$"):
        parse_defaults("d", ["x=fast"])


def test_select_and_reorder_restack_the_rows_and_reject_unknown_names() -> None:
    rc = robot_constraints(UR10, UR10_YAML, sides=3)
    sub = rc.select(["wrist_2_joint", "shoulder_pan_joint"])
    assert sub.names == ("wrist_2_joint", "shoulder_pan_joint") and sub.A.shape[1] == 4
    np.testing.assert_array_equal(sub.joints[0].A, rc.joints[4].A)
    x = np.array([0.1, -0.2, 0.5, 0.3])
    full = np.zeros(12)
    full[[4, 0, 10, 6]] = x
    assert sub.margin(x) == pytest.approx(max(rc.select(["wrist_2_joint"]).margin(x[[0, 2]]),
                                             rc.select(["shoulder_pan_joint"]).margin(x[[1, 3]])))
    assert rc.reorder(list(reversed(rc.names))).names == tuple(reversed(rc.names))
    with pytest.raises(DescriptionError) as e:
        rc.reorder(["elbow_joint", "hand"])
    assert str(e.value) == (
        "reorder: joint names do not match (unknown 'hand'; missing 'shoulder_pan_joint', "
        "'shoulder_lift_joint', 'wrist_1_joint', 'wrist_2_joint', 'wrist_3_joint'); given: "
        "elbow_joint, hand; available: shoulder_pan_joint, shoulder_lift_joint, elbow_joint, "
        "wrist_1_joint, wrist_2_joint, wrist_3_joint")


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"sides": 1}, "sides must be in [2, 2000], got 1"),
    ({"period": -1.0}, "period must be > 0, got -1.0"),
    ({"default_acceleration": 0.0}, "default_acceleration must be a finite number > 0, got 0.0"),
])
def test_bad_numeric_arguments_are_named(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError) as e:
        robot_constraints(UR10, UR10_YAML, **kwargs)
    assert str(e.value) == message


def test_robot_limits_round_trip_to_robot_limits_type() -> None:
    assert isinstance(describe_robot(UR10, UR10_YAML).robot_limits(), RobotLimits)


@settings(max_examples=25, deadline=None)
@given(lims=st.lists(joint_limits(), min_size=1, max_size=3),
       period=st.sampled_from([0.001, 0.008, None]), sides=st.integers(2, 6))
def test_random_asymmetric_limits_pass_through_and_every_joint_is_certified(
        lims: list[JointLimits], period: float | None, sides: int) -> None:
    joints = "".join(revolute(f"j{i}", lim.q_min, lim.q_max, lim.v_max)
                     for i, lim in enumerate(lims))
    yaml_text = "joint_limits:\n" + "".join(
        f"  j{i}: {{max_velocity: {lim.v_max!r}, min_velocity: {lim.v_min!r}, "
        f"max_acceleration: {lim.a_max!r}, min_acceleration: {lim.a_min!r}}}\n"
        for i, lim in enumerate(lims))
    rc = robot_constraints(parse_urdf(urdf(joints)), parse_joint_limits_yaml(yaml_text),
                           sides=sides, period=period)
    assert [j.spec.limits() for j in rc.joints] == lims  # exact: repr round-trips floats
    assert rc.certified
    for jc in rc.joints:
        assert certify_polygon(jc.viable_set, jc.spec.limits(), period).viable  # type: ignore[arg-type]
