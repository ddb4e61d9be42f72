"""The vertex certificate (viability.jerk.certificate): certified polytopes, witnesses."""

from __future__ import annotations

import numpy as np
import pytest

from tests.jerk_cases import TEST_JOINT, T
from viability.jerk import (
    JerkMaximalSet,
    JerkPolytope,
    certify_polytope,
    dip_gain,
    peak_gain,
    sampled_polytope,
)


@pytest.fixture(scope="module")
def poly() -> JerkPolytope:
    return sampled_polytope(TEST_JOINT, sides=2, rings=1, period=T)


def test_polytope_is_certified_and_inside_the_maximal_set(poly: JerkPolytope) -> None:
    cert = certify_polytope(poly)
    assert cert.viable and cert.witness is None and cert.worst_margin >= 0
    assert certify_polytope(poly, tol=0.0).viable  # also the exact mathematical check
    assert JerkMaximalSet(TEST_JOINT).contains(poly.vertices, tol=1e-12).all()
    assert 0.5 < poly.volume_ratio() < 1.0
    d = poly.to_dict()
    assert {"A", "b", "vertices", "volume", "volume_ratio", "facets"} <= set(d)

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
