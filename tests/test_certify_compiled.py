"""The compiled StepBounds core (viability.certify.compiled) against the Python path.

The compiled methods evaluate the Python path's operations in its order: every box end, every
``inside`` verdict and every braking input is equal (``==``) to the Python path's, on 10⁵
random states of random robots (limits over orders of magnitude, large offsets, h = 2…8,
periods 1 ms…50 ms, both integration schemes, a continuous joint), inside and outside the
sets, far states included. Then the switch (``VIABILITY_CORE``) and the fallback when numba
does not import.
"""

from __future__ import annotations

import subprocess
import sys
import warnings

import numpy as np
import pytest

import viability._compiled as core
from viability.certify import StepBounds, sampled_polygon
from viability.certify.band import sampled_band
from viability.errors import SetError, SolverError
from viability.limits import JointLimits, RobotLimits

pytest.importorskip("numba")


@pytest.fixture(autouse=True)
def _auto_core(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every test starts from the default switch, whatever the environment says."""
    monkeypatch.setenv(core.ENV, "auto")


def _random_robot(rng: np.random.Generator, integration: str, band: bool
                  ) -> tuple[list[object], RobotLimits, float]:
    """A robot of 2…7 joints, each limit drawn over orders of magnitude, offsets up to 1e3."""
    T = float(rng.choice([0.001, 0.004, 0.008, 0.05]))
    n = int(rng.integers(2, 8))
    joints: list[JointLimits] = []
    sets: list[object] = []
    while len(joints) < n:
        L = 10.0 ** rng.uniform(-1.5, 1.5)
        off = float(rng.choice([0.0, 1.0, -37.0, 1e3])) * rng.uniform(0.5, 1.5)
        lo = off - L * rng.uniform(0.1, 0.9)
        v = 10.0 ** rng.uniform(-1, 1.5)
        a = 10.0 ** rng.uniform(-0.5, 2.5)
        lim = JointLimits(q_min=lo, q_max=lo + L, v_min=-v * rng.uniform(0.3, 1.0), v_max=v,
                          a_min=-a, a_max=a * rng.uniform(0.3, 1.0), name=f"j{len(joints)}")
        try:
            if band and not joints:
                s: object = sampled_band(lim.v_min, lim.v_max, lim.a_min, lim.a_max, T)
            else:
                s = sampled_polygon(lim, int(rng.choice([2, 3, 4, 8])), T,
                                    integration=integration)
        except SetError:  # a period the limits leave no room for at this offset
            continue
        joints.append(lim)
        sets.append(s)
    return sets, RobotLimits.from_joints(joints), T


def _states(rng: np.random.Generator, lim: RobotLimits, count: int) -> np.ndarray:
    """States around the limits (within 1.3 spans), some far (1e8 spans), some at rest."""
    span_q = lim.q_max - lim.q_min
    mid = 0.5 * (lim.q_min + lim.q_max)
    q = mid + span_q * rng.uniform(-0.65, 0.65, (count, lim.n))
    v = (lim.v_max - lim.v_min) * rng.uniform(-0.7, 0.7, (count, lim.n))
    far = rng.random((count, 1)) < 0.01
    q = np.where(far, q * 1e8, q)
    v[::17] = 0.0
    return np.ascontiguousarray(np.concatenate([q, v], axis=1))


def _python_and_compiled(sets: list[object], lim: RobotLimits, T: float, integration: str
                         ) -> StepBounds:
    sb = StepBounds(sets, lim, T, integration=integration)  # type: ignore[arg-type]
    assert sb.compiled
    return sb


@pytest.mark.parametrize("integration", ["acceleration", "velocity"])
def test_boxes_and_inside_equal_the_python_path_on_random_robots(integration: str) -> None:
    """5·10⁴ states per scheme for the acceleration box, every fifth for the others."""
    rng = np.random.default_rng(21 if integration == "acceleration" else 22)
    total, inside_seen, outside_seen = 0, 0, 0
    while total < 50_000:
        sets, lim, T = _random_robot(rng, integration, band=total % 3 == 0)
        sb = _python_and_compiled(sets, lim, T, integration)
        xs = _states(rng, lim, 2500)
        got = np.array([np.concatenate(sb.acceleration_box(x)) for x in xs])
        want = np.array([np.concatenate(sb._acceleration_box(x)) for x in xs])
        np.testing.assert_array_equal(got, want)
        few = xs[::5]
        got = np.array([np.concatenate(sb.velocity_box(x)) for x in few])
        want = np.array([np.concatenate(sb._velocity_box(x)) for x in few])
        np.testing.assert_array_equal(got, want)
        ins = np.array([sb.inside(x) for x in few])
        np.testing.assert_array_equal(ins, np.array([sb._inside(x) for x in few]))
        inside_seen += int(ins.sum())
        outside_seen += int((~ins).sum())
        total += len(xs)
    assert inside_seen > 2_000 and outside_seen > 2_000  # both sides of the sets were seen


def test_braking_equals_the_python_path_inside_and_outside() -> None:
    rng = np.random.default_rng(23)
    empty = 0
    for k in range(4):
        integration = ("acceleration", "velocity")[k % 2]
        sets, lim, T = _random_robot(rng, integration, band=k == 0)
        sb = _python_and_compiled(sets, lim, T, integration)
        xs = _states(rng, lim, 30)
        xs[:, :lim.n] = 0.5 * (lim.q_min + lim.q_max) + 0.4 * (xs[:, :lim.n] - 0.5 * (
            lim.q_min + lim.q_max))  # mostly inside: the Python search outside is slow
        xs[:, lim.n:] *= 0.25
        got = np.array([sb.braking(x) for x in xs])
        np.testing.assert_array_equal(got, np.array([sb._braking(x) for x in xs]))
        empty += sum(int((lo > hi).sum()) for lo, hi in map(sb._acceleration_box, xs))
        assert np.all(got >= lim.a_min) and np.all(got <= lim.a_max)
    assert empty > 10  # the least-violation branch ran


def test_compiled_errors_are_the_python_paths() -> None:
    rng = np.random.default_rng(24)
    sets, lim, T = _random_robot(rng, "acceleration", band=False)
    sb = _python_and_compiled(sets, lim, T, "acceleration")
    x = np.zeros(2 * lim.n)
    x[-1] = np.nan
    for method in (sb.acceleration_box, sb.velocity_box, sb.inside, sb.braking):
        with pytest.raises(SetError, match=r"x must hold finite numbers.*nan at index"):
            method(x)
        with pytest.raises(SetError, match="x must be the stacked state"):
            method(np.zeros(2 * lim.n + 1))
    # lists, integers and strided views are accepted as the Python path accepts them
    x = np.zeros(4 * lim.n)[::2]
    np.testing.assert_array_equal(sb.acceleration_box(x)[1], sb._acceleration_box(x)[1])
    np.testing.assert_array_equal(sb.inside([0] * (2 * lim.n)), sb._inside(x))


def _sets_ur() -> tuple[list[object], RobotLimits]:
    lim = RobotLimits.symmetric([2.0] * 3, 1.5, 5.0)
    return [sampled_polygon(j, 2, 0.01) for j in lim], lim


def test_core_switch_python_and_compiled(monkeypatch: pytest.MonkeyPatch) -> None:
    sets, lim = _sets_ur()
    monkeypatch.setenv(core.ENV, "python")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert not StepBounds(sets, lim, 0.01).compiled  # type: ignore[arg-type]
    monkeypatch.setenv(core.ENV, "compiled")
    assert StepBounds(sets, lim, 0.01).compiled  # type: ignore[arg-type]
    monkeypatch.setenv(core.ENV, "auto")
    assert StepBounds(sets, lim, 0.01).compiled  # type: ignore[arg-type]


def test_numba_missing_falls_back_with_one_warning(monkeypatch: pytest.MonkeyPatch) -> None:
    sets, lim = _sets_ur()
    monkeypatch.setattr(core, "numba_module", lambda: (None, "numba does not import (test)"))
    monkeypatch.setattr(core, "_warned", set())
    monkeypatch.setenv(core.ENV, "auto")
    with pytest.warns(core.CoreWarning, match=r"StepBounds runs on the Python path.*\(test\)"):
        sb = StepBounds(sets, lim, 0.01)  # type: ignore[arg-type]
    assert not sb.compiled
    lo, hi = sb.acceleration_box(np.zeros(6))
    assert lo.tolist() == [-5.0] * 3 and hi.tolist() == [5.0] * 3
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # said once
        assert not StepBounds(sets, lim, 0.01).compiled  # type: ignore[arg-type]
    monkeypatch.setenv(core.ENV, "compiled")
    with pytest.raises(SolverError, match=r"StepBounds: VIABILITY_CORE=compiled.*\(test\)"):
        StepBounds(sets, lim, 0.01)  # type: ignore[arg-type]


def test_import_viability_imports_no_numba() -> None:
    code = ("import sys, viability, viability.certify, viability.jerk, viability.mpc; "
            "print('numba' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"
