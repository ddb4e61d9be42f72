"""A ``trajectory_msgs/JointTrajectory`` as ROS 2 tools write it: YAML, JSON or CSV.

* **YAML** — what ``ros2 topic echo /controller/joint_trajectory`` prints: ``joint_names``
  and ``points``, each point with ``positions``, ``velocities``, ``accelerations`` (an empty
  list means "not given", as in the message) and ``time_from_start: {sec, nanosec}``; the
  ``header`` and ``effort`` are not used. The message may be nested under ``trajectory`` (a
  ``FollowJointTrajectory`` goal) or ``joint_trajectory`` (a MoveIt ``RobotTrajectory``); the
  ``---`` that ends an echoed message is fine, several messages in one file are not.
* **JSON** — the same fields (``time_from_start`` may also be a number of seconds).
* **CSV** — a header row, a time column (``time``, ``t`` or ``time_from_start``, seconds) and
  per-joint columns ``NAME`` or ``NAME/position``, optionally ``NAME/velocity`` and
  ``NAME/acceleration``.

Every value is checked: the times must increase (by 1 ns at least, the message's
resolution), every list must have one entry per joint (or none), every number must be finite.
A bad file raises a :class:`~viability.errors.TrajectoryError` naming the file, the field and
the value.

Examples:
    >>> traj = parse_trajectory('''
    ... joint_names: [j1, j2]
    ... points:
    ... - positions: [0.0, 1.0]
    ...   velocities: []
    ...   time_from_start: {sec: 0, nanosec: 0}
    ... - positions: [0.5, 1.0]
    ...   time_from_start: {sec: 1, nanosec: 500000000}
    ... ''')
    >>> traj.joint_names, traj.times.tolist(), traj.fields
    (('j1', 'j2'), [0.0, 1.5], ('positions',))
"""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from viability.errors import TrajectoryError
from viability.io._files import read_text

__all__ = ["FIELDS", "TIME_COLUMNS", "JointTrajectory", "parse_trajectory", "read_trajectory"]

#: Per-point fields read, in the order of their derivative.
FIELDS: tuple[str, ...] = ("positions", "velocities", "accelerations")
#: Names accepted for the time column of a CSV file.
TIME_COLUMNS: tuple[str, ...] = ("time", "t", "time_from_start")
_CSV_SUFFIX = {"position": "positions", "velocity": "velocities",
               "acceleration": "accelerations"}


@dataclass(frozen=True, eq=False)
class JointTrajectory:
    """The samples of a joint trajectory.

    Attributes:
        joint_names: Joint names, n of them.
        times: ``time_from_start`` of each point [s], shape (N,), increasing by >= 1 ns.
        positions: Shape (N, n) [rad] or [m].
        velocities: Shape (N, n) [rad/s]; a row of NaN where the point gives none.
        accelerations: Shape (N, n) [rad/s²]; a row of NaN where the point gives none.
        source: File name (or ``"<string>"``) for messages.
    """

    joint_names: tuple[str, ...]
    times: NDArray[np.float64]
    positions: NDArray[np.float64]
    velocities: NDArray[np.float64]
    accelerations: NDArray[np.float64]
    source: str = "<string>"

    def __post_init__(self) -> None:
        src, n = self.source, len(self.joint_names)
        t = np.array(self.times, dtype=float)
        if t.ndim != 1 or t.size == 0 or not np.isfinite(t).all():
            raise _fail(src, f"times must be a non-empty 1-D array of finite seconds, got "
                             f"shape {t.shape}")
        bad = np.flatnonzero(np.diff(t) < 1e-9)
        if bad.size:
            i = int(bad[0]) + 1
            raise _fail(src, f"time_from_start must increase, by 1 ns at least (the message's "
                             f"resolution): points[{i}] is at {t[i]:.10g} s after "
                             f"{t[i - 1]:.10g} s")
        t.setflags(write=False)
        object.__setattr__(self, "times", t)
        for f in FIELDS:
            a = np.array(getattr(self, f), dtype=float)
            if a.shape != (t.size, n):
                raise _fail(src, f"{f} must have shape ({t.size}, {n}), got {a.shape}")
            bad_rows = np.isnan(a).any(axis=1) & ~np.isnan(a).all(axis=1)
            if np.isinf(a).any() or (f == "positions" and np.isnan(a).any()) or bad_rows.any():
                raise _fail(src, f"{f} must hold finite numbers (a row of NaN: not given)")
            a.setflags(write=False)
            object.__setattr__(self, f, a)

    @property
    def fields(self) -> tuple[str, ...]:
        """The fields every point gives (positions always)."""
        return tuple(f for f in FIELDS if not np.isnan(getattr(self, f)).any())


def _fail(source: str, what: str) -> TrajectoryError:
    return TrajectoryError(f"{source}: {what}")


def _seconds(source: str, i: int, raw: Any) -> float:
    """``time_from_start`` as seconds: ``{sec, nanosec}`` or a number."""
    if isinstance(raw, dict):
        unknown = sorted(set(map(str, raw)) - {"sec", "nanosec"})
        if unknown or "sec" not in raw:
            raise _fail(source, f"points[{i}].time_from_start must be {{sec, nanosec}}, got "
                                f"{raw!r}")
        sec, nsec = raw.get("sec"), raw.get("nanosec", 0)
        if not (isinstance(sec, int) and isinstance(nsec, int)) or isinstance(sec, bool) \
                or isinstance(nsec, bool):
            raise _fail(source, f"points[{i}].time_from_start: sec and nanosec must be "
                                f"integers, got {raw!r}")
        return float(sec) + float(nsec) * 1e-9
    if isinstance(raw, bool) or not isinstance(raw, int | float) or not math.isfinite(raw):
        raise _fail(source, f"points[{i}].time_from_start must be {{sec, nanosec}} or a "
                            f"number of seconds, got {raw!r}")
    return float(raw)


def _row(source: str, i: int, field: str, raw: Any, n: int) -> list[float]:
    if raw is None:
        return [math.nan] * n
    if not isinstance(raw, list):
        raise _fail(source, f"points[{i}].{field} must be a list, got {raw!r}")
    if not raw:
        if field == "positions":
            raise _fail(source, f"points[{i}].positions is empty: every point needs one "
                                f"position per joint")
        return [math.nan] * n
    if len(raw) != n:
        raise _fail(source, f"points[{i}].{field} has {len(raw)} values for {n} joints")
    for v in raw:
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise _fail(source, f"points[{i}].{field} must hold finite numbers, got {v!r}")
    return [float(v) for v in raw]


def _message(doc: Any, source: str) -> dict[str, Any]:
    """The JointTrajectory mapping, under ``trajectory`` / ``joint_trajectory`` if nested."""
    for _ in range(3):
        if not isinstance(doc, dict) or "joint_names" in doc:
            break
        inner = [k for k in ("trajectory", "joint_trajectory") if k in doc]
        if not inner:
            break
        doc = doc[inner[0]]
    if not isinstance(doc, dict) or "joint_names" not in doc or "points" not in doc:
        raise _fail(source, "expected a JointTrajectory: a mapping with joint_names and points")
    return doc


def from_message(doc: Any, source: str = "<string>") -> JointTrajectory:
    """A :class:`JointTrajectory` from a parsed message (the YAML/JSON mapping).

    Raises:
        TrajectoryError: A missing or bad field (the message names it and the value).
    """
    msg = _message(doc, source)
    names, points = msg["joint_names"], msg["points"]
    if (not isinstance(names, list) or not names
            or not all(isinstance(n, str) and n for n in names)):
        raise _fail(source, f"joint_names must be a non-empty list of names, got {names!r}")
    if len(set(names)) != len(names):
        raise _fail(source, f"joint_names repeats a name: {names!r}")
    if not isinstance(points, list) or not points:
        raise _fail(source, f"points must be a non-empty list, got {points!r}")
    n = len(names)
    rows: dict[str, list[list[float]]] = {f: [] for f in FIELDS}
    times = []
    for i, p in enumerate(points):
        if not isinstance(p, dict):
            raise _fail(source, f"points[{i}] must be a mapping, got {p!r}")
        if "time_from_start" not in p:
            raise _fail(source, f"points[{i}] has no time_from_start")
        times.append(_seconds(source, i, p["time_from_start"]))
        for f in FIELDS:
            rows[f].append(_row(source, i, f, p.get(f), n))
    return _trajectory(tuple(names), times, rows, source)


def _trajectory(names: tuple[str, ...], times: list[float], rows: dict[str, list[list[float]]],
                source: str) -> JointTrajectory:
    arrays = {f: np.asarray(rows[f], dtype=float).reshape(len(times), len(names))
              for f in FIELDS}
    return JointTrajectory(names, np.asarray(times, dtype=float), arrays["positions"],
                           arrays["velocities"], arrays["accelerations"], source)


def _cell(source: str, line: int, column: str, raw: str) -> float:
    try:
        val = float(raw)
    except ValueError:
        val = math.nan
    if not math.isfinite(val):
        raise _fail(source, f"line {line}, column {column!r}: expected a finite number, "
                            f"got {raw!r}")
    return val


def _csv(text: str, source: str) -> JointTrajectory:
    table = [r for r in csv.reader(io.StringIO(text)) if any(c.strip() for c in r)]
    if len(table) < 2:
        raise _fail(source, "a CSV trajectory needs a header row and at least one sample")
    head = [c.strip() for c in table[0]]
    times = [c for c in head if c in TIME_COLUMNS]
    if len(times) != 1:
        raise _fail(source, f"a CSV trajectory needs one time column ({', '.join(TIME_COLUMNS)}); "
                            f"the header is {', '.join(head)}")
    cols: dict[str, dict[str, int]] = {}
    for k, c in enumerate(head):
        if c == times[0]:
            continue
        name, _, suffix = c.rpartition("/") if "/" in c else (c, "", "position")
        if suffix not in _CSV_SUFFIX or not name:
            raise _fail(source, f"column {c!r}: expected NAME, NAME/position, NAME/velocity "
                                f"or NAME/acceleration")
        if _CSV_SUFFIX[suffix] in cols.setdefault(name, {}):
            raise _fail(source, f"column {c!r} repeats joint {name!r}'s {suffix}")
        cols[name][_CSV_SUFFIX[suffix]] = k
    names = tuple(cols)
    missing = [n for n in names if "positions" not in cols[n]]
    if not names or missing:
        raise _fail(source, f"every joint needs a position column; missing for "
                            f"{', '.join(missing) or 'every joint (no joint column)'}")
    for f in FIELDS[1:]:
        some = [n for n in names if f in cols[n]]
        if some and len(some) != len(names):
            raise _fail(source, f"{f} columns are given for {', '.join(some)} but not for every "
                                f"joint")
    rows: dict[str, list[list[float]]] = {f: [] for f in FIELDS}
    t_col = head.index(times[0])
    t: list[float] = []
    for line, r in enumerate(table[1:], 2):
        if len(r) != len(head):
            raise _fail(source, f"line {line} has {len(r)} cells for {len(head)} columns")
        t.append(_cell(source, line, times[0], r[t_col]))
        for f in FIELDS:
            rows[f].append([_cell(source, line, head[cols[n][f]], r[cols[n][f]])
                            if f in cols[n] else math.nan for n in names])
    steps = np.flatnonzero(np.diff(t) < 1e-9)
    if steps.size:
        k = int(steps[0]) + 1
        raise _fail(source, f"line {k + 2}: {times[0]} must increase, by 1 ns at least: "
                            f"{t[k]:.10g} s after {t[k - 1]:.10g} s")
    return _trajectory(names, t, rows, source)


def _documents(text: str, source: str) -> Any:
    try:
        import yaml
    except ImportError as e:  # pragma: no cover - pyyaml is in the io extra
        raise _fail(source, "reading a YAML trajectory needs PyYAML: pip install "
                            "'viability[io]'") from e
    try:
        docs = [d for d in yaml.safe_load_all(text) if d is not None]
    except yaml.YAMLError as e:
        raise _fail(source, f"malformed YAML: {str(e).splitlines()[0]}") from e
    if len(docs) != 1:
        raise _fail(source, f"expected one JointTrajectory message, found {len(docs)} "
                            f"documents")
    return docs[0]


def parse_trajectory(text: str, source: str = "<string>",
                     fmt: str | None = None) -> JointTrajectory:
    """Parse a trajectory file's text.

    Args:
        text: The file's content.
        source: Name used in messages.
        fmt: ``"yaml"``, ``"json"`` or ``"csv"``; None guesses from ``source``'s suffix, then
            the content (``{`` starts JSON; a first line with a comma and no colon is CSV).

    Returns:
        The samples.

    Raises:
        TrajectoryError: Malformed text, or a bad field (named with its value).
    """
    if fmt is None:
        suffix = Path(source).suffix.lower().lstrip(".")
        first = text.lstrip().split("\n", 1)[0]
        fmt = ({"yml": "yaml", "yaml": "yaml", "json": "json", "csv": "csv"}.get(suffix)
               or ("json" if first.startswith("{") else
                   "csv" if "," in first and ":" not in first else "yaml"))
    if fmt == "csv":
        return _csv(text, source)
    if fmt == "json":
        try:
            doc = json.loads(text)
        except json.JSONDecodeError as e:
            raise _fail(source, f"malformed JSON: {e}") from e
        return from_message(doc, source)
    if fmt == "yaml":
        return from_message(_documents(text, source), source)
    raise _fail(source, f"fmt must be yaml, json or csv, got {fmt!r}")


def read_trajectory(path: str | Path, fmt: str | None = None) -> JointTrajectory:
    """Read a trajectory file (see :func:`parse_trajectory`).

    Raises:
        TrajectoryError: The file is missing or unreadable, or parsing fails.
    """
    p, text = read_text(path, "trajectory file", "the trajectory", TrajectoryError)
    return parse_trajectory(text, str(p), fmt)
