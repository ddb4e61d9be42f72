"""mink: ViabilityLimit inside mink's own loop, on MuJoCo's qpos / dof addresses.

The rows sit on ``jnt_dofadr`` by joint name (the shipped reconstructed Panda MJCF: an
unlimited wrist, a passive hinge, fingers tied by an ``<equality>``; and the same rows stacked
out of order); on the Panda compiled from example-robot-data's URDF (viability.lab.demos.ik)
they give no infeasible step and no violation, where mink's own limits break the acceleration
limits (they stop a joint within a step) and the boxes of Eqs. 4–6 go infeasible and overshoot.
``project`` clips the solver's velocity to the rows' box: with it OSQP at its default
tolerances, which takes the UR5's elbow 145 mrad past its limit without it, never passes one.
"""

from __future__ import annotations

import importlib
import sys
import warnings
from importlib import resources
from types import SimpleNamespace

import numpy as np
import pytest

from viability.integrations import IntegrationError
from viability.io import example_robots, robot_constraints
from viability.io.mjcf import mujoco_from_urdf

mujoco = pytest.importorskip("mujoco")
mink = pytest.importorskip("mink")

from viability.integrations.errors import MissingExtraError  # noqa: E402
from viability.integrations.mink import ViabilityLimit  # noqa: E402

DT = 0.008
MJCF = str(resources.files("viability").joinpath("data", "mjcf", "panda_arm.xml"))
needs_panda = pytest.mark.skipif("panda.urdf" not in example_robots(),
                                 reason="example-robot-data is not installed")


def _arm(order: str = "file"):
    rc = robot_constraints(MJCF, default_acceleration=10.0, default_velocity=2.0, sides=3,
                           period=DT, integration="velocity")
    if order == "reversed":
        rc = rc.reorder(rc.names[::-1])
    return rc, mujoco.MjModel.from_xml_path(MJCF)


def _conf(model, q):
    return SimpleNamespace(data=SimpleNamespace(qpos=np.asarray(q, dtype=float)))


@pytest.mark.parametrize("order", ["file", "reversed"])
def test_rows_sit_on_mujoco_dof_addresses_by_joint_name(order: str) -> None:
    rc, model = _arm(order)
    assert set(rc.description.skipped) == {"cable_guide_hinge", "finger_joint1"}
    rng = np.random.default_rng(5)
    q = rng.uniform(-0.3, 0.3, model.nq)
    q[[5, 6]] = 0.02  # fingers inside their 0..0.04 m range
    v = rng.uniform(-0.05, 0.05, model.nv)
    limit = ViabilityLimit(model, rc, velocity=v)
    G, h = limit.compute_qp_inequalities(_conf(model, q), DT)
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in rc.names]
    dof = model.jnt_dofadr[ids]
    np.testing.assert_array_equal(limit.indices, dof)
    np.testing.assert_array_equal(G, np.vstack([np.eye(model.nv)[dof], -np.eye(model.nv)[dof]]))
    x = np.r_[q[model.jnt_qposadr[ids]], v[dof]]
    lo, hi = limit.step.bounds.velocity_box(x)
    np.testing.assert_array_equal(h, np.r_[DT * hi, -DT * lo])
    assert not G[:, [4, 5]].any()  # the passive hinge and the tied finger: no rows


def test_the_same_joint_gets_the_same_rows_in_any_stacking_order() -> None:
    (rc_a, model), (rc_b, _) = _arm(), _arm("reversed")
    q, v = np.full(model.nq, 0.02), np.full(model.nv, 0.3)
    out = {}
    for rc in (rc_a, rc_b):
        h = ViabilityLimit(model, rc, velocity=v).compute_qp_inequalities(_conf(model, q), DT)[1]
        out[rc.names] = dict(zip(rc.names, zip(h[:rc.n], h[rc.n:], strict=True), strict=True))
    a, b = out.values()
    assert a == b


def test_the_unlimited_wrist_gets_velocity_rows_only() -> None:
    rc, model = _arm()
    limit = ViabilityLimit(model, rc)
    i = rc.names.index("wrist_roll")
    q1, q2 = np.zeros(model.nq), np.zeros(model.nq)
    q2[3] = 100.0  # many turns: no position limit
    h1 = limit.compute_qp_inequalities(_conf(model, q1), DT)[1]
    limit.reset()
    h2 = limit.compute_qp_inequalities(_conf(model, q2), DT)[1]
    assert (h1[i], h1[rc.n + i]) == (h2[i], h2[rc.n + i])


@needs_panda
def test_in_minks_loop_viability_has_no_infeasible_step_nor_violation() -> None:
    from viability.lab.demos.ik import QUICK_STEPS, run_stack

    runs = {v: run_stack("mink", v, QUICK_STEPS).metrics() for v in ("own", "box",
                                                                    "viability")}
    ours = runs["viability"]
    assert ours["infeasible_steps"] == 0 and ours["max_violation"] == 0.0
    assert ours["max_velocity_excess"] == 0.0 and ours["max_acceleration_excess"] < 1e-9
    # mink's own limits keep the position by stopping joint 4 within one step (2.175 rad/s)
    assert runs["own"]["max_violation"] == 0.0
    assert runs["own"]["max_acceleration_excess"] > 100.0
    assert runs["box"]["infeasible_steps"] > 100 and runs["box"]["max_violation"] > 0.1


@needs_panda
def test_from_model_gives_the_rows_of_from_files_on_the_same_limits() -> None:
    from viability.lab.demos.ik import JOINTS, PANDA_ACCELERATIONS, panda_mujoco_model, panda_urdf

    model = panda_mujoco_model()
    vel = dict(zip(JOINTS, (2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61), strict=True))
    acc = dict(zip(JOINTS, PANDA_ACCELERATIONS, strict=True))
    a = ViabilityLimit.from_model(model, vel, acc, dt=DT)
    b = ViabilityLimit.from_files(model, panda_urdf(), dt=DT, joints=list(JOINTS),
                                  default_acceleration=[f"{n}={x}" for n, x in acc.items()])
    assert a.constraints.names == b.constraints.names == JOINTS
    q = np.r_[0.1, -0.3, 0.0, -1.0, 0.0, 1.6, 0.8, 0.02, 0.02]
    for limit in (a, b):
        limit.reset(np.r_[np.full(7, 0.5), 0.0, 0.0])
    ga, gb = a.compute_qp_inequalities(_conf(model, q), DT), b.compute_qp_inequalities(
        _conf(model, q), DT)
    np.testing.assert_array_equal(ga.G, gb.G)
    np.testing.assert_array_equal(ga.h, gb.h)


def test_joints_that_cannot_carry_rows_are_named() -> None:
    model = mujoco.MjModel.from_xml_string(
        '<mujoco><worldbody><body><joint name="ball" type="ball"/><geom size="0.1"/>'
        '<body><joint name="hinge" range="-1 1"/><geom size="0.1"/></body></body>'
        '</worldbody></mujoco>')
    with pytest.raises(IntegrationError) as e:
        ViabilityLimit.from_model(model, {"ball": 1.0}, {"ball": 1.0}, dt=DT)
    assert str(e.value) == "joint 'ball' is not a hinge or slide joint"
    with pytest.raises(IntegrationError) as e:
        ViabilityLimit.from_model(model, {"elbow": 1.0}, {"elbow": 1.0}, dt=DT)
    assert str(e.value) == "MuJoCo model has no joint elbow; available: ball, hinge"
    with pytest.raises(IntegrationError, match="must name the same joints"):
        ViabilityLimit.from_model(model, {"hinge": 1.0}, {}, dt=DT)
    rc, _ = _arm()
    with pytest.raises(IntegrationError, match=r"^MuJoCo model: joint names do not match "
                                               r"\(unknown 'joint1', 'joint2'"):
        ViabilityLimit(model, rc)


def test_mink_solve_ik_takes_the_limit_in_its_limits_list() -> None:
    rc, model = _arm()
    conf = mink.Configuration(model, np.r_[0.0, 0.0, 0.0, 0.0, 0.0, 0.02, 0.02])
    task = mink.PostureTask(model, cost=1.0)
    task.set_target(np.r_[2.5, 0.0, 0.0, 0.0, 0.0, 0.02, 0.02])
    limit = ViabilityLimit(model, rc)
    v = mink.solve_ik(conf, [task], DT, solver="daqp", limits=[limit], primal_tol=1e-12)
    assert v[0] == pytest.approx(DT * 10.0, rel=1e-9)  # from rest: one period at 10 rad/s^2


def test_without_mink_the_import_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "mink", None)
    monkeypatch.delitem(sys.modules, "viability.integrations.mink")
    with pytest.raises(MissingExtraError) as e:
        importlib.import_module("viability.integrations.mink")
    assert str(e.value) == ("viability.integrations.mink needs mink: pip install "
                            "'viability[mink]'")


def test_from_files_reads_an_mjcf_and_a_joint_limits_yaml(tmp_path) -> None:
    yaml = tmp_path / "joint_limits.yaml"
    yaml.write_text("joint_limits:\n" + "".join(
        f"  {n}:\n    has_velocity_limits: true\n    max_velocity: 1.5\n"
        f"    has_acceleration_limits: true\n    max_acceleration: 6.0\n"
        for n in ("joint1", "joint2", "joint3", "wrist_roll", "finger_joint2")))
    model = mujoco.MjModel.from_xml_path(MJCF)
    limit = ViabilityLimit.from_files(model, MJCF, yaml, dt=DT, sides=5)
    rc = limit.constraints
    assert rc.names == ("joint1", "joint2", "joint3", "wrist_roll", "finger_joint2")
    assert rc.certified and rc.integration == "velocity" and rc.sides == 5
    assert {(j.spec.v_max, j.spec.a_min) for j in rc.joints} == {(1.5, -6.0)}


def _ur5_elbow_past_its_limit(solver: str, project: bool, **options) -> dict[str, float]:
    """mink + ViabilityLimit on the UR5 (example-robot-data's URDF, 5 rad/s²), the elbow
    driven from rest toward 2 rad past its upper limit (π); excesses over the *true* limits."""
    urdf = example_robots()["ur5_robot.urdf"]
    model = mujoco_from_urdf(urdf)
    limit = ViabilityLimit.from_files(model, urdf, dt=DT, default_acceleration=5.0)
    lim = limit.constraints.description.robot_limits()
    conf = mink.Configuration(model, np.zeros(model.nq))
    task = mink.PostureTask(model, cost=1.0)
    task.set_target(np.r_[0.0, 0.0, lim.q_max[2] + 2.0, 0.0, 0.0, 0.0])
    qs, vs, moved = [np.zeros(6)], [np.zeros(6)], [0.0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # qpsolvers' sparse conversions, the tolerance warning
        for _ in range(400):
            v = mink.solve_ik(conf, [task], DT, solver=solver, limits=[limit], **options)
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


@pytest.mark.skipif("ur5_robot.urdf" not in example_robots(),
                    reason="example-robot-data is not installed")
def test_project_makes_osqp_at_its_default_tolerances_safe() -> None:
    pytest.importorskip("osqp")
    loose = _ur5_elbow_past_its_limit("osqp", project=False)
    assert loose["overshoot"] > 1e-3  # OSQP's eps_abs = 1e-3 on Δq: 145 mrad, 7.5 rad/s²
    assert loose["acceleration"] > 1.0
    safe = _ur5_elbow_past_its_limit("osqp", project=True)
    assert safe["overshoot"] <= 0.0 and safe["velocity"] <= 0.0
    assert safe["acceleration"] < 1e-9  # round-off of the finite difference only
    assert safe["moved"] > 1e-3  # the projection did the work
    exact = _ur5_elbow_past_its_limit("daqp", project=True, primal_tol=1e-12)
    assert exact["overshoot"] <= 0.0 and exact["moved"] < 1e-9  # nothing to move


def test_project_clips_the_constrained_dofs_only_on_the_box_of_the_rows() -> None:
    rc, model = _arm()
    q = np.r_[0.0, 0.0, 0.0, 0.0, 0.0, 0.02, 0.02]
    limit = ViabilityLimit(model, rc, velocity=np.full(model.nv, 0.1))
    G, h = limit.compute_qp_inequalities(_conf(model, q), DT)
    lo, hi = limit.step.bounds.velocity_box(limit.step.state(q))
    wild = np.arange(1.0, model.nv + 1.0)  # far above every box
    v, moved = limit.project(_conf(model, q), wild)
    dof = limit.indices
    np.testing.assert_array_equal(v[dof], hi)
    np.testing.assert_array_equal(limit.project(_conf(model, q), -wild)[0][dof], lo)
    assert (G @ (DT * v) <= h).all()  # the rows mink was given, met exactly
    free = sorted(set(range(model.nv)) - set(dof.tolist()))  # passive hinge, tied finger
    np.testing.assert_array_equal(v[free], wild[free])
    assert moved == float(np.max(wild[dof] - v[dof]))
    inside, none = limit.project(_conf(model, q), v)
    np.testing.assert_array_equal(inside, v)
    assert none == 0.0
