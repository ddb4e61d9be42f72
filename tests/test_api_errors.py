"""Bad input to the Python API: one clear ViabilityError naming what was wrong."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from viability.certify import admissible_interval, certify_polygon, sampled_polygon
from viability.errors import LimitsError, SetError, ViabilityError
from viability.limits import JointLimits
from viability.sets import MaximalSet, VelocityBand, linear_set, optimal_polygon

LIM = JointLimits.symmetric(1.0, 1.0, 2.0)
POLY = optimal_polygon(LIM, 3)


@pytest.mark.parametrize("call", [
    lambda x: MaximalSet(LIM).contains(x),
    lambda x: POLY.contains(x),
    lambda x: VelocityBand(-1.0, 1.0).contains(x),
    lambda x: admissible_interval(POLY, LIM, x, 0.01),
])
def test_a_state_of_the_wrong_shape_is_refused_by_name(call: Any) -> None:
    with pytest.raises(SetError, match=r"^x must have shape \(\.\.\., 2\) as \(q, qd\), got "
                                       r"shape \(3,\)$"):
        call([0.0, 0.0, 99.0])


@pytest.mark.parametrize("call", [
    lambda x: MaximalSet(LIM).contains(x),
    lambda x: POLY.margin(x),
    lambda x: admissible_interval(POLY, LIM, x, 0.01),
])
def test_a_state_of_strings_is_a_viability_error_not_numpys(call: Any) -> None:
    with pytest.raises(SetError, match=r"^x must be an array of numbers \(q, qd\), got "):
        call(["zero", "one"])


@pytest.mark.parametrize("bad", [None, "limits", 3.0])
@pytest.mark.parametrize("call", [
    lambda lim: optimal_polygon(lim, 3),
    lambda lim: linear_set(lim),
    lambda lim: MaximalSet(lim),
    lambda lim: sampled_polygon(lim, 3, 0.01),
    lambda lim: certify_polygon(POLY, lim, 0.01),
    lambda lim: admissible_interval(POLY, lim, [0.0, 0.0], 0.01),
])
def test_limits_that_are_not_limits_are_refused_by_type(bad: Any, call: Any) -> None:
    with pytest.raises(LimitsError, match=r"^limits must be a JointLimits \(or a dict with "
                                          r"q_min, q_max, v_min, v_max, a_min, a_max\), got "):
        call(bad)


def test_limits_given_as_a_dict_are_accepted_everywhere() -> None:
    d = LIM.to_dict()
    assert optimal_polygon(d, 3).area == POLY.area  # type: ignore[arg-type]
    assert MaximalSet(d).area == MaximalSet(LIM).area  # type: ignore[arg-type]
    lo, hi = admissible_interval(sampled_polygon(LIM, 3, 0.01), d, [0.0, 0.0],  # type: ignore
                                 0.01)
    assert float(lo) <= float(hi)
    with pytest.raises(LimitsError, match=r"^limits dict is missing a_min, a_max$"):
        optimal_polygon({k: v for k, v in d.items() if not k.startswith("a")}, 3)  # type: ignore


def test_every_bad_input_error_derives_from_the_package_base() -> None:
    for exc in (LimitsError, SetError):
        assert issubclass(exc, ViabilityError) and issubclass(exc, ValueError)
    with pytest.raises(ViabilityError):
        MaximalSet(LIM).margin(np.zeros((4, 3)))
