"""A deceleration limit folded into the acceleration limits (viability.limits.deceleration)."""

from __future__ import annotations

import math

import pytest

from viability.errors import LimitsError
from viability.limits import JointLimits, deceleration_bounds, with_deceleration


def test_a_deceleration_below_the_acceleration_tightens_both_sides() -> None:
    lim = JointLimits(q_min=-1.0, q_max=2.0, v_min=-3.0, v_max=1.5, a_min=-8.0, a_max=6.0,
                      name="j")
    out = with_deceleration(lim, 4.0)
    assert (out.a_min, out.a_max) == (-4.0, 4.0)
    assert (out.q_min, out.q_max, out.v_min, out.v_max, out.name) == (-1.0, 2.0, -3.0, 1.5, "j")


def test_a_deceleration_between_asymmetric_sides_tightens_only_the_larger() -> None:
    assert deceleration_bounds(-8.0, 6.0, 7.0) == (-7.0, 6.0)
    assert deceleration_bounds(-2.0, 6.0, 3.0) == (-2.0, 3.0)


def test_a_deceleration_above_the_acceleration_changes_nothing() -> None:
    lim = JointLimits.symmetric(1.0, 1.0, 5.0)
    assert with_deceleration(lim, 20.0).as_array().tolist() == lim.as_array().tolist()


@pytest.mark.parametrize("d", [0.0, -1.0, math.nan, math.inf, "2", True])
def test_a_deceleration_that_is_not_a_positive_number_is_refused(d: object) -> None:
    with pytest.raises(LimitsError, match="deceleration must be"):
        with_deceleration(JointLimits.symmetric(1.0, 1.0, 5.0), d)  # type: ignore[arg-type]


def test_bounds_of_the_wrong_sign_are_refused() -> None:
    with pytest.raises(LimitsError, match=r"a_min must be < 0, got 1\.0"):
        deceleration_bounds(1.0, 2.0, 1.0)
    with pytest.raises(LimitsError, match=r"a_max must be > 0, got -2\.0"):
        deceleration_bounds(-1.0, -2.0, 1.0)


def test_a_deceleration_outside_the_supported_range_is_refused() -> None:
    with pytest.raises(LimitsError, match="supported range"):
        with_deceleration(JointLimits.symmetric(1.0, 1.0, 5.0), 1e-12)
