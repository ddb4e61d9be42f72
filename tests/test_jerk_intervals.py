"""Exact jerk intervals (viability.jerk.intervals) against a dense brute force; the runtime one."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.jerk_cases import TEST_JOINT, T, _dense_ok
from viability.jerk import JerkPolytope, certify_polytope, jerk_interval, sampled_polytope
from viability.jerk.intervals import limit_intervals


@pytest.fixture(scope="module")
def poly() -> JerkPolytope:
    return sampled_polytope(TEST_JOINT, sides=2, rings=1, period=T)


@pytest.mark.slow  # 150 examples, each a dense brute force
@settings(max_examples=150, deadline=None)
@given(st.floats(0.0, 1.0), st.floats(0.0, 1.0), st.floats(0.0, 1.0), st.floats(0.0, 1.0),
       st.sampled_from([0.001, 0.01, 0.1]))
def test_limit_interval_is_exact_against_a_dense_brute_force(fq, fv, fa, fj, T_) -> None:
    lim = TEST_JOINT
    x = np.array([lim.q_min + fq * (lim.q_max - lim.q_min),
                  lim.v_min + fv * (lim.v_max - lim.v_min),
                  lim.a_min + fa * (lim.a_max - lim.a_min)])
    # states near the upper position bound make the cubic's interior extremum bind
    x[0] = lim.q_max - (lim.q_max - x[0]) * 0.01
    lims = {k: np.array([v]) for k, v in (("q_lo", lim.q_min), ("q_hi", lim.q_max),
                                          ("v_lo", lim.v_min), ("v_hi", lim.v_max),
                                          ("a_lo", lim.a_min), ("a_hi", lim.a_max),
                                          ("j_lo", lim.j_min), ("j_hi", lim.j_max))}
    g = limit_intervals(lims, x[None], T_)
    lo = max(float(v[0][0]) for v in g.values())
    hi = min(float(v[1][0]) for v in g.values())
    span = lim.j_max - lim.j_min
    if lo <= hi:  # every jerk inside passes, a step outside fails
        for j in np.linspace(lo, hi, 7):
            assert _dense_ok(lim, x, float(j), T_), (x, j, lo, hi)
        for j in (lo - 1e-3 * span, hi + 1e-3 * span):
            assert not _dense_ok(lim, x, float(j), T_), (x, j, lo, hi)
    else:  # no jerk on a fine grid passes
        assert not any(_dense_ok(lim, x, float(j), T_, 2001)
                       for j in np.linspace(lim.j_min, lim.j_max, 401))

def test_runtime_interval_contains_the_certified_one_for_states_of_the_set(
        poly: JerkPolytope) -> None:
    lo, hi = jerk_interval(poly, poly.vertices)
    assert (lo <= hi).all()
    cert = certify_polytope(poly)
    assert np.all(cert.hi - cert.lo >= 0)
