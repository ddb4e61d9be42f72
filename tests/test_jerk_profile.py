"""Braking profiles (viability.jerk.profile): the minimal peak against brute force, Ruckig, LP."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from tests.jerk_cases import _state_in_w, jerk_limits, lp_min_peak
from viability.jerk import JerkLimits, dip_gain, peak_gain, rest_profile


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
