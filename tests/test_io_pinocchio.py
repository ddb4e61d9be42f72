"""Rows in pinocchio's own q/v layout: out-of-order, continuous (nq=2) and mimic joints."""

import json

import numpy as np
import pytest
from click.testing import CliRunner

from viability.cli.main import cli
from viability.errors import DescriptionError
from viability.io import ExportedConstraints, example_robots, robot_constraints
from viability.io.pinocchio import build_model, pinocchio_constraints, pinocchio_order

pin = pytest.importorskip("pinocchio")
URDFS = example_robots()
pytestmark = pytest.mark.skipif("tiago.urdf" not in URDFS,
                                reason="example-robot-data is not installed")


def _robot(name: str):
    rc = robot_constraints(URDFS[name], default_acceleration=10.0, sides=3)
    return rc, build_model(rc.description.model)


def _stacked_state(rc, model, q, v) -> np.ndarray:
    """The document-order state x = (q_1..q_n, qd_1..qd_n) of pinocchio's (q, v)."""
    x = np.zeros(2 * rc.n)
    for i, name in enumerate(rc.names):
        joint = model.joints[model.getJointId(name)]
        x[i] = q[joint.idx_q] if joint.nq == 1 else np.arctan2(q[joint.idx_q + 1],
                                                                 q[joint.idx_q])
        x[rc.n + i] = v[joint.idx_v]
    return x


@pytest.mark.parametrize("name", ["tiago.urdf", "talos_full_v2.urdf", "panda.urdf",
                                  "baxter.urdf"])
def test_rows_on_pinocchio_q_and_v_equal_the_stacked_rows(name: str) -> None:
    rc, model = _robot(name)
    pc = pinocchio_constraints(rc, model)
    assert pc.A_q.shape == (rc.A.shape[0], model.nq) and pc.A_v.shape == (rc.A.shape[0],
                                                                          model.nv)
    rng = np.random.default_rng(0)
    for _ in range(20):
        q, v = pin.randomConfiguration(model), rng.uniform(-3, 3, model.nv)
        lhs = pc.A_q @ q + pc.A_v @ v - pc.b
        np.testing.assert_allclose(lhs, rc.A @ _stacked_state(rc, model, q, v) - rc.b,
                                   atol=1e-12)


def test_continuous_wheels_have_rows_on_v_only_and_zero_cos_sin_columns() -> None:
    rc, model = _robot("tiago.urdf")
    pc = pinocchio_constraints(rc, model)
    assert (model.nq, model.nv) == (50, 48)
    for name in ("wheel_right_joint", "wheel_left_joint"):
        i = rc.names.index(name)
        joint = model.joints[model.getJointId(name)]
        assert (joint.nq, joint.nv, pc.nq_joint[i]) == (2, 1, 2)
        rows = pc.rows[i]
        assert not pc.A_q[:, joint.idx_q:joint.idx_q + 2].any()
        np.testing.assert_array_equal(pc.A_v[rows, joint.idx_v], [1.0, -1.0])  # band rows


def test_pinocchio_order_differs_from_urdf_order_and_reorders_the_rows() -> None:
    rc, model = _robot("talos_full_v2.urdf")
    order = pinocchio_order(rc.names, model)
    assert order != rc.names and sorted(order) == sorted(rc.names)
    assert [model.joints[model.getJointId(n)].idx_v for n in order] == sorted(
        model.joints[model.getJointId(n)].idx_v for n in order)
    re = rc.reorder(order)
    pc_a, pc_b = pinocchio_constraints(rc, model), pinocchio_constraints(re, model)
    q, v = pin.randomConfiguration(model), np.full(model.nv, 0.3)
    assert pc_a.margin(q, v) == pytest.approx(pc_b.margin(q, v), abs=1e-12)


def test_mimic_joints_keep_zero_columns() -> None:
    rc, model = _robot("panda.urdf")
    pc = pinocchio_constraints(rc, model)
    mimic = model.joints[model.getJointId("panda_finger_joint2")]
    assert "panda_finger_joint2" in rc.description.skipped
    assert not pc.A_q[:, mimic.idx_q].any() and not pc.A_v[:, mimic.idx_v].any()


def test_a_name_the_model_lacks_lists_both_sides() -> None:
    rc, model = _robot("panda.urdf")
    sub = rc.select(["panda_joint1"])
    reduced = pin.buildReducedModel(model, [model.getJointId("panda_joint1")],
                                    pin.neutral(model))
    with pytest.raises(DescriptionError) as e:
        pinocchio_constraints(sub, reduced)
    assert str(e.value) == ("pinocchio model: joint names do not match (unknown "
                            "'panda_joint1'); given: panda_joint1; available: " +
                            ", ".join(list(reduced.names)[1:]))


def test_exported_json_maps_and_selects_like_the_constraints() -> None:
    rc, model = _robot("tiago.urdf")
    back = ExportedConstraints.from_dict(json.loads(json.dumps(rc.to_dict())))
    names = ["wheel_left_joint", "arm_1_joint"]
    sub_a, sub_b = rc.select(names), back.select(names)
    np.testing.assert_array_equal(sub_a.dense(), sub_b.A)
    assert sub_b.names == tuple(names) and [r.stop - r.start for r in sub_b.rows] == [
        r.stop - r.start for r in sub_a.rows]
    pa, pb = pinocchio_constraints(sub_a, model), pinocchio_constraints(sub_b, model)
    np.testing.assert_array_equal(pa.A_q, pb.A_q)
    np.testing.assert_array_equal(pa.A_v, pb.A_v)


def test_cli_order_pinocchio_lists_joints_in_the_models_order() -> None:
    path = str(URDFS["talos_full_v2.urdf"])
    res = CliRunner().invoke(cli, ["robot", "--urdf", path, "-H", "3", "--default-acceleration",
                                   "10", "--order", "pinocchio", "--json"])
    assert res.exit_code == 0, res.stderr
    doc = json.loads(res.stdout)
    rc, model = _robot("talos_full_v2.urdf")
    assert doc["names"] == list(pinocchio_order(rc.names, model))
    assert [j["name"] for j in doc["joints"]] == doc["names"]


def test_without_pinocchio_the_error_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    import sys

    rc, _ = _robot("panda.urdf")
    monkeypatch.setitem(sys.modules, "pinocchio", None)
    with pytest.raises(DescriptionError) as e:
        build_model(rc.description.model)
    assert str(e.value) == (f"{URDFS['panda.urdf']}: a pinocchio model needs pinocchio: pip "
                            "install 'viability[torque]'")
