"""The issue's target: one command line certifies every example-robot-data URDF that moves."""

import pytest

from viability.cli.robot import invoke
from viability.io import example_robot_urdfs
from viability.lab.survey import COMMAND, format_table, run_one, survey

try:
    URDFS = example_robot_urdfs()
except ModuleNotFoundError:
    URDFS = []
pytestmark = pytest.mark.skipif(not URDFS, reason="example-robot-data is not installed")
NO_MOVABLE_JOINT = {"iris_simple", "quadrotor_base", "ur3"}


@pytest.fixture(scope="module")
def rows():
    return {r.robot if r.robot != "anymal" else r.path: r for r in survey(URDFS, invoke)}


def test_the_command_line_is_the_issues() -> None:
    assert " ".join(COMMAND) == ("robot --urdf {urdf} --sides 4 --period 0.008 "
                                 "--default-acceleration 10 --json")


@pytest.mark.slow  # the rows fixture: all 69 URDFs
def test_every_urdf_with_a_movable_joint_is_certified_and_none_raises(rows) -> None:
    assert len(rows) == len(URDFS) == 69
    assert not [r.path for r in rows.values() if r.traceback]
    refused = {r.robot for r in rows.values() if r.exit_code == 2}
    assert refused == NO_MOVABLE_JOINT
    moving = [r for r in rows.values() if r.robot not in NO_MOVABLE_JOINT]
    assert len(moving) == 66 and all(r.exit_code == 0 and r.certified for r in moving)
    for robot in NO_MOVABLE_JOINT:
        assert "no revolute, prismatic or continuous joint to constrain" in rows[robot].error


@pytest.mark.slow  # the rows fixture: all 69 URDFs
@pytest.mark.parametrize(("robot", "constrained", "skipped"), [
    ("centauro", 35, {"no range": 4}),
    ("quadruped", 4, {"no range": 4}),
    ("double_pendulum", 0, {"no range": 2}),
    ("double_pendulum_continuous", 0, {'velocity="0"': 2}),
    ("iris", 0, {'velocity="0"': 4}),
    ("romeo", 31, {"mimic": 22, 'velocity="0"': 2}),
    ("tiago_dual", 93, {"no <limit> (passive)": 8}),
])
def test_quirky_joints_are_skipped_with_their_reason_not_the_robot(rows, robot: str,
                                                                   constrained: int,
                                                                   skipped: dict) -> None:
    r = rows[robot]
    assert (r.exit_code, r.constrained, r.skipped, r.certified) == (0, constrained, skipped,
                                                                    True)


@pytest.mark.slow  # the rows fixture: all 69 URDFs
def test_the_table_has_one_row_per_file_and_the_tally(rows) -> None:
    table = format_table(list(rows.values()))
    assert table.count("\n| ") == 69
    assert table.endswith("66 of 66 files with a movable joint certified; 3 without one "
                          "refused; 0 tracebacks; 69 files")


def test_a_few_urdfs_are_surveyed_as_in_the_whole_survey() -> None:
    """The fast loop's share of the survey: a file without a movable joint, two quirky ones."""
    few = [p for p in URDFS if p.stem in {"iris_simple", "double_pendulum", "quadruped"}]
    rows = {r.robot: r for r in survey(few, invoke)}
    assert set(rows) == {"iris_simple", "double_pendulum", "quadruped"}
    assert rows["iris_simple"].exit_code == 2 and not rows["iris_simple"].traceback
    assert "no revolute, prismatic or continuous joint to constrain" in rows["iris_simple"].error
    for robot, constrained, skipped in (("double_pendulum", 0, {"no range": 2}),
                                        ("quadruped", 4, {"no range": 4})):
        r = rows[robot]
        assert (r.exit_code, r.constrained, r.skipped, r.certified) == (0, constrained, skipped,
                                                                        True)
    assert format_table(list(rows.values())).endswith(
        "2 of 2 files with a movable joint certified; 1 without one refused; 0 tracebacks; "
        "3 files")


def test_run_one_reports_a_usage_error_as_its_line() -> None:
    row = run_one(URDFS[0], invoke, ("robot", "--urdf", "{urdf}", "--sides", "1"))
    assert row.exit_code == 2 and row.error.startswith("Error: Invalid value for '--sides'")
