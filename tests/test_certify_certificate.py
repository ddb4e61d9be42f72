"""The exact certificate: verdicts, witnesses, margins, serialisation, cross-checks."""

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from tests.strategies import joint_limits, short_joint_limits, wild_joint_limits, wild_periods
from tests.test_certify_reference import lp_interval
from viability.certify import (
    Certificate,
    Witness,
    admissible_interval,
    certify_polygon,
    inside,
    sampled_polygon,
)
from viability.certify.maximal import contained_in_maximal
from viability.certify.scheme import INTEGRATIONS
from viability.errors import LimitsError, SetError
from viability.limits import JointLimits
from viability.paper import MPC_PERIOD, ur10_joint1, ur10_limits
from viability.sets import ConvexPolygon, linear_set, optimal_polygon

SETTINGS = settings(max_examples=40, deadline=None)
PERIODS = st.sampled_from([0.001, 0.008, 0.05, 0.2])
SLOW = JointLimits.symmetric(q=1.0, v=0.05, a=20.0, name="reduced_speed")


def paper_counter_example(lim: JointLimits) -> ConvexPolygon:
    """Section 2: the straight line through (q_max, 0) and where Eq. 7 meets q̇ = q̇_max.

    Built from its exact vertices, so that no corner is a rounding error off the limits.
    """
    du, dl = lim.v_max**2 / (-2 * lim.a_min), lim.v_min**2 / (2 * lim.a_max)
    return ConvexPolygon.from_vertices([
        [lim.q_max, 0.0], [lim.q_max - du, lim.v_max], [lim.q_min, lim.v_max], [lim.q_min, 0.0],
        [lim.q_min + dl, lim.v_min], [lim.q_max, lim.v_min]])


@pytest.mark.parametrize("joint", list(ur10_limits()), ids=lambda j: j.name)
@pytest.mark.parametrize("h", [2, 3, 6, 11])
def test_paper_polygons_of_the_ur10_are_certified_at_the_paper_period(joint: JointLimits,
                                                                       h: int) -> None:
    exact = certify_polygon(optimal_polygon(joint, h), joint, MPC_PERIOD, tol=0)
    assert exact.viable and exact.witness is None and exact.worst_margin > 0
    robust = certify_polygon(sampled_polygon(joint, h, MPC_PERIOD), joint, MPC_PERIOD)
    assert robust.viable and robust.worst_margin > 0 and not robust.tolerance.is_zero


def test_a_polygon_touching_the_limits_has_no_room_for_the_round_off_allowance() -> None:
    lim = ur10_joint1()
    poly = optimal_polygon(lim, 4)  # the paper's: vertex 0 is (q_max, 0)
    assert certify_polygon(poly, lim, MPC_PERIOD, tol=0).viable
    cert = certify_polygon(poly, lim, MPC_PERIOD)
    assert not cert.viable and cert.witness is not None and cert.worst_margin == -np.inf
    assert cert.witness.reason.startswith("vertex 0 (q = 3.14, qd = 9.17999e-09) lies outside "
                                          "the position limits [-3.14, 3.14] rad once moved out "
                                          "by its round-off allowance")
    # The checked state is the vertex moved out by 2.125 ε on each of its edges.
    eps = cert.tolerance
    np.testing.assert_allclose(cert.worst_state, (3.14 + 2.125 * eps.q, 2.125 * eps.v),
                               rtol=1e-6)


@SETTINGS
@given(lim=st.one_of(joint_limits(), short_joint_limits()), h=st.integers(2, 20))
def test_continuous_polygon_is_certified_when_a_t_is_small_against_the_velocity_limits(
        lim: JointLimits, h: int) -> None:
    poly = optimal_polygon(lim, h)
    v_small = min(poly.upper.v_top, poly.lower.v_top)
    T = max(0.05 * v_small / max(-lim.a_min, lim.a_max), 1e-6)
    cert = certify_polygon(poly, lim, T, tol=0)
    assert cert.viable, str(cert)


def test_continuous_polygon_of_a_reduced_speed_joint_is_rejected_with_a_witness() -> None:
    poly = optimal_polygon(SLOW, 4)
    cert = certify_polygon(poly, SLOW, 0.008, tol=0)
    assert not cert.viable and cert.worst_margin < 0
    w = cert.witness
    assert isinstance(w, Witness)
    assert w.state == tuple(poly.vertices[w.vertex]) == cert.worst_state
    assert "velocity limits at the next sample require u >= " in w.reason
    assert "position limits between samples require u <= " in w.reason
    # The witness is genuine: an independent LP finds no admissible u there.
    assert lp_interval(poly, SLOW, np.array(w.state), 0.008) is None


def test_paper_counter_example_line_is_rejected_with_a_witness() -> None:
    lim = ur10_joint1()
    poly = paper_counter_example(lim)
    for period in (MPC_PERIOD, None):
        cert = certify_polygon(poly, lim, period, tol=0)
        assert not cert.viable and cert.witness is not None
        q, v = cert.witness.state
        assert v in (lim.v_max, lim.v_min)  # the top (or bottom) corner of the line
        assert abs(abs(q) - (lim.q_max - lim.v_max**2 / (2 * 6.0))) < 1e-9
    discrete = certify_polygon(poly, lim, MPC_PERIOD, tol=0)
    assert discrete.witness is not None
    assert "the acceleration limits require u >= -6" in discrete.witness.reason
    assert lp_interval(poly, lim, np.array(discrete.witness.state), MPC_PERIOD) is None


def test_polygon_safe_at_the_samples_but_peaking_between_them_is_rejected() -> None:
    lim = JointLimits.symmetric(q=1.0, v=1.0, a=10.0)
    T = 0.1  # from (0.995, 0.5) braking at -10 peaks at 0.995 + 0.25/20 = 1.0075 > q_max
    poly = ConvexPolygon.from_vertices([[-0.995, -0.5], [0.995, -0.5], [0.995, 0.5],
                                        [-0.995, 0.5]])
    for x in poly.vertices:  # a check at the sampling instants only accepts every vertex
        assert lp_interval(poly, lim, x, T, between=False) is not None
    cert = certify_polygon(poly, lim, T, tol=0)
    assert not cert.viable and cert.witness is not None
    assert "the position limits between samples require u " in cert.witness.reason
    assert abs(cert.witness.state[0]) == 0.995 and abs(cert.witness.state[1]) == 0.5


@SETTINGS
@given(lim=joint_limits(), T=PERIODS, seed=st.integers(0, 2**31), spread=st.floats(0.05, 1.0),
       scheme=st.sampled_from(INTEGRATIONS))
def test_certificate_agrees_with_an_lp_check_of_every_vertex(lim: JointLimits, T: float,
                                                             seed: int, spread: float,
                                                             scheme: str) -> None:
    rng = np.random.default_rng(seed)
    pts = np.stack([lim.q_mean + 0.5 * lim.q_range * spread * rng.uniform(-1, 1, 8),
                    0.5 * (lim.v_max + lim.v_min)
                    + 0.5 * (lim.v_max - lim.v_min) * spread * rng.uniform(-1, 1, 8)], axis=1)
    try:
        poly = ConvexPolygon.from_vertices(pts[ConvexHull(pts).vertices])
    except Exception:
        return
    cert = certify_polygon(poly, lim, T, tol=0, integration=scheme)
    refs = [lp_interval(poly, lim, x, T, integration=scheme) for x in poly.vertices]
    grid = 1e-4 * (lim.a_max - lim.a_min)
    if cert.worst_margin > grid:
        assert all(r is not None for r in refs)
    if cert.worst_margin < -grid:
        k = cert.worst_vertex
        assert refs[k] is None or refs[k][1] - refs[k][0] < grid


@settings(max_examples=25, deadline=None)
@given(lim=wild_joint_limits(), T=wild_periods, h=st.integers(2, 12), seed=st.integers(0, 2**31),
       scheme=st.sampled_from(INTEGRATIONS))
def test_every_state_of_a_certified_set_has_a_non_empty_runtime_interval(
        lim: JointLimits, T: float, h: int, seed: int, scheme: str) -> None:
    poly = sampled_polygon(lim, h, T, integration=scheme)
    cert = certify_polygon(poly, lim, T, integration=scheme)
    assert cert.viable
    # Convex combinations of the checked states (just outside the certified set), its boundary
    # above all: the runtime interval must be non-empty there, exactly, in floating point.
    rng = np.random.default_rng(seed)
    w = rng.dirichlet(np.full(len(cert.vertices), 0.2), size=300)
    pts = np.vstack([w @ cert.vertices, cert.vertices])
    lo, hi = admissible_interval(poly, lim, pts, T, integration=scheme)
    assert np.all(lo <= hi), (lo - hi).max()
    assert inside(poly, lim, w @ poly.vertices, T).all()
    assert not inside(poly, lim, cert.vertices, T).any()


@SETTINGS
@given(lim=joint_limits(), T=st.one_of(st.none(), PERIODS), h=st.integers(2, 12))
def test_a_certified_polygon_lies_inside_the_maximal_set(lim: JointLimits, T: float | None,
                                                         h: int) -> None:
    poly = optimal_polygon(lim, h) if T is None else sampled_polygon(lim, h, T)
    cert = certify_polygon(poly, lim, T)
    assert cert.viable and cert.in_maximal
    assert contained_in_maximal(poly, lim, T)
    if T is not None:
        vel = sampled_polygon(lim, h, T, integration="velocity")
        assert contained_in_maximal(vel, lim, T, integration="velocity")


@SETTINGS
@given(lim=joint_limits(), h=st.integers(2, 20))
def test_continuous_time_check_accepts_the_optimal_polygon_and_eq_8(lim: JointLimits,
                                                                    h: int) -> None:
    assert certify_polygon(optimal_polygon(lim, h), lim, None).viable
    assert certify_polygon(linear_set(lim), lim, None).viable


def test_continuous_time_check_rejects_an_edge_the_velocity_crosses_outward() -> None:
    lim = JointLimits.symmetric(1.0, 1.0, 1.0)
    poly = ConvexPolygon.from_vertices([[-1, -0.5], [1, -0.5], [1, 0.5], [-1, 0.5]])
    cert = certify_polygon(poly, lim, None)
    assert not cert.viable and cert.mode == "continuous"
    assert cert.witness is not None and cert.witness.state == (-1.0, -0.5)
    assert cert.witness.reason == ("no admissible acceleration points into the polygon at "
                                   "vertex 0 (q = -1, qd = -0.5): the velocity carries the "
                                   "state out through edge 3 whatever the acceleration")
    assert cert.margins[0] == cert.margins[2] == -np.inf
    np.testing.assert_allclose(cert.margins[[1, 3]], 1.0, rtol=1e-8)
    lim_cone = certify_polygon(paper_counter_example(ur10_joint1()), ur10_joint1(), None)
    assert lim_cone.witness is not None
    assert "requires u in [-inf, -12] rad/s^2, which misses the acceleration limits [-6, 6]" \
        in lim_cone.witness.reason


def test_vertex_outside_the_limits_is_a_witness_with_an_infinite_margin() -> None:
    lim = JointLimits.symmetric(1.0, 1.0, 1.0)
    poly = ConvexPolygon.from_vertices([[-0.5, -0.1], [1.5, -0.1], [-0.5, 0.1]])
    cert = certify_polygon(poly, lim, 0.01, tol=0)
    assert not cert.viable and cert.worst_margin == -np.inf
    assert cert.witness is not None
    assert cert.witness.reason == ("vertex 1 (q = 1.5, qd = -0.1) lies outside the position "
                                   "limits [-1, 1] rad")
    assert cert.to_dict()["worst_margin"] is None


def test_polygon_read_back_from_json_rounding_is_still_certified() -> None:
    poly = sampled_polygon(ur10_joint1(), 5, MPC_PERIOD)
    data = json.loads(json.dumps(poly.to_dict()))
    again = ConvexPolygon.from_halfplanes(data["A"], data["b"])
    assert certify_polygon(again, ur10_joint1(), MPC_PERIOD).viable
    assert certify_polygon(again, ur10_joint1(), MPC_PERIOD, tol=0).viable


def test_certificate_serialises_to_strict_json_with_the_documented_keys() -> None:
    cert = certify_polygon(optimal_polygon(SLOW, 4), SLOW, 0.008, tol=0)
    data = json.loads(json.dumps(cert.to_dict(), allow_nan=False))
    assert {"viable", "worst_margin", "vertices_checked", "witness", "integration",
            "tolerance"} <= set(data)
    assert data["viable"] is False and data["vertices_checked"] == 10
    assert set(data["witness"]) >= {"state", "reason"} and len(data["witness"]["state"]) == 2
    assert data["integration"] == "acceleration" and data["tolerance"] == {"q": 0.0, "v": 0.0}
    ok = certify_polygon(sampled_polygon(SLOW, 2, 0.008), SLOW, 0.008).to_dict()
    assert ok["viable"] is True and ok["witness"] is None and ok["tolerance"]["q"] > 0


def test_certificate_prints_verdict_margin_and_witness() -> None:
    text = str(certify_polygon(optimal_polygon(SLOW, 4), SLOW, 0.008, tol=0))
    assert text.splitlines()[0] == ("NOT VIABLE for sampling period T = 0.008 s, acceleration "
                                    "integration")
    assert "vertices checked: 10" in text and "witness: no admissible acceleration" in text
    good = certify_polygon(optimal_polygon(SLOW, 4), SLOW, None)
    assert isinstance(good, Certificate) and bool(good)
    assert str(good).splitlines()[0] == "VIABLE for continuous time (Nagumo)"


def test_certify_rejects_a_non_polygon_and_a_bad_tolerance_by_name() -> None:
    lim = ur10_joint1()
    with pytest.raises(SetError, match=r"^polygon must be a ConvexPolygon, got list$"):
        certify_polygon([[0, 0]], lim, 0.008)  # type: ignore[arg-type]
    with pytest.raises(SetError, match=r"^tol must be a number in \[0, 1e-3\], got -1$"):
        certify_polygon(optimal_polygon(lim, 2), lim, 0.008, tol=-1)
    with pytest.raises(SetError, match=r"^period must be > 0, got -0.5$"):
        certify_polygon(optimal_polygon(lim, 2), lim, -0.5)
    with pytest.raises(SetError, match=r"^period must be in \[1e-06, 10\] s \(the supported "
                                       r"range\), got 1e\+300$"):
        certify_polygon(optimal_polygon(lim, 2), lim, 1e300)
    with pytest.raises(SetError, match=r"^integration must be one of acceleration, velocity, "
                                       r"got 'euler'$"):
        certify_polygon(optimal_polygon(lim, 2), lim, 0.008, integration="euler")
    with pytest.raises(LimitsError, match=r"^limits must be a JointLimits \(or a dict with "):
        certify_polygon(optimal_polygon(lim, 2), None, 0.008)  # type: ignore[arg-type]
