"""Correctness of the benchmark baselines, oracles and output (no timing assertions)."""

import copy
import datetime
import json
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from viability.errors import SetError
from viability.lab.bench import SMOKE, format_report, run_benchmarks, runner
from viability.lab.bench.baselines import (
    SlsqpPolygon,
    _Eq23,
    eq23_area,
    eq23_violation,
    slsqp_polygon,
)
from viability.lab.bench.closed_loop import LoopStep, mpc_step_fn, run_loop, run_loops
from viability.lab.bench.cvxpy_mpc import CvxpyMPC
from viability.lab.bench.instrument import SolveLog, StalledBackend, recording
from viability.lab.bench.machine import machine_info
from viability.lab.bench.markdown import render_markdown
from viability.lab.bench.nmpc import ExactNMPC, eq7_margin
from viability.lab.bench.profile import profile_step, profiled_mpc
from viability.lab.bench.quality import full_preview
from viability.lab.bench.results import ResultsError, json_ready, read_results, write_results
from viability.lab.bench.scaling import loglog_slope
from viability.lab.bench.scenario import experiment_reference, replicated, stress_reference
from viability.lab.bench.solver import iteration_fit, recommend_cap
from viability.lab.bench.stress import our_mpc
from viability.mpc import JointSpaceMPC, MPCConfig
from viability.paper import ur10_joint1, ur10_limits
from viability.sets import MaximalSet, optimal_polygon, quarter_area_ratio

from .bench_parts import batch_part, realtime_part

T, N = 0.008, 20


def _chain_is_viable(lim, res: SlsqpPolygon) -> bool:
    """Condition (22) on every edge and every vertex inside the maximal set."""
    x, y = res.px, res.py
    cond = y[:-1] * (y[1:] - y[:-1]) + lim.a_min * (x[:-1] - x[1:])
    inside = MaximalSet(lim).contains(np.stack([x, y], axis=1), tol=1e-8)
    return bool(np.all(cond >= -1e-8) and np.all(inside))


@pytest.mark.parametrize("a_max", [6.0, 3.0])
@pytest.mark.parametrize("sides", [3, 5, 8])
def test_slsqp_baseline_is_a_feasible_viable_chain_no_larger_than_ours(a_max, sides):
    lim = ur10_joint1(a_max)
    res = slsqp_polygon(lim, sides, starts=5, seed=1)
    assert res.violation <= 1e-8
    assert _chain_is_viable(lim, res)
    assert res.px[0] == lim.q_mean and res.py[0] == lim.v_max
    assert res.px[-1] == lim.q_max and res.py[-1] == 0.0
    assert res.quarter_ratio <= quarter_area_ratio(optimal_polygon(lim, sides)) + 1e-9


@pytest.mark.parametrize("a_max", [6.0, 3.0])
def test_fair_slsqp_from_the_parabola_start_reaches_our_optimum_for_every_h_up_to_11(a_max):
    lim = ur10_joint1(a_max)
    for h in range(3, 12):
        res = slsqp_polygon(lim, h, parabola=True)
        assert res.starts == 1 and _chain_is_viable(lim, res)
        assert res.quarter_ratio == pytest.approx(quarter_area_ratio(optimal_polygon(lim, h)),
                                                  abs=1e-6)


def test_paper_variant_of_eq23_drops_condition_22_on_the_first_edge_only():
    lim = ur10_joint1(6.0)
    x = np.array([lim.q_mean, lim.q_mean + 0.01, lim.q_max])
    y = np.array([lim.v_max, 0.1, 0.0])  # first edge far too steep, second edge viable
    assert eq23_violation(lim, x, y, first=0) > 0.1
    assert eq23_violation(lim, x, y, first=1) <= 0.0


def test_eq23_area_is_the_trapezoid_sum():
    assert eq23_area([0.0, 1.0, 3.0], [2.0, 2.0, 0.0]) == pytest.approx(2.0 + 2.0)


@settings(max_examples=25, deadline=None)
@given(st.integers(min_value=2, max_value=9), st.integers(min_value=0, max_value=10**6),
       st.booleans())
def test_eq23_gradients_match_central_finite_differences(sides, seed, paper):
    prob = _Eq23(ur10_joint1(3.0), sides, 1 if paper else 0)
    z = prob.random_start(np.random.default_rng(seed))
    eps = 1e-6
    eye = np.eye(z.size)
    fd_cost = np.array([(prob.cost(z + eps * e) - prob.cost(z - eps * e)) / (2 * eps)
                        for e in eye])
    fd_jac = np.stack([(prob.ineq(z + eps * e) - prob.ineq(z - eps * e)) / (2 * eps)
                       for e in eye], axis=1)
    np.testing.assert_allclose(prob.cost_grad(z), fd_cost, atol=1e-7)
    np.testing.assert_allclose(prob.ineq_jac(z), fd_jac, atol=1e-7)


def test_slsqp_rejects_bad_sides_and_starts():
    with pytest.raises(SetError, match=r"^sides must be >= 2, got 1$"):
        slsqp_polygon(ur10_joint1(), 1)
    with pytest.raises(SetError, match=r"^starts must be >= 1, got 0$"):
        slsqp_polygon(ur10_joint1(), 3, starts=0)


def test_stress_reference_jumps_every_0_4_s_and_a_third_of_its_targets_pass_the_limits():
    lim = ur10_limits()
    ref = stress_reference(lim, 1500)
    assert ref.shape == (1521, 6) and np.all(ref[0] == 0.0)
    jumps = np.flatnonzero(np.any(np.diff(ref[1:], axis=0) != 0, axis=1)) + 1
    assert set(np.diff(jumps)) == {50}
    beyond = np.mean(np.abs(ref[1:]) > 3.0)
    assert 0.2 < beyond < 0.45
    assert np.all(np.abs(stress_reference(lim, 200, beyond=True)[1:]) > 3.0)


def _stress_states(steps=60):
    lim = ur10_limits()
    ref = stress_reference(lim, steps)
    rec = run_loop(mpc_step_fn(our_mpc(lim)), ref, lim, T, N)
    return lim, ref, rec


@pytest.mark.parametrize("mode", ["polygon", "eq8", "box"])
def test_cvxpy_baseline_is_our_qp_the_same_first_input_on_binding_stress_states(mode):
    lim, ref, rec = _stress_states(60)
    mpc = our_mpc(lim, position_mode=mode)
    base = CvxpyMPC(mpc, "CLARABEL", {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10,
                                      "tol_feas": 1e-10})
    worst = 0.0
    for k in range(0, 60, 6):
        ours = mpc.step(rec.states[k], ref[k + 1:k + 1 + N])
        r = base.step(rec.states[k], ref[k + 1:k + 1 + N])
        assert r.status == "optimal" and ours.n_solved == 6
        worst = max(worst, float(np.max(np.abs(r.u - ours.u))))
    assert worst <= 1e-5


def test_cvxpy_baseline_refuses_position_mode_none():
    with pytest.raises(ValueError, match=r"^CvxpyMPC needs position_mode box, eq8 or polygon"):
        CvxpyMPC(our_mpc(ur10_limits(), position_mode="none"))


def test_closed_loop_oracle_sees_a_violation_between_samples():
    lim = ur10_limits()
    ref = np.zeros((N + 11, 6))

    def push(x, r):  # full acceleration towards q_max, however close it is
        return LoopStep(u=np.full(6, 3.0), status="push", fallback=np.zeros(6, bool),
                        infeasible=np.zeros(6, bool), iterations=np.zeros(6, int), n_solved=0,
                        solver_s=0.0)

    x0 = np.concatenate([np.full(6, 2.9999), np.zeros(6)])
    rec = run_loop(push, ref, lim, T, N, x0=x0)
    assert rec.violation.max() > 0 and rec.summary()["violation_steps"] > 0
    assert rec.u.shape == (10, 6) and rec.states.shape == (11, 12)


def test_interleaved_runs_equal_separate_runs_and_keep_every_limit():
    lim, ref, rec = _stress_states(60)
    both = run_loops({"a": mpc_step_fn(our_mpc(lim)),
                      "b": mpc_step_fn(our_mpc(lim, solver="osqp"))}, ref[:N + 9], lim, T, N)
    np.testing.assert_allclose(both["a"].u, rec.u[:8], atol=1e-12)
    s = rec.summary()
    assert s["max_violation"] == 0 and s["infeasible_steps"] == 0 and s["fallback_steps"] == 0


def test_recording_backend_logs_every_joint_solve_and_changes_no_input():
    lim, ref, rec = _stress_states(30)
    log = SolveLog()
    mpc = JointSpaceMPC(lim, MPCConfig(), backend=recording("daqp", log))
    out = run_loop(mpc_step_fn(mpc), ref, lim, T, N)
    np.testing.assert_allclose(out.u, rec.u, atol=1e-12)
    its, times = log.arrays()
    assert its.size == out.n_solved.sum() and np.all(times > 0)


def test_stalled_backend_puts_every_joint_on_the_braking_law():
    lim = ur10_limits()
    mpc = JointSpaceMPC(lim, MPCConfig(), backend=StalledBackend)
    res = mpc.step(np.zeros(12), np.full((N, 6), 5.0))
    assert res.fallback and res.joint_fallback.all()
    assert set(res.joint_status) == {"iteration_limit"}


@pytest.mark.parametrize("screen", [True, False])
def test_profiled_step_replays_step_exactly(screen):
    _, ref, rec = _stress_states(30)
    mpc, timer = profiled_mpc(screen=screen)
    for k in range(30):
        res, stages = profile_step(mpc, timer, rec.states[k], ref[k + 1:k + 1 + N])
        np.testing.assert_allclose(res.u, rec.u[k], atol=1e-12)
        assert all(v >= 0 for v in stages.values()) and stages["solver"] > 0


def test_iteration_fit_recovers_a_line_and_the_cap_is_a_rounded_multiple():
    it = np.array([1, 2, 5, 10, 20])
    fit = iteration_fit(it, 4e-6 + 2e-6 * it)
    assert fit["per_iteration_s"] == pytest.approx(2e-6) and fit["fixed_s"] == pytest.approx(4e-6)
    assert fit["per_iteration_p99_s"] >= 2e-6
    assert recommend_cap(65) == 100 and recommend_cap(10, factor=2, step=10) == 20


def test_full_preview_is_a_ceiling_for_our_mpc_and_its_bounds_bracket_the_exact_optimum():
    from viability.lab.paper import run_experiment

    lim = ur10_limits()
    ref = experiment_reference("exp1")
    K = len(ref) - N - 1
    lo = full_preview(lim.joint(0), ref[:K + 1, 0])
    hi = full_preview(lim.joint(0), ref[:K + 1, 0], tighten=True)
    assert lo["status"] == hi["status"] == "optimal"
    assert lo["cost"] <= hi["cost"] + 1e-9 and hi["max_excursion"] == 0.0
    assert np.all(np.abs(np.diff(hi["q"])) <= T * 2.0 + 1e-9)  # velocity cap 2 rad/s
    ours = run_experiment("exp1", "h4").metrics()["rms_tracking_error"][0]
    assert lo["rms"] < ours < 2 * lo["rms"]


def test_full_preview_tracks_a_feasible_reference_exactly():
    lim = ur10_limits()
    t = T * np.arange(101)
    ref = 0.5 * (1.0 - np.cos(t))  # from rest; 0.5 rad/s, 0.5 rad/s²: inside the limits
    res = full_preview(lim.joint(0), ref, lam=0.0)
    assert res["rms"] < 1e-6


def test_exact_nmpc_respects_eq7_and_touches_it_on_a_short_run():
    lim = ur10_limits()
    nmpc = ExactNMPC(lim, period=T, horizon=N, lam=1e-6)
    x = np.zeros(12)
    x[0], x[6] = 2.2, 1.8
    x[5], x[11] = -0.5, -1.0
    ref = np.tile(np.array([3.5, 0.1, 0.0, 0.0, 0.0, -1.0]), (N, 1))
    margins, statuses = [], []
    for _ in range(15):
        res = nmpc.step(x, ref)
        statuses.append(res.success)
        margins.append(float(np.max(eq7_margin(lim, res.predicted_q, res.predicted_qd))))
        u = np.clip(res.u, lim.a_min, lim.a_max)
        x = np.concatenate([x[:6] + T * x[6:] + 0.5 * T**2 * u, x[6:] + T * u])
        assert float(eq7_margin(lim, x[:6], x[6:])) <= 1e-7
    assert all(statuses)
    assert max(margins) <= 1e-6
    assert max(margins) >= -1e-4  # Eq. 7 was active: the check could have failed


def test_replicated_limits_repeat_the_ur10_and_loglog_slope_of_a_line_is_one():
    lim = replicated(2)
    assert lim.n == 12
    np.testing.assert_array_equal(lim.v_max[6:], ur10_limits().v_max)
    assert loglog_slope([6, 12, 24], [1.0, 2.0, 4.0]) == pytest.approx(1.0)


def test_machine_info_names_cpu_cores_and_versions():
    info = machine_info()
    assert info["cores"] >= 1 and info["cpu"]
    assert info["numpy"] == np.__version__


@pytest.fixture(scope="module")
def smoke():
    return run_benchmarks(sizes=SMOKE)


def test_bench_json_has_the_headline_keys(smoke):
    out = json.loads(json.dumps(smoke))
    for b in ("daqp", "osqp"):
        s = out["mpc"]["stress"][b]
        for key in ("median_s", "p99_s", "max_s", "cpu_p99_s", "fallback_steps",
                    "infeasible_steps", "max_violation"):
            assert key in s, (b, key)
        assert s["median_s"] > 0 and s["p99_s"] >= s["median_s"] and s["max_s"] >= s["p99_s"]
    jit = out["mpc"]["stress"]["machine_jitter"]
    assert jit["p99_over_median"] >= 1.0 and jit["ops"] >= 1 and jit["count"] >= 100
    assert out["mpc"]["stress"]["p99_over_median"]["fixed_work"] == jit["p99_over_median"]
    assert out["mpc"]["speedup_vs_cvxpy_param"] > 0
    assert out["mpc"]["speedup_vs_cvxpy_param_screened"] > 0
    assert out["polygon"]["speedup"] > out["polygon"]["speedup_fair"] > 0
    assert out["quality"]["ceiling_rms"] > 0
    assert set(out["quality"]["ratio"]) == {"eq8", "h3", "h4", "h6", "h11"}
    assert all(set(v) == {"20", "40"} for v in out["quality"]["ratio"].values())
    assert {r["n"] for r in out["scaling"]["rows"]} == {6, 12}
    assert set(out["mpc"]["profile"]["screen"]["stages"]) >= {"step_bounds", "solver"}
    assert out["mpc"]["daqp"]["recommendation"]["iter_limit"] >= 25
    for key in ("cpu", "cores", "python", "numpy", "osqp", "viability", "started_utc",
                "ended_utc"):
        assert out["machine"][key]


def test_bench_stress_keeps_every_limit_and_our_mpc_never_beats_the_ceiling(smoke):
    s = smoke["mpc"]["stress"]["daqp"]
    assert s["max_violation"] == 0 and s["infeasible_steps"] == 0
    assert all(v["20"] >= 1.0 - 1e-6 for v in smoke["quality"]["ratio"].values())
    assert smoke["polygon"]["area_ok"] is True and smoke["polygon"]["fair_optimal"] is True


def test_bench_report_names_the_machine_and_every_part(smoke):
    text = format_report(smoke)
    assert text.startswith("machine: ")
    for title in ("1. Polygon", "2. MPC stress", "3. Scaling", "4. Quality", "profile (screen)",
                  "machine jitter: identical numpy work"):
        assert title in text


def test_blas_threads_are_pinned_and_restored():
    from viability.lab.bench.blas import blas_threads, limit_blas_threads, set_blas_threads

    before = blas_threads()
    try:
        assert all(v == 1 for v in limit_blas_threads(1).values())
    finally:
        assert set_blas_threads(before) == before


@pytest.mark.slow  # a Python process per script: about 1 s each
@pytest.mark.parametrize("script", sorted(p.name for p in
                                          (Path(__file__).parents[2] / "benchmarks").glob("*.py")))
def test_benchmark_scripts_parse_their_options(script: str) -> None:
    import subprocess
    import sys

    path = Path(__file__).parents[2] / "benchmarks" / script
    out = subprocess.run([sys.executable, str(path), "--help"], capture_output=True, text=True,
                         check=True).stdout
    assert "--quick" in out and "--json" in out


def test_run_benchmarks_records_the_run_the_machine_and_the_load(monkeypatch):
    monkeypatch.setattr(runner, "_RUNNERS", {"polygon": lambda s: {"ran": s.quick}})
    out = run_benchmarks(parts=("polygon",), sizes=SMOKE, command=["viability", "bench"])
    m = out["machine"]
    start = datetime.datetime.fromisoformat(m["started_utc"])
    end = datetime.datetime.fromisoformat(m["ended_utc"])
    assert start.utcoffset() == datetime.timedelta(0) and start <= end
    assert m["command"] == ["viability", "bench"]
    assert m["options"] == {"quick": True, "only": ["polygon"], "parts": ["polygon"],
                            "sizes": "smoke"}
    assert m["viability"] == metadata.version("viability")
    for key in ("load_average", "load_average_end"):
        assert m[key] is None or len(m[key]) == 3
    assert "date" not in out and "load_average_end" not in out  # one place: the machine block
    monkeypatch.setattr(runner, "_RUNNERS", {p: (lambda s: {}) for p in runner.PARTS})
    m = run_benchmarks(quick=True)["machine"]
    assert m["options"]["only"] is None and m["command"] is None
    assert m["options"]["parts"] == list(runner.available_parts(quick=True))
    assert m["options"]["sizes"] == "quick"


def test_results_file_is_strict_json_and_reads_back(tmp_path):
    res = {"machine": {"cpu": "x"}, "seconds": {"mpc": 1.5}, "mpc": {"r": [1.0, float("nan")]}}
    path = tmp_path / "bench.json"
    written = write_results(res, path)
    text = path.read_text(encoding="utf-8")
    assert "NaN" not in text and text.endswith("\n")
    assert read_results(path) == written == {**res, "mpc": {"r": [1.0, None]},
                                             "non_finite": ["mpc.r[1] = nan"]}
    assert json_ready(written) == written  # idempotent
    for content, msg in (("{", "is not JSON"), ("[]", "holds a list"),
                         ('{"machine": {}}', "no 'seconds' object")):
        path.write_text(content, encoding="utf-8")
        with pytest.raises(ResultsError, match=msg):
            read_results(path)


def test_markdown_page_of_a_smoke_run_has_every_part_and_is_deterministic(smoke):
    res = json.loads(json.dumps(json_ready(smoke)))
    page = render_markdown(res)
    assert page == render_markdown(copy.deepcopy(res)) and page.endswith("\n")
    assert page.startswith("# Performance\n")
    m = res["machine"]
    for text in (f"| CPU | {m['cpu']} |", f"| logical cores | {m['cores']} |",
                 f"numpy {m['numpy']}", f"| viability | {m['viability']} |",
                 "a **smoke run**", "## Optimal polygon: closed form vs SLSQP on Eq. 23",
                 "## MPC stress test: ours (DAQP) vs the OSQP backend",
                 "## MPC: ours vs cvxpy with Parameters", "## MPC: the DAQP backend",
                 "## MPC: where a step's time goes", "## Scaling with the number of joints",
                 "## Tracking quality", "## One-step robot bounds",
                 "## Batch safety filter: many robots against a plain clip",
                 "## Real-time: the compiled MPC step against the Python step",
                 "## Real-time: the compiled one-step bounds",
                 "## Real-time: the compiled jerk MPC\n\nMeasured only in a full run", "## Targets",
                 "## Where we lose", "## Run time"):
        assert text in page, text
    assert "## Jerk-limited joints" not in page  # not in a smoke run
    rows = [line for line in page.splitlines() if line.startswith("| ")]
    assert all(line.endswith(" |") for line in rows)


def test_markdown_figures_come_from_the_result(smoke):
    res = json.loads(json.dumps(json_ready(smoke)))
    res["polygon"]["rows"][0]["speedup"] = 12345.0
    res["mpc"]["stress"]["osqp"]["median_s"] = 0.5
    st = res["mpc"]["stress"]
    side = st.get("daqp_side_by_side", st["daqp"])
    side["median_s"] = 0.25e-3
    page = render_markdown(res)
    assert "| 12,345× |" in page
    assert "| median step | 250.0 µs | 500.00 ms | 2,000× |" in page


def test_markdown_leaves_out_missing_parts_and_shows_failed_ones(smoke):
    res = json.loads(json.dumps(json_ready(smoke)))
    del res["scaling"]
    res["quality"] = {"error": "quality needs the 'bench' extra: no module named casadi"}
    page = render_markdown(res)
    assert "## Scaling" not in page
    assert "## Tracking quality\n\nNot measured in this run: quality needs the 'bench' extra" \
        in page
    bare = render_markdown({"machine": {"cpu": "X", "cores": 2}, "seconds": {}})
    assert "##" not in bare and "| CPU | X |" in bare


def test_where_we_lose_says_only_what_the_numbers_say(smoke):
    res = json.loads(json.dumps(json_ready(smoke)))
    c = res["mpc"]["cvxpy"]["stress"]["cvxpy"]["clarabel"]
    c["ratio"], c["agrees"], c["max_abs_du"] = 2.0, True, 1e-7
    res["mpc"]["cvxpy"]["stress"]["speedup"] = 2.0
    page = render_markdown(res)
    assert "cvxpy + clarabel is faster than our step on stress" not in page
    c["ratio"] = 0.5
    assert "cvxpy + clarabel is faster than our step on stress" in render_markdown(res)
    c["ratio"], c["agrees"], c["max_abs_du"] = 1.5, False, 0.25
    page = render_markdown(res)
    assert ("cvxpy + clarabel (defaults) is faster than the baseline we quote on stress "
            "(ours ÷ it: 1.50× against 2.00×), but its first inputs differ from ours by up "
            "to 0.25 rad/s²") in page
    res["mpc"]["daqp"]["screen_speedup"] = {"stress": 2.0}
    assert "Screening costs time on" not in render_markdown(res)
    res["mpc"]["daqp"]["screen_speedup"] = {"stress": 0.5}
    assert "Screening costs time on stress (median step 2.00× the default's)" in \
        render_markdown(res)


def test_performance_page_is_the_rendering_of_the_recorded_results():
    root = Path(__file__).parents[2] / "docs"
    data = read_results(root / "data" / "bench.json")
    assert data["machine"]["command"][:2] == ["viability", "bench"]
    assert (root / "performance.md").read_text(encoding="utf-8") == render_markdown(data)


def _jerk_part(ours_violations=0, box_rms=0.2):
    demo = [{"scenario": "step", "variant": v, "violations": {"q": q, "qd": 0, "qdd": 0,
                                                              "jerk": 0},
             "max_jerk_ratio": 1.0, "infeasible_steps": 0, "fallback_steps": 0,
             "rms_error": rms, "setup_s": 0.5, "step_mean_s": 1e-3, "step_max_s": 2e-3}
            for v, q, rms in (("jerk-viable", ours_violations, 0.1), ("box", 0, box_rms))]
    adv = {"accepted": 50, "violating": 3, "worst_violation": 1e-3, "empty_ranges": 0}
    return {"volume": [{"case": "c", "sides": 3, "rings": 1, "facets_per_bound": 9,
                        "rows": 20, "vertices": 30, "volume_ratio": 0.8125, "certified": True,
                        "build_s": 0.2, "certify_s": 0.01}],
            "ruckig": [{"case": "c", "states": 500, "max_dt_s": 1e-12, "max_dq_rad": 2e-12,
                        "peak_gap_min_rad": 0.0, "peak_gap_max_rad": 1e-9, "ruckig_us": 30.0,
                        "peak_gain_us": 0.5}],
            "klimits": [{"case": "c", "states": 50, "seconds": 0.5,
                         "klimits_width_mean": 100.0, "ours_width_mean": 80.0,
                         "klimits_wider_frac": 0.25, "klimits_contains_ours_frac": 0.9,
                         "klimits_us_per_call": 40.0, "ours_us_per_call": 20.0,
                         "klimits": adv, "ours": {**adv, "violating": 0}}],
            "demo": demo}


def test_markdown_jerk_part_tables_and_losses():
    res = {"machine": {"cpu": "X", "cores": 2}, "seconds": {"jerk": 12.0}, "jerk": _jerk_part()}
    page = render_markdown(res)
    assert "## Jerk-limited joints" in page
    assert "| c | 3 | 1 | 9 | 20 | 0.8125 | yes |" in page
    assert "| 30.0 µs | 0.5 µs | 60.0× |" in page  # Ruckig ÷ ours
    assert "| 40.0 µs | 20.0 µs | 2.00× |" in page  # klimits ÷ ours
    assert "hold 0.812 to 0.812 of the maximal set's volume" in page
    assert "klimits' one-step range is wider than ours on 25 % of the states of c" in page
    assert "jerk-viable MPC violated" not in page and "tracks better" not in page
    res["jerk"] = _jerk_part(ours_violations=2, box_rms=0.05)
    page = render_markdown(res)
    assert "the jerk-viable MPC violated a limit 2 times" in page
    assert "the box MPC tracks better without violating a limit: RMS error 0.0500 rad" in page


def test_markdown_batch_section_rows_targets_and_losses():
    res = {"machine": {"cpu": "X", "cores": 2}, "seconds": {}, "batch": batch_part()}
    page = render_markdown(res)
    assert "## Batch safety filter: many robots against a plain clip" in page
    assert "median over 3 rounds of the mean time per step. PyTorch ran on one thread." in page
    assert "| NumPy | 4,096 | 6.05 ms | 167.4 µs | 36.1× | 4.74 M | 171 M |" in page
    assert "| JAX (`jax.jit`) | 1 | 675.0 µs | 8.6 µs | 78.5× |" in page
    assert ("The targets, NumPy at 4,096 robots: at least 14 M joint-steps/s (measured "
            "4.74 M): **missed**; at most 1.50× a clip (measured 36.1×): **missed**.") in page
    assert ("- The batch filter takes a multiple of a plain clip's time (the clip certifies "
            "nothing, but it is what the filter replaces): 36.1× on NumPy at 4,096 robots "
            "(6.05 ms against 167.4 µs a step), 72.3× on PyTorch (eager, CPU)") in page
    assert "Not installed" not in page
    for B in ("1", "256", "4096"):  # the filter as cheap as the clip: no loss on NumPy
        res["batch"]["numpy"][B]["clip_ratio"] = 0.75
    page = render_markdown(res)
    assert "| NumPy | 4,096 | 6.05 ms | 167.4 µs | 0.75× |" in page
    assert "replaces): 72.3× on PyTorch" in page and "on NumPy at" not in page
    res["batch"] = batch_part(("numpy",))  # PyTorch and JAX not installed
    page = render_markdown(res)
    assert "Not installed in this run, so not measured: PyTorch (eager, CPU), JAX" in page
    assert "| PyTorch" not in page and "one thread" not in page


def test_markdown_realtime_sections_targets_and_losses():
    res = {"machine": {"cpu": "X", "cores": 2}, "seconds": {}, "realtime": realtime_part()}
    page = render_markdown(res)
    for text in ("## Real-time: the compiled MPC step against the Python step",
                 "1,500 steps × 1 repetition, each",
                 "| median step | 95.0 µs | 306.4 µs | 0.31× | ≤ 0.30×: **missed** |",
                 "| p99 step | 182.7 µs | 468.7 µs | 0.39× | ≤ 0.40×: met |",
                 "| alone: median step | 76.9 µs | 291.1 µs | 0.26× |  |",
                 "| median | 95.0 µs | 54.0 µs | 1.76× | ≤ 2.00×: met |",
                 "inputs are equal, bit for bit, on every step; the joints' statuses are the "
                 "same", "| construction in a fresh process (the kernels from numba's on-disk "
                 "cache, the warm-up steps) | 600.00 ms | – |",
                 "## Real-time: the compiled one-step bounds",
                 "| `acceleration_box` | 2.9 µs | 23.6 µs | 0.12× |", "on 64/64 states",
                 "## Real-time: the compiled jerk MPC\n\nMeasured only in a full run; not in "
                 "this one.",
                 "- The compiled MPC step's median is 0.31× the Python step's (95.0 µs against "
                 "306.4 µs), over the target of 0.30×; alone on the same states, 0.26×.",
                 "- The compiled MPC step gains less in the tail than at the median"):
        assert text in page, text
    assert "fell back" not in page and "disagree" not in page and "jerk MPC misses" not in page
    s = res["realtime"]["stress"]
    s.update(p99_ratio=0.45, max_abs_du=1e-9, same_status=False, fallback_steps=3)
    page = render_markdown(res)
    assert ("p99 is 0.45× the Python step's (182.7 µs against 468.7 µs), over the target of "
            "0.40×; in CPU time 0.41×") in page
    assert "gains less in the tail" not in page
    assert "differ by at most 1e-09 rad/s²; the joints' statuses are **not** the same" in page
    assert ("disagree: inputs up to 1e-09 rad/s² apart, and the joints' statuses differ on "
            "some step") in page
    assert "fell back to the braking law on 3 of 1,500 stress steps" in page


def test_markdown_realtime_jerk_mpc_tail_against_the_machines_own():
    res = {"machine": {"cpu": "X", "cores": 2}, "seconds": {},
           "realtime": realtime_part(jerk=True)}
    page = render_markdown(res)
    assert "Measured only in a full run" not in page
    assert ("| ramp | 450.0 µs | 717.0 µs | 4.80 ms | 1.59× | 430.0 µs | 760.0 µs | 4.60 ms | "
            "1.77× |") in page
    assert "| step | 2,600 | 450.0 µs | 720.0 µs |" in page
    assert "Python 215.6 µs (compiled ÷ Python 0.015×); equal on 64/64 states" in page
    assert "p99 **missed**, worst step **missed**" in page
    assert ("- The compiled jerk MPC misses its p99 and worst-step targets on the ramp: p99 "
            "717.0 µs, max 4.80 ms, median 450.0 µs. Fixed work of 430.0 µs on the same "
            "machine had a p99 of 760.0 µs") in page
    assert "tail on the ramp is longer" not in page  # 1.59× its median against 1.77×
    res["realtime"] = realtime_part(jerk=True, control_p99=500e-6)
    page = render_markdown(res)
    assert ("The compiled jerk MPC's tail on the ramp is longer than the machine's own: its "
            "p99 is 1.59× its median, fixed work's 1.16×") in page
    res["realtime"]["targets_s"] = {"onestep7": 5e-6, "jerk_p99": 250e-6, "jerk_max": 500e-6}
    page = render_markdown(res)
    assert "The target of at most 5.0 µs a call: met." in page
    assert "p99 at most 250.0 µs **missed**, worst step at most 500.0 µs **missed**" in page
    assert "(the median alone is over the p99 target of 250.0 µs)" in page
