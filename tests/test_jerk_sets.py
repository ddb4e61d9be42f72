"""Third-order sets: the minimal peak against brute force, Ruckig and an LP; the maximal set."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

from viability.errors import LimitsError, SetError
from viability.limits import JerkLimits
from viability.sets.jerk import (
    JerkMaximalSet,
    JerkPolytope,
    dip_gain,
    peak_gain,
    rest_profile,
    va_boundary,
)


@st.composite
def jerk_limits(draw: st.DrawFn) -> JerkLimits:
    """Random asymmetric jerk limits (ranges long enough for the braking distances)."""
    v_max = draw(st.floats(0.2, 3.0))
    a_max = draw(st.floats(1.0, 20.0))
    j_max = draw(st.floats(20.0, 5000.0))
    q_min = draw(st.floats(-3.0, 0.0))
    return JerkLimits(q_min=q_min, q_max=q_min + draw(st.floats(2.0, 6.0)), v_min=-v_max
                      * draw(st.floats(0.3, 3.0)), v_max=v_max,
                      a_min=-a_max * draw(st.floats(0.3, 3.0)), a_max=a_max,
                      j_min=-j_max * draw(st.floats(0.3, 3.0)), j_max=j_max)


def _state_in_w(draw: st.DrawFn, lim: JerkLimits) -> tuple[float, float]:
    a = draw(st.floats(lim.a_min, lim.a_max))
    v_hi = lim.v_max + (a * a / (2 * lim.j_min) if a > 0 else 0.0)
    v_lo = lim.v_min + (a * a / (2 * lim.j_max) if a < 0 else 0.0)
    assume(v_lo <= v_hi)  # W has states at this acceleration
    v = v_lo + (v_hi - v_lo) * draw(st.floats(0.0, 1.0))
    return v, a


def greedy_brute_force(lim: JerkLimits, v: float, a: float, dt: float) -> float:
    """Simulate the pointwise-lowest motion in small steps; its highest rise of q."""
    q = peak = 0.0
    for _ in range(10_000_000):
        a_low = max(lim.a_min, -np.sqrt(max(2 * lim.j_max * (v - lim.v_min), 0.0)))
        j = lim.j_min if a + lim.j_min * dt >= a_low else (a_low - a) / dt
        q += v * dt + a * dt * dt / 2 + j * dt**3 / 6
        v += a * dt + j * dt * dt / 2
        a += j * dt
        peak = max(peak, q)
        if v < 0 and a <= 0:
            return peak
    raise AssertionError("did not stop")


@settings(max_examples=25, deadline=None)
@given(st.data())
def test_peak_gain_matches_a_brute_force_simulation_of_the_greedy_motion(data) -> None:
    lim = data.draw(jerk_limits())
    v, a = _state_in_w(data.draw, lim)
    t_total = ((lim.v_max - lim.v_min) / -lim.a_min
               + 2 * (lim.a_max - lim.a_min) / min(-lim.j_min, lim.j_max))
    dt = t_total / 40_000  # a bounded number of brute-force steps
    # the brute force switches up to one step late: O(speed * dt) in position
    assert float(peak_gain(lim, v, a)) == pytest.approx(
        greedy_brute_force(lim, v, a, dt), rel=1e-6,
        abs=1e-9 + 4 * (lim.v_max - lim.v_min) * dt)


def lp_min_peak(lim: JerkLimits, v0: float, a0: float, dt: float, K: int) -> float | None:
    """Smallest peak of q over K steps of held jerk (bounds at the samples), by LP."""
    # variables: jerks j_0..j_{K-1}, then the peak s
    idx = np.arange(K)
    rows_q, rows_v, rows_a = [], [], []
    for k in range(1, K + 1):
        n = k - idx - 1
        on = idx < k
        rows_q.append(np.where(on, dt**3 * (1 / 6 + n / 2 + n * n / 2), 0.0))
        rows_v.append(np.where(on, dt * dt * (k - idx - 0.5), 0.0))
        rows_a.append(np.where(on, dt, 0.0))
    Gq, Gv, Ga = map(np.array, (rows_q, rows_v, rows_a))
    t = dt * np.arange(1, K + 1)
    q_free, v_free, a_free = v0 * t + a0 * t * t / 2, v0 + a0 * t, a0 + 0 * t
    A_ub = np.vstack([np.hstack([Gq, -np.ones((K, 1))]),
                      np.hstack([Gv, np.zeros((K, 1))]), np.hstack([-Gv, np.zeros((K, 1))]),
                      np.hstack([Ga, np.zeros((K, 1))]), np.hstack([-Ga, np.zeros((K, 1))])])
    b_ub = np.concatenate([-q_free, lim.v_max - v_free, v_free - lim.v_min,
                           lim.a_max - a_free, a_free - lim.a_min])
    A_eq = np.vstack([np.append(Gv[-1], 0.0), np.append(Ga[-1], 0.0)])  # rest at the end
    b_eq = np.array([-v_free[-1], -a_free[-1]])
    # scale: jerks by J, rows to unit norm (HiGHS dislikes dt^3-sized coefficients)
    J = max(-lim.j_min, lim.j_max)
    A_ub[:, :K] *= J
    A_eq[:, :K] *= J
    nu, ne = np.linalg.norm(A_ub, axis=1), np.linalg.norm(A_eq, axis=1)
    c = np.zeros(K + 1)
    c[-1] = 1.0
    res = linprog(c, A_ub=A_ub / nu[:, None], b_ub=b_ub / nu, A_eq=A_eq / ne[:, None],
                  b_eq=b_eq / ne, bounds=[(lim.j_min / J, lim.j_max / J)] * K + [(0.0, None)],
                  method="highs")
    return float(res.x[-1]) if res.status == 0 else None


@settings(max_examples=10, deadline=None)
@given(st.data())
def test_no_admissible_motion_peaks_lower_than_peak_gain_lp_brute_force(data) -> None:
    lim = data.draw(jerk_limits())
    v, a = _state_in_w(data.draw, lim)
    v_hi = lim.v_max + (a * a / (2 * lim.j_min) if a > 0 else 0.0)
    v_lo = max(lim.v_min + (a * a / (2 * lim.j_max) if a < 0 else 0.0), 0.0)
    assume(v_lo < 0.95 * v_hi)
    v = v_lo + data.draw(st.floats(0.0, 1.0)) * (0.95 * v_hi - v_lo)  # towards q_max, in W
    t_stop = v / -lim.a_min + 2 * (lim.a_max - lim.a_min) / min(-lim.j_min, lim.j_max)
    K = 160
    dt = 3 * t_stop / K
    lp = lp_min_peak(lim, v, a, dt, K)
    assert lp is not None
    d = float(peak_gain(lim, v, a))
    # the LP's motions are admissible up to their inter-sample excursions (O(dt^2) in q)
    slack = 2 * (abs(v) + lim.a_max * dt) * dt
    assert d <= lp + slack
    assert lp <= d + 20 * slack  # the discretised optimum approaches D+ as dt -> 0


def _ruckig_stop(lim: JerkLimits, v: float, a: float) -> tuple[float, float, float]:
    pytest.importorskip("ruckig")
    from viability.lab.bench.jerk import ruckig_stop

    return ruckig_stop(lim, v, a)


@settings(max_examples=60, deadline=None)
@given(st.data())
def test_time_optimal_stop_matches_ruckig_on_random_states(data) -> None:
    lim = data.draw(jerk_limits())
    lim = JerkLimits(**{**lim.to_dict(), "j_min": -lim.j_max})  # Ruckig: symmetric jerk
    v, a = _state_in_w(data.draw, lim)
    duration, distance, peak = _ruckig_stop(lim, v, a)
    mine_t, mine_d = rest_profile(lim, v, a)
    assert float(mine_t) == pytest.approx(duration, rel=1e-9, abs=1e-12)
    assert float(mine_d) == pytest.approx(distance, rel=1e-9, abs=1e-12)
    # braking through rest never rises higher than Ruckig's time-optimal stop does
    assert float(peak_gain(lim, v, a)) <= max(peak, 0.0) + 1e-12


def test_peak_gain_is_zero_at_rest_and_moving_away_and_mirrors_to_dip_gain() -> None:
    lim = JerkLimits(q_min=-1, q_max=2, v_min=-1, v_max=2, a_min=-3, a_max=4, j_min=-50,
                     j_max=70)
    assert peak_gain(lim, [0.0, -0.5, 0.0], [0.0, 0.0, -2.0]).tolist() == [0.0, 0.0, 0.0]
    assert float(dip_gain(lim, -0.7, 1.0)) == pytest.approx(
        float(peak_gain(lim.mirrored(), 0.7, -1.0)))
    # second-order limit: a huge jerk gives Eq. 7's v^2 / (2 |a_min|)
    fast = JerkLimits(**{**lim.to_dict(), "j_min": -1e8, "j_max": 1e8})
    assert float(peak_gain(fast, 1.5, 0.0)) == pytest.approx(1.5**2 / 6, rel=1e-5)


def test_maximal_set_volume_converges_and_matches_monte_carlo() -> None:
    lim = JerkLimits(q_min=-0.5, q_max=0.7, v_min=-1.2, v_max=1.0, a_min=-4, a_max=3,
                     j_min=-30, j_max=20)
    m = JerkMaximalSet(lim)
    v80, v320 = m.volume_quadrature(80), m.volume_quadrature(320)
    assert m.volume == pytest.approx(v320, rel=2e-5)
    assert v80 == pytest.approx(v320, rel=1e-3)
    rng = np.random.default_rng(1)
    lo = np.array([lim.q_min, lim.v_min, lim.a_min])
    hi = np.array([lim.q_max, lim.v_max, lim.a_max])
    x = lo + (hi - lo) * rng.random((400_000, 3))
    mc = float(np.mean(m.contains(x, tol=0.0))) * float(np.prod(hi - lo))
    assert mc == pytest.approx(m.volume, rel=0.01)


def test_outer_bound_is_the_maximal_set_lp_feasibility_brute_force() -> None:
    """2 % inside the bound an LP finds a braking motion; 2 % outside none exists."""
    lim = JerkLimits(q_min=-2, q_max=2, v_min=-1.2, v_max=1.0, a_min=-4, a_max=3, j_min=-30,
                     j_max=20)
    m = JerkMaximalSet(lim)
    rng = np.random.default_rng(2)
    checked = 0
    while checked < 12:
        v, a = rng.uniform(0.05, 0.95), rng.uniform(-3.5, 2.5)
        if va_boundary(lim, v, a) > -1e-3:
            continue
        d = float(peak_gain(lim, v, a))
        K = 160
        lp = lp_min_peak(lim, v, a, 3 * (v / 4 + 0.5) / K, K)
        assert lp is not None
        assert 0.98 * d - 1e-4 <= lp <= 1.02 * d + 1e-4
        inside = [lim.q_max - 1.02 * d - 1e-4, v, a]
        outside = [lim.q_max - 0.98 * d + 1e-4, v, a]
        assert m.contains(inside, tol=0.0) and not m.contains(outside, tol=0.0)
        checked += 1


def test_jerk_limits_validate_with_one_clear_message() -> None:
    with pytest.raises(LimitsError, match=r"^j_min must be < 0, got 1.0$"):
        JerkLimits(q_min=-1, q_max=1, v_min=-1, v_max=1, a_min=-1, a_max=1, j_min=1, j_max=1)
    with pytest.raises(LimitsError, match=r"^j_max must be > 0, got -2.0$"):
        JerkLimits.symmetric(1, 1, 1, -2)
    with pytest.raises(LimitsError, match=r"^a_max must be > 0, got 0.0$"):
        JerkLimits.symmetric(1, 1, 0, 2)
    with pytest.raises(LimitsError, match="jerk limits dict is missing j_min, j_max"):
        JerkLimits.from_dict({"q_min": -1, "q_max": 1, "v_min": -1, "v_max": 1, "a_min": -1,
                              "a_max": 1})
    lim = JerkLimits.from_bounds(q_max=2, v_max=1, a_max=3, j_max=40, q_min=-1, j_min=-10)
    assert JerkLimits.from_dict(lim.to_dict()) == lim
    assert lim.lifted.q_range == pytest.approx(2.0) and lim.lifted.a_min == -10
    assert lim.mirrored().mirrored() == lim


def test_hull_polytope_has_unit_rows_contains_its_vertices_and_rejects_flat_input() -> None:
    lim = JerkLimits.symmetric(1, 1, 1, 10)
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [0.2, 0.2, 0.2]], float)
    P = JerkPolytope.hull(pts, lim)
    np.testing.assert_allclose(np.linalg.norm(P.A, axis=1), 1.0)
    assert P.contains(pts, tol=1e-12).all()
    assert P.volume == pytest.approx(1 / 6)
    with pytest.raises(SetError, match="points must span a 3-D polytope"):
        JerkPolytope.hull(pts[:, :] * [1, 1, 0], lim)


def test_stacked_polytopes_accept_exactly_the_states_every_joint_accepts() -> None:
    from viability.sets.jerk import stack_polytopes

    rng = np.random.default_rng(4)
    lims = [JerkLimits.symmetric(1, 1, 1, 10), JerkLimits.symmetric(2, 1, 3, 10)]
    polys = [JerkPolytope.hull(rng.normal(size=(12, 3)) * [1, 0.5, 0.5], li) for li in lims]
    A, b, rows = stack_polytopes(polys)
    assert rows == (slice(0, len(polys[0].b)), slice(len(polys[0].b), len(b)))
    x = rng.normal(size=(500, 2, 3)) * 0.4
    stacked = np.concatenate([x[:, :, 0], x[:, :, 1], x[:, :, 2]], axis=1)
    each = np.all([p.contains(x[:, i]) for i, p in enumerate(polys)], axis=0)
    assert ((stacked @ A.T <= b).all(axis=1) == each).all()
    assert 0 < each.sum() < 500
    with pytest.raises(SetError, match="polytopes must hold at least one polytope, got 0"):
        stack_polytopes([])
