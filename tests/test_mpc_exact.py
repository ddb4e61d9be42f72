"""The MPC's first inputs are the exact optima of its QPs.

On over 1,000 binding instances — steps of experiments 1 and 2 in all the paper's modes and of
the random stress scenario, joints whose unconstrained minimiser breaks a constraint — the
first input the controller applies (DAQP, hot-started, shifted, screened) equals Clarabel's
solution of the same QP (tolerances 1e-10) to 1e-6 rad/s².
"""

from __future__ import annotations

import numpy as np
import pytest

from viability.lab.bench.exact_qp import binding_joints, clarabel_plan
from viability.lab.bench.scenario import experiment_reference, stress_reference
from viability.mpc import JointSpaceMPC, MPCConfig
from viability.mpc.build import first_bounds
from viability.paper import MPC_HORIZON, MPC_PERIOD, ur10_limits

DU_TOL = 1e-6  # rad/s²
MODES = {"exp1": ("none", "box", "eq8"), "exp2": ("eq8", "h3", "h4")}


def _config(mode: str) -> MPCConfig:
    if mode in ("none", "box", "eq8"):
        return MPCConfig(position_mode=mode)
    return MPCConfig(position_mode="polygon", sides=int(mode[1:]))


def _instances(mpc: JointSpaceMPC, ref: np.ndarray, every: int = 1):
    """Closed loop on the exact plant; yields (x, window, vec, u, joint) for binding joints."""
    n, T, N = mpc.n, MPC_PERIOD, MPC_HORIZON
    x = np.concatenate([ref[0], np.zeros(n)])
    for k in range(len(ref) - N - 1):
        window = ref[k + 1:k + 1 + N]
        res = mpc.step(x, window)
        if k % every == 0 and not mpc.braking:
            vec = mpc.qp.vectors(x, window, first_bounds(mpc.bounds, mpc.limits, x))
            bind = binding_joints(mpc.qp, vec, x, window)
            for i in np.flatnonzero(bind & ~res.joint_fallback):
                yield vec, float(res.u[i]), int(i)
        x = np.concatenate([x[:n] + T * x[n:] + 0.5 * T * T * res.u, x[n:] + T * res.u])


def _worst(mpc: JointSpaceMPC, ref: np.ndarray, every: int = 1) -> tuple[int, float]:
    count, worst = 0, 0.0
    for vec, u, i in _instances(mpc, ref, every):
        z, status = clarabel_plan(mpc.qp, vec, i)
        assert status == "Solved"
        worst = max(worst, abs(z[0] * mpc.qp.a_scale[i] - u))
        count += 1
    return count, worst


@pytest.fixture(scope="module")
def results() -> dict[str, tuple[int, float]]:
    lim = ur10_limits()
    out = {f"{name}/{mode}": _worst(JointSpaceMPC(lim, _config(mode)), experiment_reference(name),
                                    every=2)
           for name, modes in MODES.items() for mode in modes}
    out["stress"] = _worst(JointSpaceMPC(lim, MPCConfig()), stress_reference(lim, 240), every=2)
    return out


@pytest.mark.slow  # the results fixture: every paper run against Clarabel
def test_first_inputs_equal_clarabels_on_over_a_thousand_binding_instances(results):
    total = sum(c for c, _ in results.values())
    worst = max(w for _, w in results.values())
    assert total >= 1000, results
    assert worst <= DU_TOL, results


@pytest.mark.slow  # the results fixture: every paper run against Clarabel
@pytest.mark.parametrize("run", [f"{n}/{m}" for n, ms in MODES.items() for m in ms])
def test_every_paper_run_has_binding_instances_and_exact_first_inputs(results, run):
    count, worst = results[run]
    if run != "exp2/h4":  # h = 4 contains experiment 2's reference: nothing binds there
        assert count > 0
    assert worst <= DU_TOL


def test_first_inputs_equal_clarabels_on_a_short_stress_run():
    """The fast loop's share of the comparison above: the stress scenario's first steps."""
    lim = ur10_limits()
    count, worst = _worst(JointSpaceMPC(lim, MPCConfig()), stress_reference(lim, 60), every=2)
    assert count >= 100 and worst <= DU_TOL


def test_the_comparison_can_fail_on_a_wrong_input():
    lim = ur10_limits()
    mpc = JointSpaceMPC(lim, MPCConfig())
    ref = stress_reference(lim, 40)
    vec, u, i = next(iter(_instances(mpc, ref)))
    z, _ = clarabel_plan(mpc.qp, vec, i)
    assert abs(z[0] * mpc.qp.a_scale[i] - (u + 1e-5)) > DU_TOL

