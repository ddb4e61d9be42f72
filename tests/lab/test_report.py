"""The report's prose comes from the data: f windows, the reference's exit, quick runs, layers."""

from __future__ import annotations

import ast
import importlib
import inspect
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest

import viability.lab.paper.report.captions as captions
import viability.lab.paper.report.prose as report
from viability.lab.paper.experiments import accel_fraction_windows, reference_exit


def scan_row(f: float, ok: bool, j6: bool = False) -> dict[str, object]:
    return {"f": f, "all": ok, "exp1_j6_outside_maximal": j6, "exp2_j3_between_eq7_eq8": False}


def test_report_imports_nothing_from_the_cli() -> None:
    for path in Path(report.__file__).parent.glob("*.py"):  # every module of the report
        tree = ast.parse(path.read_text())
        mods = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
        assert not [m for m in mods if m.startswith("viability.cli")], path


def test_f_windows_are_the_runs_of_the_scan() -> None:
    rows = [scan_row(f, f in (0.2, 0.21, 0.3)) for f in (0.19, 0.2, 0.21, 0.22, 0.3, 0.31)]
    assert accel_fraction_windows(rows) == [(0.2, 0.21), (0.3, 0.3)]
    assert accel_fraction_windows([scan_row(0.1, True), scan_row(0.2, True)]) == [(0.1, 0.2)]
    assert accel_fraction_windows([scan_row(0.1, False)]) == []


def test_the_choice_of_f_paragraph_states_the_windows_of_its_scan() -> None:
    rows = [scan_row(round(0.1 + 0.01 * k, 2), 3 <= k <= 5, j6=k < 2) for k in range(10)]
    data = {"accel_fraction_scan": rows, "settings": {"f": 0.14},
            "f_windows": accel_fraction_windows(rows)}
    text = report._f_paragraph(data)
    assert "(f from 0.1 to 0.19, step 0.01) both hold only for 0.13 ≤ f ≤ 0.15." in text
    assert "We use f = 0.14 (in the window 0.13–0.15)." in text
    assert "only for 0.1 ≤ f ≤ 0.11, never together with joint 1's statements;" in text
    assert "0.22" not in text and "0.315" not in text


def test_experiment_1_leaves_the_maximal_set_only_through_the_velocity_cap() -> None:
    ex = reference_exit(0.3)
    assert round(ex["peak_velocity"], 4) == 2.0014 and ex["velocity_cap"] == 2.0
    assert ex["outside_maximal"] and ex["only_through_cap"]
    assert captions._exit_sentence(ex) == (
        "Experiment 1's reference of joint 1 leaves the maximal set only by peaking at 2.0014 "
        "rad/s against q̇_max = 2 rad/s: with the velocity cap lifted it stays inside Eq. 7 "
        "(Figure 7, bottom right).")
    low = reference_exit(0.225)  # in the lower window it crosses the braking curve instead
    assert low["outside_maximal"] and not low["only_through_cap"]


def test_the_sensitivity_paragraph_reports_each_f_from_the_data() -> None:
    claims = [{"id": "a", "kind": "claim", "holds": True},
              {"id": "b", "kind": "claim", "holds": True}]
    row = {"claims": {"a": True, "b": False}, "exp1_none_peak_q_j1": 2.99,
           "exp2_ref_inside_h3_j1": True, "exp2_rms_j1": {"eq8": 0.07, "h3": 1e-4, "h4": 2e-4}}
    data = {"f_windows": [(0.3, 0.31)], "claims": claims, "settings": {"f": 0.3},
            "main_run": {"claims": {"a": True, "b": True}, "exp1_none_peak_q_j1": 3.0879},
            "sensitivity": {"f": {"0.225": row}}}
    lines = report._sensitivity_paragraph(data).splitlines()
    assert lines[0].startswith("- f = 0.225 (outside the windows): b fails; experiment 1's "
                               "reference peaks at 1.8077 rad/s (cap 2) and the unbounded MPC "
                               "reaches 2.9900 rad, 10.0 mrad short of q_max.")
    assert lines[1] == ("- f = 0.3 (in the window 0.3–0.31): every closed-loop claim holds; "
                        "experiment 1's reference peaks at 2.0014 rad/s (cap 2) and the "
                        "unbounded MPC reaches 3.0879 rad, 87.9 mrad past q_max.")
    assert lines[2] == ("- At f = 0.225 the h = 3 polygon already contains experiment 2's "
                        "reference of joint 1 (RMS 0.100 mrad with h = 3, 0.200 mrad with "
                        "h = 4).")  # twice the error: not "alike"


def test_the_tables_paragraph_names_the_columns_that_differ() -> None:
    tab = {"paper": {"eq8": 0.5, "3": 0.6, "4": 0.6, "eq7": 1.0},
           "diff": {"eq8": 0.0, "3": 0.0, "4": 0.01, "eq7": 0.0}}
    assert report._tables_paragraph([tab]) == (
        "Ours match the paper to ±5e-5 except Table 1 at h = 4, where ours are larger. Our "
        "polygons are the global optimum of Eq. 23 in closed form, so the paper's multi-start "
        "search stopped at local optima there (its tables repeat the h = 3 value at h = 4).")


def test_a_joint_that_ends_off_its_target_is_said_to_end_there() -> None:
    m = {"final_position_per_joint": [2.9, 2.826], "final_velocity_per_joint": [-7e-4, 0.174],
         "duration_s": 3.072}
    assert report._end_phrase(0, m, 0.0, 2.9) == (
        "joint 1 settles on Q_end = 2.9 rad (2.9000 rad at t = 3.072 s)")
    assert report._end_phrase(1, m, 0.5, 2.9) == (
        "joint 2 ends the run (t = 3.072 s) at 2.8260 rad, 74.0 mrad short of Q_end = 2.9 rad, "
        "still moving at 0.174 rad/s")
    down = {"final_position_per_joint": [-1.49], "final_velocity_per_joint": [0.0],
            "duration_s": 1.0}
    assert "10.0 mrad short of Q_end = -1.5 rad" in report._end_phrase(0, down, 0.5, -1.5)
    assert "10.0 mrad past Q_end = -1.48 rad" in report._end_phrase(0, down, 0.5, -1.48)


def _solver_data(steps: int, solver: int, screened: int) -> dict[str, Any]:
    run = {"steps": steps, "solver_steps": solver, "screened_steps": screened}
    return {"experiments": {"exp": {"runs": {"a": run, "b": run}}},
            "settings": {"screen": screened > 0}}


def test_the_solve_time_caption_counts_solver_and_screened_steps() -> None:
    assert captions._solver_note(_solver_data(10, 10, 0)) == (
        " Every one of the 20 MPC steps of these 2 runs called the QP solver; screening (off) "
        "answered no joint without it.")
    assert captions._solver_note(_solver_data(10, 7, 4)) == (
        " 14 of the 20 MPC steps of these 2 runs called the QP solver and 6 did not; in 8 steps "
        "screening answered at least one joint without it.")


def test_screening_is_counted_per_step_in_the_run_metrics() -> None:
    from viability.lab.paper import LineReference, mode_config, simulate
    from viability.paper import Q_END, Q_START, ur10_limits

    r = simulate(ur10_limits(), LineReference(Q_START, Q_END, 2.65, 0.3),
                 mode_config("h4", screen=True), 0.2)
    m = r.metrics()
    assert r.n_screened is not None and r.n_screened.max() > 0
    assert m["screened_steps"] == int((r.n_screened > 0).sum()) > 0
    assert m["solver_steps"] == int((r.n_solved > 0).sum()) <= m["steps"]
    assert m["joint_solves"] + int(r.n_screened.sum()) <= 6 * m["steps"]


def _tables(gains6: list[float], gains3: list[float]) -> list[dict[str, Any]]:
    def ours(eq8: float, gains: list[float]) -> dict[str, float]:
        out, x = {"eq8": eq8, "3": 0.9}, 0.9
        for h, g in zip((4, 5, 6), gains, strict=True):
            x += g
            out[str(h)] = x
        return out

    return [{"a_max": 6.0, "ours": ours(0.91, gains6)}, {"a_max": 3.0, "ours": ours(0.82, gains3)}]


def test_the_figure_4_note_compares_the_tables_it_reads() -> None:
    every = captions._fig4_note(_tables([0.01, 0.005, 0.002], [0.02, 0.01, 0.004]))
    assert every == (" Eq. 8 covers 0.8200 of the maximal set's first-quarter area here, against "
                     "0.9100 with q̈ ±6 rad/s²; every edge added from h = 3 to h = 6 wins back "
                     "more area than there.")
    some = captions._fig4_note(_tables([0.01, 0.005, 0.002], [0.02, 0.001, 0.004]))
    assert some.endswith("an added edge wins back more area than there only at h = 4 and 6.")
    assert captions._fig4_note(_tables([0.01] * 3, [0.001] * 3)).endswith(
        "no added edge wins back more area than there.")
    assert captions._fig3_note(_tables([0.01] * 3, [0.01] * 3)) == (
        " First-quarter area over the maximal set's (Table 1): Eq. 8 0.9100, h = 3 0.9000, "
        "h = 4 0.9100, h = 6 0.9300.")


def test_the_polygons_paragraph_names_the_polygons_the_runs_used() -> None:
    rows = [{"viable_at_T": True, "area_loss_sampled": 0.0}, {"viable_at_T": False}]
    sampled = report._polygons_paragraph(rows, 0.008, "sampled")
    assert sampled.startswith("The h = 3 and h = 4 runs use `sampled_polygon`, the largest")
    assert "finds 1 of the 2 viable" in sampled and "returns the same polygons" in sampled
    assert report._polygons_paragraph(rows, 0.008, "continuous").startswith(
        "The h = 3 and h = 4 runs use the paper's continuous-time optimal polygons.")


def test_the_choice_of_f_paragraph_says_whether_joint_6_can_join_joint_1() -> None:
    def text(j6: set[int]) -> str:
        rows = [scan_row(round(0.1 + 0.01 * k, 2), 3 <= k <= 5, j6=k in j6) for k in range(10)]
        return report._f_paragraph({"accel_fraction_scan": rows, "settings": {"f": 0.14},
                                    "f_windows": accel_fraction_windows(rows)})

    assert "only for 0.1 ≤ f ≤ 0.11, never together with joint 1's statements;" in text({0, 1})
    assert ("only for 0.12 ≤ f ≤ 0.14, together with joint 1's statements for 0.13 ≤ f ≤ 0.14;"
            in text({2, 3, 4}))


def test_the_lag_sentence_states_the_measured_gap() -> None:
    assert report._lag_gap({"0.02": {"max_measured_minus_mpc": 0.0123}}) == (
        "the measured position then differs from the MPC's by up to 12.300 mrad with τ = 0.02 s")


def test_limits_are_written_as_they_are() -> None:
    assert report._pm([-3.0] * 2, [3.0] * 2, "rad") == "±3 rad"
    assert report._pm([-2.0, -3.0], [2.0, 3.0], "rad/s") == "±(2, 3) rad/s"
    assert report._pm([-1.0, -3.0], [2.0, 3.0], "rad") == "[-1, 2], [-3, 3] rad"


def _docstrings(mod: ModuleType) -> list[str]:
    out = [mod.__doc__ or ""]
    for obj in vars(mod).values():
        if getattr(obj, "__module__", None) != mod.__name__:
            continue
        out.append(getattr(obj, "__doc__", None) or "")
        if inspect.isclass(obj):
            out += [getattr(v, "__doc__", None) or "" for v in vars(obj).values()]
    return out


@pytest.mark.parametrize("name", ["viability.lab.paper.report", "viability.plots",
                                  "viability.lab.paper", "viability.lab.paper.experiments",
                                  "viability.lab.demos.ik", "viability.lab.demos.jerk",
                                  "viability.lab.campaign", "viability.lab.paper.loop",
                                  "viability.lab.paper.tables", "viability.lab.paper.trajectory",
                                  "viability.cli.reproduce", "viability.cli.demo"])
def test_api_reference_and_help_have_no_tracker_words(name: str) -> None:
    pytest.importorskip("click")
    text = " ".join(_docstrings(importlib.import_module(name))).lower()
    assert text.strip()
    for word in ("issue", "moonshot", "tracker"):
        assert word not in text, (name, word)


def test_cli_help_has_no_tracker_words() -> None:
    from click.testing import CliRunner

    from viability.cli.main import cli

    for args in (["reproduce", "--help"], ["demo", "--help"], ["demo", "ik", "--help"]):
        out = CliRunner().invoke(cli, args).output.lower()
        assert "usage" in out
        assert not [w for w in ("issue", "moonshot", "tracker") if w in out], args
