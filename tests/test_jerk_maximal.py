"""The maximal set (viability.jerk.maximal): its volume, and the outer bound against an LP."""

from __future__ import annotations

import numpy as np
import pytest

from tests.jerk_cases import lp_min_peak
from viability.jerk import JerkLimits, JerkMaximalSet, peak_gain, va_boundary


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
