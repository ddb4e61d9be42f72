"""Polytopes (viability.jerk.polytope): hulls with unit rows, robot-level stacking."""

from __future__ import annotations

import numpy as np
import pytest

from viability.errors import SetError
from viability.jerk import JerkLimits, JerkPolytope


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
    from viability.jerk import stack_polytopes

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
