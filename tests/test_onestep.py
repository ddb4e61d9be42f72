"""One-step robot bounds: StepBounds equals the per-joint intervals; the benchmark report."""

from __future__ import annotations

import numpy as np
import pytest

from viability.certify import StepBounds, admissible_interval, sampled_polygon
from viability.io import example_robots
from viability.lab.bench.onestep import format_onestep, run_onestep
from viability.limits import JointLimits, RobotLimits

needs_panda = pytest.mark.skipif("panda.urdf" not in example_robots(),
                                 reason="example-robot-data is not installed")


def check_step_bounds_equal_the_per_joint_intervals(scheme: str, samples: int) -> None:
    joints = [JointLimits(q_min=-0.5, q_max=1.2, v_min=-0.3, v_max=1.5, a_min=-8.0, a_max=3.0),
              JointLimits.symmetric(1.0, 0.05, 20.0), JointLimits.symmetric(3.0, 2.0, 3.0)]
    lim, T = RobotLimits.from_joints(joints), 0.05
    sb = StepBounds([sampled_polygon(j, 5, T, integration=scheme) for j in joints], lim, T,
                    integration=scheme)
    sets = list(sb.sets)
    rng = np.random.default_rng(0)
    for _ in range(samples):
        q = rng.uniform(lim.q_min - 0.1, lim.q_max + 0.1)
        if rng.uniform() < 0.3:
            q = np.where(rng.uniform(size=3) < 0.5, lim.q_min, lim.q_max)
        x = np.r_[q, rng.uniform(1.2 * lim.v_min, 1.2 * lim.v_max)]
        ref = admissible_interval(sets, lim, np.stack([x[:3], x[3:]], axis=1), T,
                                  integration=scheme)
        for a, b in zip(sb.acceleration_box(x), ref, strict=True):
            np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12)
        for a, b in zip(sb.velocity_box(x), (x[3:] + T * ref[0], x[3:] + T * ref[1]),
                        strict=True):
            np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12)


@pytest.mark.slow  # 3000 random states, the one-step bounds of each against the intervals
@pytest.mark.parametrize("scheme", ["acceleration", "velocity"])
def test_step_bounds_equal_the_per_joint_intervals_inside_outside_and_on_the_limits(
        scheme: str) -> None:
    check_step_bounds_equal_the_per_joint_intervals(scheme, 3000)


@pytest.mark.parametrize("scheme", ["acceleration", "velocity"])
def test_step_bounds_equal_the_per_joint_intervals_on_a_few_states(scheme: str) -> None:
    """The fast loop's share of the check above: its first 300 random states."""
    check_step_bounds_equal_the_per_joint_intervals(scheme, 300)


@pytest.mark.slow  # a timed benchmark run: 4 to 8 s
@needs_panda
def test_quick_run_reports_every_candidate_and_beats_the_per_joint_loop() -> None:
    res = run_onestep(quick=True)
    assert res["joints"] == 7 and res["checked"] == "64/64"
    assert {"acceleration_box", "velocity_box", "loop_admissible_interval",
            "admissible_interval_all"} <= set(res["median_s"])
    assert res["ratios"]["acceleration_box"] > 3 and res["ratios"]["velocity_box"] > 3
    text = format_onestep(res)
    assert "loop_admissible_interval" in text and "(baseline)" in text and "target 20 us" in text

