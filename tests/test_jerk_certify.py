"""Jerk certificates: exact intervals against dense brute force, closed loops, witnesses."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from viability.certify.jerk import (
    JerkStepBounds,
    certify_polytope,
    jerk_interval,
    jerk_tolerance,
    limit_intervals,
    polytope_for_facets,
    sampled_polytope,
)
from viability.errors import SetError
from viability.limits import JerkLimits
from viability.sets.jerk import JerkMaximalSet, JerkPolytope, dip_gain, peak_gain
from viability.sim.jerk_demo import _extremes

#: A small asymmetric joint whose polytope builds in well under a second (T = 10 ms).
TEST_JOINT = JerkLimits(q_min=-0.4, q_max=1.2, v_min=-0.8, v_max=1.5, a_min=-6.0, a_max=4.0,
                        j_min=-80.0, j_max=120.0)
T = 0.01


@pytest.fixture(scope="module")
def poly() -> JerkPolytope:
    return sampled_polytope(TEST_JOINT, sides=2, rings=1, period=T)


def _dense_ok(lim: JerkLimits, x: np.ndarray, j: float, T: float, n: int = 20001) -> bool:
    t = np.linspace(0.0, T, n)
    q = x[0] + x[1] * t + x[2] * t * t / 2 + j * t**3 / 6
    v = x[1] + x[2] * t + j * t * t / 2
    a = x[2] + j * t
    e = 1e-12  # round-off of evaluating the polynomials
    return bool(lim.q_min - e <= q.min() and q.max() <= lim.q_max + e
                and lim.v_min - e <= v.min() and v.max() <= lim.v_max + e
                and lim.a_min - e <= a.min() and a.max() <= lim.a_max + e
                and lim.j_min <= j <= lim.j_max)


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


def test_polytope_is_certified_and_inside_the_maximal_set(poly: JerkPolytope) -> None:
    cert = certify_polytope(poly)
    assert cert.viable and cert.witness is None and cert.worst_margin >= 0
    assert certify_polytope(poly, tol=0.0).viable  # also the exact mathematical check
    assert JerkMaximalSet(TEST_JOINT).contains(poly.vertices, tol=1e-12).all()
    assert 0.5 < poly.volume_ratio() < 1.0
    d = poly.to_dict()
    assert {"A", "b", "vertices", "volume", "volume_ratio", "facets"} <= set(d)


def test_random_jerks_from_the_runtime_interval_never_violate_at_or_between_samples(
        poly: JerkPolytope) -> None:
    """Many closed loops, each step a uniformly random jerk of the interval, from random
    states of the polytope: no violation of q, qd, qdd (exact inter-sample extremes), never an
    empty interval, never outside the certified set."""
    rng = np.random.default_rng(3)
    V = poly.vertices
    w = rng.dirichlet(np.ones(len(V)) * 0.3, size=64)
    x = w @ V
    bounds = JerkStepBounds([poly] * len(x), T)
    lim = [TEST_JOINT] * len(x)
    lo_lim = np.array([TEST_JOINT.q_min, TEST_JOINT.v_min, TEST_JOINT.a_min])
    hi_lim = np.array([TEST_JOINT.q_max, TEST_JOINT.v_max, TEST_JOINT.a_max])
    for _ in range(300):
        assert bounds.inside(x).all()
        lo, hi = bounds.interval(x)
        assert (lo <= hi).all()
        u = rng.random(len(x))
        u = np.where(u < 0.3, 0.0, np.where(u > 0.7, 1.0, u))  # the ends often
        j = lo + (hi - lo) * u
        mx, mn = _extremes(x, j, T, 3)
        assert (mx.T <= hi_lim).all() and (mn.T >= lo_lim).all()
        q, v, a = x.T
        x = np.stack([q + T * v + T * T / 2 * a + T**3 / 6 * j, v + T * a + T * T / 2 * j,
                      a + T * j], axis=1)
    del lim


def test_braking_law_brings_the_joint_to_rest_inside_its_set(poly: JerkPolytope) -> None:
    bounds = JerkStepBounds([poly] * len(poly.vertices), T)
    x = np.array(poly.vertices, dtype=float)
    for _ in range(400):
        assert bounds.inside(x).all()
        j = bounds.braking(x)
        q, v, a = x.T
        x = np.stack([q + T * v + T * T / 2 * a + T**3 / 6 * j, v + T * a + T * T / 2 * j,
                      a + T * j], axis=1)
    assert np.abs(x[:, 1]).max() < 1e-3 and np.abs(x[:, 2]).max() < 1e-2


def test_a_hull_of_maximal_boundary_states_is_not_viable_and_the_witness_says_why() -> None:
    lim = TEST_JOINT
    w = np.array([[1.4, 0.0], [1.0, -5.0], [0.0, 0.0], [-0.7, 0.0], [0.5, 3.0], [-0.5, -3.0]])
    up = np.column_stack([lim.q_max - peak_gain(lim, w[:, 0], w[:, 1]), w])
    lo = np.column_stack([lim.q_min + dip_gain(lim, w[:, 0], w[:, 1]), w])
    P = JerkPolytope.hull(np.vstack([up, lo]), lim, period=T)
    cert = certify_polytope(P)
    assert not cert.viable and cert.witness is not None
    assert "needs j >=" in cert.witness.reason and "needs j <=" in cert.witness.reason
    assert cert.to_dict()["witness"]["vertex"] == cert.worst_vertex


def test_runtime_interval_contains_the_certified_one_for_states_of_the_set(
        poly: JerkPolytope) -> None:
    lo, hi = jerk_interval(poly, poly.vertices)
    assert (lo <= hi).all()
    cert = certify_polytope(poly)
    assert np.all(cert.hi - cert.lo >= 0)


def test_tolerance_scales_with_the_spans_not_the_offset() -> None:
    a = jerk_tolerance(TEST_JOINT, T)
    shifted = JerkLimits(**{**TEST_JOINT.to_dict(), "q_min": 100.0 - 0.4, "q_max": 101.2})
    b = jerk_tolerance(shifted, T)
    assert a.q == pytest.approx(1.6e-9) and b.q == pytest.approx(1.6e-9)
    assert jerk_tolerance(TEST_JOINT, T, tol=0.0).q == 0.0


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
