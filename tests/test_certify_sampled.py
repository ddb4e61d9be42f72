"""Sampling-aware polygons: always certified, never larger than continuous, cheap in area."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.strategies import joint_limits, short_joint_limits, wild_joint_limits, wild_periods
from tests.test_certify_reference import max_position, min_position
from viability.certify import admissible_interval, certify_polygon, sampled_polygon, sampling_cost
from viability.certify.scheme import INTEGRATIONS
from viability.errors import SetError
from viability.limits import JointLimits
from viability.paper import MPC_PERIOD, ur10_joint1, ur10_limits
from viability.sets import ViablePolygon, optimal_polygon

PERIODS = (0.001, 0.008, 0.05, 0.2)
SLOW = JointLimits.symmetric(q=1.0, v=0.05, a=20.0, name="reduced_speed")


@st.composite
def strong_slow_joints(draw: st.DrawFn) -> JointLimits:
    """Reduced-speed joints with strong drives: a T far above the velocity limits."""
    v = draw(st.floats(0.01, 0.2))
    return JointLimits(q_min=-draw(st.floats(0.01, 3.0)), q_max=draw(st.floats(0.01, 3.0)),
                       v_min=-v * draw(st.floats(0.2, 5.0)), v_max=v,
                       a_min=-draw(st.floats(5.0, 100.0)), a_max=draw(st.floats(5.0, 100.0)))


@pytest.mark.slow  # 4 to 24 s: its wild examples vary from run to run
@settings(max_examples=25, deadline=None)
@given(lim=st.one_of(joint_limits(), short_joint_limits(), strong_slow_joints(),
                     wild_joint_limits()),
       h=st.integers(2, 20), scheme=st.sampled_from(INTEGRATIONS))
def test_sampled_polygon_is_certified_for_its_period(lim: JointLimits, h: int,
                                                     scheme: str) -> None:
    continuous = optimal_polygon(lim, h)
    for T in PERIODS:
        poly = sampled_polygon(lim, h, T, integration=scheme)
        cert = certify_polygon(poly, lim, T, integration=scheme)
        assert cert.viable, str(cert)
        # With the allowance, hence also exactly (the issue's 3,331 of 10,000 failed at tol=0).
        assert certify_polygon(poly, lim, T, tol=0, integration=scheme).viable
        assert isinstance(poly, ViablePolygon) and poly.period == T and poly.limits == lim
        assert poly.area <= continuous.area * (1 + 1e-9)
        assert poly.upper.decel <= -lim.a_min and poly.lower.decel <= lim.a_max


@pytest.mark.parametrize("scheme", INTEGRATIONS)
def test_sampled_polygons_of_two_fixed_joints_are_certified_for_their_period(scheme: str) -> None:
    """The fast loop's share of the property above: the reduced-speed and the UR10's joint 1."""
    for lim in (SLOW, ur10_joint1()):
        continuous = optimal_polygon(lim, 6)
        for T in PERIODS:
            poly = sampled_polygon(lim, 6, T, integration=scheme)
            assert certify_polygon(poly, lim, T, integration=scheme).viable
            assert certify_polygon(poly, lim, T, tol=0, integration=scheme).viable
            assert poly.area <= continuous.area * (1 + 1e-9)


@pytest.mark.slow  # up to 20 s on a loaded machine
@settings(max_examples=25, deadline=None)
@given(lim=st.one_of(strong_slow_joints(), wild_joint_limits()), T=wild_periods,
       scheme=st.sampled_from(INTEGRATIONS))
def test_more_sides_never_give_a_smaller_sampled_polygon(lim: JointLimits, T: float,
                                                         scheme: str) -> None:
    areas = [sampled_polygon(lim, h, T, integration=scheme).area for h in range(2, 10)]
    assert all(b >= a for a, b in itertools.pairwise(areas)), areas


@pytest.mark.slow  # 13 polygons of an extreme joint: 2 to 8 s
def test_issue_reproducer_sampled_polygon_area_is_monotone_in_the_number_of_sides() -> None:
    lim = JointLimits(q_min=-0.00094857, q_max=0.00034120, v_min=-3.2680, v_max=0.0016588,
                      a_min=-449.93, a_max=0.22070)
    areas = [sampled_polygon(lim, h, 0.087048).area for h in range(3, 16)]
    assert all(b >= a for a, b in itertools.pairwise(areas)), areas
    assert areas[0] > 1.65e-05  # h = 3 was 1.6535e-05, and h = 4 fell to 1.4710e-05


@pytest.mark.parametrize("q0", [1000.0, 1e6])
def test_issue_reproducer_offset_joint_is_certified_exactly_and_its_best_input_is_safe(
        q0: float) -> None:
    span = 1e-5 if q0 == 1000.0 else 1e-3
    lim = JointLimits(q_min=q0, q_max=q0 + span, v_min=-0.01, v_max=0.01, a_min=-5, a_max=5)
    poly = sampled_polygon(lim, 4, 0.05)
    assert certify_polygon(poly, lim, 0.05, tol=0).viable
    assert certify_polygon(poly, lim, 0.05).viable
    lo, hi = admissible_interval(poly, lim, poly.vertices, 0.05)
    assert np.all(lo <= hi)
    for u in (lo, hi):  # the extreme inputs keep the exact position inside the limits
        assert np.all(max_position(poly.vertices[:, 0], poly.vertices[:, 1], u, 0.05)
                      <= lim.q_max)
        assert np.all(min_position(poly.vertices[:, 0], poly.vertices[:, 1], u, 0.05)
                      >= lim.q_min)


@pytest.mark.parametrize("joint", [*ur10_limits(), ur10_joint1(6.0)],
                         ids=lambda j: j.name)
def test_sampling_costs_the_ur10_nothing_at_the_paper_period(joint: JointLimits) -> None:
    poly = sampled_polygon(joint, 6, MPC_PERIOD)
    # The continuous-time polygon, built 4 ε inside the limits (a few 1e-9 of the range).
    np.testing.assert_allclose(poly.area, optimal_polygon(joint, 6).area, rtol=1e-7)
    np.testing.assert_allclose(poly.vertices, optimal_polygon(joint, 6).vertices, atol=1e-7)
    assert poly.sides == 6 and poly.upper.decel == -joint.a_min


@pytest.mark.parametrize("period", [0.008, 0.05, 0.2])
def test_reduced_speed_joint_loses_under_a_tenth_of_a_percent_of_area(period: float) -> None:
    assert not certify_polygon(optimal_polygon(SLOW, 6), SLOW, period, tol=0).viable
    assert 0.999 < sampling_cost(SLOW, 6, period) < 1.0


def test_a_joint_too_weak_for_its_period_is_a_clear_error_at_construction() -> None:
    # 1 mrad at 1e6 rad: positions there are resolved to 1.2e-10 rad, and 1e-3 rad/s² moves
    # a joint by 5e-10 rad in a millisecond: too little to undo 64 units of round-off.
    weak = JointLimits(q_min=1e6, q_max=1e6 + 1e-3, v_min=-1.0, v_max=1.0, a_min=-1e-3,
                       a_max=1e-3, name="weak")
    with pytest.raises(SetError, match=r"^no polygon can be certified for joint weak at period "
                                       r"0.001 s with acceleration integration: the position "
                                       r"allowance 7.45e-09 rad \(64 units in the last place.*"
                                       r"a T\^2/4 = 2.5e-10 rad.*a period of at least 0.00546 s"):
        sampled_polygon(weak, 4, 0.001)
    fine = JointLimits(q_min=1e6, q_max=1e6 + 1e-3, v_min=-1.0, v_max=1.0, a_min=-1e-2,
                       a_max=1e-2)
    assert certify_polygon(sampled_polygon(fine, 4, 0.01), fine, 0.01).viable


def test_sampled_polygon_rejects_bad_arguments_by_name() -> None:
    with pytest.raises(SetError, match=r"^sides must be in \[2, 2000\], got 1$"):
        sampled_polygon(SLOW, 1, 0.008)
    with pytest.raises(SetError, match=r"^period must be > 0, got 0.0$"):
        sampled_polygon(SLOW, 3, 0.0)
    with pytest.raises(SetError, match=r"^period must be in \[1e-06, 10\] s"):
        sampled_polygon(SLOW, 3, 1e300)
