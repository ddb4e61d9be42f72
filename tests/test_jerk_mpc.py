"""Jerk MPC: certified runs never violate and never go infeasible; boxes do; bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from viability.cli.main import cli
from viability.errors import LimitsError, SetError
from viability.lab.demos.jerk import violations
from viability.limits import JerkLimits
from viability.mpc.jerk import JerkMPC, JerkMPCConfig, jerk_maps

JOINTS = (JerkLimits(q_min=-0.4, q_max=1.2, v_min=-0.8, v_max=1.5, a_min=-6.0, a_max=4.0,
                     j_min=-80.0, j_max=120.0),
          JerkLimits.symmetric(q=0.8, v=1.0, a=5.0, j=100.0))
T, N = 0.01, 15


def _run(mode: str, steps: int = 250, terminal_only: bool = True
         ) -> tuple[dict[str, int], int, int]:
    mpc = JerkMPC(JOINTS, JerkMPCConfig(period=T, horizon=N, mode=mode, sides=2, rings=1,
                                        terminal_only=terminal_only))
    x = np.zeros((2, 3))
    goal = np.array([1.6, -1.2])  # beyond both joints' limits: a step into them
    xs, js, infeasible, fallback = [x], [], 0, 0
    for _ in range(steps):
        res = mpc.step(x, np.tile(goal, (N, 1)))
        infeasible += int(res.infeasible)
        fallback += int(res.status != "solved")
        j = res.j
        q, v, a = x.T
        x = np.stack([q + T * v + T * T / 2 * a + T**3 / 6 * j, v + T * a + T * T / 2 * j,
                      a + T * j], axis=1)
        xs.append(x)
        js.append(j)
    return violations(JOINTS, np.array(xs), np.array(js), T, 3), infeasible, fallback


@pytest.mark.parametrize("terminal_only", [True, False])
def test_jerk_viable_mpc_never_violates_and_never_goes_infeasible(terminal_only: bool) -> None:
    viol, infeasible, fallback = _run("polytope", terminal_only=terminal_only)
    assert viol == {"q": 0, "qd": 0, "qdd": 0, "jerk": 0}
    assert infeasible == 0
    assert fallback == 0  # every step's plan solved and checked (not the braking law's)


def test_box_limits_go_infeasible_and_violate_the_position_limit() -> None:
    viol, infeasible, _ = _run("box")
    assert infeasible > 0 and viol["q"] > 0


def test_condensed_maps_match_stepping_the_triple_integrator() -> None:
    Gq, Gv, Ga, _ = jerk_maps(0.1, 5)
    j = np.array([3.0, -1.0, 2.0, 0.5, -4.0])
    x = np.zeros(3)
    for k in range(5):
        q, v, a = x
        x = np.array([q + 0.1 * v + 0.005 * a + 0.1**3 / 6 * j[k], v + 0.1 * a + 0.005 * j[k],
                      a + 0.1 * j[k]])
        assert x == pytest.approx([Gq[k] @ j, Gv[k] @ j, Ga[k] @ j], abs=1e-14)


def test_bad_input_is_one_clear_error() -> None:
    mpc = JerkMPC(JOINTS[:1], JerkMPCConfig(period=T, horizon=N, mode="box"))
    with pytest.raises(LimitsError, match=r"^x0 must have shape \(1, 3\), got \(3,\)$"):
        mpc.step(np.zeros(3), np.zeros((N, 1)))
    with pytest.raises(SetError, match="mode must be one of polytope, box, got 'eq8'"):
        JerkMPCConfig(mode="eq8")
    with pytest.raises(LimitsError, match="non-empty sequence of JerkLimits"):
        JerkMPC([])


RUN = CliRunner()


def test_polytope_cli_json_has_the_documented_keys_and_is_certified() -> None:
    res = RUN.invoke(cli, ["polytope", "--q-max", "1", "--v-max", "1", "--a-max", "5",
                           "--j-max", "500", "--facets", "12", "--period", "0.01", "--json"],
                     catch_exceptions=False)
    assert res.exit_code == 0, res.output
    data = json.loads(res.output)
    assert {"A", "b", "vertices", "volume", "volume_ratio", "certified"} <= set(data)
    assert data["certified"] is True and 0 < data["volume_ratio"] < 1
    A, b, V = np.array(data["A"]), np.array(data["b"]), np.array(data["vertices"])
    assert A.shape[1] == 3 and (V @ A.T <= b + 1e-9).all()
    assert max(data["facets"]["upper"], data["facets"]["lower"]) <= 12


@pytest.mark.parametrize(("args", "message"), [
    (["--j-max", "-3", "--facets", "10"], "Error: Invalid value for '--j-max': j_max must be > 0, "
                                          "got -3.0"),
    (["--j-max", "3", "--j-min", "1", "--facets", "10"],
     "Error: Invalid value for '--j-min': j_min must be < 0, got 1.0"),
    (["--j-max", "500", "--facets", "2", "--period", "0.01"], "Error: facets must be at least"),
])
def test_polytope_cli_bad_input_exits_2_with_one_line(args: list[str], message: str) -> None:
    res = RUN.invoke(cli, ["polytope", "--q-max", "1", "--v-max", "1", "--a-max", "5", *args])
    assert res.exit_code == 2
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(message), res.output


def test_moveit_yaml_max_jerk_is_read_into_the_limits() -> None:
    pytest.importorskip("yaml")
    from viability.io.moveit import parse_joint_limits_yaml

    text = """
joint_limits:
  panda_joint1:
    has_velocity_limits: true
    max_velocity: 2.175
    has_acceleration_limits: true
    max_acceleration: 15.0
    has_jerk_limits: true
    max_jerk: 7500.0
  panda_joint2:
    has_jerk_limits: false
    max_jerk: 3750.0
"""
    lim = parse_joint_limits_yaml(text)
    assert (lim["panda_joint1"].j_min, lim["panda_joint1"].j_max) == (-7500.0, 7500.0)
    assert lim["panda_joint2"].j_max is None
    jl = lim["panda_joint1"].jerk_limits(JerkLimits.symmetric(2.9, 2.175, 15.0, 1.0).joint)
    assert jl is not None and (jl.j_min, jl.j_max, jl.a_max) == (-7500.0, 7500.0, 15.0)
    assert lim["panda_joint2"].jerk_limits(jl.joint) is None
    with pytest.raises(Exception, match="max_jerk must be > 0"):
        parse_joint_limits_yaml("joint_limits:\n  j:\n    max_jerk: -1.0\n")


def test_bench_part_measures_a_member_and_formats_markdown(monkeypatch) -> None:
    from viability.lab.bench import jerk as bench

    short = {k: v for k, v in bench.CASES.items() if k.startswith("short")}
    monkeypatch.setattr(bench, "CASES", short)
    rows = bench.bench_volume(((2, 1),))
    assert [r["case"] for r in rows] == list(short) and all(r["certified"] for r in rows)
    demo = [{"scenario": "ramp", **bench.run_variant("box", duration=0.05).to_dict()}]
    lines = bench.format_jerk({"volume": rows, "ruckig": {"error": "x"}, "klimits": {"error": "x"},
                               "demo": demo})
    assert lines[0].startswith("| case | sides | rings | facets/bound") and "| ramp | box |" in \
        lines[-1]


def test_an_exception_in_the_backend_is_a_status_and_the_braking_jerk() -> None:
    mpc = JerkMPC(JOINTS, JerkMPCConfig(period=T, horizon=N, mode="polytope", sides=2, rings=1,
                                        terminal_only=True))

    class Broken:
        name = "broken"

        def solve(self, joints: np.ndarray, vec: object) -> None:
            raise RuntimeError("solver crashed")

        def reset(self, joints: object = None) -> None:
            pass

    mpc.backend = Broken()  # type: ignore[assignment]
    x = np.zeros((2, 3))
    res = mpc.step(x, np.zeros((N, 2)))
    assert res.joint_status == ("error", "error") and res.status == "fallback"
    np.testing.assert_allclose(res.j, mpc.braking_law(x))
