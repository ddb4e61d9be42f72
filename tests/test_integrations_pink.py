"""pink: ViabilityLimit inside pink's own loop, on pinocchio's own vectors.

The rows sit on pinocchio's tangent indices by joint name (out-of-order Talos, continuous
Tiago wheels, the Panda's mimic finger); on the Panda of example-robot-data driven into joint
4's limit (viability.lab.demos.ik) they give no infeasible step and no violation where pink's
own limits and the boxes of Eqs. 4–6 go infeasible and overshoot; ``project`` makes OSQP at its
default tolerances safe on the UR5, leaves a free flyer's twist alone and brakes a joint outside
its set.
"""

from __future__ import annotations

import importlib
import sys
import warnings
from types import SimpleNamespace

import numpy as np
import pytest

from viability.integrations import IntegrationError, StaleVelocityError
from viability.io import example_robots, robot_constraints
from viability.io.pinocchio import build_model

pin = pytest.importorskip("pinocchio")
pink = pytest.importorskip("pink")
URDFS = example_robots()
pytestmark = pytest.mark.skipif("panda.urdf" not in URDFS,
                                reason="example-robot-data is not installed")

from viability.integrations.errors import MissingExtraError, SolverToleranceWarning  # noqa: E402
from viability.integrations.pink import ViabilityLimit  # noqa: E402
from viability.lab.demos.ik import (  # noqa: E402
    PANDA_ACCELERATIONS,
    Q0,
    QUICK_STEPS,
    panda_constraints,
    panda_urdf,
    reference,
    run_stack,
)

DT = 0.008


def _robot(name: str, scheme: str = "velocity"):
    rc = robot_constraints(URDFS[name], default_acceleration=10.0, sides=3, period=DT,
                           integration=scheme)
    return rc, build_model(rc.description.model)


def _stacked(rc, model, q, v) -> np.ndarray:
    """x = (q_1..q_n, qd_1..qd_n) by name, independently of the limit (continuous: 0)."""
    x = np.zeros(2 * rc.n)
    for i, name in enumerate(rc.names):
        joint = model.joints[model.getJointId(name)]
        x[i] = q[joint.idx_q] if joint.nq == 1 else 0.0
        x[rc.n + i] = v[joint.idx_v]
    return x


@pytest.mark.parametrize("name", ["talos_full_v2.urdf", "tiago.urdf", "panda.urdf"])
def test_rows_sit_on_pinocchio_tangent_indices_by_joint_name(name: str) -> None:
    rc, model = _robot(name)
    rng = np.random.default_rng(3)
    pin.seed(3)
    q = pin.randomConfiguration(model)
    v = rng.uniform(-0.05, 0.05, model.nv)  # slow: every state inside its set
    limit = ViabilityLimit(model, rc, velocity=v)
    G, h = limit.compute_qp_inequalities(SimpleNamespace(q=q), DT)
    assert G.shape == (2 * rc.n, model.nv) and limit.outside == ()
    idx = [int(model.joints[model.getJointId(n)].idx_v) for n in rc.names]
    np.testing.assert_array_equal(limit.indices, idx)
    np.testing.assert_array_equal(G[:rc.n], np.eye(model.nv)[idx])
    np.testing.assert_array_equal(G[rc.n:], -np.eye(model.nv)[idx])
    lo, hi = limit.step.bounds.velocity_box(_stacked(rc, model, q, v))
    np.testing.assert_array_equal(h, np.r_[DT * hi, -DT * lo])
    free = sorted(set(range(model.nv)) - set(idx))  # mimic, locked, skipped: no rows
    assert not G[:, free].any()


def test_continuous_joints_ignore_their_cos_sin_and_mimic_fingers_get_no_rows() -> None:
    rc, model = _robot("tiago.urdf")
    limit = ViabilityLimit(model, rc)
    wheel = rc.names.index("wheel_left_joint")
    assert limit.step.layout.q_index[wheel] == -1
    q_a, q_b = pin.neutral(model), pin.neutral(model)
    j = model.joints[model.getJointId("wheel_left_joint")]
    q_b[j.idx_q:j.idx_q + 2] = [0.0, 1.0]  # the wheel turned by 90 degrees
    h_a = limit.compute_qp_inequalities(SimpleNamespace(q=q_a), DT)[1]
    limit.reset()
    np.testing.assert_array_equal(h_a, limit.compute_qp_inequalities(SimpleNamespace(q=q_b),
                                                                      DT)[1])
    rc_p, model_p = _robot("panda.urdf")
    assert "panda_finger_joint2" in rc_p.description.skipped
    mimic = model_p.joints[model_p.getJointId("panda_finger_joint2")].idx_v
    assert not ViabilityLimit(model_p, rc_p).projection_matrix[:, mimic].any()


def test_in_pinks_loop_viability_has_no_infeasible_step_nor_violation_where_pinks_own_fail(
        ) -> None:
    runs = {v: run_stack("pink", v, QUICK_STEPS).metrics() for v in ("own", "box",
                                                                    "viability")}
    ours = runs["viability"]
    assert ours["infeasible_steps"] == 0 and ours["max_violation"] == 0.0
    assert ours["max_velocity_excess"] == 0.0 and ours["max_acceleration_excess"] < 1e-9
    assert runs["own"]["infeasible_steps"] > 100 and runs["own"]["max_violation"] > 1e-3
    assert runs["box"]["infeasible_steps"] > 100 and runs["box"]["max_violation"] > 0.1


def test_from_model_gives_the_rows_of_from_files_on_the_same_limits() -> None:
    model = pin.buildModelFromUrdf(str(panda_urdf()))
    acc = np.r_[PANDA_ACCELERATIONS, 0.0, 0.0]  # fingers: no acceleration limit, no rows
    a = ViabilityLimit.from_model(model, acc, dt=DT)
    b = ViabilityLimit(model, panda_constraints("velocity"))
    assert a.constraints.names == b.constraints.names
    conf = SimpleNamespace(q=np.r_[0.1, -0.3, 0.0, -1.0, 0.0, 1.6, 0.8, 0.02, 0.02])
    for limit in (a, b):
        limit.reset(np.r_[np.full(7, 0.5), 0.0, 0.0])
    for x, y in zip(a.compute_qp_inequalities(conf, DT), b.compute_qp_inequalities(conf, DT),
                    strict=True):
        np.testing.assert_array_equal(x, y)


def test_a_start_outside_the_set_is_braked_back_without_an_infeasible_step() -> None:
    model = pin.buildModelFromUrdf(str(panda_urdf()))
    limit = ViabilityLimit(model, panda_constraints("velocity"))
    q0 = np.r_[0.0, -0.3, 0.0, 0.0, 0.0, 1.6, 0.8, 0.02, 0.02]  # joint 4 above -0.0698
    conf = pink.Configuration(model, model.createData(), q0)
    task = pink.tasks.PostureTask(cost=1.0)
    task.set_target(q0)
    seen = []
    for _ in range(200):
        v = pink.solve_ik(conf, [task], DT, solver="daqp", limits=[limit], safety_break=False,
                          primal_tol=1e-12)
        seen.append(limit.outside)
        conf.integrate_inplace(v, DT)
        limit.set_last_integration(v, DT)
    assert seen[0] == ("panda_joint4",) and seen[-1] == ()
    assert conf.q[3] <= model.upperPositionLimit[3]


def test_the_default_daqp_tolerance_is_reported_once() -> None:
    model = pin.buildModelFromUrdf(str(panda_urdf()))
    limit = ViabilityLimit(model, panda_constraints("velocity"))
    q_ref = reference(np.arange(1, 21) * DT)[0]  # the demo's first steps: joint 1 brakes
    conf = pink.Configuration(model, model.createData(), np.r_[Q0, 0.02, 0.02])
    task = pink.tasks.PostureTask(cost=1.0)
    with pytest.warns(SolverToleranceWarning, match="DAQP's default primal_tol is 1e-6"):
        for k in range(20):
            task.set_target(np.r_[q_ref[k], 0.02, 0.02])
            v = pink.solve_ik(conf, [task], DT, solver="daqp", limits=[limit])
            conf.integrate_inplace(v, DT)
            limit.set_last_integration(v, DT)
    assert limit.step.excess > 0.0


def test_errors_name_the_argument_and_the_fix() -> None:
    rc, model = _robot("panda.urdf")
    limit = ViabilityLimit(model, rc)
    conf = SimpleNamespace(q=pin.neutral(model))
    with pytest.raises(IntegrationError) as e:
        limit.compute_qp_inequalities(conf, 0.01)
    assert str(e.value) == ("dt must be the period the sets are certified for (0.008 s), got "
                            "dt=0.01; build the limit with that dt")
    with pytest.raises(IntegrationError, match=r"^velocity must be a finite array of shape "
                                               r"\(9,\) \(the tangent velocity\), got shape "
                                               r"\(7,\)$"):
        limit.set_last_integration(np.zeros(7), DT)
    rc_a, _ = _robot("panda.urdf", "acceleration")
    with pytest.raises(IntegrationError) as e:
        ViabilityLimit(model, rc_a)
    assert str(e.value) == ("constraints are certified for the acceleration scheme, but pink "
                            "and mink integrate q+ = q + dt v+: build them with "
                            "integration='velocity'")
    rc_c = robot_constraints(URDFS["panda.urdf"], default_acceleration=10.0, period=None)
    with pytest.raises(IntegrationError, match=r"^constraints are certified in continuous"):
        ViabilityLimit(model, rc_c)


def test_a_configuration_moved_without_its_velocity_is_refused() -> None:
    rc, model = _robot("panda.urdf")
    limit = ViabilityLimit(model, rc)
    q = pin.neutral(model)
    q[3] = -1.0
    limit.compute_qp_inequalities(SimpleNamespace(q=q), DT)
    limit.compute_qp_inequalities(SimpleNamespace(q=q), DT)  # same q: fine
    moved = q.copy()
    moved[0] += 0.01
    with pytest.raises(StaleVelocityError, match=r"call limit.set_last_integration\(v, dt\)"):
        limit.compute_qp_inequalities(SimpleNamespace(q=moved), DT)
    limit.reset()
    limit.compute_qp_inequalities(SimpleNamespace(q=moved), DT)


def test_a_joint_the_model_lacks_is_named_with_both_sides() -> None:
    rc, model = _robot("panda.urdf")
    reduced = pin.buildReducedModel(model, [model.getJointId("panda_joint7")],
                                    pin.neutral(model))
    with pytest.raises(IntegrationError, match=r"^pinocchio model: joint names do not match "
                                               r"\(unknown 'panda_joint7'\); given: "):
        ViabilityLimit(reduced, rc)


def test_without_pink_the_import_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "pink", None)
    monkeypatch.setitem(sys.modules, "pink.limits", None)
    monkeypatch.delitem(sys.modules, "viability.integrations.pink")
    with pytest.raises(MissingExtraError) as e:
        importlib.import_module("viability.integrations.pink")
    assert str(e.value) == ("viability.integrations.pink needs pink: pip install "
                            "'viability[pink]'")
    assert isinstance(e.value, ImportError)


def _ur5_elbow_past_its_limit(solver: str, project: bool, **options) -> dict[str, float]:
    """pink + ViabilityLimit on the UR5 (example-robot-data's URDF, 5 rad/s²), the elbow
    driven from rest toward 2 rad past its upper limit (π); excesses over the *true* limits."""
    urdf = URDFS["ur5_robot.urdf"]
    model = pin.buildModelFromUrdf(str(urdf))
    limit = ViabilityLimit.from_files(model, urdf, dt=DT, default_acceleration=5.0)
    lim = limit.constraints.description.robot_limits()
    conf = pink.Configuration(model, model.createData(), np.zeros(model.nq))
    task = pink.tasks.PostureTask(cost=1.0)
    task.set_target(np.r_[0.0, 0.0, lim.q_max[2] + 2.0, 0.0, 0.0, 0.0])
    qs, vs, moved = [np.zeros(6)], [np.zeros(6)], [0.0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # qpsolvers' sparse conversions, the tolerance warning
        for _ in range(400):
            v = pink.solve_ik(conf, [task], DT, solver=solver, limits=[limit],
                              safety_break=False, **options)
            if project:
                v, m = limit.project(conf, v)
                moved.append(m)
            conf.integrate_inplace(v, DT)
            limit.set_last_integration(v, DT)
            qs.append(conf.q.copy())
            vs.append(v.copy())
    q, vel = np.array(qs), np.array(vs)
    u = np.diff(vel, axis=0) / DT
    return {"overshoot": float(np.max(np.maximum(q - lim.q_max, lim.q_min - q))),
            "velocity": float(np.max(np.maximum(vel - lim.v_max, lim.v_min - vel))),
            "acceleration": float(np.max(np.maximum(u - lim.a_max, lim.a_min - u))),
            "moved": max(moved)}


@pytest.mark.skipif("ur5_robot.urdf" not in URDFS, reason="example-robot-data has no UR5")
def test_project_makes_osqp_at_its_default_tolerances_safe() -> None:
    pytest.importorskip("osqp")
    loose = _ur5_elbow_past_its_limit("osqp", project=False)
    assert loose["overshoot"] > 1e-3  # OSQP's eps_abs = 1e-3 on Δq: 145 mrad, 7.5 rad/s²
    assert loose["acceleration"] > 1.0
    safe = _ur5_elbow_past_its_limit("osqp", project=True)
    assert safe["overshoot"] <= 0.0 and safe["velocity"] <= 0.0
    assert safe["acceleration"] < 1e-9  # round-off of the finite difference only
    assert safe["moved"] > 1e-3  # the projection did the work


def test_project_leaves_the_free_flyer_and_unconstrained_joints_alone() -> None:
    model = pin.buildModelFromUrdf(str(panda_urdf()), pin.JointModelFreeFlyer())
    rc = panda_constraints("velocity")
    q = pin.neutral(model)
    q[7:14] = Q0
    limit = ViabilityLimit(model, rc)
    limit.compute_qp_inequalities(SimpleNamespace(q=q), DT)
    wild = np.random.default_rng(4).uniform(-50.0, 50.0, model.nv)
    v, moved = limit.project(SimpleNamespace(q=q), wild)
    idx = limit.indices
    np.testing.assert_array_equal(idx, np.arange(6, 13))  # after the free flyer's twist
    lo, hi = limit.step.bounds.velocity_box(_stacked(rc, model, q, np.zeros(model.nv)))
    np.testing.assert_array_equal(v[idx], np.clip(wild[idx], lo, hi))
    free = [0, 1, 2, 3, 4, 5, 13, 14]  # the base's twist, the fingers
    np.testing.assert_array_equal(v[free], wild[free])
    assert moved == float(np.max(np.abs(v - wild))) > 1.0


def test_project_gives_a_joint_outside_its_set_its_braking_velocity() -> None:
    model = pin.buildModelFromUrdf(str(panda_urdf()))
    limit = ViabilityLimit(model, panda_constraints("velocity"))
    q0 = np.r_[0.0, -0.3, 0.0, 0.0, 0.0, 1.6, 0.8, 0.02, 0.02]  # joint 4 above -0.0698
    conf = pink.Configuration(model, model.createData(), q0)
    v, _ = limit.project(conf, np.zeros(model.nv))
    assert limit.outside == ("panda_joint4",)
    x = limit.step.state(q0)
    stop = x[7 + 3] + DT * limit.step.bounds.braking(x)[3]
    assert v[3] == stop < 0.0  # back toward the set
    with warnings.catch_warnings():
        warnings.simplefilter("error", SolverToleranceWarning)
        conf.integrate_inplace(v, DT)
        limit.set_last_integration(v, DT)
    assert limit.step.excess == 0.0
