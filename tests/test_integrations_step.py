"""VelocityStep and JointLayout without any stack: the rows, the held velocity, the errors."""

from __future__ import annotations

import numpy as np
import pytest

from viability.integrations import IntegrationError, JointLayout, VelocityStep
from viability.io import example_path, robot_constraints

DT = 0.008


def _ur10(**kw):
    return robot_constraints(example_path("ur10"), example_path("ur10", "limits"), period=DT,
                             integration="velocity", **kw)


def _layout(rc, nq=8, nv=8):
    """The UR10's joints at q / v indices 7, 6, ..., 2 of 8-vectors (out of order, gaps)."""
    idx = np.arange(rc.n)[::-1] + 2
    return JointLayout(rc.names, idx, idx, nq=nq, nv=nv)


def test_rows_are_the_velocity_box_scattered_to_the_stacks_indices() -> None:
    rc = _ur10()
    step = VelocityStep(rc, _layout(rc))
    q, v = np.linspace(-1, 1, 8), np.linspace(-0.5, 0.5, 8)
    step.reset(v)
    G, h = step.inequalities(q, DT)
    idx = np.arange(6)[::-1] + 2
    lo, hi = step.bounds.velocity_box(np.r_[q[idx], v[idx]])
    np.testing.assert_array_equal(G, np.vstack([np.eye(8)[idx], -np.eye(8)[idx]]))
    np.testing.assert_array_equal(h, np.r_[DT * hi, -DT * lo])
    assert not G[:, :2].any() and not G.flags.writeable


def test_held_velocity_starts_at_rest_and_is_replaced_by_the_integrated_one() -> None:
    rc = _ur10()
    step = VelocityStep(rc, _layout(rc))
    assert not step.velocity.any()
    q = np.zeros(8)
    step.inequalities(q, DT)
    v = np.full(8, 0.01)
    step.set_last_integration(v, DT)
    np.testing.assert_array_equal(step.velocity, v)
    step.inequalities(q + DT * v, DT)
    step.reset()
    assert not step.velocity.any() and step.outside == ()


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"q_index": [0, 1], "v_index": [0, 1]},
     "q_index and v_index must have shape (6,) (one per name), got (2,) and (2,)"),
    ({"v_index": [0, 0, 1, 2, 3, 4]}, "v_index must be distinct, got [0, 0, 1, 2, 3, 4]"),
    ({"v_index": [0, 1, 2, 3, 4, 9]},
     "indices must lie in q (nq=6) and v (nv=6), got q_index=[0, 1, 2, 3, 4, 5], "
     "v_index=[0, 1, 2, 3, 4, 9]"),
])
def test_a_bad_layout_is_one_error_naming_the_indices(kwargs: dict, message: str) -> None:
    rc = _ur10()
    args = {"q_index": list(range(6)), "v_index": list(range(6)), **kwargs}
    with pytest.raises(IntegrationError) as e:
        JointLayout(rc.names, nq=6, nv=6, **args)
    assert str(e.value) == message


def test_bad_arguments_are_named() -> None:
    rc = _ur10()
    step = VelocityStep(rc, _layout(rc))
    with pytest.raises(IntegrationError, match=r"^configuration q must have shape \(8,\), "
                                               r"got \(6,\)$"):
        step.inequalities(np.zeros(6), DT)
    with pytest.raises(IntegrationError, match=r"got dt='0.008'"):
        step.inequalities(np.zeros(8), "0.008")  # type: ignore[arg-type]
    with pytest.raises(IntegrationError, match=r"with non-finite entries$"):
        step.set_last_integration(np.full(8, np.nan), DT)
    sub = rc.select(["elbow_joint"])
    with pytest.raises(IntegrationError, match=r"^layout names"):
        VelocityStep(sub, _layout(rc))
    with pytest.raises(IntegrationError, match=r"^layout must be a JointLayout, got tuple$"):
        VelocityStep(rc, ())  # type: ignore[arg-type]


def test_uncertified_joints_are_refused_with_their_names(
        monkeypatch: pytest.MonkeyPatch) -> None:
    from viability.io.robot import JointConstraints

    rc = _ur10()
    monkeypatch.setattr(JointConstraints, "certified", property(lambda self: False))
    with pytest.raises(IntegrationError) as e:
        VelocityStep(rc, _layout(rc))
    assert str(e.value) == (f"joints {', '.join(rc.names)} are not certified for period "
                            "0.008 s (see their certificate's witness)")
