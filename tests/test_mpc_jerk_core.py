"""The compiled jerk MPC step (viability.mpc.jerk_core) against the Python path, its reference.

Both controllers step from the same states (the Python path drives the plant), so that their
DAQP workspaces see the same problems and their hot starts agree: the jerks must agree to 1e-12
(they are equal bit for bit on this project's machine), every status, iteration count and the
infeasible flag must be the same, and the predicted states agree to round-off. The joints'
limits span orders of magnitude, with offsets; the references jump beyond the limits.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
import pytest

pytest.importorskip("numba")
pytest.importorskip("daqp")

import viability._compiled as switch
from viability.errors import LimitsError, SetError, SolverError
from viability.jerk import JerkLimits, JerkPolytope, sampled_polytope
from viability.mpc import JerkMPC, JerkMPCConfig, daqp_c
from viability.mpc.jerk import JerkStep

if isinstance(daqp_c.load(), str):  # pragma: no cover - the core's own installation
    pytest.skip(f"the compiled core cannot run here: {daqp_c.load()}", allow_module_level=True)

T, N = 0.01, 15
#: Ranges 0.1…22 rad, jerks 40…2000 rad/s³, offsets up to 1e3 rad; two polytope sizes.
JOINTS = (
    (JerkLimits(q_min=-0.3, q_max=0.5, v_min=-1.5, v_max=2.0, a_min=-4.0, a_max=6.0,
                j_min=-60.0, j_max=40.0), 2),
    (JerkLimits(q_min=39.2, q_max=41.0, v_min=-0.4, v_max=0.3, a_min=-2.0, a_max=1.5,
                j_min=-200.0, j_max=150.0), 2),
    (JerkLimits(q_min=-10.0, q_max=12.0, v_min=-1.0, v_max=1.0, a_min=-5.0, a_max=5.0,
                j_min=-500.0, j_max=500.0), 3),
    (JerkLimits(q_min=-0.05, q_max=0.05, v_min=-0.2, v_max=0.2, a_min=-3.0, a_max=3.0,
                j_min=-300.0, j_max=300.0), 2),
    (JerkLimits(q_min=998.0, q_max=1003.0, v_min=-2.0, v_max=2.0, a_min=-20.0, a_max=20.0,
                j_min=-2000.0, j_max=2000.0), 3),
)
LIMS = [lim for lim, _ in JOINTS]
n = len(LIMS)


@pytest.fixture(autouse=True)
def _auto_core(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every test starts from the default switch, whatever the environment says."""
    monkeypatch.setenv(switch.ENV, "auto")


@pytest.fixture(scope="module")
def polytopes() -> list[JerkPolytope]:
    return [sampled_polytope(lim, sides, 1, T) for lim, sides in JOINTS]


def _pair(polys: list[JerkPolytope], **config: Any) -> tuple[JerkMPC, JerkMPC]:
    kw: dict[str, Any] = {"period": T, "horizon": N, **config}
    if kw.get("mode", "polytope") == "polytope":
        kw["polytopes"] = polys
    py = JerkMPC(LIMS, JerkMPCConfig(core="python", **kw))
    cc = JerkMPC(LIMS, JerkMPCConfig(core="compiled", **kw))
    assert (py.core, cc.core) == ("python", "compiled")
    return py, cc


def _targets(steps: int, seed: int) -> np.ndarray:
    """(steps + N, n) references: a new target every 0.3 s, up to a span beyond the limits."""
    rng = np.random.default_rng(seed)
    lo = np.array([li.q_min for li in LIMS])
    hi = np.array([li.q_max for li in LIMS])
    mid, span = 0.5 * (lo + hi), hi - lo
    hold = round(0.3 / T)
    goals = mid + span * rng.uniform(-1.0, 1.0, ((steps + N) // hold + 1, n))
    return np.repeat(goals, hold, axis=0)[:steps + N]


def _advance(x: np.ndarray, j: np.ndarray) -> np.ndarray:
    q, v, a = x[:, 0], x[:, 1], x[:, 2]
    return np.stack([q + T * v + 0.5 * T * T * a + T**3 / 6.0 * j, v + T * a + 0.5 * T * T * j,
                     a + T * j], axis=1)


def _same(a: JerkStep, b: JerkStep, where: str, iterations: bool = True) -> float:
    """Every field but the times agrees; returns the jerks' largest difference.

    ``iterations=False`` once the compiled controller has handed a step to its Python path
    (whose DAQP models then start from other working sets than the reference's).
    """
    assert (a.status, a.joint_status, a.infeasible) == (b.status, b.joint_status,
                                                        b.infeasible), where
    assert a.iterations == b.iterations or not iterations, where
    assert a.predicted.shape == b.predicted.shape == (N, n, 3), where
    scale = 1.0 + np.abs(b.predicted).max()  # the plans' tails: to round-off, or to DAQP's
    tol = 1e-12 if iterations else 1e-9      # tolerance after other working sets
    assert np.abs(a.predicted - b.predicted).max() <= tol * scale, where
    return float(np.max(np.abs(a.j - b.j)))


def _loop(py: JerkMPC, cc: JerkMPC, steps: int, seed: int, x: np.ndarray | None = None
          ) -> tuple[float, set[str]]:
    ref = _targets(steps, seed)
    if x is None:
        x = np.zeros((n, 3))
        x[:, 0] = [0.5 * (li.q_min + li.q_max) for li in LIMS]
    worst, seen = 0.0, set()
    for k in range(steps):
        r = np.ascontiguousarray(ref[k:k + N])
        a, b = cc.step(x, r), py.step(x, r)
        worst = max(worst, _same(a, b, f"step {k}", iterations=cc.python_steps == 0))
        seen.add(b.status)
        x = _advance(x, b.j)
    return worst, seen


@pytest.mark.parametrize("terminal_only", [True, False])
def test_closed_loops_give_the_python_paths_jerks_and_statuses(
        polytopes: list[JerkPolytope], terminal_only: bool) -> None:
    py, cc = _pair(polytopes, terminal_only=terminal_only)
    worst, seen = _loop(py, cc, 400, seed=7)
    assert worst <= 1e-12
    assert seen == {"solved"}


def test_the_dense_plan_check_gives_the_same_jerks(polytopes: list[JerkPolytope]) -> None:
    """Joints whose rows are checked by ``G z`` itself, not their stage fits: the same steps."""
    py, cc = _pair(polytopes)
    assert cc._core.idx[:, 5].all()  # every row of the jerk MPC fits
    cc._core.idx[[0, 3], 5] = 0
    worst, seen = _loop(py, cc, 200, seed=5)
    assert worst <= 1e-12 and seen == {"solved"}


def test_box_mode_latches_the_same_braking(polytopes: list[JerkPolytope]) -> None:
    py, cc = _pair(polytopes, mode="box")
    worst, seen = _loop(py, cc, 300, seed=3)
    assert worst <= 1e-12
    assert "braking" in seen  # the boxes went infeasible and both latched on the same step
    assert py.braking and cc.braking


def test_a_state_outside_its_set_brakes_as_the_python_path(
        polytopes: list[JerkPolytope]) -> None:
    py, cc = _pair(polytopes)
    x = np.zeros((n, 3))
    x[:, 0] = [li.q_max for li in LIMS]
    x[:, 1] = [li.v_max for li in LIMS]  # at the upper limit, racing on: no jerk saves it
    a, b = cc.step(x, np.zeros((N, n))), py.step(x, np.zeros((N, n)))
    assert b.status == "outside" and "outside" in b.joint_status
    assert _same(a, b, "outside") == 0.0
    worst, _ = _loop(py, cc, 60, seed=5, x=x)  # and on, from there
    assert worst <= 1e-12


@pytest.mark.parametrize("mode", ["polytope", "box"])
def test_a_far_reference_takes_the_python_path_for_that_step(
        polytopes: list[JerkPolytope], mode: str) -> None:
    """A target 1e9 spans away: the Python path's scaled, certified solve, on both paths."""
    py, cc = _pair(polytopes, mode=mode)
    x = np.zeros((n, 3))
    x[:, 0] = [0.5 * (li.q_min + li.q_max) for li in LIMS]
    far = np.array([li.q_max + 1e9 * (li.q_max - li.q_min) for li in LIMS])
    for k in range(5):
        ref = np.ascontiguousarray(np.tile(far, (N, 1)))
        a, b = cc.step(x, ref), py.step(x, ref)
        assert _same(a, b, f"far {k}", iterations=False) <= 1e-12
        x = _advance(x, b.j)
    assert cc.python_steps == 5 and py.python_steps == 0
    assert sum(py.backend.rescaled) > 0  # the scaled solve ran (the kernel did not try)


@pytest.mark.parametrize("mode", ["polytope", "box"])
def test_a_solver_failure_takes_the_python_path_for_that_step(
        polytopes: list[JerkPolytope], mode: str) -> None:
    py, cc = _pair(polytopes, mode=mode, solver_settings={"max_iter": 1})  # 1 iteration
    ref = np.ascontiguousarray(np.tile([li.q_max for li in LIMS], (N, 1)))
    x = np.zeros((n, 3))
    x[:, 0] = [li.q_min + 0.2 * (li.q_max - li.q_min) for li in LIMS]
    a, b = cc.step(x, ref), py.step(x, ref)
    assert "iteration_limit" in b.joint_status and b.status == "fallback"
    assert _same(a, b, "iteration cap") == 0.0  # the same step, from the Python path
    # polytope mode hands the step to the Python path; box mode keeps DAQP's verdict
    assert cc.python_steps == (1 if mode == "polytope" else 0) and py.python_steps == 0
    assert not cc.braking and not py.braking  # an iteration cap latches nothing, in any mode


def test_inputs_are_checked_as_on_the_python_path(polytopes: list[JerkPolytope]) -> None:
    py, cc = _pair(polytopes)
    x = np.zeros((n, 3))
    x[:, 0] = [0.5 * (li.q_min + li.q_max) for li in LIMS]
    ref = np.tile(x[:, 0], (N, 1))
    want = py.step(x, ref)
    frozen = x.copy()
    frozen.setflags(write=False)
    for xi, ri in ((x.tolist(), ref.tolist()),  # lists
                   (np.asfortranarray(x), ref),  # not C-contiguous
                   (x.astype(">f8"), ref.astype(">f8")),  # big-endian float64
                   (frozen, ref)):  # read-only
        got = cc.step(xi, ri)
        assert got.status == "solved" and np.array_equal(got.j, want.j), type(xi)
    for bad_x, bad_ref, what in ((np.full((n, 3), np.nan), ref, "x0"),
                                 (x, np.full((N, n), np.inf), "q_ref"),
                                 (np.zeros((n, 2)), ref, "x0")):
        for mpc in (py, cc):
            with pytest.raises(LimitsError, match=what):
                mpc.step(bad_x, bad_ref)


def test_polytopes_of_other_limits_or_periods_are_refused(polytopes: list[JerkPolytope]) -> None:
    with pytest.raises(SetError, match=r"polytopes\[1\] was built for other limits"):
        JerkMPC(LIMS, JerkMPCConfig(period=T, horizon=N,
                                    polytopes=[polytopes[0], polytopes[0], *polytopes[2:]]))
    with pytest.raises(SetError, match=r"polytopes\[0\] was built for period 0.01"):
        JerkMPC(LIMS, JerkMPCConfig(period=0.02, horizon=N, polytopes=polytopes))


def test_the_core_is_chosen_by_the_config_and_the_environment(
        polytopes: list[JerkPolytope], monkeypatch: pytest.MonkeyPatch) -> None:
    kw: dict[str, Any] = {"period": T, "horizon": N, "polytopes": polytopes}
    assert JerkMPC(LIMS, JerkMPCConfig(**kw)).core == "compiled"  # auto, where it runs
    assert JerkMPC(LIMS, JerkMPCConfig(solver="osqp", **kw)).core == "python"
    with pytest.raises(SolverError, match="does not cover solver='osqp'"):
        JerkMPC(LIMS, JerkMPCConfig(solver="osqp", core="compiled", **kw))
    with pytest.raises(SetError, match="core must be one of"):
        JerkMPCConfig(core="fast")
    monkeypatch.setenv(switch.ENV, "python")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert JerkMPC(LIMS, JerkMPCConfig(**kw)).core == "python"


def test_kernels_that_fail_to_load_are_one_warning_and_the_python_path(
        polytopes: list[JerkPolytope], monkeypatch: pytest.MonkeyPatch) -> None:
    from viability.mpc import jerk_core

    def broken(*args: Any, **kwargs: Any) -> None:
        raise RuntimeError("no LLVM today")

    monkeypatch.setattr(jerk_core.JerkCompiledCore, "__init__", broken)
    monkeypatch.setattr(switch, "_warned", set())
    kw: dict[str, Any] = {"period": T, "horizon": N, "polytopes": polytopes}
    with pytest.warns(switch.CoreWarning, match="JerkMPC runs on the Python path.*no LLVM"):
        mpc = JerkMPC(LIMS, JerkMPCConfig(**kw))
    assert mpc.core == "python"
    with pytest.raises(SolverError, match="no LLVM today"):
        JerkMPC(LIMS, JerkMPCConfig(core="compiled", **kw))


def test_warm_up_and_reset_leave_the_cold_start_of_a_fresh_controller(
        polytopes: list[JerkPolytope]) -> None:
    py, cc = _pair(polytopes)
    x = np.zeros((n, 3))
    x[:, 0] = [li.q_min + 0.2 * (li.q_max - li.q_min) for li in LIMS]
    ref = np.ascontiguousarray(np.tile([li.q_max for li in LIMS], (N, 1)))  # a jump
    first = cc.step(x, ref)
    assert first.iterations > 1 and _same(first, py.step(x, ref), "first") == 0.0
    _loop(py, cc, 30, seed=11)
    cc.reset()
    again = cc.step(x, ref)  # reset: the cold start again, to the last bit
    assert again.iterations == first.iterations and np.array_equal(again.j, first.j)
    cc.warm_up(x, ref)  # the step to come, solved now: hot
    hot = cc.step(x, ref)
    assert hot.iterations <= 1
    np.testing.assert_allclose(hot.j, first.j, rtol=1e-6, atol=1e-9)
