"""The trajectory check: hand cases, files as ROS 2 tools write them, and a dense-sampling oracle.

The oracle (:func:`dense_excess`) is written here independently of the library: each segment's
polynomial is solved from its end conditions with a linear system, sampled densely, and every
kind of excess is computed from its definition. The library's exact answer must agree with it on
1,000 random small trajectories: nothing the samples see is missed, every reported worst is
real (the oracle's polynomial gives the same excess at the reported time) and no sample beats it.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from viability.cli.main import cli
from viability.errors import TrajectoryError
from viability.io.trajectory import JointTrajectory, parse_trajectory, read_trajectory
from viability.io.trajectory_check import (
    KINDS,
    Finding,
    TrajectoryLimits,
    check_trajectory,
    segment_coefficients,
)

pytest.importorskip("yaml")


def lim(name: str = "j", q: float | None = 2.0, v: float = 1.0, a: float = 5.0,
        d: float | None = None, j: float | None = None) -> TrajectoryLimits:
    return TrajectoryLimits(name, None if q is None else (-q, q), (-v, v), (-a, a), d,
                            None if j is None else (-j, j))


def traj(times: list[float], p: list[list[float]], v: list[list[float]] | None = None,
         a: list[list[float]] | None = None, names: tuple[str, ...] = ("j",)) -> JointTrajectory:
    nan = np.full((len(times), len(names)), np.nan)
    return JointTrajectory(names, np.array(times, dtype=float), np.array(p, dtype=float),
                           nan if v is None else np.array(v, dtype=float),
                           nan if a is None else np.array(a, dtype=float))


def kinds(findings: tuple[Finding, ...]) -> list[tuple[str, float, float]]:
    return [(f.kind, round(f.time, 9), round(f.amount, 9)) for f in findings]


# ---------------------------------------------------------------------------------------------
# Hand cases, each worked out on paper.


def test_positions_only_interpolate_linearly_velocity_is_the_slope() -> None:
    rep = check_trajectory(traj([0, 1, 2], [[0.0], [1.5], [2.0]]), [lim(q=3.0, v=1.0)])
    (f,) = rep.findings
    assert rep.interpolation == ("linear", "linear")
    assert (f.kind, f.start, f.end, f.value, f.limit) == ("velocity", 0.0, 1.0, 1.5, 1.0)
    assert f.amount == pytest.approx(0.5)


def test_rest_to_rest_cubic_every_excess_where_it_is() -> None:
    # q = 3 t^2 - 2 t^3: qd = 6 t - 6 t^2 (1.5 at 0.5), qdd = 6 - 12 t, qddd = -12.
    rep = check_trajectory(traj([0, 1], [[0.0], [1.0]], [[0.0], [0.0]]),
                           [lim(v=1.0, a=5.0, j=10.0)])
    assert rep.interpolation == ("cubic",)
    assert kinds(rep.findings) == [("acceleration", 0.0, 1.0), ("jerk", 0.0, 2.0),
                                   ("velocity", 0.5, 0.5), ("acceleration", 1.0, 1.0)]
    vel = rep.findings[2]
    lo, hi = 0.5 - math.sqrt(1 / 12), 0.5 + math.sqrt(1 / 12)  # 6 t - 6 t^2 = 1
    assert (vel.start, vel.end) == (pytest.approx(lo), pytest.approx(hi))


def test_deceleration_is_checked_while_slowing_down_only() -> None:
    # Same cubic, a = 10 (never exceeded), d = 4: slowing from t = 0.5, |qdd| > 4 from t = 5/6.
    rep = check_trajectory(traj([0, 1], [[0.0], [1.0]], [[0.0], [0.0]]),
                           [lim(v=2.0, a=10.0, d=4.0)])
    (f,) = rep.findings
    assert (f.kind, f.limit, f.value, f.time) == ("deceleration", -4.0, -6.0, 1.0)
    assert (f.start, f.end, f.amount) == (pytest.approx(5 / 6), 1.0, pytest.approx(2.0))
    # Speeding up at 6 rad/s^2 with a = 5 is an acceleration excess, not a deceleration one.
    rep = check_trajectory(traj([0, 1], [[0.0], [1.0]], [[0.0], [0.0]]),
                           [lim(v=2.0, a=5.0, d=8.0)])
    assert kinds(rep.findings) == [("acceleration", 0.0, 1.0)]
    assert rep.findings[0].end == pytest.approx(1 / 12)


def test_a_state_that_cannot_stop_inside_the_limit_is_not_viable() -> None:
    # Constant velocity 1 towards q_max = 1 with braking 2: the stop is q + 1/4, beyond 1 from
    # q = 0.75 on, while the position itself stays inside until t = 1.
    rep = check_trajectory(traj([0, 1], [[0.0], [1.0]]), [lim(q=1.0, v=2.0, a=2.0)])
    (f,) = rep.findings
    assert (f.kind, f.limit, f.start, f.end, f.time) == ("not_viable", 1.0, pytest.approx(0.75),
                                                         1.0, 1.0)
    assert (f.value, f.amount) == (pytest.approx(1.25), pytest.approx(0.25))
    # The deceleration limit is the braking bound when there is one: 8 stops within 1/16.
    rep = check_trajectory(traj([0, 1], [[0.0], [1.0]]), [lim(q=1.0, v=2.0, a=2.0, d=8.0)])
    assert rep.findings[0].start == pytest.approx(1 - 1 / 16)


def test_quintic_reproduces_a_quintic_and_a_single_point_is_checked() -> None:
    t = np.linspace(0.0, 1.0, 4)
    p, v, a = t**5, 5 * t**4, 20 * t**3
    rep = check_trajectory(traj(list(t), p[:, None], v[:, None], a[:, None]),
                           [lim(q=2.0, v=10.0, a=30.0, j=50.0)])
    assert rep.interpolation == ("quintic",) * 3
    coef, _ = segment_coefficients(traj(list(t), p[:, None], v[:, None], a[:, None]))
    assert coef[0, 0] == pytest.approx([0, 0, 0, 0, 0, 1], abs=1e-12)
    (f,) = rep.findings  # jerk 60 t^2 > 50 after t = sqrt(5/6)
    assert (f.kind, f.start, f.amount) == ("jerk", pytest.approx(math.sqrt(5 / 6)),
                                           pytest.approx(10.0))
    one = check_trajectory(traj([0.5], [[2.5]], [[0.0]]), [lim()])
    assert kinds(one.findings) == [("position", 0.5, 0.5)]
    assert one.findings[0].start == one.findings[0].end == 0.5


def test_a_limit_ridden_exactly_is_clean_and_tol_decides() -> None:
    tr = traj([0, 1], [[0.0], [1.0]])
    assert check_trajectory(tr, [lim(v=1.0, q=5.0)]).clean
    assert not check_trajectory(tr, [lim(v=1.0 - 1e-6, q=5.0)]).clean
    assert check_trajectory(tr, [lim(v=1.0 - 1e-6, q=5.0)], tol=1e-5).clean
    with pytest.raises(TrajectoryError, match="tol must be a finite number >= 0, got -1"):
        check_trajectory(tr, [lim()], tol=-1)


def test_a_joint_without_limits_is_named() -> None:
    with pytest.raises(TrajectoryError) as e:
        check_trajectory(traj([0, 1], [[0.0], [1.0]], names=("elbow",)), [lim("j")])
    assert str(e.value) == ("<string>: joint_names 'elbow' is not constrained by the limits; "
                            "constrained: j")


# ---------------------------------------------------------------------------------------------
# The oracle: dense samples of independently solved polynomials.


def solve_segment(h: float, ends: list[tuple[float, ...]]) -> np.ndarray:
    """The polynomial matching ``ends[0]`` at 0 and ``ends[1]`` at h (value, derivatives)."""
    m = len(ends[0])  # conditions per end
    deg = 2 * m - 1
    rows, rhs = [], []
    for s, cond in ((0.0, ends[0]), (h, ends[1])):
        for k, val in enumerate(cond):
            rows.append([math.perm(i, k) * s ** (i - k) if i >= k else 0.0
                         for i in range(deg + 1)])
            rhs.append(val)
    return np.linalg.solve(np.array(rows), np.array(rhs))


def oracle_polys(tr: JointTrajectory, i: int) -> list[tuple[float, float, np.ndarray]]:
    out = []
    for k in range(len(tr.times) - 1):
        fields = [tr.positions]
        for extra in (tr.velocities, tr.accelerations):
            if np.isnan(extra[k]).any() or np.isnan(extra[k + 1]).any():
                break
            fields.append(extra)
        ends = [tuple(f[k + e, i] for f in fields) for e in (0, 1)]
        t0, t1 = float(tr.times[k]), float(tr.times[k + 1])
        out.append((t0, t1, solve_segment(t1 - t0, ends)))
    return out


def derivs(c: np.ndarray, s: np.ndarray) -> list[np.ndarray]:
    return [np.polynomial.polynomial.polyval(s, np.polynomial.polynomial.polyder(c, m))
            for m in range(4)]


def excess(lm: TrajectoryLimits, kind: str, side: int, q: np.ndarray, v: np.ndarray,
           a: np.ndarray, j: np.ndarray, closed: bool = False) -> np.ndarray:
    """How far beyond the limit, by definition (-inf where the kind does not apply)."""
    off = np.full(q.shape, -np.inf)
    up = side > 0
    assert lm.position is not None, "every random joint has position limits"
    (q_min, q_max), (v_min, v_max), (a_min, a_max) = lm.position, lm.velocity, lm.acceleration
    d = lm.deceleration
    if kind == "position":
        return (q - q_max) if up else (q_min - q)
    if kind == "velocity":
        return (v - v_max) if up else (v_min - v)
    if kind == "jerk":
        if lm.jerk is None:
            return off
        return (j - lm.jerk[1]) if up else (lm.jerk[0] - j)
    if kind in ("acceleration", "deceleration"):
        raw = (a - a_max) if up else (a_min - a)
        if d is None:
            return raw if kind == "acceleration" else off
        speeding = v * a >= 0 if not closed else np.ones(q.shape, dtype=bool)
        slowing = v * a < 0 if not closed else np.ones(q.shape, dtype=bool)
        if kind == "acceleration":
            return np.where(speeding, raw, -np.inf)
        slow = (a - d) if up else (-d - a)
        return np.where(slowing & ((v < 0) if up else (v > 0)) | closed, slow, -np.inf)
    b_up, b_dn = (d, d) if d is not None else (-a_min, a_max)
    if up:
        return np.where((v > 0) | closed, q + v**2 / (2 * b_up) - q_max, -np.inf)
    return np.where((v < 0) | closed, q_min - (q - v**2 / (2 * b_dn)), -np.inf)


def dense_excess(tr: JointTrajectory, lims: list[TrajectoryLimits], samples: int = 300,
                 ) -> dict[tuple[str, str, int], tuple[np.ndarray, np.ndarray]]:
    """``(joint, kind, side) -> (times, excess)`` on dense samples of every segment."""
    out = {}
    for i, lm in enumerate(lims):
        ts = np.concatenate([t0 + np.linspace(0.0, t1 - t0, samples)
                             for t0, t1, _ in oracle_polys(tr, i)])
        qvaj = [np.concatenate(x) for x in zip(*(derivs(c, np.linspace(0.0, t1 - t0, samples))
                                                 for t0, t1, c in oracle_polys(tr, i)),
                                               strict=True)]
        for kind in KINDS:
            for side in (1, -1):
                out[(lm.name, kind, side)] = (ts, excess(lm, kind, side, *qvaj))
    return out


def excess_at(tr: JointTrajectory, lm: TrajectoryLimits, i: int, f: Finding) -> list[float]:
    """The oracle's excess of ``f``'s kind at ``f.time``, on each segment holding that time."""
    side = 1 if f.limit == _limit(lm, f.kind, 1) else -1
    vals = []
    for t0, t1, c in oracle_polys(tr, i):
        if t0 - 1e-12 <= f.time <= t1 + 1e-12:
            q, v, a, j = derivs(c, np.array([f.time - t0]))
            vals.append(float(excess(lm, f.kind, side, q, v, a, j, closed=True)[0]))
    return vals


def _limit(lm: TrajectoryLimits, kind: str, side: int) -> float | None:
    """The upper bound of ``kind`` (None for ``side`` < 0: callers compare with the upper)."""
    if side < 0:
        return None
    assert lm.position is not None
    return {"position": lm.position[1], "not_viable": lm.position[1],
            "velocity": lm.velocity[1], "acceleration": lm.acceleration[1],
            "deceleration": lm.deceleration,
            "jerk": None if lm.jerk is None else lm.jerk[1]}[kind]


def random_case(rng: np.random.Generator) -> tuple[JointTrajectory, list[TrajectoryLimits]]:
    n = int(rng.integers(1, 3))
    pts = int(rng.integers(2, 4))
    times = np.cumsum(np.concatenate([[rng.uniform(0, 0.5)], rng.uniform(0.2, 1.0, pts - 1)]))
    names = tuple(f"j{i}" for i in range(n))
    p = rng.uniform(-1.0, 1.0, (pts, n))
    mode = rng.integers(0, 4)  # 0 positions, 1 + velocities, 2 + accelerations, 3 mixed
    v = rng.uniform(-2.0, 2.0, (pts, n)) if mode else np.full((pts, n), np.nan)
    a = rng.uniform(-6.0, 6.0, (pts, n)) if mode >= 2 else np.full((pts, n), np.nan)
    if mode == 3:
        v[rng.random(pts) < 0.3] = np.nan
        a[rng.random(pts) < 0.3] = np.nan
    lims = [TrajectoryLimits(nm, (-rng.uniform(0.6, 1.3), rng.uniform(0.6, 1.3)),
                             (-rng.uniform(0.5, 2.5), rng.uniform(0.5, 2.5)),
                             (-rng.uniform(1.0, 8.0), rng.uniform(1.0, 8.0)),
                             rng.uniform(1.0, 8.0) if rng.random() < 0.5 else None,
                             (-x, x) if (x := rng.uniform(5.0, 60.0)) and rng.random() < 0.6
                             else None) for nm in names]
    return JointTrajectory(names, times, p, v, a), lims


def test_agrees_with_dense_sampling_on_1000_random_trajectories() -> None:
    rng = np.random.default_rng(2026)
    seen = dict.fromkeys(KINDS, 0)
    for case in range(1000):
        tr, lims = random_case(rng)
        rep = check_trajectory(tr, lims)
        dense = dense_excess(tr, lims)
        for (name, kind, side), (ts, es) in dense.items():
            mine = [f for f in rep.findings if f.joint == name and f.kind == kind
                    and (f.limit == _limit(lims[tr.joint_names.index(name)], kind, 1))
                    == (side > 0)]
            worst = max((f.amount for f in mine), default=0.0)
            # Nothing the samples see is missed, and no sample beats the reported worst.
            assert es.max() <= worst + 1e-7, (case, name, kind, side, es.max(), worst)
            # Every sample beyond the limit lies in a reported interval of its kind and side.
            seen_t = ts[es > 1e-6]
            spans = np.array([[f.start - 1e-9, f.end + 1e-9] for f in mine]).reshape(-1, 2)
            inside = ((seen_t[:, None] >= spans[:, 0]) & (seen_t[:, None] <= spans[:, 1]))
            assert inside.any(axis=1).all(), (case, name, kind, seen_t[~inside.any(axis=1)])
        for f in rep.findings:
            i = tr.joint_names.index(f.joint)
            seen[f.kind] += 1
            # The reported worst is real: the oracle's polynomial gives it at that time.
            assert any(abs(e - f.amount) <= 1e-7 * max(1.0, abs(f.limit))
                       for e in excess_at(tr, lims[i], i, f)), (case, f)
            assert f.amount > 0 and f.start <= f.time <= f.end
    assert all(count > 50 for count in seen.values()), seen


# ---------------------------------------------------------------------------------------------
# Files as ROS 2 tools write them.

def echo_point(p: list[float], v: list[float], sec: int, nanosec: int) -> str:
    """One point as ``ros2 topic echo`` prints it (block lists, empty fields as [])."""
    lines = ["- positions:", *(f"  - {x}" for x in p), "  velocities:",
             *(f"  - {x}" for x in v), "  accelerations: []", "  effort: []",
             "  time_from_start:", f"    sec: {sec}", f"    nanosec: {nanosec}"]
    return "\n".join(lines) + "\n"


ECHO = ("header:\n  stamp:\n    sec: 0\n    nanosec: 0\n  frame_id: ''\njoint_names:\n"
        "- shoulder_pan_joint\n- elbow_joint\npoints:\n"
        + echo_point([0.0, 0.0], [0.0, 0.0], 0, 0)
        + echo_point([1.0, -0.5], [0.0, 0.0], 2, 500000000) + "---\n")


def test_ros2_topic_echo_yaml_json_and_csv_read_the_same() -> None:
    y = parse_trajectory(ECHO, "echo.yaml")
    assert (y.joint_names, y.times.tolist(), y.fields) == (
        ("shoulder_pan_joint", "elbow_joint"), [0.0, 2.5], ("positions", "velocities"))
    msg = {"joint_names": list(y.joint_names), "points": [
        {"positions": [0.0, 0.0], "velocities": [0.0, 0.0], "time_from_start": 0},
        {"positions": [1.0, -0.5], "velocities": [0.0, 0.0], "time_from_start": 2.5}]}
    j = parse_trajectory(json.dumps({"trajectory": msg}), "goal.json")
    c = parse_trajectory("time,shoulder_pan_joint,shoulder_pan_joint/velocity,elbow_joint,"
                         "elbow_joint/velocity\n0,0,0,0,0\n2.5,1,0,-0.5,0\n", "t.csv")
    for other in (j, c):
        assert other.joint_names == y.joint_names
        for field in ("times", "positions", "velocities"):
            np.testing.assert_array_equal(getattr(other, field), getattr(y, field))


@pytest.mark.parametrize(("text", "name", "message"), [
    ("joint_names: [a]\npoints:\n- {positions: [0], time_from_start: {sec: 1}}\n"
     "- {positions: [1], time_from_start: {sec: 1}}\n", "t.yaml",
     "t.yaml: time_from_start must increase, by 1 ns at least (the message's resolution): "
     "points[1] is at 1 s after 1 s"),
    ("joint_names: [a, b]\npoints:\n- {positions: [0], time_from_start: {sec: 0}}\n", "t.yaml",
     "t.yaml: points[0].positions has 1 values for 2 joints"),
    ("joint_names: [a]\npoints:\n- {positions: [.nan], time_from_start: {sec: 0}}\n", "t.yaml",
     "t.yaml: points[0].positions must hold finite numbers, got nan"),
    ("joint_names: [a]\npoints:\n- {positions: [0], time_from_start: {secs: 0}}\n", "t.yaml",
     "t.yaml: points[0].time_from_start must be {sec, nanosec}, got {'secs': 0}"),
    ("joint_names: [a]\npoints:\n- {positions: [0]}\n", "t.yaml",
     "t.yaml: points[0] has no time_from_start"),
    (ECHO + ECHO, "two.yaml", "two.yaml: expected one JointTrajectory message, found 2 documents"),
    ("positions: [1]\n", "t.yaml",
     "t.yaml: expected a JointTrajectory: a mapping with joint_names and points"),
    ("time,a\n0,x\n", "t.csv", "t.csv: line 2, column 'a': expected a finite number, got 'x'"),
    ("time,a\n0,0\n0.5,1\n0.5,2\n", "t.csv",
     "t.csv: line 4: time must increase, by 1 ns at least: 0.5 s after 0.5 s"),
    ("a,b\n0,1\n", "t.csv",
     "t.csv: a CSV trajectory needs one time column (time, t, time_from_start); the header "
     "is a, b"),
    ("t,a/speed\n0,1\n", "t.csv",
     "t.csv: column 'a/speed': expected NAME, NAME/position, NAME/velocity or "
     "NAME/acceleration"),
])
def test_bad_files_name_the_field_and_the_value(text: str, name: str, message: str) -> None:
    with pytest.raises(TrajectoryError) as e:
        parse_trajectory(text, name)
    assert str(e.value) == message


def test_a_missing_file_is_named(tmp_path: Path) -> None:
    with pytest.raises(TrajectoryError, match=r"trajectory file not found: .*nope\.yaml"):
        read_trajectory(tmp_path / "nope.yaml")


# ---------------------------------------------------------------------------------------------
# The command line.

URDF = """<robot name="r">
  <joint name="shoulder_pan_joint" type="revolute"><parent link="a"/><child link="b"/>
    <limit lower="-3" upper="3" velocity="1.0" effort="10" acceleration="2.0"/></joint>
  <joint name="elbow_joint" type="revolute"><parent link="b"/><child link="c"/>
    <limit lower="-3" upper="3" velocity="1.0" effort="10"/></joint>
</robot>"""


def run(tmp_path: Path, *args: str) -> tuple[int, str]:
    (tmp_path / "r.urdf").write_text(URDF, encoding="utf-8")
    (tmp_path / "echo.yaml").write_text(ECHO, encoding="utf-8")
    res = CliRunner().invoke(cli, ["check-trajectory", *args])
    return res.exit_code, res.output


def test_cli_json_findings_and_exit_status(tmp_path: Path) -> None:
    code, out = run(tmp_path, str(tmp_path / "echo.yaml"), "--urdf", str(tmp_path / "r.urdf"),
                    "--default-acceleration", "0.4", "--json")
    doc = json.loads(out)
    assert code == 1 and doc["clean"] is False and doc["segments"] == 1
    # The elbow's 0.48 rad/s^2 exceeds the default 0.4 (twice: speeding up, then slowing
    # down); the shoulder's 0.96 is within its URDF acceleration="2.0".
    assert [(f["joint"], f["kind"], f["limit"]) for f in doc["findings"]] == [
        ("elbow_joint", "acceleration", -0.4), ("elbow_joint", "acceleration", 0.4)]
    assert set(doc["findings"][0]) >= {"joint", "time", "kind", "amount", "limit"}
    # Cubic 0 -> 1 in 2.5 s: |qdd| <= 6/2.5^2 = 0.96 rad/s^2, speed <= 0.6; the elbow
    # (0.5 rad, 0.48) is within the default 1.0, the shoulder within its URDF 2.0.
    code, out = run(tmp_path, str(tmp_path / "echo.yaml"), "--urdf", str(tmp_path / "r.urdf"),
                    "--default-acceleration", "2.0")
    assert code == 0 and out.strip().endswith("clean: no limit is exceeded")


def test_cli_bad_input_is_one_line_and_exit_2(tmp_path: Path) -> None:
    code, out = run(tmp_path, str(tmp_path / "missing.yaml"), "--urdf",
                    str(tmp_path / "r.urdf"))
    assert code == 2 and out == f"Error: trajectory file not found: {tmp_path / 'missing.yaml'}\n"
    (tmp_path / "bad.yaml").write_text("joint_names: [wrist]\npoints:\n- {positions: [0], "
                                       "time_from_start: {sec: 0}}\n", encoding="utf-8")
    code, out = run(tmp_path, str(tmp_path / "bad.yaml"), "--urdf", str(tmp_path / "r.urdf"),
                    "--default-acceleration", "1")
    assert code == 2 and "'wrist'" in out and out.count("\n") == 1 and "Traceback" not in out


# ---------------------------------------------------------------------------------------------
# Trajectories of real generators.


def ruckig_samples(dt: float, times: list[float] | None = None) -> tuple[JointTrajectory,
                                                                         list[TrajectoryLimits]]:
    ruckig = pytest.importorskip("ruckig")
    inp = ruckig.InputParameter(2)
    inp.current_position, inp.target_position = [0.0, 0.0], [1.0, -0.5]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [1.0, 1.0], [3.0, 3.0], [20.0, 20.0]
    out = ruckig.Trajectory(2)
    ruckig.Ruckig(2).calculate(inp, out)
    ts = sorted(set(times or []) | set(np.append(np.arange(0.0, out.duration, dt),
                                                 out.duration).tolist()))
    p, v, a = (np.array(x) for x in zip(*(out.at_time(t) for t in ts), strict=True))
    lims = [TrajectoryLimits(n, (-2.0, 2.0), (-1.0, 1.0), (-3.0, 3.0), None, (-20.0, 20.0))
            for n in ("a", "b")]
    return JointTrajectory(("a", "b"), np.array(ts), p, v, a), lims


def test_ruckig_trajectory_within_its_limits_and_beyond_tighter_ones() -> None:
    tr, lims = ruckig_samples(0.05)
    tight = [TrajectoryLimits(lm.name, (-0.9, 0.9), (-0.8, 0.8), (-2.5, 2.5), 2.0, (-15.0, 15.0))
             for lm in lims]
    rep = check_trajectory(tr, tight)
    found = {(f.joint, f.kind) for f in rep.findings}
    assert {("a", "velocity"), ("a", "acceleration"), ("a", "deceleration"), ("a", "jerk"),
            ("a", "not_viable")} <= found
    # Sampled only at 50 ms, the quintic between samples stays within speed and acceleration
    # to 1 % (its jerk does not: a quintic is not ruckig's piecewise cubic).
    loose = [TrajectoryLimits(lm.name, (-2.0, 2.0), (-1.01, 1.01), (-3.03, 3.03)) for lm in lims]
    assert check_trajectory(tr, loose).clean


def test_toppra_trajectory_is_checked() -> None:
    ta = pytest.importorskip("toppra")
    constraint = pytest.importorskip("toppra.constraint")
    algo = pytest.importorskip("toppra.algorithm")
    path = ta.SplineInterpolator(np.linspace(0, 1, 5), np.array(
        [[0.0, 0.0], [0.3, -0.2], [0.5, 0.1], [0.8, -0.3], [1.0, -0.5]]))
    vlim = np.array([[-1.0, 1.0]] * 2)
    alim = np.array([[-3.0, 3.0]] * 2)
    inst = algo.TOPPRA([constraint.JointVelocityConstraint(vlim),
                        constraint.JointAccelerationConstraint(alim)], path,
                       parametrizer="ParametrizeConstAccel")
    jt = inst.compute_trajectory()
    ts = np.linspace(0, jt.duration, 200)
    tr = JointTrajectory(("a", "b"), ts, jt(ts), jt(ts, 1), jt(ts, 2))
    tight = [TrajectoryLimits(n, (-2.0, 2.0), (-0.5, 0.5), (-3.0, 3.0)) for n in ("a", "b")]
    assert {f.kind for f in check_trajectory(tr, tight).findings} >= {"velocity"}
