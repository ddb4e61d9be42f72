"""The round-off allowance of a jerk-limited joint (viability.jerk.tolerance)."""

from __future__ import annotations

import pytest

from tests.jerk_cases import TEST_JOINT, T
from viability.jerk import JerkLimits, jerk_tolerance


def test_tolerance_scales_with_the_spans_not_the_offset() -> None:
    a = jerk_tolerance(TEST_JOINT, T)
    shifted = JerkLimits(**{**TEST_JOINT.to_dict(), "q_min": 100.0 - 0.4, "q_max": 101.2})
    b = jerk_tolerance(shifted, T)
    assert a.q == pytest.approx(1.6e-9) and b.q == pytest.approx(1.6e-9)
    assert jerk_tolerance(TEST_JOINT, T, tol=0.0).q == 0.0
