"""VelocityStep and JointLayout without any stack: the rows, the held velocity, the errors."""

from __future__ import annotations

import numpy as np
import pytest

from viability.certify import StepBounds
from viability.errors import SetError
from viability.integrations import (
    IntegrationError,
    JointLayout,
    StaleVelocityError,
    VelocityStep,
)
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


def _bounds(scheme: str) -> StepBounds:
    rc = robot_constraints(example_path("ur10"), example_path("ur10", "limits"), period=DT,
                           integration=scheme)
    return StepBounds(rc.polygons, rc.limits, DT, integration=scheme)


@pytest.mark.parametrize("scheme", ["acceleration", "velocity"])
def test_step_bounds_project_clips_to_the_box_and_says_how_far(scheme: str) -> None:
    sb = _bounds(scheme)
    x = np.r_[np.linspace(-1.0, 1.0, 6), np.linspace(-0.5, 0.5, 6)]
    wish = np.array([-100.0, 100.0, 0.0, -100.0, 100.0, 0.0])
    for project, box in ((sb.project_acceleration, sb.acceleration_box),
                         (sb.project_velocity, sb.velocity_box)):
        lo, hi = box(x)
        w = np.where(wish > 0, wish, np.where(wish < 0, wish, 0.5 * (lo + hi)))
        out, moved, braked = project(x, w)
        np.testing.assert_array_equal(out, np.clip(w, lo, hi))
        assert out[[0, 3]].tolist() == lo[[0, 3]].tolist()
        assert out[[1, 4]].tolist() == hi[[1, 4]].tolist()
        assert moved == float(np.max(np.abs(out - w))) > 90.0
        assert not braked.any() and braked.shape == (6,)
        again, none, _ = project(x, out)  # already in the box: unchanged
        np.testing.assert_array_equal(again, out)
        assert none == 0.0


@pytest.mark.parametrize("scheme", ["acceleration", "velocity"])
def test_step_bounds_project_brakes_a_joint_outside_its_set(scheme: str) -> None:
    sb = _bounds(scheme)
    x = np.zeros(12)
    x[2], x[8] = sb.limits.q_max[2] - 1e-3, 2.0  # the elbow, fast, just below its limit
    assert not sb.inside(x)[2] and sb.inside(x)[[0, 1, 3, 4, 5]].all()
    u, _, braked = sb.project_acceleration(x, np.zeros(6))
    assert braked.tolist() == [False, False, True, False, False, False]
    assert u[2] == sb.braking(x)[2] == sb.limits.a_min[2]
    v, _, braked_v = sb.project_velocity(x, np.zeros(6))
    assert braked_v.tolist() == braked.tolist() and v[2] == 2.0 + DT * u[2]


def test_step_bounds_project_names_a_bad_input() -> None:
    sb = _bounds("velocity")
    x = np.zeros(12)
    with pytest.raises(SetError, match=r"^u must be an array of shape \(6,\), got "
                                       r"shape \(5,\)$"):
        sb.project_acceleration(x, np.zeros(5))
    with pytest.raises(SetError, match=r"^u must be an array of 6 real numbers, got"):
        sb.project_acceleration(x, np.full(6, 1j))
    with pytest.raises(SetError, match=r"^x must be the stacked state"):
        sb.project_acceleration(np.zeros(6), np.zeros(6))


@pytest.mark.parametrize("scheme", ["acceleration", "velocity"])
def test_step_bounds_project_brakes_the_joints_of_a_failed_solve(scheme: str) -> None:
    sb = _bounds(scheme)
    x = np.r_[np.linspace(-1.0, 1.0, 6), np.linspace(-0.5, 0.5, 6)]
    stop = sb.braking(x)
    for project, box, safe in ((sb.project_acceleration, sb.acceleration_box, stop),
                               (sb.project_velocity, sb.velocity_box, x[6:] + DT * stop)):
        lo, hi = box(x)
        mid = 0.5 * (lo + hi)
        w = mid.copy()
        w[[1, 4]] = [np.nan, -np.inf]
        out, moved, braked = project(x, w)
        assert braked.tolist() == [False, True, False, False, True, False]
        assert moved == np.inf
        np.testing.assert_array_equal(out[[1, 4]], safe[[1, 4]])
        assert ((lo <= out) & (out <= hi)).all()  # the braking law is admissible inside
        np.testing.assert_array_equal(out[[0, 2, 3, 5]], mid[[0, 2, 3, 5]])


def test_velocity_step_project_reuses_the_box_of_the_rows_and_no_more() -> None:
    rc = _ur10()
    step = VelocityStep(rc, _layout(rc), velocity=np.full(8, 0.1))
    q = np.linspace(-1, 1, 8)
    G, h = step.inequalities(q, DT)
    wild = np.full(8, 50.0)
    v, moved = step.project(q, wild)
    idx = np.arange(6)[::-1] + 2
    hi = step.bounds.velocity_box(step.state(q))[1]
    np.testing.assert_array_equal(v[idx], hi)
    assert (G @ (DT * v) <= h).all()
    np.testing.assert_array_equal(v[:2], wild[:2])  # no rows: untouched
    assert moved == float(np.max(50.0 - hi)) > 40.0
    step.set_last_integration(v, DT)
    assert step.excess == 0.0
    q2 = q + DT * v
    v2, _ = step.project(q2, wild)  # a new state: its own box, not the cached one
    np.testing.assert_array_equal(v2[idx], step.bounds.velocity_box(step.state(q2))[1])
    step.set_last_integration(v2, DT)
    step.inequalities(q2 + DT * v2, DT)
    with pytest.raises(StaleVelocityError):
        step.project(q2 + 2 * DT * v2, v2)  # moved again without telling the limit
    with pytest.raises(IntegrationError, match=r"^velocity must be a finite array of shape "
                                               r"\(8,\)"):
        step.project(q2, np.zeros(6))


def test_velocity_step_project_turns_a_failed_solve_into_braking() -> None:
    rc = _ur10()
    step = VelocityStep(rc, _layout(rc), velocity=np.full(8, 0.1))
    q = np.linspace(-1, 1, 8)
    step.inequalities(q, DT)
    v, moved = step.project(q, np.full(8, np.nan))
    idx = np.arange(6)[::-1] + 2
    x = step.state(q)
    np.testing.assert_array_equal(v[idx], x[6:] + DT * step.bounds.braking(x))
    lo, hi = step.bounds.velocity_box(x)
    assert ((lo <= v[idx]) & (v[idx] <= hi)).all()
    assert v[:2].tolist() == [0.0, 0.0] and moved == np.inf  # no rows: stopped
