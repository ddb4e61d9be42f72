"""Properties of the viable sets: convexity, containment, continuous-time viability, area."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from tests.strategies import joint_limits, short_joint_limits
from viability.errors import SetError
from viability.limits import JointLimits
from viability.paper import ur10_joint1
from viability.sets import (
    ConvexPolygon,
    MaximalSet,
    linear_set,
    optimal_polygon,
    quarter_area_ratio,
)
from viability.sets.chain import unit_shape

SETTINGS = settings(max_examples=60, deadline=None)


def nagumo_violation(poly: ConvexPolygon, lim: JointLimits) -> float:
    """Largest tangent-condition violation over the vertices (<= 0: viable in continuous time).

    At a vertex x = (q, v) with adjacent outward normals n1, n2 some u in [a_min, a_max] must
    satisfy n_i . (v, u) <= 0 for both edges; along an edge the condition is affine in x, so
    the vertices decide it.
    """
    worst = -np.inf
    m = len(poly.vertices)
    for k, (_q, v) in enumerate(poly.vertices):
        lo, hi = lim.a_min, lim.a_max
        viol = -np.inf
        for n in (poly.A[k - 1], poly.A[k]):  # edges ending and starting at vertex k
            nq, nv = n
            if abs(nv) < 1e-15:
                viol = max(viol, nq * v)
            elif nv > 0:
                hi = min(hi, -nq * v / nv)
            else:
                lo = max(lo, -nq * v / nv)
        viol = max(viol, lo - hi)
        worst = max(worst, viol)
    assert m == len(poly.A)
    return float(worst)


def assert_convex_ccw(poly: ConvexPolygon) -> None:
    hull = ConvexHull(poly.vertices)
    assert len(hull.vertices) == len(poly.vertices)
    e = np.roll(poly.vertices, -1, axis=0) - poly.vertices
    cross = e[:, 0] * np.roll(e[:, 1], -1) - e[:, 1] * np.roll(e[:, 0], -1)
    assert (cross > 0).all()
    np.testing.assert_allclose(np.linalg.norm(poly.A, axis=1), 1.0)
    np.testing.assert_allclose(poly.area, hull.volume, rtol=1e-9)


@SETTINGS
@given(lim=st.one_of(joint_limits(), short_joint_limits()), h=st.integers(2, 20))
def test_polygon_is_convex_viable_and_inside_the_maximal_set(lim, h):
    poly = optimal_polygon(lim, h)
    assert_convex_ccw(poly)
    assert MaximalSet(lim).contains(poly.vertices, tol=1e-9 * (1 + lim.q_range)).all()
    assert nagumo_violation(poly, lim) <= 1e-9 * max(1.0, -lim.a_min, lim.a_max)
    assert poly.n_edges <= 2 * h + 2
    np.testing.assert_array_less(poly.vertices @ poly.A.T - poly.b[None, :], 1e-9)


@SETTINGS
@given(lim=st.one_of(joint_limits(), short_joint_limits()))
def test_area_never_decreases_with_h_and_tends_to_the_maximal_area(lim):
    areas = [optimal_polygon(lim, h).area for h in range(2, 21)]
    assert all(b >= a * (1 - 1e-12) for a, b in itertools.pairwise(areas))
    maximal = MaximalSet(lim).area
    assert areas[-1] <= maximal * (1 + 1e-12)
    assert optimal_polygon(lim, 400).area >= 0.995 * maximal


@SETTINGS
@given(lim=joint_limits())
def test_h2_is_equation_8_whenever_the_velocity_cap_is_reachable(lim):
    poly = optimal_polygon(lim, 2)
    if poly.upper.reaches_cap and poly.lower.reaches_cap:
        np.testing.assert_allclose(poly.area, linear_set(lim).area, rtol=1e-9)


@SETTINGS
@given(lim=short_joint_limits(), h=st.integers(2, 12))
def test_short_joints_never_reach_the_cap_yet_stay_viable(lim, h):
    poly = optimal_polygon(lim, h)
    assert not poly.upper.reaches_cap
    assert poly.upper.v_top < lim.v_max
    assert poly.upper.offsets[-1] <= lim.q_range
    assert nagumo_violation(poly, lim) <= 1e-9 * max(1.0, -lim.a_min, lim.a_max)


def test_the_optimal_shape_satisfies_the_tightness_inequality_used_in_the_proof():
    # chain.py's proof needs 3 E(s) >= c(s) for the optimal shape of every m.
    for m in range(1, 2001):
        _, c, e = unit_shape(m)
        assert 3 * e >= c
        assert e > 1 / 6


def test_linear_set_matches_equation_8_on_the_ur10_joint():
    lim = ur10_joint1(6.0)
    p = linear_set(lim)
    # Corner of Eq. 8 at the velocity cap: q = q_max - v_max^2/|a_min|.
    corner = [lim.q_max - lim.v_max**2 / 6.0, lim.v_max]
    assert np.min(np.linalg.norm(p.vertices - corner, axis=1)) < 1e-12
    assert quarter_area_ratio(p, lim) == pytest.approx(0.91390, abs=5e-6)


def test_maximal_set_area_is_exact():
    lim = JointLimits(q_min=-1, q_max=2, v_min=-0.5, v_max=1.0, a_min=-2.0, a_max=1.0)
    # Monte Carlo against the closed form (seeded, 4e5 samples: 3-sigma ~ 0.5 %).
    rng = np.random.default_rng(0)
    x = np.column_stack([rng.uniform(-1, 2, 400_000), rng.uniform(-0.5, 1.0, 400_000)])
    mc = MaximalSet(lim).contains(x).mean() * 3 * 1.5
    assert MaximalSet(lim).area == pytest.approx(mc, rel=5e-3)


def test_maximal_set_boundary_states_are_on_the_boundary():
    lim = ur10_joint1(3.0)
    b = MaximalSet(lim).boundary(50)
    assert np.abs(MaximalSet(lim).margin(b)).max() < 1e-12


def test_bad_sides_are_rejected_with_the_value():
    lim = ur10_joint1()
    with pytest.raises(SetError, match=r"^sides must be in \[2, 2000\], got 1$"):
        optimal_polygon(lim, 1)
    with pytest.raises(SetError, match=r"^sides must be an integer, got 2.5$"):
        optimal_polygon(lim, 2.5)  # type: ignore[arg-type]


def test_polygon_from_halfplanes_drops_redundant_rows_and_orders_vertices():
    A = [[1, 0], [-1, 0], [0, 1], [0, -1], [1, 1], [2, 0]]
    b = [1, 1, 1, 1, 10, 5]
    p = ConvexPolygon.from_halfplanes(A, b)
    assert p.n_edges == 4 and p.area == pytest.approx(4.0)
    assert_convex_ccw(p)


@pytest.mark.parametrize(
    ("A", "b", "message"),
    [
        ([[1, 0], [-1, 0], [0, 1]], [1, 1, 1], "A x <= b must describe a bounded set"),
        ([[1, 0], [-1, 0], [0, 1], [0, -1]], [1, -2, 1, 1], "must describe a set with an"),
        ([[1, 0], [0, 0], [0, 1]], [1, 1, 1], "A must have no zero row, got row 1 = 0"),
        ([[1, 0]], [1], "A must have shape (m, 2) with m >= 3"),
    ],
)
def test_bad_halfplanes_are_reported(A, b, message):
    with pytest.raises(SetError) as info:
        ConvexPolygon.from_halfplanes(A, b)
    assert message in str(info.value)


def test_nonconvex_vertices_are_rejected():
    with pytest.raises(SetError, match="reflex vertex"):
        ConvexPolygon.from_vertices([[0, 0], [2, 0], [1, 0.2], [2, 2], [0, 2]])
