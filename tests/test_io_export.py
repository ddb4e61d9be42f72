"""Exports: JSON and NPZ round-trips, and qpsolvers / cvxpy / CasADi hand-offs that solve."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

import viability.io as vio
from viability.errors import DescriptionError, SetError
from viability.io import (
    ExportedConstraints,
    as_arrays,
    example_path,
    load_json,
    load_npz,
    parse_urdf,
    robot_constraints,
    save_json,
    save_npz,
    to_casadi,
    to_cvxpy,
    to_qpsolvers,
)
from viability.limits import RobotLimits
from viability.sets import robot_polygons, stack

UR10 = robot_constraints(example_path("ur10"), example_path("ur10", "limits"), sides=3)
#: Two joints: an asymmetric revolute one and a continuous one (velocity band).
MIXED = robot_constraints(parse_urdf(
    '<robot name="m"><joint name="arm" type="revolute"><parent link="a"/><child link="b"/>'
    '<limit lower="-0.5" upper="2" velocity="1.5" effort="1"/></joint>'
    '<joint name="wheel" type="continuous"><parent link="b"/><child link="c"/>'
    '<limit velocity="4" effort="1"/></joint></robot>'), default_acceleration=2.0, sides=4)
#: A target state far outside the UR10 set (near every joint's upper corner) [rad, rad/s].
TARGET = np.r_[np.full(6, 2.9), np.full(6, 2.5)]


def assert_same(back: ExportedConstraints, rc: vio.RobotConstraints) -> None:
    np.testing.assert_array_equal(back.A, rc.dense())
    np.testing.assert_array_equal(back.b, rc.b)
    assert back.names == rc.names and back.rows == rc.rows
    for i, jc in enumerate(rc.joints):
        A_i, b_i = back.joint_rows(i)
        np.testing.assert_array_equal(A_i, jc.A)
        np.testing.assert_array_equal(b_i, jc.b)
        np.testing.assert_array_equal(np.array(back.joints[i]["A"]), jc.A)
        assert back.joints[i]["name"] == jc.name
        assert back.joints[i]["certificate"]["viable"] is True
    assert back.certified is True and back.meta["schema"] == "viability.robot_constraints/1"


@pytest.mark.parametrize("rc", [UR10, MIXED], ids=["ur10", "mixed"])
def test_json_round_trip_is_exact(rc: vio.RobotConstraints, tmp_path: Path) -> None:
    p = tmp_path / "c.json"
    text = save_json(rc, p)
    back = load_json(p)
    assert_same(back, rc)
    assert json.loads(text) == json.loads(p.read_text())
    assert back.to_dict() == {**json.loads(text)}  # loads back to the same document


@pytest.mark.parametrize("rc", [UR10, MIXED], ids=["ur10", "mixed"])
def test_npz_round_trip_is_exact_and_needs_no_pickle(rc: vio.RobotConstraints,
                                                     tmp_path: Path) -> None:
    p = tmp_path / "c.bin"  # written exactly there, no suffix added
    save_npz(rc, p)
    back = load_npz(p)
    assert_same(back, rc)
    assert back.to_dict() == load_json_text(save_json(rc))
    with np.load(p, allow_pickle=False) as z:
        assert z["A"].shape == rc.A.shape and z["names"].tolist() == list(rc.names)
        assert z["rows"].tolist() == [[r.start, r.stop] for r in rc.rows]
        assert float(z["period"]) == 0.008 and int(z["sides"]) == rc.sides
        assert z["certified"].tolist() == [True] * rc.n


def load_json_text(text: str) -> dict:
    return ExportedConstraints.from_dict(json.loads(text)).to_dict()


def test_npz_holds_nan_for_a_continuous_joints_position_limits(tmp_path: Path) -> None:
    save_npz(MIXED, tmp_path / "m.npz")
    with np.load(tmp_path / "m.npz", allow_pickle=False) as z:
        assert z["types"].tolist() == ["revolute", "continuous"]
        np.testing.assert_array_equal(z["limits"][0], [-0.5, 2.0, -1.5, 1.5, -2.0, 2.0])
        assert np.isnan(z["limits"][1, :2]).all() and z["limits"][1, 3] == 4.0


def test_json_writes_null_for_missing_limits_and_infinite_areas() -> None:
    doc = json.loads(save_json(MIXED))
    wheel = doc["joints"][1]
    assert wheel["limits"]["q_min"] is None and wheel["area"] is None
    assert wheel["set"] == "velocity_band" and wheel["A"] == [[0.0, 1.0], [0.0, -1.0]]


def test_stacked_constraints_from_the_sets_layer_export_and_load_back(tmp_path: Path) -> None:
    c = stack(robot_polygons(RobotLimits.symmetric(3.0, [2.0, 3.0], 3.0), sides=3))
    save_json(c, tmp_path / "s.json")
    save_npz(c, tmp_path / "s.npz")
    for back in (load_json(tmp_path / "s.json"), load_npz(tmp_path / "s.npz")):
        np.testing.assert_array_equal(back.A, c.dense())
        assert back.names == c.names and back.rows == c.rows
        assert back.certified is None  # the sets layer does not certify


def test_loaders_name_the_missing_or_broken_file(tmp_path: Path) -> None:
    with pytest.raises(DescriptionError, match=r"^constraints file not found: "):
        load_json(tmp_path / "none.json")
    with pytest.raises(DescriptionError, match=r"^constraints file not found: "):
        load_npz(tmp_path / "none.npz")
    (tmp_path / "bad.json").write_text("{", encoding="utf-8")
    with pytest.raises(DescriptionError, match=r"bad\.json: cannot read constraints JSON: "):
        load_json(tmp_path / "bad.json")
    (tmp_path / "x.json").write_text('{"A": [[1, 0]]}', encoding="utf-8")
    with pytest.raises(DescriptionError, match=r"^constraints document must be an object with "
                                               r"'A' and 'b'$"):
        load_json(tmp_path / "x.json")


def test_as_arrays_gives_dense_copies() -> None:
    A, _ = as_arrays(UR10)
    assert isinstance(A, np.ndarray) and A.shape == UR10.A.shape
    A[0, 0] = 99.0
    assert UR10.A[0, 0] != 99.0


def test_qpsolvers_projection_satisfies_the_rows_and_matches_cvxpy() -> None:
    import cvxpy as cp
    import qpsolvers

    G, h = to_qpsolvers(UR10, sparse=True)
    assert sp.issparse(G)
    x = qpsolvers.solve_qp(sp.identity(12, format="csc"), -TARGET, G, h, solver="clarabel")
    assert x is not None and UR10.margin(x) <= 1e-7
    assert UR10.margin(TARGET) > 0.1  # the target was outside: the rows were active
    z = cp.Variable(12)
    cp.Problem(cp.Minimize(cp.sum_squares(z - TARGET)), [to_cvxpy(UR10, z)]).solve(
        solver=cp.CLARABEL)
    np.testing.assert_allclose(x, z.value, atol=1e-6)


def test_qpsolvers_map_on_accelerations_is_feasible_from_every_vertex() -> None:
    """One control step with variables u: from any vertex state, some |u| <= 3 stays inside."""
    import qpsolvers

    T, n = 0.008, 6
    M = np.vstack([T**2 / 2 * np.eye(n), T * np.eye(n)])
    verts = [jc.viable_set.vertices for jc in UR10.joints]  # type: ignore[union-attr]
    for k in range(min(len(v) for v in verts)):
        x0 = np.r_[[v[k, 0] for v in verts], [v[k, 1] for v in verts]]
        G, h = to_qpsolvers(UR10, M=M, offset=np.r_[x0[:n] + T * x0[n:], x0[n:]], sparse=True)
        u = qpsolvers.solve_qp(sp.identity(n, format="csc"), -np.full(n, 3.0), G, h,
                               lb=np.full(n, -3.0),
                               ub=np.full(n, 3.0), solver="clarabel")
        assert u is not None, f"infeasible from vertex {k}"
        x1 = np.r_[x0[:n] + T * x0[n:] + T**2 / 2 * u, x0[n:] + T * u]
        assert UR10.margin(x1) <= 1e-7


def test_cvxpy_constraint_accepts_an_affine_expression_of_the_variables() -> None:
    import cvxpy as cp

    u = cp.Variable(2)
    x = cp.hstack([0.5 + 0.01 * u[0], u[1]])  # q_arm, qd_wheel fixed by u
    x_full = cp.hstack([x[0], 1e3, 1.4, x[1]])
    prob = cp.Problem(cp.Maximize(cp.sum(u)), [to_cvxpy(MIXED, x_full), u <= 100])
    prob.solve(solver=cp.CLARABEL)
    assert prob.status == "optimal"
    assert MIXED.margin(x_full.value) <= 1e-7 and u.value[1] == pytest.approx(4.0, abs=1e-6)


def test_casadi_opti_projection_satisfies_the_rows() -> None:
    import casadi as ca

    opti = ca.Opti()
    x = opti.variable(12)
    opti.minimize(ca.sumsqr(x - TARGET))
    opti.subject_to(to_casadi(UR10, x))
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes"})
    xs = np.array(opti.solve().value(x)).ravel()
    assert UR10.margin(xs) <= 1e-6
    import qpsolvers

    G, h = to_qpsolvers(UR10, sparse=True)
    ref = qpsolvers.solve_qp(sp.identity(12, format="csc"), -TARGET, G, h, solver="clarabel")
    np.testing.assert_allclose(xs, ref, atol=1e-5)


@pytest.mark.parametrize(("helper", "bad"), [(to_cvxpy, "cvxpy"), (to_casadi, "casadi")])
def test_missing_optional_dependency_is_a_clear_import_error(
        helper: object, bad: str, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, bad, None)  # makes `import bad` raise ImportError
    with pytest.raises(ImportError) as e:
        helper(UR10, np.zeros(12))  # type: ignore[operator]
    assert str(e.value) == (f"{helper.__name__} needs the optional package {bad!r}: "  # type: ignore[attr-defined]
                            f"pip install {bad} (or pip install 'viability[qp]')")


def test_shape_errors_name_what_was_expected() -> None:
    import cvxpy as cp

    with pytest.raises(SetError, match=r"^to_cvxpy: x must have shape \(12,\) or \(12, 1\), "
                                       r"got \(3,\)$"):
        to_cvxpy(UR10, cp.Variable(3))
    with pytest.raises(SetError, match=r"^M must have shape \(12, p\), got \(3, 3\)$"):
        to_qpsolvers(UR10, M=np.eye(3))
    with pytest.raises(SetError, match=r"^offset must have shape \(12,\), got \(2,\)$"):
        to_qpsolvers(UR10, offset=[1.0, 2.0])


def test_io_all_is_honest() -> None:
    import viability.io.export as ex
    import viability.io.moveit as mv
    import viability.io.robot as rb
    import viability.io.urdf as ur

    for mod in (vio, ex, mv, rb, ur):
        for name in mod.__all__:
            assert hasattr(mod, name), f"{mod.__name__}.{name}"
