"""Stacking per-joint polygons into one A x <= b on x = (q_1..q_n, qd_1..qd_n)."""

import numpy as np
import pytest
import scipy.sparse as sp

from viability.errors import SetError
from viability.limits import JointLimits
from viability.paper import ur10_limits
from viability.sets import VelocityBand, optimal_polygon, robot_polygons, stack


def test_stacked_rows_act_on_each_joints_position_and_velocity_columns():
    lim = ur10_limits()
    polys = robot_polygons(lim, sides=4)
    c = stack(polys)
    n = lim.n
    assert sp.issparse(c.A) and c.A.shape == (sum(p.n_edges for p in polys), 2 * n)
    assert c.A.nnz <= 2 * c.A.shape[0]
    dense = c.dense()
    for i, (p, rows) in enumerate(zip(polys, c.rows, strict=True)):
        np.testing.assert_array_equal(dense[rows][:, [i, n + i]], p.A)
        others = np.delete(dense[rows], [i, n + i], axis=1)
        assert not others.any()
        np.testing.assert_array_equal(c.b[rows], p.b)
    assert c.names == lim.names


def test_stacked_membership_equals_every_joints_membership():
    lim = ur10_limits()
    polys = robot_polygons(lim, sides=3)
    c = stack(polys)
    rng = np.random.default_rng(1)
    x = np.column_stack([rng.uniform(-3.2, 3.2, (500, 6)), rng.uniform(-3.2, 3.2, (500, 6))])
    per_joint = np.all([p.contains(x[:, [i, 6 + i]]) for i, p in enumerate(polys)], axis=0)
    np.testing.assert_array_equal(c.contains(x), per_joint)
    assert c.to_dict()["joints"][0]["name"] == "shoulder_pan"


def test_stack_accepts_a_velocity_band_between_polygons():
    arm = optimal_polygon(JointLimits.symmetric(q=2.0, v=1.0, a=3.0, name="arm"), 3)
    tool = optimal_polygon(JointLimits.symmetric(q=0.5, v=0.2, a=1.0, name="tool"), 2)
    band = VelocityBand(-4.0, 3.0)
    c = stack([arm, band, tool])
    assert c.names == ("arm", "joint2", "tool") and c.polygons[1] is band
    assert c.A.shape == (arm.n_edges + 2 + tool.n_edges, 6)
    assert c.rows[1] == slice(arm.n_edges, arm.n_edges + 2)
    dense = c.dense()
    np.testing.assert_array_equal(dense[c.rows[1]], [[0, 0, 0, 0, 1, 0], [0, 0, 0, 0, -1, 0]])
    np.testing.assert_array_equal(c.b[c.rows[1]], [3.0, 4.0])
    rng = np.random.default_rng(2)
    span = np.array([2.5, 1e6, 0.6, 1.3, 5.0, 0.25])  # the band's position is free
    x = rng.uniform(-1.0, 1.0, (400, 6)) * span
    sets = (arm, band, tool)
    per_joint = np.all([s.contains(x[:, [i, 3 + i]]) for i, s in enumerate(sets)], axis=0)
    assert per_joint.any() and not per_joint.all()
    np.testing.assert_array_equal(c.contains(x), per_joint)
    joints = c.to_dict()["joints"]
    assert "limits" not in joints[1] and joints[1]["A"] == [[0.0, 1.0], [0.0, -1.0]]
    assert joints[0]["limits"] == arm.limits.to_dict()


def test_stack_rejects_an_empty_list():
    with pytest.raises(SetError, match=r"^polygons must hold at least one polygon, got 0$"):
        stack([])


def test_vectorised_polygon_arrays_equal_the_per_joint_polygons():
    from viability.limits import RobotLimits
    from viability.sets import optimal_polygon
    from viability.sets.polygon import polygon_arrays

    rng = np.random.default_rng(3)
    lo = rng.uniform(-3, 0, 50)
    lim = RobotLimits(q_min=lo, q_max=lo + rng.uniform(1e-3, 4, 50),
                      v_min=-rng.uniform(0.1, 3, 50), v_max=rng.uniform(0.1, 3, 50),
                      a_min=-rng.uniform(0.5, 20, 50), a_max=rng.uniform(0.5, 20, 50))
    for h in (2, 5):
        A, b, v = polygon_arrays(lim, h)
        for i, joint in enumerate(lim):
            p = optimal_polygon(joint, h)
            np.testing.assert_allclose(A[i], p.A, atol=1e-12)
            np.testing.assert_allclose(b[i], p.b, atol=1e-12)
            np.testing.assert_allclose(v[i], p.vertices, atol=1e-12)
