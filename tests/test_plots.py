"""Plotting API and the ``viability plot`` command."""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np
import pytest
from click.testing import CliRunner

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from viability.cli.main import cli
from viability.limits import JointLimits
from viability.paper import ur10_joint1
from viability.plots import (
    covered,
    phase_window,
    plot_joint_sets,
    plot_phase,
    plot_positions,
    quarter_window,
)
from viability.sets import optimal_polygon


def test_joint_sets_draw_one_line_per_set() -> None:
    fig, ax = plt.subplots()
    plot_joint_sets(ax, ur10_joint1(), sides=(3, 4, 11),
                    polygons={"mine": optimal_polygon(ur10_joint1(), 6)})
    labels = [ln.get_label() for ln in ax.lines]
    assert labels == ["maximal set (Eq. 7)", "linear set (Eq. 8)", "polygon h = 3",
                      "polygon h = 4", "polygon h = 11", "mine"]
    plt.close(fig)


def test_quarter_view_covers_eq8_from_its_top_to_q_max() -> None:
    lim = ur10_joint1(3.0)
    (q0, q1), (v0, v1) = quarter_window(lim)
    assert q0 <= lim.q_max - lim.v_max**2 / 3.0 and q1 > lim.q_max
    assert v0 == 0.0 and v1 > lim.v_max


def test_phase_and_positions_draw_reference_and_runs() -> None:
    t = np.linspace(0, 1, 50)
    q, v = 3.0 * t**2, 6.0 * t
    fig, (a, b) = plt.subplots(1, 2)
    plot_phase(a, ur10_joint1(), {"eq8": (q, v)}, reference=(q, v), sides=(3,))
    plot_positions(b, t, {"eq8": (q, q + 0.5)}, reference=q, limits=ur10_joint1())
    assert "reference" in [ln.get_label() for ln in a.lines]
    assert [ln.get_label() for ln in b.lines][:3] == ["reference", "measured, Eq. 8",
                                                     "MPC output, Eq. 8"]
    plt.close(fig)


def test_plot_command_writes_a_png(tmp_path: Path) -> None:
    out = tmp_path / "sets.png"
    res = CliRunner().invoke(cli, ["plot", "--q-max", "3.14", "--v-max", "2.16", "--a-max", "6",
                                   "--sides", "3", "--sides", "4", "--quarter", "--out",
                                   str(out)])
    assert res.exit_code == 0, res.output
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(("args", "hint"), [(["--sides", "1"], "--sides"),
                                            (["--v-max", "-1"], "--v-max")])
def test_plot_command_rejects_bad_options(tmp_path: Path, args: list[str], hint: str) -> None:
    base = {"--q-max": "3", "--v-max": "2", "--a-max": "3"}
    for k, v in zip(args[::2], args[1::2], strict=True):
        base[k] = v
    flat = [x for kv in base.items() for x in kv]
    res = CliRunner().invoke(cli, ["plot", *flat, "--out", str(tmp_path / "x.png")])
    assert res.exit_code == 2 and hint in res.output


def test_phase_view_is_the_quadrant_where_the_joint_moves() -> None:
    lim = JointLimits.symmetric(3.0, 3.0, 3.0)
    t = np.linspace(0.0, 1.0, 60)
    q, v = 0.5 - 2.0 * t**2, -4.0 * t  # moving towards q_min, q̇ <= 0
    fig, ax = plt.subplots()
    plot_phase(ax, lim, {"eq8": (q, v)}, reference=(q, v))
    (q0, q1), (v0, v1) = ax.get_xlim(), ax.get_ylim()
    assert q0 < lim.q_min < q1 < 1.0 and v0 < lim.v_min - 0.5 and 0.0 < v1 < 0.5
    assert phase_window(lim, np.stack([q, v], 1), +1.0)[1][1] > lim.v_max  # the other way up
    plt.close(fig)


def test_phase_plot_draws_both_position_limits_with_one_legend_entry() -> None:
    lim = ur10_joint1()
    fig, ax = plt.subplots()
    q = np.linspace(0.0, 3.0, 30)
    plot_phase(ax, lim, {"eq8": (q, np.ones(30))})
    verticals = [ln for ln in ax.lines if ln.get_label() in ("q_min, q_max", "_q_max")]
    assert sorted(ln.get_xdata()[0] for ln in verticals) == [lim.q_min, lim.q_max]
    assert ax.get_legend_handles_labels()[1].count("q_min, q_max") == 1
    plt.close(fig)


def test_a_curve_under_another_gets_no_legend_entry_and_is_reported() -> None:
    lim = ur10_joint1()
    t = np.linspace(0.0, 1.0, 80)
    q, v = 3.0 * t, 2.0 * np.sin(np.pi * t)
    fig, ax = plt.subplots()
    hidden = plot_phase(ax, lim, {"none": (q, v), "box": (q, v + 0.3), "eq8": (q, v + 1e-4)},
                        reference=(q, v))
    labels = ax.get_legend_handles_labels()[1]
    assert hidden == {"none": "eq8"}
    assert "MPC, no position bound" not in labels and "MPC, Eq. 8" in labels
    assert "reference" in labels  # thicker than the runs drawn over it: still visible
    plt.close(fig)


def test_covered_measures_in_the_axes_frame() -> None:
    a = np.array([[0.0, 0.0], [1.0, 1.0]])
    up = np.array([0.0, 1.0])
    win = ((0.0, 1.0), (0.0, 1.0))
    assert covered(a + 0.002 * up, a, win) and not covered(a + 0.01 * up, a, win)
    assert covered(a + 0.01 * up, a, ((0.0, 100.0), (0.0, 100.0)))  # zoomed out: one line


def test_positions_draw_one_curve_where_measured_equals_mpc_output() -> None:
    t = np.linspace(0, 1, 50)
    fig, ax = plt.subplots()
    plot_positions(ax, t, {"eq8": (t, t), "h3": (t, t + 0.2)})
    assert [ln.get_label() for ln in ax.lines] == ["measured = MPC output, Eq. 8",
                                                  "measured, polygon h = 3",
                                                  "MPC output, polygon h = 3"]
    plt.close(fig)


def test_set_legends_sit_outside_the_data() -> None:
    fig, ax = plt.subplots()
    plot_joint_sets(ax, ur10_joint1(), sides=(3, 4))
    fig.canvas.draw()
    legend = ax.get_legend().get_window_extent()
    assert legend.x0 >= ax.get_window_extent().x1
    plt.close(fig)
