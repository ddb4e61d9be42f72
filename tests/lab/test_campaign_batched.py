"""The one-step campaign run batched: the same cases, the same judge, the same counts."""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np
import pytest
from click.testing import CliRunner

from viability.certify import safe_input, sampled_polygon
from viability.certify.batch import BatchStepBounds
from viability.cli.main import cli
from viability.lab.campaign import draw_case, run_campaign
from viability.lab.campaign.batched import batched_one_step_run
from viability.lab.campaign.runs import MUST_BE_ZERO, _cases

COUNTS = ("runs", "steps", "violation_steps", "empty_inside", "left_set", "exceptions",
          "refused", "warnings", "decel_runs", "decel_steps", "decel_violation_steps", "ran",
          "violations_by", "left_by")


def _record(monkeypatch: pytest.MonkeyPatch) -> list[tuple[Any, ...]]:
    """Every call of the batch filter's projection: (filter, states, wishes, inputs)."""
    calls: list[tuple[Any, ...]] = []
    real = BatchStepBounds.project_acceleration

    def spy(self: BatchStepBounds, x: Any, u: Any) -> Any:
        out = real(self, x, u)
        calls.append((self, np.array(x), np.array(u), np.array(out[0])))
        return out

    monkeypatch.setattr(BatchStepBounds, "project_acceleration", spy)
    return calls


def test_batched_campaign_finds_nothing_on_a_small_seed() -> None:
    out = run_campaign(12, 150, seed=11, batch=4)
    assert out.clean, out.messages
    assert all(getattr(out, k) == 0 for k in MUST_BE_ZERO)
    ran = sum(out.ran.values())
    assert ran >= 4 * 6 and ran % 4 == 0  # most cases build; each runs four loops
    assert out.runs == ran + out.refused and out.steps > 0


def test_one_loop_per_case_repeats_the_unbatched_campaign() -> None:
    plain = run_campaign(10, 120, seed=3).to_dict()
    batched = run_campaign(10, 120, seed=3, batch=1).to_dict()
    assert {k: batched[k] for k in COUNTS} == {k: plain[k] for k in COUNTS}
    assert plain["steps"] > 0


def test_batched_inputs_equal_safe_input_bit_for_bit(monkeypatch: pytest.MonkeyPatch) -> None:
    calls = _record(monkeypatch)
    cases = [draw_case(rng) for rng in _cases(4, "onestep", 0, 8)]
    out = batched_one_step_run(cases, 60, replicas=3)
    assert out.clean, out.messages
    checked = 0
    for bb, x, wish, u in calls:
        for e in range(x.shape[0]):
            sb = bb.bounds[e]
            lim = sb.limits.joint(0)
            want = float(safe_input(sb.sets[0], lim, x[e], sb.period, float(wish[e, 0]),
                                    integration=sb.integration))
            got = float(u[e, 0])
            assert got == want or (math.isnan(got) and math.isnan(want)), (e, x[e], wish[e])
            checked += 1
    assert checked > 1000


def test_cases_of_one_period_share_one_filter_with_their_own_limits(
        monkeypatch: pytest.MonkeyPatch) -> None:
    calls = _record(monkeypatch)
    cases = []
    for rng in _cases(9, "onestep", 0, 30):
        c = replace(draw_case(rng, faults=True), period=0.01, sides=4)
        try:  # keep the cases the library builds at this period
            sampled_polygon(c.controlled, c.sides, c.period, integration=c.integration)
        except Exception:
            continue
        cases.append(c)
    acc = [c for c in cases if c.integration == "acceleration"][:5]
    assert len(acc) == 5
    out = batched_one_step_run(acc, 50, replicas=2)
    assert out.clean, out.messages
    filters = {id(bb): bb for bb, *_ in calls}
    assert len(filters) == 1  # one filter for the whole group
    (bb,) = filters.values()
    assert bb.envs == 10 and calls[0][1].shape == (10, 2)
    spans = {float(sb.limits.q_max[0] - sb.limits.q_min[0]) for sb in bb.bounds}
    assert len(spans) == 5  # each case's own limits


def test_bad_batch_arguments() -> None:
    with pytest.raises(ValueError, match="batch"):
        run_campaign(2, 10, batch=-1)
    with pytest.raises(ValueError, match="batch"):
        run_campaign(2, 10, kind="mpc", batch=2)
    with pytest.raises(ValueError, match="replicas"):
        batched_one_step_run([], 10, replicas=0)
    for args in (["--mpc", "--runs", "2", "--batched"], ["--runs", "2", "--batched", "0"]):
        res = CliRunner().invoke(cli, ["campaign", *args])
        assert res.exit_code == 2 and "--batched" in res.output


def test_cli_batched_line_and_json() -> None:
    res = CliRunner().invoke(cli, ["campaign", "--one-step-runs", "3", "--mpc-runs", "0",
                                   "--steps", "40", "--workers", "1", "--batched", "2"])
    assert res.exit_code == 0, res.output
    assert "one_step (batched, 2 loops per case)" in res.stdout
    res = CliRunner().invoke(cli, ["campaign", "--runs", "3", "--steps", "40", "--workers",
                                   "1", "--batched", "--json"])
    assert res.exit_code == 0, res.output
    assert '"replicas": 8' in res.stdout
