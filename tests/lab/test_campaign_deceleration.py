"""Deceleration limits in the campaign: drawn d != a, folded in, and judged on both bounds."""

from __future__ import annotations

import dataclasses
from fractions import Fraction

import numpy as np
import pytest

from viability.lab.campaign import Case, ExactJoint, draw_case, exact_excess, mpc_run, one_step_run
from viability.lab.campaign.cases import DECEL_SHARE, draw_deceleration
from viability.limits import JointLimits, with_deceleration

F = Fraction
#: a = 4 both ways (asymmetric sides are covered by the draw).
LIM = JointLimits.symmetric(1.0, 1.5, 4.0)


def excess(v: float, u: float, d: float | None, T: float = 0.01) -> Fraction:
    return ExactJoint(LIM, T, "acceleration", d).input_excess(F(v), F(u))


def test_slowing_down_harder_than_d_is_caught_though_within_a() -> None:
    assert excess(1.0, -3.0, d=2.0) == 1   # |u| = 3 > d = 2 while slowing down
    assert excess(-1.0, 3.0, d=2.0) == 1
    assert excess(1.0, -3.0, d=None) <= 0  # within a: fine without a deceleration limit
    assert excess(1.0, -2.0, d=2.0) == 0   # on d exactly: no excess


def test_speeding_up_is_bounded_by_a_however_large_d_is() -> None:
    assert excess(1.0, 5.0, d=8.0) == 1
    assert excess(0.0, -5.0, d=8.0) == 1   # from rest every input speeds up
    assert excess(1.0, -8.0, d=8.0) <= 0   # braking at d > a is admitted


def test_a_velocity_that_changes_sign_within_the_period_must_respect_both() -> None:
    # From 0.01 rad/s, u = -8 for 10 ms crosses zero: slowing down, then speeding up at 8 > a.
    assert excess(0.01, -8.0, d=8.0) == 4
    # Ending exactly at rest is slowing down alone (0.08 - 0.01 * 8 = 0, exactly in rationals
    # only when the doubles say so: use a period that is a power of two).
    assert excess(0.5, -8.0, d=8.0, T=0.0625) == 0
    assert excess(0.25, -8.0, d=8.0, T=0.0625) == 4


def test_the_whole_step_counts_the_input_excess() -> None:
    assert exact_excess(LIM, 0.0, 1.0, -3.0, 0.01, "acceleration", deceleration=2.0) == 1
    assert exact_excess(LIM, 0.0, 1.0, -3.0, 0.01, "acceleration") == 0


def test_the_draw_gives_d_below_and_above_a_on_a_share_of_the_joints() -> None:
    draws = [draw_case(np.random.default_rng([9, i])) for i in range(2000)]
    ds = [(c.deceleration, c.limits) for c in draws if c.deceleration is not None]
    assert abs(len(ds) / len(draws) - DECEL_SHARE) < 0.05
    below = sum(d < min(-lim.a_min, lim.a_max) for d, lim in ds)
    above = sum(d > max(-lim.a_min, lim.a_max) for d, lim in ds)
    assert below > 0.3 * len(ds) and above > 0.3 * len(ds)
    assert all(d not in (-lim.a_min, lim.a_max) for d, lim in ds)
    assert min(d for d, _ in ds) < 1e-7 and max(d for d, _ in ds) > 1e7  # every magnitude
    again = draws[0].limits
    assert draw_deceleration(np.random.default_rng(1), again) == draw_deceleration(
        np.random.default_rng(1), again)


def test_the_draw_of_d_leaves_the_other_draws_alone() -> None:
    """Every field but d is drawn as before d existed; d comes from the seed's own stream."""
    from viability.lab.campaign.cases import (
        FAULTS,
        REFERENCES,
        decel_stream,
        draw_limits,
        draw_period,
    )

    for i in range(40):
        case = draw_case(np.random.default_rng([5, i]))
        rng = np.random.default_rng([5, i])  # the draw without deceleration limits
        lim = draw_limits(rng)
        fault = str(rng.choice(FAULTS)) if rng.uniform() < 0.5 else "none"
        old = Case(limits=lim, period=draw_period(rng), sides=int(rng.integers(2, 51)),
                   integration=str(rng.choice(["acceleration", "velocity"])),
                   reference=str(rng.choice(REFERENCES)), fault=fault,
                   seed=int(rng.integers(0, 2**31)))
        assert dataclasses.replace(case, deceleration=None) == old
        assert case.deceleration == draw_deceleration(decel_stream(case.seed), case.limits)
        assert case.controlled == (case.limits if case.deceleration is None
                                   else with_deceleration(case.limits, case.deceleration))


def bang(d: float) -> Case:
    return Case(limits=LIM, period=1e-3, sides=8, integration="acceleration",
                reference="bang", fault="none", seed=4, start="interior", deceleration=d)


@pytest.mark.parametrize("d", [1.0, 16.0])
def test_the_one_step_recipe_with_d_folded_in_respects_both_bounds(d: float) -> None:
    out = one_step_run(bang(d), 400)
    assert out.clean and out.decel_runs == 1 and out.decel_steps == 400, out.to_dict()


def test_the_oracle_is_not_blind_to_a_controller_that_ignores_d(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """Given the limits without d = a/4, the recipe brakes at a: every such step is caught."""
    monkeypatch.setattr(Case, "controlled", property(lambda self: self.limits))
    out = one_step_run(bang(1.0), 400)
    assert out.violation_steps > 0
    assert out.decel_violation_steps == out.violation_steps
    assert "violation" in out.messages[0]


def test_the_mpc_with_d_on_both_joints_respects_both_bounds() -> None:
    other = JointLimits(q_min=-0.5, q_max=2.0, v_min=-1.0, v_max=2.0, a_min=-6.0, a_max=3.0)
    out = mpc_run(bang(2.0), 60, ("polygon", "sampled", False), "daqp", "none", other=other,
                  other_deceleration=9.0)
    assert out.clean and out.decel_runs == 1 and out.steps == 60, out.to_dict()
