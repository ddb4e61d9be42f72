import math

import numpy as np
import pytest

from viability.errors import LimitsError, ViabilityError
from viability.limits import FIELDS, JerkLimits, JointLimits, RobotLimits

GOOD = dict(q_min=-1.0, q_max=2.0, v_min=-1.5, v_max=1.0, a_min=-3.0, a_max=2.0)


def test_asymmetric_limits_are_kept_as_given():
    j = JointLimits(**GOOD)
    assert j.as_array().tolist() == [GOOD[f] for f in FIELDS]
    assert j.q_range == 3.0 and j.q_mean == 0.5


def test_limits_are_immutable():
    j = JointLimits(**GOOD)
    with pytest.raises(AttributeError):
        j.q_max = 5.0  # type: ignore[misc]


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("q_max", math.nan, "q_max must be a finite number, got nan"),
        ("v_max", math.inf, "v_max must be a finite number, got inf"),
        ("q_min", 2.0, "q_min must be < q_max, got q_min=2.0, q_max=2.0"),
        ("v_min", 0.0, "v_min must be < 0, got 0.0"),
        ("v_max", -1.0, "v_max must be > 0, got -1.0"),
        ("a_min", 1.0, "a_min must be < 0, got 1.0"),
        ("a_max", 0.0, "a_max must be > 0, got 0.0"),
        ("a_max", "3", "a_max must be a finite number, got '3'"),
    ],
)
def test_bad_joint_limits_name_the_field_and_value(field, value, message):
    with pytest.raises(LimitsError) as info:
        JointLimits(**{**GOOD, field: value})
    assert str(info.value) == message
    assert isinstance(info.value, ValueError) and isinstance(info.value, ViabilityError)


def test_from_bounds_defaults_lower_bounds_to_negated_upper():
    j = JointLimits.from_bounds(q_max=3.0, v_max=2.0, a_max=4.0, a_min=-1.0)
    assert (j.q_min, j.v_min, j.a_min) == (-3.0, -2.0, -1.0)


def test_from_bounds_names_the_upper_bound_that_is_not_positive():
    with pytest.raises(LimitsError, match=r"^a_max must be > 0, got 0.0$"):
        JointLimits.from_bounds(q_max=1.0, v_max=1.0, a_max=0.0)
    with pytest.raises(LimitsError, match=r"^q_max must be > 0 when q_min is omitted, got -1.0$"):
        JointLimits.from_bounds(q_max=-1.0, v_max=1.0, a_max=1.0)


def test_braking_distance_uses_the_deceleration_towards_each_bound():
    j = JointLimits(**GOOD)
    np.testing.assert_allclose(j.braking_distance([1.0, -1.0, 0.0]), [1 / 6, 1 / 4, 0.0])


def test_dict_round_trip():
    j = JointLimits(**GOOD, name="elbow")
    assert JointLimits.from_dict(j.to_dict()) == j
    assert JointLimits.from_dict(j.to_dict()).name == "elbow"


def test_robot_limits_vectorise_and_iterate_joints():
    r = RobotLimits.symmetric(q=3.0, v=[2, 2, 3], a=3.0, names=("a", "b", "c"))
    assert r.n == 3 and r.q_min.shape == (3,)
    assert [j.v_max for j in r] == [2.0, 2.0, 3.0]
    assert r.joint(2).name == "c"
    assert r.as_array().shape == (3, 6)
    assert not r.q_max.flags.writeable
    back = RobotLimits.from_joints(list(r))
    np.testing.assert_array_equal(back.as_array(), r.as_array())


def test_robot_limits_errors_name_field_index_and_joint():
    with pytest.raises(LimitsError) as info:
        RobotLimits(q_min=[-1, -1], q_max=[1, 1], v_min=[-1, -1], v_max=[1, 1],
                    a_min=[-1, 0.5], a_max=[1, 1], names=("j1", "j2"))
    assert str(info.value) == "a_min[1] must be < 0, got 0.5 (joint 'j2')"
    with pytest.raises(LimitsError, match=r"^q_max must have shape \(2,\), got \(3,\)$"):
        RobotLimits(q_min=[-1, -1], q_max=[1, 1, 1], v_min=[-1, -1], v_max=[1, 1],
                    a_min=[-1, -1], a_max=[1, 1])
    with pytest.raises(LimitsError, match=r"^v_max\[1\] must be a finite number, got nan$"):
        RobotLimits(q_min=[-1, -1], q_max=[1, 1], v_min=[-1, -1], v_max=[1, np.nan],
                    a_min=[-1, -1], a_max=[1, 1])
    with pytest.raises(LimitsError, match=r"^names must have 2 entries, got 1$"):
        RobotLimits.symmetric(q=[1, 1], v=1, a=1, names=("x",))


def test_jerk_limits_validate_with_one_clear_message() -> None:
    with pytest.raises(LimitsError, match=r"^j_min must be < 0, got 1.0$"):
        JerkLimits(q_min=-1, q_max=1, v_min=-1, v_max=1, a_min=-1, a_max=1, j_min=1, j_max=1)
    with pytest.raises(LimitsError, match=r"^j_max must be > 0, got -2.0$"):
        JerkLimits.symmetric(1, 1, 1, -2)
    with pytest.raises(LimitsError, match=r"^a_max must be > 0, got 0.0$"):
        JerkLimits.symmetric(1, 1, 0, 2)
    with pytest.raises(LimitsError, match="jerk limits dict is missing j_min, j_max"):
        JerkLimits.from_dict({"q_min": -1, "q_max": 1, "v_min": -1, "v_max": 1, "a_min": -1,
                              "a_max": 1})
    lim = JerkLimits.from_bounds(q_max=2, v_max=1, a_max=3, j_max=40, q_min=-1, j_min=-10)
    assert JerkLimits.from_dict(lim.to_dict()) == lim
    assert lim.lifted.q_range == pytest.approx(2.0) and lim.lifted.a_min == -10
    assert lim.mirrored().mirrored() == lim
