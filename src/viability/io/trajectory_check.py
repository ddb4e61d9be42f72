"""Check a joint trajectory against a robot's limits exactly, between its samples too.

The samples are interpolated as ros2_controllers' JointTrajectoryController does, segment by
segment, by the fields both ends of a segment give:

============================= ================================================================
positions only                linear: constant velocity, zero acceleration in the segment
positions, velocities         cubic Hermite
positions, velocities,        quintic Hermite (position, velocity and acceleration match at
accelerations                 both ends)
============================= ================================================================

The check starts at the first point (the controller's blend from the robot's current state
before it is not part of the file). Within each segment every quantity is a polynomial in
time, so the check is exact: each segment is cut at the real roots of the derivatives of
position (orders 1 to 4), of each quantity minus its limit, and of the stopping-position
functions' derivatives; on each piece every quantity is monotone and every excess keeps its
sign, so the worst value is at a cut. No dense sampling. Derivatives are those of each
segment's polynomial: the jump of a linear interpolation's velocity at a sample (or of a
cubic's acceleration) is not an excess of the next derivative.

Kinds of finding, per joint:

* ``position``: ``q`` outside ``[q_min, q_max]`` (joints with position limits);
* ``velocity``: ``q̇`` outside ``[v_min, v_max]``;
* ``acceleration``: ``q̈`` outside ``[a_min, a_max]`` while speeding up (``q̇ q̈ >= 0``), or
  anywhere when the joint has no deceleration limit;
* ``deceleration``: ``|q̈| > d`` while slowing down (``q̇ q̈ < 0``), for a joint with a
  deceleration limit ``d`` (ros2_control's meaning);
* ``jerk``: ``q⃛`` outside ``[j_min, j_max]`` (joints with a jerk limit);
* ``not_viable``: the joint, braking at its braking bound (``d``, else the acceleration limit
  against the motion) from this state, would stop beyond the position limit it moves towards:
  ``q + q̇²/(2 b) > q_max`` for ``q̇ > 0``, ``q - q̇²/(2 b) < q_min`` for ``q̇ < 0`` — the
  state is outside the maximal viable set.

A contiguous excess of one kind, on one side, of one joint is one :class:`Finding` with its
interval, its worst amount (how far beyond the limit: rad, rad/s, … for ``not_viable`` the
overrun of the stopping position) and the time of that worst. An excess counts when it is
larger than ``tol · max(1, |limit|)`` (default ``tol = 1e-9``: round-off of a trajectory that
rides a limit is not a finding).

Examples:
    >>> from viability.io.trajectory import parse_trajectory
    >>> traj = parse_trajectory('''
    ... joint_names: [j]
    ... points:
    ... - {positions: [0.0], velocities: [0.0], time_from_start: {sec: 0, nanosec: 0}}
    ... - {positions: [1.0], velocities: [0.0], time_from_start: {sec: 1, nanosec: 0}}
    ... ''')
    >>> lim = TrajectoryLimits("j", position=(-2.0, 2.0), velocity=(-1.0, 1.0),
    ...                        acceleration=(-10.0, 10.0))
    >>> report = check_trajectory(traj, [lim])
    >>> [(f.kind, f.time, round(f.amount, 6)) for f in report.findings]
    [('velocity', 0.5, 0.5)]
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.polynomial import polynomial as npoly
from numpy.typing import NDArray

from viability.errors import TrajectoryError
from viability.io.spec import JointSpec, RobotDescription
from viability.io.trajectory import JointTrajectory

__all__ = ["KINDS", "Finding", "TrajectoryLimits", "TrajectoryReport", "check_trajectory",
           "segment_coefficients"]

#: The kinds of finding, in the order of the derivative they bound.
KINDS: tuple[str, ...] = ("position", "velocity", "acceleration", "deceleration", "jerk",
                          "not_viable")
#: A polynomial's coefficients, ascending powers of the local time.
_Poly = NDArray[Any]

#: Interpolation of a segment by the fields both of its ends give.
INTERPOLATIONS: tuple[str, ...] = ("linear", "cubic", "quintic")


@dataclass(frozen=True)
class TrajectoryLimits:
    """One joint's limits as the check reads them (ros2_control's meaning).

    Attributes:
        name: Joint name.
        position: ``(q_min, q_max)`` [rad] or [m]; None for a joint without position limits.
        velocity: ``(v_min, v_max)`` [rad/s], ``v_min < 0 < v_max``.
        acceleration: ``(a_min, a_max)`` while speeding up [rad/s²], ``a_min < 0 < a_max``.
        deceleration: ``|q̈|`` bound while slowing down [rad/s²], or None (then the
            acceleration limits hold both ways).
        jerk: ``(j_min, j_max)`` [rad/s³], or None.
    """

    name: str
    position: tuple[float, float] | None
    velocity: tuple[float, float]
    acceleration: tuple[float, float]
    deceleration: float | None = None
    jerk: tuple[float, float] | None = None

    @classmethod
    def from_spec(cls, spec: JointSpec) -> TrajectoryLimits:
        """The limits of a merged joint: its acceleration as given, deceleration and jerk."""
        pos = None if spec.q_min is None or spec.q_max is None else (spec.q_min, spec.q_max)
        return cls(spec.name, pos, (spec.v_min, spec.v_max), spec.acceleration,
                   spec.deceleration, spec.jerk)


@dataclass(frozen=True)
class Finding:
    """One contiguous excess of one kind, on one side, of one joint.

    Attributes:
        joint: Joint name.
        time: Time of the worst excess [s] (``time_from_start``).
        kind: One of :data:`KINDS`.
        amount: The worst excess beyond the limit, > 0, in the quantity's unit.
        limit: The bound exceeded (signed: ``q_min`` is a lower bound).
        value: The quantity at :attr:`time` (for ``not_viable``: the stopping position).
        start: Start of the excess interval [s].
        end: End of the excess interval [s] (equal to ``start`` for one sample).
    """

    joint: str
    time: float
    kind: str
    amount: float
    limit: float
    value: float
    start: float
    end: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: ``joint``, ``time``, ``kind``, ``amount``, ``limit``, then the rest."""
        return {"joint": self.joint, "time": self.time, "kind": self.kind,
                "amount": self.amount, "limit": self.limit, "value": self.value,
                "start": self.start, "end": self.end}


@dataclass(frozen=True)
class TrajectoryReport:
    """The findings of :func:`check_trajectory`, sorted by time.

    Attributes:
        findings: Every excess, grouped per joint, kind, side and interval.
        joints: The joints checked, in the trajectory's order.
        interpolation: Per segment, ``"linear"``, ``"cubic"`` or ``"quintic"``.
        duration: Time of the last point [s].
    """

    findings: tuple[Finding, ...]
    joints: tuple[str, ...]
    interpolation: tuple[str, ...]
    duration: float

    @property
    def clean(self) -> bool:
        """Whether there is no finding."""
        return not self.findings

    def to_dict(self) -> dict[str, Any]:
        """``{"clean", "findings", "joints", "segments", "interpolation", "duration"}``."""
        counts = {m: self.interpolation.count(m) for m in INTERPOLATIONS
                  if m in self.interpolation}
        return {"clean": self.clean, "findings": [f.to_dict() for f in self.findings],
                "joints": list(self.joints), "segments": len(self.interpolation),
                "interpolation": counts, "duration": self.duration}


def _hermite(p0: float, v0: float, a0: float, p1: float, v1: float, a1: float, h: float,
             kind: str) -> NDArray[np.float64]:
    """Coefficients (ascending powers of the local time, 6 of them) of one segment."""
    dp = p1 - p0
    if kind == "linear":
        return np.array([p0, dp / h, 0.0, 0.0, 0.0, 0.0])
    if kind == "cubic":
        return np.array([p0, v0, (3 * dp - (2 * v0 + v1) * h) / h**2,
                         (-2 * dp + (v0 + v1) * h) / h**3, 0.0, 0.0])
    return np.array([p0, v0, a0 / 2,
                     (20 * dp - (8 * v1 + 12 * v0) * h - (3 * a0 - a1) * h**2) / (2 * h**3),
                     (-30 * dp + (14 * v1 + 16 * v0) * h + (3 * a0 - 2 * a1) * h**2)
                     / (2 * h**4),
                     (12 * dp - 6 * (v1 + v0) * h + (a1 - a0) * h**2) / (2 * h**5)])


def segment_coefficients(traj: JointTrajectory) -> tuple[NDArray[np.float64], tuple[str, ...]]:
    """The interpolating polynomials, as the JointTrajectoryController builds them.

    Args:
        traj: The samples (N points, n joints).

    Returns:
        ``coef`` of shape (N - 1, n, 6): segment ``k``, joint ``i``, ascending powers of
        ``s = t - times[k]`` in ``[0, times[k+1] - times[k]]``; and each segment's
        interpolation (:data:`INTERPOLATIONS`).
    """
    t, p, v, a = traj.times, traj.positions, traj.velocities, traj.accelerations
    has_v = [not np.isnan(row).any() for row in v]
    has_a = [not np.isnan(row).any() for row in a]
    coef = np.zeros((max(len(t) - 1, 0), len(traj.joint_names), 6))
    kinds = []
    for k in range(len(t) - 1):
        both_v = bool(has_v[k] and has_v[k + 1])
        kind = "quintic" if both_v and has_a[k] and has_a[k + 1] else (
            "cubic" if both_v else "linear")
        kinds.append(kind)
        h = float(t[k + 1] - t[k])
        for i in range(coef.shape[1]):
            coef[k, i] = _hermite(p[k, i], v[k, i], a[k, i], p[k + 1, i], v[k + 1, i],
                                  a[k + 1, i], h, kind)
    return coef, tuple(kinds)


@dataclass(frozen=True)
class _Check:
    """``sign * (f(s) - limit) > tol`` where the motion is in ``region``.

    ``region``: None (always), ``"speeding"`` (``q̇ q̈ >= 0``), ``"slowing_down"`` (``q̇ < 0 <
    q̈``), ``"slowing_up"`` (``q̈ < 0 < q̇``), ``"up"`` (``q̇ > 0``) or ``"down"`` (``q̇ < 0``).
    """

    kind: str
    sign: int
    f: _Poly
    limit: float
    region: str | None = None


def _trim(c: _Poly) -> _Poly:
    scale = float(np.max(np.abs(c))) if c.size else 0.0
    nz = np.flatnonzero(np.abs(c) > 1e-14 * scale) if scale > 0 else np.zeros(0, dtype=int)
    return c[: int(nz[-1]) + 1] if nz.size else c[:0]


def _roots(polys: Sequence[_Poly], h: float) -> list[float]:
    """Real roots in ``(0, h)`` of every polynomial (ascending); near-real ones too.

    The roots are the eigenvalues of the companion matrices, all of one degree at once.
    """
    by_degree: dict[int, list[_Poly]] = {}
    for c in polys:
        c = _trim(np.asarray(c, dtype=float))
        if c.size >= 2:
            by_degree.setdefault(c.size - 1, []).append(c / c[-1])
    found: list[float] = []
    for deg, group in by_degree.items():
        monic = np.array(group)  # (k, deg + 1), leading coefficient 1
        if deg == 1:
            r = -monic[:, 0]
        else:
            comp = np.zeros((len(group), deg, deg))
            comp[:, 1:, :-1] = np.eye(deg - 1)
            comp[:, :, -1] = -monic[:, :-1]
            ev = np.linalg.eigvals(comp).ravel()
            r = ev[np.abs(ev.imag) <= 1e-6 * (1.0 + np.abs(ev.real))].real
        found += [float(x) for x in r if 0.0 < x < h]
    return found


def _checks(lim: TrajectoryLimits, c: _Poly) -> list[_Check]:
    d = [npoly.polyder(c, m) if m else c for m in range(4)]
    (v_min, v_max), (a_min, a_max), dec = lim.velocity, lim.acceleration, lim.deceleration
    out = [_Check("velocity", 1, d[1], v_max), _Check("velocity", -1, d[1], v_min)]
    if dec is None:
        out += [_Check("acceleration", 1, d[2], a_max), _Check("acceleration", -1, d[2], a_min)]
    else:
        out += [_Check("acceleration", 1, d[2], a_max, "speeding"),
                _Check("acceleration", -1, d[2], a_min, "speeding"),
                _Check("deceleration", 1, d[2], dec, "slowing_down"),
                _Check("deceleration", -1, d[2], -dec, "slowing_up")]
    if lim.jerk is not None:
        out += [_Check("jerk", 1, d[3], lim.jerk[1]), _Check("jerk", -1, d[3], lim.jerk[0])]
    if lim.position is not None:
        (q_min, q_max), (b_up, b_down) = lim.position, _braking(lim)
        vv = npoly.polymul(d[1], d[1])
        out += [_Check("position", 1, c, q_max), _Check("position", -1, c, q_min),
                _Check("not_viable", 1, npoly.polyadd(c, vv / (2 * b_up)), q_max, "up"),
                _Check("not_viable", -1, npoly.polysub(c, vv / (2 * b_down)), q_min, "down")]
    return out


def _braking(lim: TrajectoryLimits) -> tuple[float, float]:
    """Braking bounds ``(b_up, b_down)`` > 0: moving up, moving down."""
    if lim.deceleration is not None:
        return lim.deceleration, lim.deceleration
    return -lim.acceleration[0], lim.acceleration[1]


def _cuts(lim: TrajectoryLimits, c: _Poly, checks: Sequence[_Check], h: float,
          tol: float) -> NDArray[np.float64]:
    """The local times where some quantity may turn, change sign or cross its threshold."""
    polys = [npoly.polyder(c, m) for m in range(1, 5)]
    if lim.position is not None:
        b_up, b_down = _braking(lim)
        polys += [npoly.polyadd(polys[1], [b_up]), npoly.polysub(polys[1], [b_down])]
    polys += [npoly.polysub(ch.f, [ch.limit + ch.sign * _tol(ch.limit, tol)]) for ch in checks]
    return np.array(sorted({0.0, h, *_roots(polys, h)}))


def _tol(limit: float, tol: float) -> float:
    return tol * max(1.0, abs(limit))


def _regions(c: _Poly, mids: NDArray[np.float64]) -> dict[str | None, NDArray[np.bool_]]:
    v, a = npoly.polyval(mids, npoly.polyder(c, 1)), npoly.polyval(mids, npoly.polyder(c, 2))
    return {None: np.ones(mids.shape, dtype=bool), "speeding": v * a >= 0,
            "slowing_down": (v < 0) & (a > 0), "slowing_up": (v > 0) & (a < 0), "up": v > 0,
            "down": v < 0}


#: ``(kind, sign) -> (check, [start, end, worst time, worst excess, value])``: open excesses.
_Open = dict[tuple[str, int], tuple[_Check, list[float]]]


def _scan(name: str, lim: TrajectoryLimits, c: _Poly, t0: float, t1: float,
          tol: float, open_: _Open, out: list[Finding]) -> None:
    """Extend, open or close the excess intervals over one segment ``[t0, t1]``.

    On each piece between two cuts every quantity is monotone, so its worst is at an end of
    the piece (the middle is evaluated too, and decides the region).
    """
    h = t1 - t0
    checks = _checks(lim, c)
    cuts = _cuts(lim, c, checks, h, tol)
    if cuts.size == 1:  # a single point: one piece of length zero
        cuts = np.array([0.0, 0.0])
    mids = 0.5 * (cuts[:-1] + cuts[1:])
    regions = _regions(c, mids)
    abs_t = np.where(cuts == h, t1, t0 + cuts)
    width = max(ch.f.size for ch in checks)
    table = np.zeros((len(checks), width))
    for r, ch in enumerate(checks):
        table[r, : ch.f.size] = ch.f
    powers = np.concatenate([cuts, mids])[:, None] ** np.arange(width)
    values = table @ powers.T  # (checks, cuts + mids)
    piece = np.arange(mids.size)
    for r, ch in enumerate(checks):
        key = (ch.kind, ch.sign)
        at_cut, at_mid = values[r, : cuts.size], values[r, cuts.size:]
        cand = np.stack([at_cut[:-1], at_cut[1:], at_mid])  # (3, pieces)
        excess = ch.sign * (cand - ch.limit)
        which = np.argmax(excess, axis=0)
        worst = excess[which, piece]
        # Inside a piece the excess minus the tolerance keeps its sign, so the middle decides;
        # an end decides only by a clear margin (a crossing the roots missed), as an end on a
        # crossing sits at the tolerance itself.
        tol_l = _tol(ch.limit, tol)
        hit = regions[ch.region] & ((excess[2] > tol_l) | (worst > tol_l + _tol(ch.limit, 1e-7))
                                    | ((cuts[1:] == cuts[:-1]) & (worst > tol_l)))
        where = np.where(which == 2, t0 + mids, np.where(which == 0, abs_t[:-1], abs_t[1:]))
        for k in piece:
            if not hit[k]:
                if key in open_:
                    out.append(_finding(name, *open_.pop(key)))
                continue
            if key not in open_:
                open_[key] = (ch, [float(abs_t[k]), 0.0, 0.0, -np.inf, 0.0])
            cur = open_[key][1]
            cur[1] = float(abs_t[k + 1])
            if worst[k] > cur[3]:
                cur[2:] = [float(where[k]), float(worst[k]), float(cand[which[k], k])]


def _finding(name: str, ch: _Check, cur: list[float]) -> Finding:
    return Finding(joint=name, time=cur[2], kind=ch.kind, amount=cur[3], limit=ch.limit,
                   value=cur[4], start=cur[0], end=cur[1])


def _limits(traj: JointTrajectory,
            limits: RobotDescription | Sequence[TrajectoryLimits] | Mapping[str, TrajectoryLimits],
            ) -> list[TrajectoryLimits]:
    if isinstance(limits, RobotDescription):
        table = {j.name: TrajectoryLimits.from_spec(j) for j in limits.joints}
        skipped = dict(limits.skipped)
    elif isinstance(limits, Mapping):
        table, skipped = dict(limits), {}
    else:
        table, skipped = {lim.name: lim for lim in limits}, {}
    missing = [n for n in traj.joint_names if n not in table]
    if missing:
        why = "; ".join(f"{n}: {skipped[n]}" for n in missing if n in skipped)
        raise TrajectoryError(f"{traj.source}: joint_names {', '.join(map(repr, missing))} "
                              f"{'is' if len(missing) == 1 else 'are'} not constrained by the "
                              f"limits" + (f" ({why})" if why else "") + f"; constrained: "
                              f"{', '.join(table) or '(none)'}")
    return [table[n] for n in traj.joint_names]


def check_trajectory(traj: JointTrajectory,
                     limits: RobotDescription | Sequence[TrajectoryLimits]
                     | Mapping[str, TrajectoryLimits], tol: float = 1e-9) -> TrajectoryReport:
    """Every excess of a trajectory, exactly, between samples too.

    Args:
        traj: The samples (:func:`~viability.io.trajectory.read_trajectory`).
        limits: The robot (:func:`~viability.io.describe_robot`: each joint's acceleration
            as given, its deceleration and jerk limits), or per-joint
            :class:`TrajectoryLimits` (a sequence, or a mapping by name).
        tol: Relative tolerance: an excess counts when it exceeds ``tol · max(1, |limit|)``.

    Returns:
        The findings, sorted by time, then joint.

    Raises:
        TrajectoryError: A joint of the trajectory has no limits here, or ``tol`` is not a
            finite number >= 0.
    """
    if isinstance(tol, bool) or not isinstance(tol, int | float) or not math.isfinite(tol) \
            or tol < 0:
        raise TrajectoryError(f"tol must be a finite number >= 0, got {tol!r}")
    lims = _limits(traj, limits)
    coef, kinds = segment_coefficients(traj)
    t = traj.times
    out: list[Finding] = []
    for i, lim in enumerate(lims):
        open_: _Open = {}
        if len(t) == 1:
            v, a = (float(np.nan_to_num(x[0, i])) for x in (traj.velocities,
                                                             traj.accelerations))
            _scan(lim.name, lim, np.array([traj.positions[0, i], v, a / 2]), float(t[0]),
                  float(t[0]), tol, open_, out)
        for k in range(len(kinds)):
            _scan(lim.name, lim, coef[k, i], float(t[k]), float(t[k + 1]), tol, open_, out)
        out += [_finding(lim.name, ch, cur) for ch, cur in open_.values()]
    out.sort(key=lambda f: (f.start, f.joint, KINDS.index(f.kind), f.time))
    return TrajectoryReport(tuple(out), traj.joint_names, kinds, float(t[-1]))

