"""The runtime (viability.jerk.step): closed loops on the runtime interval, the braking law."""

from __future__ import annotations

import numpy as np
import pytest

from tests.jerk_cases import TEST_JOINT, T
from viability.jerk import JerkPolytope, JerkStepBounds, sampled_polytope
from viability.lab.demos.jerk import _extremes


@pytest.fixture(scope="module")
def poly() -> JerkPolytope:
    return sampled_polytope(TEST_JOINT, sides=2, rings=1, period=T)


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
