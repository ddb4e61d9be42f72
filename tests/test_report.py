"""The report's prose comes from the data: f windows, the reference's exit, quick runs, layers."""

from __future__ import annotations

import ast
from pathlib import Path

import viability.report as report
from viability.sim.experiments import accel_fraction_windows, reference_exit


def scan_row(f: float, ok: bool, j6: bool = False) -> dict[str, object]:
    return {"f": f, "all": ok, "exp1_j6_outside_maximal": j6, "exp2_j3_between_eq7_eq8": False}


def test_report_imports_nothing_from_the_cli() -> None:
    tree = ast.parse(Path(report.__file__).read_text())
    mods = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
    assert not [m for m in mods if m.startswith("viability.cli")]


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
    assert "only for 0.1 ≤ f ≤ 0.11," in text
    assert "0.22" not in text and "0.315" not in text


def test_experiment_1_leaves_the_maximal_set_only_through_the_velocity_cap() -> None:
    ex = reference_exit(0.3)
    assert round(ex["peak_velocity"], 4) == 2.0014 and ex["velocity_cap"] == 2.0
    assert ex["outside_maximal"] and ex["only_through_cap"]
    assert report._exit_sentence(ex) == (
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
    assert lines[2].startswith("- At f = 0.225 the h = 3 polygon already contains")


def test_the_tables_paragraph_names_the_columns_that_differ() -> None:
    tab = {"paper": {"eq8": 0.5, "3": 0.6, "4": 0.6, "eq7": 1.0},
           "diff": {"eq8": 0.0, "3": 0.0, "4": 0.01, "eq7": 0.0}}
    assert report._tables_paragraph([tab]) == (
        "Ours match the paper to ±5e-5 except Table 1 at h = 4, where ours are larger. Our "
        "polygons are the global optimum of Eq. 23 in closed form, so the paper's multi-start "
        "search stopped at local optima there (its tables repeat the h = 3 value at h = 4).")
