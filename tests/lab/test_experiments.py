"""The paper's Section 5 claims, on one run of each experiment (module-scoped)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from viability.errors import SetError
from viability.lab.paper import (
    EXCEED_TOL,
    NEVER_TOL,
    RunResult,
    accel_fraction_scan,
    mode_config,
    run_all,
    run_experiment,
)
from viability.lab.paper.experiments import evaluate_claims
from viability.paper import Q_END


@pytest.fixture(scope="module")
def runs() -> dict[str, dict[str, RunResult]]:
    return run_all()


def m(runs: dict[str, dict[str, RunResult]], exp: str, mode: str) -> dict:
    return runs[exp][mode].metrics()


def test_exp1_without_position_bounds_exceeds_q_max(runs: dict) -> None:
    assert m(runs, "exp1", "none")["max_violation"] > EXCEED_TOL


def test_exp1_box_becomes_infeasible_and_still_exceeds_q_max(runs: dict) -> None:
    box = m(runs, "exp1", "box")
    assert box["infeasible_steps"] > 0 and box["infeasible_steps_per_joint"][0] > 0
    assert box["max_violation"] > EXCEED_TOL
    r = runs["exp1"]["box"]
    first = int(np.flatnonzero(r.joint_infeasible.any(axis=1))[0])
    assert all(s == "braking" for s in r.status[first:])


def test_exp1_eq8_is_never_infeasible_and_never_exceeds_a_limit(runs: dict) -> None:
    eq8 = m(runs, "exp1", "eq8")
    assert eq8["infeasible_steps"] == 0
    assert eq8["max_violation"] <= NEVER_TOL


def test_exp2_every_run_is_feasible_and_within_the_limits(runs: dict) -> None:
    for mode in ("eq8", "h3", "h4"):
        r = m(runs, "exp2", mode)
        assert r["infeasible_steps"] == 0 and r["max_violation"] <= NEVER_TOL, mode


def test_exp2_joint1_tracking_error_decreases_eq8_h3_h4(runs: dict) -> None:
    rms = [m(runs, "exp2", k)["rms_tracking_error"][0] for k in ("eq8", "h3", "h4")]
    assert rms[0] > rms[1] > rms[2]


def test_exp2_h4_polygon_contains_the_whole_reference_of_joint1(runs: dict) -> None:
    assert m(runs, "exp2", "h4")["reference_inside_set"][0]
    assert not m(runs, "exp2", "h3")["reference_inside_set"][0]
    assert not m(runs, "exp2", "eq8")["reference_inside_set"][0]


def test_joint6_does_not_exceed_its_limit_without_bounds_unlike_the_paper(runs: dict) -> None:
    """The paper says joint 6 exceeds too; with this reference the MPC stops it at 2.9004 rad.

    Its reference ends at 2.9 rad braking gently enough for the MPC to follow (see the report).
    """
    assert m(runs, "exp1", "none")["max_violation_per_joint"][5] == 0.0


def test_every_closed_loop_claim_holds_and_the_remarks_are_reported(runs: dict) -> None:
    claims = evaluate_claims(runs)
    assert all(c["holds"] for c in claims if c["kind"] == "claim")
    remarks = {c["id"]: c["holds"] for c in claims if c["kind"] == "remark"}
    assert remarks == {"exp1_joint6_exceeds": False, "exp1_reference_outside_maximal": False,
                       "exp2_joint3_between": False}


def test_ideal_tracking_measures_the_mpc_positions(runs: dict) -> None:
    r = runs["exp2"]["h3"]
    np.testing.assert_allclose(r.q_meas, r.q_mpc, atol=1e-12)


def test_metrics_are_json_ready_with_per_joint_lists(runs: dict) -> None:
    for exp in runs.values():
        for r in exp.values():
            data = json.loads(json.dumps(r.metrics(), allow_nan=False))
            for key in ("rms_tracking_error", "max_tracking_error", "reference_inside_set"):
                assert len(data[key]) == 6
            assert isinstance(data["infeasible_steps"], int)


def test_f_of_0_3_lies_in_a_window_where_the_reference_matches_the_paper() -> None:
    rows = {r["f"]: r["all"] for r in accel_fraction_scan([0.25, 0.3, 0.35])}
    assert rows == {0.25: False, 0.3: True, 0.35: False}


def test_a_lagged_joint_lets_the_measured_position_differ_from_the_mpc() -> None:
    r = run_experiment("exp2", "h4", lag=0.02)
    assert np.abs(r.q_meas - r.q_mpc).max() > 1e-4
    assert r.metrics()["infeasible_steps"] == 0


def test_unknown_experiment_and_mode_are_rejected() -> None:
    with pytest.raises(SetError, match="name must be one of exp1, exp2, got 'exp3'"):
        run_experiment("exp3", "eq8")
    with pytest.raises(SetError, match="mode must be none, box, eq8 or h<sides>, got 'hx'"):
        mode_config("hx")


def test_metrics_record_where_each_joint_ends_and_where_the_reference_leaves_its_set(
        runs: dict) -> None:
    r = runs["exp1"]["eq8"]
    M = r.metrics()
    assert M["final_position_per_joint"] == r.q_meas[-1].tolist()
    assert M["final_velocity_per_joint"] == r.qd_meas[-1].tolist()
    assert M["duration_s"] == float(r.t[-1]) and M["max_measured_minus_mpc"] <= 1e-12
    # Eq. 8 caps joint 6 at q̇ <= q_max - q: it is still short of Q_end when the run ends
    assert Q_END[5] - M["final_position_per_joint"][5] > EXCEED_TOL
    assert abs(M["final_position_per_joint"][0] - Q_END[0]) <= EXCEED_TOL
    exits = runs["exp2"]["h3"].metrics()["reference_exit_position_per_joint"]
    h3 = runs["exp2"]["h3"].sets[0]
    assert h3 is not None and exits[0] is not None
    k = int(np.flatnonzero(runs["exp2"]["h3"].q_ref[:, 0] == exits[0])[0])
    x = runs["exp2"]["h3"]
    assert h3.margin(np.array([x.q_ref[k, 0], x.qd_ref[k, 0]])) > 1e-9
    assert (h3.margin(np.stack([x.q_ref[:k, 0], x.qd_ref[:k, 0]], 1)) <= 1e-9).all()
    assert runs["exp2"]["h4"].metrics()["reference_exit_position_per_joint"][0] is None
    assert runs["exp1"]["none"].metrics()["reference_exit_position_per_joint"] == [None] * 6


def test_solver_steps_count_the_steps_that_called_the_solver(runs: dict) -> None:
    for exp in runs.values():
        for r in exp.values():
            M = r.metrics()
            assert M["solver_steps"] == int((r.n_solved > 0).sum())
            assert M["joint_solves"] == int(r.n_solved.sum())
            assert M["screened_steps"] == 0  # screening is off by default
