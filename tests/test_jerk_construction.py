"""Construction (viability.jerk.construction): the facet budget, bad arguments."""

from __future__ import annotations

import pytest

from tests.jerk_cases import TEST_JOINT, T
from viability.errors import SetError
from viability.jerk import JerkLimits, polytope_for_facets, sampled_polytope


def test_facet_budget_picks_a_member_within_it_and_errors_below_the_smallest() -> None:
    lim = JerkLimits.symmetric(q=1.0, v=1.0, a=5.0, j=500.0)
    P = polytope_for_facets(lim, 20, 0.01)
    assert max(P.facet_counts["upper"], P.facet_counts["lower"]) <= 20
    with pytest.raises(SetError, match=r"^facets must be at least \d+ for these limits"):
        polytope_for_facets(lim, 2, 0.01)

def test_sampled_polytope_rejects_bad_arguments() -> None:
    with pytest.raises(SetError, match="sides must be in"):
        sampled_polytope(TEST_JOINT, sides=1, rings=1, period=T)
    with pytest.raises(SetError, match="period must be in"):
        sampled_polytope(TEST_JOINT, sides=2, rings=1, period=100.0)
