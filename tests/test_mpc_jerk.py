"""Jerk MPC (viability.mpc.jerk): certified runs never violate and never go infeasible; boxes do."""

from __future__ import annotations

import numpy as np
import pytest

from viability.errors import LimitsError, SetError
from viability.jerk import JerkLimits
from viability.lab.demos.jerk import violations
from viability.mpc import JerkMPC, JerkMPCConfig
from viability.mpc.jerk import jerk_maps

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
