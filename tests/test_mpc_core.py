"""The compiled MPC step (viability.mpc.core) against the Python path, its reference.

Both paths step from the same states (the Python path drives the plant), so that their DAQP
workspaces see the same sequence of problems and their hot starts agree: the first inputs must
agree to 1e-12 (they are equal bit for bit on this project's machine: the core computes its cost
vectors with numpy's own BLAS routine), and every status, flag and iteration count must be the
same. Then the check of DAQP's C interface: a wrong version or size is one CoreWarning and the
Python path, or a SolverError where the compiled core is required.
"""

from __future__ import annotations

import ctypes
import pickle
import warnings
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

pytest.importorskip("numba")
pytest.importorskip("daqp")

from viability import _compiled
from viability._compiled import CoreWarning
from viability.errors import LimitsError, SetError, SolverError
from viability.lab.bench.scenario import stress_reference
from viability.mpc import JointSpaceMPC, MPCConfig, StepResult, daqp_c
from viability.paper import MPC_HORIZON, MPC_PERIOD, ur10_limits

LIM = ur10_limits()
N, T, n = MPC_HORIZON, MPC_PERIOD, LIM.n
TOL = 1e-12

if isinstance(daqp_c.load(), str):  # pragma: no cover - the core's own installation
    pytest.skip(f"the compiled core cannot run here: {daqp_c.load()}", allow_module_level=True)


def _pair(**config: Any) -> tuple[JointSpaceMPC, JointSpaceMPC]:
    py = JointSpaceMPC(LIM, MPCConfig(core="python", **config))
    cc = JointSpaceMPC(LIM, MPCConfig(core="compiled", **config))
    assert (py.core, cc.core) == ("python", "compiled")
    return py, cc


def _same(a: StepResult, b: StepResult, where: str) -> float:
    """Every field of two step results agrees; returns the first inputs' largest difference."""
    assert a.status == b.status, where
    assert a.joint_status == b.joint_status, where
    for name in ("joint_iterations", "joint_fallback", "joint_infeasible"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), (where, name)
    assert (a.iterations, a.n_solved, a.fallback, a.infeasible, a.outside, a.error) == \
        (b.iterations, b.n_solved, b.fallback, b.infeasible, b.outside, b.error), where
    fin = np.isfinite(a.plan_violation)
    assert np.array_equal(fin, np.isfinite(b.plan_violation)), where
    assert np.allclose(a.plan_violation[fin], b.plan_violation[fin], rtol=0, atol=1e-12), where
    return float(np.max(np.abs(a.u - b.u)))


def _stress(py: JointSpaceMPC, cc: JointSpaceMPC, steps: int, beyond: bool = False
            ) -> tuple[float, list[str]]:
    q_all = stress_reference(LIM, steps, N, T, beyond=beyond)
    x = np.concatenate([q_all[0], np.zeros(n)])
    worst, statuses = 0.0, []
    for k in range(steps):
        ref = q_all[k + 1:k + 1 + N]
        a, b = py.step(x, ref), cc.step(x, ref)
        worst = max(worst, _same(a, b, f"step {k}"))
        statuses.append(a.status)
        x = np.concatenate([x[:n] + T * x[n:] + 0.5 * T * T * a.u, x[n:] + T * a.u])
    return worst, statuses


@pytest.fixture
def fresh_check(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    """A check of the C interface that runs again, and a warning that may be said again."""
    daqp_c.load.cache_clear()
    monkeypatch.setattr(_compiled, "_warned", set())
    monkeypatch.delenv(_compiled.ENV, raising=False)
    yield
    daqp_c.load.cache_clear()


def test_the_stress_run_gives_the_python_paths_first_inputs_and_statuses() -> None:
    py, cc = _pair()
    worst, statuses = _stress(py, cc, 1500)
    assert worst <= TOL
    assert statuses.count("solved") == 1500  # the stress run has no fallback


def test_fallbacks_at_an_iteration_cap_are_the_python_paths() -> None:
    py, cc = _pair(max_iter=3)  # reached at the target jumps: iteration_limit, then braking
    worst, statuses = _stress(py, cc, 300, beyond=True)
    assert worst <= TOL and "fallback" in statuses


@pytest.mark.parametrize("mode", ["polygon", "box"])
def test_a_far_reference_takes_the_python_path_for_that_step(mode: str) -> None:
    """A target 1e9 ranges away: the Python path's scaled, certified solve, on both paths."""
    py, cc = _pair(position_mode=mode)
    x = np.concatenate([0.5 * (LIM.q_min + LIM.q_max), np.zeros(n)])
    ref = np.ascontiguousarray(np.tile(LIM.q_max + 1e9 * (LIM.q_max - LIM.q_min), (N, 1)))
    for k in range(5):
        a, b = py.step(x, ref), cc.step(x, ref)
        assert np.max(np.abs(a.u - b.u)) <= TOL and a.joint_status == b.joint_status, k
        x = np.concatenate([x[:n] + T * x[n:] + 0.5 * T * T * a.u, x[n:] + T * a.u])
    assert cc.python_steps == 5 and py.python_steps == 0
    assert py.backend.rescaled.sum() > 0  # the scaled solve ran (the kernel did not try)


@pytest.mark.parametrize(("name", "mode"), [("exp1", "none"), ("exp1", "box"), ("exp1", "eq8"),
                                            ("exp2", "h3"), ("exp2", "h4")])
def test_the_papers_experiments_are_the_python_paths(name: str, mode: str) -> None:
    from viability.lab.paper.experiments import run_experiment

    a = run_experiment(name, mode, core="python")
    b = run_experiment(name, mode, core="compiled")
    assert a.status == b.status
    assert np.max(np.abs(a.u - b.u)) <= TOL
    assert np.array_equal(a.joint_infeasible, b.joint_infeasible)
    assert np.array_equal(a.joint_fallback, b.joint_fallback)
    assert np.array_equal(a.iterations, b.iterations)
    if mode == "box":  # the paper's box: infeasible, then braking
        assert "braking" in b.status and b.joint_infeasible.any()


def test_the_first_input_interval_is_step_bounds_bit_for_bit() -> None:
    cc = JointSpaceMPC(LIM, MPCConfig(core="compiled"))
    rng = np.random.default_rng(3)
    span = np.r_[LIM.q_max - LIM.q_min, LIM.v_max - LIM.v_min]
    mid = np.r_[0.5 * (LIM.q_min + LIM.q_max), np.zeros(n)]
    for scale in (0.3, 0.6, 2.0, 1e9):  # inside, near the limits, outside, far away
        for _ in range(300):
            x = mid + scale * span * rng.uniform(-1.0, 1.0, 2 * n)
            lo, hi = cc.bounds.acceleration_box(x)  # type: ignore[union-attr]
            got = cc._core.interval(x)
            assert np.array_equal(got[0], lo) and np.array_equal(got[1], hi)


def test_a_state_outside_its_set_brakes_as_the_python_path() -> None:
    py, cc = _pair()
    x = np.zeros(2 * n)
    x[:n] = LIM.q_max - 1e-3
    x[n:] = LIM.v_max  # towards the upper limit at full speed: outside every set
    ref = np.full((N, n), 0.0)
    a, b = py.step(x, ref), cc.step(x, ref)
    assert a.status == "outside" and a.outside
    assert _same(a, b, "outside") == 0.0


def test_the_compiled_result_reads_pickles_and_resets_as_the_python_one() -> None:
    py, cc = _pair()
    x = np.r_[np.full(n, 0.2), np.full(n, -0.3)]
    ref = np.full((N, n), 1.5)
    for _ in range(3):
        a, b = py.step(x, ref), cc.step(x, ref)
    assert _same(a, b, "third") <= TOL
    assert np.allclose(a.plan, b.plan, rtol=0, atol=1e-12)
    assert np.allclose(a.predicted_qd, b.predicted_qd, rtol=0, atol=1e-12)
    again = pickle.loads(pickle.dumps(b))
    assert np.array_equal(again.predicted_q, b.predicted_q) and again.status == b.status
    assert b.solver_time_s > 0.0 and b.step_time_s >= b.solver_time_s
    cc.reset()
    fresh = JointSpaceMPC(LIM, MPCConfig(core="compiled"))
    c, d = cc.step(x, ref), fresh.step(x, ref)
    assert np.array_equal(c.u, d.u) and np.array_equal(c.joint_iterations, d.joint_iterations)


@pytest.mark.parametrize("dense", [[0, 1, 2, 3, 4, 5], [1, 4]])
def test_the_dense_plan_check_gives_the_same_steps(dense: list[int]) -> None:
    """Joints whose rows are checked by ``G z`` itself, not their stage fits: the same steps."""
    py, cc = _pair()
    assert cc._core.idx[:, 5].all()  # every row of the paper's MPC fits
    cc._core.idx[dense, 5] = 0
    worst, statuses = _stress(py, cc, 300)
    assert worst <= TOL and statuses.count("solved") == 300


def test_a_compiled_result_is_a_record_of_its_own_step() -> None:
    """Its arrays are made once from its own copy of the record: later steps, a caller's
    change of ``u``, ``replace`` and pickling before any field was read leave it whole."""
    import copy
    import dataclasses

    py, cc = _pair()
    x = np.r_[np.full(n, 0.2), np.full(n, -0.3)]
    ref = np.full((N, n), 1.5)
    a, b = py.step(x, ref), cc.step(x, ref)
    assert isinstance(b, StepResult)
    fresh = pickle.loads(pickle.dumps(b))  # nothing read yet: every field is made for it
    assert type(fresh) is StepResult and "_rec" not in fresh.__dict__
    assert _same(a, fresh, "unpickled") == 0.0
    assert np.array_equal(fresh.plan, a.plan)
    applied = b.u.copy()
    for _ in range(3):  # later steps write the kernel's buffers, not this result's record
        cc.step(x, 0.5 * ref)
    assert _same(a, b, "after later steps") == 0.0
    assert b.joint_iterations is b.joint_iterations  # made once, then kept
    b.u[:] = 0.0  # a caller's change of u is not the prediction's input
    assert np.array_equal(b.plan[0], applied) and np.array_equal(b.plan, a.plan)
    c = dataclasses.replace(b, status="replaced")
    assert c.status == "replaced" and np.array_equal(c.predicted_q, a.predicted_q)
    twin = copy.copy(b)
    assert type(twin) is StepResult and np.array_equal(twin.joint_fallback, a.joint_fallback)
    assert repr(b).startswith("StepResult(u=array(") and "joint_infeasible=array" in repr(b)
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        b.nothing  # noqa: B018 - the lookup is the test


def test_a_closed_core_solves_nothing_and_hands_its_steps_to_the_python_path() -> None:
    """After its DAQP workspaces are freed no C call reads them: every joint fails, and in a
    viable mode the step is the Python path's."""
    py, cc = _pair()
    x = np.r_[np.full(n, 0.2), np.full(n, -0.3)]
    ref = np.full((N, n), 1.5)
    cc._core.close()
    assert not cc._core.idx[:, :3].any()  # no address of freed memory left
    a, b = py.step(x, ref), cc.step(x, ref)
    assert cc.python_steps == 1 and np.array_equal(a.u, b.u) and b.status == "solved"


def test_the_compiled_step_takes_lists_and_rejects_what_the_python_path_rejects() -> None:
    py, cc = _pair()
    x, ref = [0.1] * (2 * n), np.full((N, n), 0.3).T.copy().T  # a list; a Fortran-order array
    assert _same(py.step(x, ref), cc.step(x, ref), "list") == 0.0
    frozen = np.full(2 * n, 0.1)
    frozen.setflags(write=False)
    skew = np.frombuffer(bytearray(8 * 2 * n + 1), dtype=np.float64, count=2 * n, offset=1)
    skew[:] = 0.1
    assert not skew.flags.aligned and skew.flags.writeable
    for xi in (np.full(2 * n, 0.1, dtype=">f8"), frozen, skew):  # big-endian; read-only;
        assert _same(py.step(xi, ref), cc.step(xi, ref), str(xi.dtype)) == 0.0  # unaligned
    for bad_x, bad_ref in ((np.r_[np.nan, np.zeros(2 * n - 1)], np.zeros((N, n))),
                           (np.zeros(2 * n), np.full((N, n), np.inf)),
                           (np.zeros(2 * n + 1), np.zeros((N, n)))):
        with pytest.raises(LimitsError) as want:
            py.step(bad_x, bad_ref)
        with pytest.raises(LimitsError) as got:
            cc.step(bad_x, bad_ref)
        assert str(got.value) == str(want.value)


def test_the_core_is_chosen_by_the_config_and_the_environment(
        fresh_check: None, monkeypatch: pytest.MonkeyPatch) -> None:
    assert JointSpaceMPC(LIM).core == "compiled"  # auto, where it runs
    for config in ({"solver": "osqp"}, {"screen": True}, {"solver_settings": {"shift": True}}):
        assert JointSpaceMPC(LIM, MPCConfig(**config)).core == "python"  # not covered
        with pytest.raises(SolverError, match="core='compiled'"):
            JointSpaceMPC(LIM, MPCConfig(core="compiled", **config))
    monkeypatch.setenv(_compiled.ENV, "python")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert JointSpaceMPC(LIM).core == "python"
    with pytest.raises(SetError, match="core must be one of"):
        MPCConfig(core="fast")


def test_another_daqp_release_is_one_warning_and_the_python_path(
        fresh_check: None, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(daqp_c, "installed_version", lambda: "0.10.0")
    with pytest.warns(CoreWarning, match=r"0\.10\.0") as caught:
        first = JointSpaceMPC(LIM)
        second = JointSpaceMPC(LIM)
    assert len(caught) == 1 and first.core == second.core == "python"
    res = first.step(np.zeros(2 * n), np.zeros((N, n)))
    assert res.status == "solved"
    monkeypatch.setenv(_compiled.ENV, "compiled")
    with pytest.raises(SolverError, match=r"0\.10\.0"):
        JointSpaceMPC(LIM)
    with pytest.raises(SolverError, match=r"0\.10\.0"):
        JointSpaceMPC(LIM, MPCConfig(core="compiled"))


def test_a_wrong_struct_size_fails_the_check_cleanly(
        fresh_check: None, monkeypatch: pytest.MonkeyPatch) -> None:
    class Short(ctypes.Structure):  # DAQPSettings without one double: 8 bytes short
        _fields_ = [f for f in daqp_c.DAQPSettings._fields_ if f[0] != "w_soft"]

    monkeypatch.setattr(daqp_c, "DAQPSettings", Short)
    why = daqp_c.load()
    assert isinstance(why, str) and "beyond the declared 128 bytes" in why
    with pytest.warns(CoreWarning, match="128 bytes"):
        assert JointSpaceMPC(LIM).core == "python"


def test_a_solve_that_disagrees_with_daqp_model_fails_the_check(
        fresh_check: None, monkeypatch: pytest.MonkeyPatch) -> None:
    real = daqp_c.Workspace.solve

    def misread(self: daqp_c.Workspace) -> tuple[int, int]:  # a result field read wrong
        flag, iterations = real(self)
        return flag, iterations + 1

    monkeypatch.setattr(daqp_c.Workspace, "solve", misread)
    why = daqp_c.load()
    assert isinstance(why, str) and "the known QP (cold)" in why
    with pytest.warns(CoreWarning, match="known QP"):
        assert JointSpaceMPC(LIM).core == "python"


def test_kernels_that_fail_to_load_are_one_warning_and_the_python_path(
        fresh_check: None, monkeypatch: pytest.MonkeyPatch) -> None:
    from viability.mpc import core

    def broken(*args: Any, **kwargs: Any) -> None:
        raise RuntimeError("no LLVM today")

    monkeypatch.setattr(core.CompiledCore, "__init__", broken)
    with pytest.warns(CoreWarning, match="no LLVM today"):
        mpc = JointSpaceMPC(LIM)
    assert mpc.core == "python" and mpc.step(np.zeros(2 * n), np.zeros((N, n))).status == "solved"
    with pytest.raises(SolverError, match="no LLVM today"):
        JointSpaceMPC(LIM, MPCConfig(core="compiled"))
