"""The one-step robot bounds benchmark: the proposal's box is StepBounds' box, the report."""

from __future__ import annotations

import numpy as np
import pytest

from viability.bench.onestep import FusedBox, format_onestep, run_onestep
from viability.certify import StepBounds, sampled_polygon
from viability.io.survey import example_robots
from viability.limits import JointLimits, RobotLimits

needs_panda = pytest.mark.skipif("panda.urdf" not in example_robots(),
                                 reason="example-robot-data is not installed")


@pytest.mark.parametrize("scheme", ["acceleration", "velocity"])
def test_fused_box_equals_step_bounds_inside_outside_and_on_the_limits(scheme: str) -> None:
    joints = [JointLimits(q_min=-0.5, q_max=1.2, v_min=-0.3, v_max=1.5, a_min=-8.0, a_max=3.0),
              JointLimits.symmetric(1.0, 0.05, 20.0), JointLimits.symmetric(3.0, 2.0, 3.0)]
    lim, T = RobotLimits.from_joints(joints), 0.05
    sb = StepBounds([sampled_polygon(j, 5, T, integration=scheme) for j in joints], lim, T,
                    integration=scheme)
    fused = FusedBox(sb)
    rng = np.random.default_rng(0)
    for _ in range(3000):
        q = rng.uniform(lim.q_min - 0.1, lim.q_max + 0.1)
        if rng.uniform() < 0.3:
            q = np.where(rng.uniform(size=3) < 0.5, lim.q_min, lim.q_max)
        x = np.r_[q, rng.uniform(1.2 * lim.v_min, 1.2 * lim.v_max)]
        for a, b in zip(sb.acceleration_box(x), fused.acceleration_box(x), strict=True):
            np.testing.assert_array_equal(a, b)
        for a, b in zip(sb.velocity_box(x), fused.velocity_box(x), strict=True):
            np.testing.assert_array_equal(a, b)


@needs_panda
def test_quick_run_reports_every_candidate_and_beats_the_per_joint_loop() -> None:
    res = run_onestep(quick=True)
    assert res["joints"] == 7 and res["proposal_checked"] == "64/64"
    assert {"acceleration_box", "velocity_box", "loop_admissible_interval",
            "admissible_interval_all", "proposal_acceleration_box"} <= set(res["median_s"])
    assert res["ratios"]["acceleration_box"] > 3 and res["ratios"]["velocity_box"] > 3
    text = format_onestep(res)
    assert "loop_admissible_interval" in text and "(baseline)" in text and "target 20 us" in text

