"""The closed-form polygon against independent brute-force searches (global optimality)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.strategies import joint_limits, short_joint_limits
from viability.limits import JointLimits
from viability.sets import optimal_polygon
from viability.sets.geometry import shoelace_area


def upper_half_area(lim: JointLimits, h: int) -> float:
    return optimal_polygon(lim, h).clip_box(lim.q_min, lim.q_max, 0.0, lim.v_max)


def dp_best_upper_area(lim: JointLimits, m: int, grid: int = 160, tops: int = 48) -> float:
    """Best upper-half area over chains whose breakpoints lie on a grid (dynamic programming).

    Uses only the reduction that each sloped edge sits at its steepest viable slope (D' = w_k/a
    on (w_{k-1}, w_k]); the area of a chain topped by a horizontal edge at v_t is
    L v_t - sum_k [v_t w_k (w_k - w_{k-1}) - w_k (w_k^2 - w_{k-1}^2) / 2] / a. Every top height
    v_t on a grid of (0, v_max] and every ordered breakpoint sequence on a grid of [0, v_t] is
    searched; sequences whose chain does not fit in the range are discarded afterwards.
    """
    a, L = -lim.a_min, lim.q_range
    best = 0.0
    v_hi = min(lim.v_max, np.sqrt(2 * a * L))  # no viable state is faster (Eq. 7)
    for vt in np.linspace(v_hi / tops, v_hi, tops):
        w = np.linspace(0.0, vt, grid + 1)
        lo, hi = np.meshgrid(w, w, indexing="ij")  # lo = w_{k-1}, hi = w_k
        cost = (vt * hi * (hi - lo) - hi * (hi**2 - lo**2) / 2) / a
        width = hi * (hi - lo) / a
        cost = np.where(hi > lo, cost, np.inf)
        val = np.full(grid + 1, np.inf)
        val[0], dist = 0.0, np.zeros(grid + 1)
        for _ in range(m):
            tot = val[:, None] + cost
            arg = np.argmin(tot, axis=0)
            dist = dist[arg] + width[arg, np.arange(grid + 1)]
            val = tot[arg, np.arange(grid + 1)]
        if np.isfinite(val[-1]) and dist[-1] <= L:
            best = max(best, L * vt - val[-1])
    return best


@settings(max_examples=25, deadline=None)
@given(lim=st.one_of(joint_limits(), short_joint_limits()), m=st.integers(1, 6))
def test_closed_form_beats_every_grid_chain_and_the_grid_converges_to_it(lim, m):
    ours = upper_half_area(lim, m + 1)
    dp = dp_best_upper_area(lim, m)
    assert ours >= dp * (1 - 1e-12)
    assert dp >= ours * (1 - 2e-2)


def test_dp_gap_shrinks_as_the_grid_is_refined():
    lim = JointLimits.symmetric(q=3.14, v=2.16, a=3.0)
    ours = upper_half_area(lim, 4)
    gaps = [ours - dp_best_upper_area(lim, 3, grid=g, tops=g // 4) for g in (24, 97, 301)]
    assert gaps[0] > gaps[1] > gaps[2] >= -1e-12
    assert gaps[2] < 1e-3 * ours


def raw_h3_best(lim: JointLimits, n: int = 36) -> float:
    """Exhaustive search over raw vertex coordinates of an h = 3 upper half (no theory used).

    The upper half is (q_max, 0) -> (x1, v1) -> (x2, vt) -> (q_min, vt) -> (q_min, 0). A
    candidate counts when it is convex, inside the box, and the braking tangent
    (v, a_min) points inwards at both ends of both sloped edges (the viability condition on
    every edge).
    """
    a_min, qmax, qmin = lim.a_min, lim.q_max, lim.q_min
    g = np.linspace(0, 1, n + 1)[1:]
    vt, v1f, x2f, x1f = np.meshgrid(g * lim.v_max, g[:-1], g, g, indexing="ij")
    v1 = v1f * vt
    x2 = qmin + x2f * (qmax - qmin)
    x1 = x2 + x1f * (qmax - x2)

    def inwards(xa, va, xb, vb):
        nq, nv = (va - vb), (xb - xa)  # outward normal of the CCW edge (xb,vb)->(xa,va)
        ok_a = nq * va + nv * a_min <= 1e-12
        ok_b = nq * vb + nv * a_min <= 1e-12
        return ok_a & ok_b

    ok = inwards(x1, v1, qmax, 0.0) & inwards(x2, vt, x1, v1)
    # convexity: slope of the upper edge flatter (in dq/dv) than the lower one
    ok &= (x1 - x2) * (v1 - 0.0) - (qmax - x1) * (vt - v1) >= -1e-12
    area = np.zeros_like(vt)
    pts = [np.broadcast_to(c, vt.shape) for c in (qmax, 0.0, x1, v1, x2, vt, qmin, vt, qmin, 0.0)]
    xs, ys = pts[0::2], pts[1::2]
    for i in range(5):
        j = (i + 1) % 5
        area = area + 0.5 * (xs[i] * ys[j] - xs[j] * ys[i])
    return float(np.max(np.where(ok, area, 0.0)))


@pytest.mark.parametrize(
    "lim",
    [
        JointLimits.symmetric(q=3.14, v=2.16, a=6.0),
        JointLimits.symmetric(q=3.14, v=2.16, a=3.0),
        JointLimits(q_min=-0.2, q_max=0.3, v_min=-1.0, v_max=3.0, a_min=-4.0, a_max=9.0),
    ],
)
def test_closed_form_h3_beats_an_exhaustive_search_over_raw_vertices(lim):
    ours = upper_half_area(lim, 3)
    raw = raw_h3_best(lim)
    assert ours >= raw * (1 - 1e-12)
    assert raw >= ours * 0.97
    assert shoelace_area([[0, 0], [1, 0], [0, 1]]) == 0.5
