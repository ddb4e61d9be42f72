"""``viability reproduce``: files, results.json schema, report text (one quick run)."""

from __future__ import annotations

import json
import re
from datetime import UTC, datetime, timedelta
from pathlib import Path
from typing import Any

import pytest
from click.testing import CliRunner

from viability.cli.main import cli
from viability.lab.paper.report import FIGURES


@pytest.fixture(scope="module")
def out(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    d = tmp_path_factory.mktemp("rep")
    res = CliRunner().invoke(cli, ["reproduce", "--out", str(d), "--quick"])
    assert res.exit_code == 0, res.output
    return d, res.output


def test_reproduce_writes_report_json_and_every_figure(out: tuple[Path, str]) -> None:
    d, text = out
    for name in ("report.md", "results.json", *FIGURES):
        assert (d / name).stat().st_size > 0, name
    assert "6/6 claims of the paper hold" in text


def test_results_json_has_the_documented_schema(out: tuple[Path, str]) -> None:
    data = json.loads((out[0] / "results.json").read_text())
    exps = data["experiments"]
    assert exps["exp1"]["t_end"] == 2.07 and set(exps["exp1"]["runs"]) == {"none", "box", "eq8"}
    assert exps["exp2"]["t_end"] == 2.65 and set(exps["exp2"]["runs"]) == {"eq8", "h3", "h4"}
    for block in exps.values():
        for M in block["runs"].values():
            assert isinstance(M["infeasible_steps"], int) and isinstance(M["fallback_steps"], int)
            assert isinstance(M["max_violation"], float)
            assert len(M["rms_tracking_error"]) == len(M["max_tracking_error"]) == 6
            assert M["solve_time_median_s"] <= M["solve_time_p99_s"]
            assert all(isinstance(b, bool) for b in M["reference_inside_set"])
    assert {t["a_max"] for t in data["tables"]} == {6.0, 3.0}


def test_report_shows_every_figure_with_its_sentence(out: tuple[Path, str]) -> None:
    text = (out[0] / "report.md").read_text()
    for name, sentence in FIGURES.items():
        assert f"]({name})" in text and sentence in text
    assert "Table 1" in text and "Choice of f" in text


def test_progress_bar_is_drawn(out: tuple[Path, str]) -> None:
    assert "reproduce:" in out[1] and "12/12" in out[1]


def test_quick_report_says_it_is_quick_and_cites_no_section_it_omits(out: tuple[Path, str]
                                                                      ) -> None:
    text = (out[0] / "report.md").read_text()
    assert "`viability reproduce --quick`" in text and "**Quick run**" in text
    assert "Sensitivity" not in text


def test_report_states_the_f_windows_of_its_own_scan(out: tuple[Path, str]) -> None:
    text = (out[0] / "report.md").read_text()
    data = json.loads((out[0] / "results.json").read_text())
    assert data["f_windows"] == [[0.215, 0.245], [0.3, 0.31]]
    assert "both hold only for 0.215 ≤ f ≤ 0.245 and 0.3 ≤ f ≤ 0.31." in text
    assert "0.315" not in text and "0.22 ≤" not in text


def test_report_and_fig7_say_how_experiment_1_leaves_the_maximal_set(out: tuple[Path, str]
                                                                     ) -> None:
    text = (out[0] / "report.md").read_text()
    assert text.count("leaves the maximal set only by peaking at 2.0014 rad/s against "
                      "q̇_max = 2 rad/s") == 2  # the claims section and Figure 7's caption
    words = json.loads((out[0] / "results.json").read_text())["figure_text"]
    assert words["fig7_exp1_phase.png"]["notes"] == [
        "reference peaks at\n2.0014 rad/s > q̇_max = 2:\nits only exit from\nthe maximal set"]


def test_phase_figures_list_only_visible_curves_and_name_the_hidden(out: tuple[Path, str]
                                                                    ) -> None:
    words = json.loads((out[0] / "results.json").read_text())["figure_text"]
    fig7, fig9 = words["fig7_exp1_phase.png"], words["fig9_exp2_phase.png"]
    assert "q_min, q_max" in fig7["legend"] and "q_min, q_max" in fig9["legend"]
    assert fig7["titles"][1] == "joint 3\n(MPC no bound hidden under Eq. 8)"
    assert fig9["titles"][1] == "joint 3\n(MPC Eq. 8, h = 3 hidden under h = 4)"
    assert len(fig9["legend"]) == len(set(fig9["legend"]))


def test_solve_time_figure_explains_its_median_line(out: tuple[Path, str]) -> None:
    words = json.loads((out[0] / "results.json").read_text())["figure_text"]
    assert words["fig_solve_times.png"]["titles"][0].startswith("orange line: median;")
    assert "the orange line is the median" in FIGURES["fig_solve_times.png"]


def test_reproduce_refuses_an_out_dir_under_a_file(tmp_path: Path) -> None:
    (tmp_path / "f").write_text("")
    res = CliRunner().invoke(cli, ["reproduce", "--out", str(tmp_path / "f" / "sub")])
    assert res.exit_code == 2 and len(res.stderr.splitlines()) == 1


@pytest.mark.parametrize("name", ["fig7_exp1_phase.png", "fig9_exp2_phase.png"])
def test_phase_figures_have_a_readable_width(out: tuple[Path, str], name: str) -> None:
    head = (out[0] / name).read_bytes()[:24]
    width, height = int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")
    assert width <= 1300 and height <= 1200  # 2 x 2 panels, not 4 in a 2,300 px row


def _load(out: tuple[Path, str]) -> tuple[dict[str, Any], str]:
    return (json.loads((out[0] / "results.json").read_text()),
            (out[0] / "report.md").read_text())


def test_report_says_where_joint_6_of_the_eq8_run_ends(out: tuple[Path, str]) -> None:
    data, text = _load(out)
    m = data["experiments"]["exp1"]["runs"]["eq8"]
    q6, v6, q_end = (m["final_position_per_joint"][5], m["final_velocity_per_joint"][5],
                     data["settings"]["q_end"][5])
    assert q_end - q6 > 1e-3 and v6 > 1e-2  # it is still riding the Eq. 8 line at the end
    assert (f"joint 6 ends the run (t = {m['duration_s']:.3f} s) at {q6:.4f} rad, "
            f"{1e3 * (q_end - q6):.1f} mrad short of Q_end = {q_end:g} rad, still moving at "
            f"{v6:.3f} rad/s") in text
    assert "joint 6 likewise" not in text and "settles on Q_end = 2.9 rad without" not in text


def test_solve_time_caption_counts_the_steps_that_called_the_solver(out: tuple[Path, str]
                                                                     ) -> None:
    data, text = _load(out)
    runs = [m for block in data["experiments"].values() for m in block["runs"].values()]
    total = sum(m["steps"] for m in runs)
    solver = sum(round(m["solver_step_fraction"] * m["steps"]) for m in runs)
    caption = data["figure_captions"]["fig_solve_times.png"]
    assert caption.startswith(FIGURES["fig_solve_times.png"]) and caption in text
    counted = (f"Every one of the {total} MPC steps of these {len(runs)} runs called the QP "
               "solver" if solver == total else
               f"{solver} of the {total} MPC steps of these {len(runs)} runs called the QP solver")
    assert counted in caption
    assert "unconstrained shortcut" not in text


def test_report_is_dated_in_utc_and_uses_no_relative_dates(out: tuple[Path, str]) -> None:
    data, text = _load(out)
    started = datetime.strptime(data["generated_utc"], "%Y-%m-%d %H:%M:%S UTC")
    age = datetime.now(UTC).replace(tzinfo=None) - started
    assert timedelta(0) <= age < timedelta(hours=1)
    assert text.count(data["generated_utc"]) == 2  # the header and the solve times
    assert not re.search(r"\b(today|yesterday|tonight|this (morning|week))\b", text, re.I)


def test_user_facing_output_has_no_tracker_words(out: tuple[Path, str]) -> None:
    d, cli_output = out
    for name, text in (("report.md", (d / "report.md").read_text()),
                       ("results.json", (d / "results.json").read_text()),
                       ("output", cli_output)):
        for word in ("issue", "moonshot", "tracker"):
            assert word not in text.lower(), (name, word)


def test_report_states_the_polygons_and_limits_the_runs_used(out: tuple[Path, str]) -> None:
    data, text = _load(out)
    s = data["settings"]
    assert s["polygon_kind"] == "sampled" and s["screen"] is False
    assert "The h = 3 and h = 4 runs use `sampled_polygon`" in text
    assert "We use the paper's continuous-time optimal polygons" not in text
    assert s["limits"]["v_max"] == [2.0, 2.0, 3.0, 3.0, 3.0, 3.0]
    assert "Q ±3 rad, Q̇ ±(2, 2, 3, 3, 3, 3) rad/s, Q̈ ±3 rad/s²" in text
    steps = sum(m["steps"] for b in data["experiments"].values() for m in b["runs"].values())
    assert f"was off: every joint's QP went to the solver at every step ({steps} steps" in text


def test_runs_paragraph_reads_the_exits_and_the_box_run_from_the_data(out: tuple[Path, str]
                                                                      ) -> None:
    data, text = _load(out)
    e1, e2 = data["experiments"]["exp1"]["runs"], data["experiments"]["exp2"]["runs"]
    x8, x3 = (e2[k]["reference_exit_position_per_joint"][0] for k in ("eq8", "h3"))
    assert e2["h4"]["reference_exit_position_per_joint"][0] is None
    assert x8 is not None and x3 is not None and x8 < x3
    q_max = data["settings"]["limits"]["q_max"][0]
    assert (f"joint 1's reference leaves the Eq. 8 set at q = {x8:.3f} rad "
            f"({q_max - x8:.3f} rad before q_max), leaves the h = 3 polygon at q = {x3:.3f} "
            "rad") in text
    assert "stays inside the h = 4 polygon" in text
    box = e1["box"]
    assert (f"infeasible at t = {box['first_infeasible_time_s']:.3f} s and it falls back to "
            f"braking for {box['fallback_steps']} steps") in text
    assert "follows the reference through q_max" not in text


def test_the_report_is_written_from_results_json_alone(out: tuple[Path, str]) -> None:
    from viability.lab.paper.report.markdown import render_markdown

    data, text = _load(out)
    assert render_markdown(data) == text
