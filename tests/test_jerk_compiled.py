"""The compiled jerk interval (viability.jerk.compiled) against the numpy path; the jerk MPC on it.

The kernel evaluates the numpy path's operations in its order, so the interval ends are equal
(``==``) on 10⁵ random states (limits over orders of magnitude, offsets, periods, polytopes
of different row counts side by side, inside and outside the sets, far states). The jerk MPC
on the compiled interval gives the Python path's jerks, and its warm-up leaves no hot start.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
import pytest

import viability._compiled as core
from viability.errors import SolverError
from viability.jerk import JerkStepBounds, braking_jerk, sampled_polytope
from viability.limits import JerkLimits
from viability.mpc import JerkMPC, JerkMPCConfig

pytest.importorskip("numba")


@pytest.fixture(autouse=True)
def _auto_core(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every test starts from the default switch, whatever the environment says."""
    monkeypatch.setenv(core.ENV, "auto")

Joints = list[tuple[JerkLimits, Any, float]]


#: Limits over orders of magnitude (range 0.1…22 rad, jerks 40…2000 rad/s³), offsets up to 1e3
#: rad, three periods, two polytope sizes: (limits, period, sides).
CASES = (
    (JerkLimits(q_min=-0.3, q_max=0.5, v_min=-1.5, v_max=2.0, a_min=-4.0, a_max=6.0,
                j_min=-60.0, j_max=40.0), 0.01, 2),
    (JerkLimits(q_min=39.2, q_max=41.0, v_min=-0.4, v_max=0.3, a_min=-2.0, a_max=1.5,
                j_min=-200.0, j_max=150.0), 0.02, 2),
    (JerkLimits(q_min=-3.5, q_max=-1.0, v_min=-3.0, v_max=3.0, a_min=-10.0, a_max=10.0,
                j_min=-1000.0, j_max=1000.0), 0.005, 2),
    (JerkLimits(q_min=-10.0, q_max=12.0, v_min=-1.0, v_max=1.0, a_min=-5.0, a_max=5.0,
                j_min=-500.0, j_max=500.0), 0.01, 3),
    (JerkLimits(q_min=-0.05, q_max=0.05, v_min=-0.2, v_max=0.2, a_min=-3.0, a_max=3.0,
                j_min=-300.0, j_max=300.0), 0.01, 2),
    (JerkLimits(q_min=998.0, q_max=1003.0, v_min=-2.0, v_max=2.0, a_min=-20.0, a_max=20.0,
                j_min=-2000.0, j_max=2000.0), 0.02, 3),
)


@pytest.fixture(scope="module")
def joints() -> Joints:
    return [(lim, sampled_polytope(lim, sides, 1, T), T) for lim, T, sides in CASES]


def _states(rng: np.random.Generator, lims: list[JerkLimits], count: int) -> np.ndarray:
    """Per row: a state around its joint's limits (1.3 spans), 1 % far away (1e6 spans)."""
    lo = np.array([[li.q_min, li.v_min, li.a_min] for li in lims])
    hi = np.array([[li.q_max, li.v_max, li.a_max] for li in lims])
    k = np.arange(count) % len(lims)
    mid, span = 0.5 * (lo + hi)[k], (hi - lo)[k]
    x = mid + span * rng.uniform(-0.65, 0.65, (count, 3))
    far = rng.random(count) < 0.01
    x[far] = mid[far] + 1e6 * span[far] * rng.uniform(-1, 1, (int(far.sum()), 3))
    x[::7, 1:] = 0.0  # at rest
    return np.ascontiguousarray(x)


def test_interval_and_braking_equal_the_numpy_path_on_random_states(joints: Joints) -> None:
    """10⁵ states: each call is 3,000 "joints" (the polytopes of a period repeated) at once."""
    rng = np.random.default_rng(32)
    empty = nonempty = 0
    for T, calls in ((0.01, 12), (0.02, 12), (0.005, 12), (0.0397, 1)):
        group = [(lim, P) for lim, P, t in joints if t == T] or [
            (lim, P) for lim, P, t in joints if t == 0.01]  # T·T ≠ T**2 here: the braking law
        reps = 3000 // len(group)
        lims = [g[0] for g in group] * reps
        bounds = JerkStepBounds([g[1] for g in group] * reps, T)  # type: ignore[misc]
        assert bounds.compiled
        for _ in range(calls):
            x = _states(rng, lims, len(lims))
            lo, hi = bounds.interval(x)
            plo, phi = bounds._interval(x)
            np.testing.assert_array_equal(lo, plo)
            np.testing.assert_array_equal(hi, phi)
            # the braking law's jerk at that interval: the numpy law's, to the last bit
            np.testing.assert_array_equal(
                bounds.braking(x), braking_jerk(bounds.limits, x, T, plo, phi))
            empty += int((lo > hi).sum())
            nonempty += int((lo <= hi).sum())
    assert empty + nonempty >= 100_000  # (the last period runs other joints' polytopes)
    assert empty > 10_000 and nonempty > 10_000  # inside and outside the sets


def test_interval_of_other_inputs_takes_the_numpy_path(joints: Joints) -> None:
    lim, P, T = joints[0]
    bounds = JerkStepBounds([P, P], T)  # type: ignore[list-item]
    x = np.array([[lim.q_min, 0.0, 0.0], [np.nan, 0.0, 0.0]])
    lo, hi = bounds.interval(x)  # a non-finite state: the numpy path's answer, no error
    plo, phi = bounds._interval(x)
    np.testing.assert_array_equal(lo, plo)
    np.testing.assert_array_equal(hi, phi)
    np.testing.assert_array_equal(bounds.braking(x), braking_jerk(bounds.limits, x, T, plo, phi))
    xs = [[0.5 * (lim.q_min + lim.q_max), 0, 0]] * 2  # a list of integers and floats
    np.testing.assert_array_equal(bounds.interval(xs)[1], bounds._interval(np.array(xs))[1])


def _mpc(lim: JerkLimits, P: Any, T: float) -> JerkMPC:
    return JerkMPC([lim], JerkMPCConfig(period=T, horizon=8, polytopes=[P]))  # type: ignore[list-item]


def _run(mpc: JerkMPC, x: np.ndarray, target: float, steps: int) -> list[float]:
    T = mpc.config.period
    out = []
    for _ in range(steps):
        j = mpc.step(x, np.full((mpc.config.horizon, 1), target)).j
        out.append(float(j[0]))
        q, v, a = x[0]
        x = np.array([[q + T * v + T * T / 2 * a + T**3 / 6 * j[0], v + T * a + T * T / 2 * j[0],
                       a + T * j[0]]])
    return out


def test_jerk_mpc_compiled_equals_python(joints: Joints, monkeypatch: pytest.MonkeyPatch) -> None:
    lim, P, T = joints[1]
    x0 = np.array([[0.5 * (lim.q_min + lim.q_max), 0.0, 0.0]])
    target = lim.q_max + 0.5 * (lim.q_max - lim.q_min)  # beyond the limit: the sets bind
    fast = _mpc(lim, P, T)
    assert fast.bounds is not None and fast.bounds.compiled
    monkeypatch.setenv(core.ENV, "python")
    slow = _mpc(lim, P, T)
    assert slow.bounds is not None and not slow.bounds.compiled
    assert _run(fast, x0, target, 150) == _run(slow, x0, target, 150)


def test_warm_up_leaves_no_hot_start_and_a_given_state_starts_hot(joints: Joints) -> None:
    lim, P, T = joints[2]
    x0 = np.array([[0.5 * (lim.q_min + lim.q_max), 0.0, 0.0]])
    ref = np.full((8, 1), lim.q_max + 0.5 * (lim.q_max - lim.q_min))  # a jump beyond the limit
    fresh = _mpc(lim, P, T)
    assert fresh.setup_time_s["warm_up"] > 0
    used = _mpc(lim, P, T)
    _run(used, x0, float(ref[0, 0]), 20)
    used.reset()
    a, b = fresh.step(x0, ref), used.step(x0, ref)  # the same cold start as after reset()
    assert a.j.tolist() == b.j.tolist() and a.iterations == b.iterations
    assert a.iterations > 1
    hot = _mpc(lim, P, T)
    hot.warm_up(x0, ref)  # the first step to come, solved at construction time
    c = hot.step(x0, ref)
    assert c.iterations <= 1 < a.iterations
    np.testing.assert_allclose(c.j, a.j, rtol=1e-6, atol=1e-9 * lim.j_max)
    assert not hot.braking


def test_core_switch_and_missing_numba(joints: Joints, monkeypatch: pytest.MonkeyPatch) -> None:
    lim, P, T = joints[0]
    monkeypatch.setenv(core.ENV, "python")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert not JerkStepBounds([P], T).compiled  # type: ignore[list-item]
    monkeypatch.setattr(core, "numba_module", lambda: (None, "numba does not import (test)"))
    monkeypatch.setattr(core, "_warned", set())
    monkeypatch.setenv(core.ENV, "auto")
    with pytest.warns(core.CoreWarning, match=r"JerkStepBounds runs on the Python path"):
        bounds = JerkStepBounds([P], T)  # type: ignore[list-item]
    assert not bounds.compiled
    lo, hi = bounds.interval(np.array([[0.5 * (lim.q_min + lim.q_max), 0.0, 0.0]]))
    assert lo[0] < 0 < hi[0]
    monkeypatch.setenv(core.ENV, "compiled")
    with pytest.raises(SolverError, match="JerkStepBounds: VIABILITY_CORE=compiled"):
        JerkStepBounds([P], T)  # type: ignore[list-item]
