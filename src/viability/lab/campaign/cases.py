"""What a campaign draws: adversarial limits, references that push at them, starts, faults.

See :mod:`viability.lab.campaign` for the ranges. Every draw comes from the run's own
:class:`numpy.random.Generator`, so a case is a pure function of the seed it was drawn from
and a run is reproduced from its :class:`Case` (its :attr:`Case.seed` draws the start, the
reference and the faults).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np
from numpy.typing import NDArray

from viability.certify import inside, joint_tolerance
from viability.certify.tolerance import INSIDE, MAX_PERIOD, MIN_PERIOD, REL_TOL
from viability.errors import LimitsError
from viability.lab.campaign.oracle import ExactSet
from viability.limits import SUPPORTED, JointLimits, with_deceleration

__all__ = ["DECEL_SHARE", "FAULTS", "HUGE_WISH", "MAX_CAMPAIGN_SIDES", "REFERENCES", "STARTS",
           "Case", "boundary_state", "boundary_states", "certified_vertices", "decel_stream",
           "draw_case", "draw_deceleration", "draw_limits", "draw_period", "inject",
           "reference", "start_state"]

#: Reference kinds of :func:`reference`.
REFERENCES: tuple[str, ...] = ("steps", "sine", "ramp", "bang")
#: Faults injected into the controller's wish (one-step runs).
FAULTS: tuple[str, ...] = ("none", "nan", "inf", "huge", "garbage")
#: The magnitude of the ``"huge"`` fault: a finite wish near the top of double precision, far
#: beyond :data:`viability._numeric.FREE` on purpose (a fault, not a "no bound" sentinel).
HUGE_WISH = 1e300
#: Where a run starts (:func:`start_state`): a vertex of the polygon, a vertex of the
#: certified set ``{A x <= b + 2h}``, a point on an edge of the certified set, or inside.
STARTS: tuple[str, ...] = ("vertex", "set_vertex", "set_edge", "interior")
#: The largest ``h`` drawn (:func:`draw_case`): the supported range of the campaign.
MAX_CAMPAIGN_SIDES = 50
#: Share of the joints drawn with a deceleration limit ``d != a`` (:func:`draw_deceleration`).
DECEL_SHARE = 0.4
#: The tag of the deceleration stream of a case's seed (:func:`decel_stream`).
_DECEL_TAG = 7


@dataclass(frozen=True)
class Case:
    """One random closed loop.

    Attributes:
        limits: The joint's limits.
        period: Sampling period [s].
        sides: ``h``.
        integration: ``"acceleration"`` or ``"velocity"``.
        reference: One of :data:`REFERENCES`.
        fault: One of :data:`FAULTS`.
        seed: Seed of the run's own random stream (start, reference, faults).
        start: Where the run starts: one of :data:`STARTS` (drawn from ``seed``), ``None``
            (drawn among them from ``seed``), a vertex index of the polygon (``int``), or an
            explicit state ``(q, q̇)``.
        deceleration: ros2_control's deceleration limit ``d`` [rad/s²] of the joint, or None.
            With one, ``limits.a_min``/``a_max`` bound ``q̈`` while speeding up and ``d``
            while slowing down: the controller gets :attr:`controlled`, the oracle judges
            both bounds.
    """

    limits: JointLimits
    period: float
    sides: int
    integration: str
    reference: str
    fault: str
    seed: int
    start: str | int | tuple[float, float] | None = None
    deceleration: float | None = None

    @property
    def controlled(self) -> JointLimits:
        """The limits the controller is given: :func:`~viability.limits.with_deceleration`."""
        if self.deceleration is None:
            return self.limits
        return with_deceleration(self.limits, self.deceleration)


def _log_uniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(10 ** rng.uniform(math.log10(lo), math.log10(hi)))


def _magnitude(value: float) -> float:
    """``value`` clamped into the supported magnitudes (:data:`viability.limits.SUPPORTED`)."""
    return min(max(value, SUPPORTED["min_magnitude"]), SUPPORTED["max_magnitude"])


def _min_span(offset: float) -> float:
    """The shortest range the supported range allows at ``|q| ≈ offset`` (2^20 ulps), padded."""
    return max(SUPPORTED["min_magnitude"],
               SUPPORTED["min_range_ulps"] * math.ulp(abs(offset)) * 1.0001)


def draw_limits(rng: np.random.Generator) -> JointLimits:
    """Adversarial joint limits over the whole supported range (:mod:`viability.lab.campaign`).

    Half the draws are robot-like (ranges 1e-4…10 rad, speeds 1e-3…10 rad/s, accelerations
    1e-1…1e3 rad/s²), half span every supported magnitude (1e-9…1e9); offsets are 0 or up to
    :data:`~viability.limits.SUPPORTED` ``["max_position"]`` (log-uniform from 1e-2), and a
    quarter of the ranges sit within 4× of the shortest the offset allows (2^20 units in the
    last place). Each side is asymmetric by up to 100×, and a quarter of the joints are too
    short to reach their velocity cap before braking.
    """
    lo, hi = SUPPORTED["min_magnitude"], SUPPORTED["max_magnitude"]
    top = SUPPORTED["max_position"]
    wide = rng.uniform() < 0.5
    offset = float(rng.choice([0.0, 1.0, -1.0])) * _log_uniform(rng, 1e-2, top)
    floor = _min_span(offset)
    if rng.uniform() < 0.25:
        span = floor * _log_uniform(rng, 1.0, 4.0)
    else:
        span = _log_uniform(rng, floor, max(floor * 1.01, hi if wide else 10.0))
    span = min(span, hi)
    if abs(offset) + span / 2 > top:  # keep both limits within ±max_position
        offset = math.copysign(max(top - span / 2, 0.0), offset)
    a_max = _magnitude(_log_uniform(rng, lo, hi) if wide else _log_uniform(rng, 1e-1, 1e3))
    v_max = _magnitude(_log_uniform(rng, lo, hi) if wide else _log_uniform(rng, 1e-3, 10.0))
    if rng.uniform() < 0.25:  # short: the braking distance at v_max exceeds the range
        v_max = _magnitude(math.sqrt(2 * a_max * span) * _log_uniform(rng, 1.5, 30.0))
    v_min = -_magnitude(v_max * _log_uniform(rng, 1e-2, 1e2))
    a_min = -_magnitude(a_max * _log_uniform(rng, 1e-2, 1e2))
    for _ in range(64):  # rounding of the offset can leave a range a hair short: widen it
        try:
            return JointLimits(q_min=offset - span / 2, q_max=offset + span / 2, v_min=v_min,
                               v_max=v_max, a_min=a_min, a_max=a_max)
        except LimitsError:
            span *= 2.0
            if abs(offset) + span / 2 > top:
                offset = math.copysign(max(top - span / 2, 0.0), offset)
    raise AssertionError("unreachable: a range of 2^64 times the floor always fits")


def decel_stream(seed: int, joint: int = 0) -> np.random.Generator:
    """The random stream of a case's deceleration limits: ``(seed, tag, joint)``.

    Apart from the case's own stream, so drawing ``d`` changes no other draw of a case.
    """
    return np.random.default_rng([seed, _DECEL_TAG, joint])


def draw_deceleration(rng: np.random.Generator, limits: JointLimits) -> float | None:
    """A deceleration limit ``d != a`` [rad/s²] on :data:`DECEL_SHARE` of the joints, else None.

    ``d`` is one side's acceleration limit times a factor, log-uniform in ``[1e-2, 0.8]``
    (``d < a``) or ``[1.25, 1e2]`` (``d > a``), half each, clamped into the supported
    magnitudes; a ``d`` equal to a side (after the clamp) is dropped.
    """
    if rng.uniform() >= DECEL_SHARE:
        return None
    side = limits.a_max if rng.uniform() < 0.5 else -limits.a_min
    factor = (_log_uniform(rng, 1e-2, 0.8) if rng.uniform() < 0.5
              else _log_uniform(rng, 1.25, 1e2))
    d = _magnitude(side * factor)
    return None if d in (limits.a_max, -limits.a_min) else d


def draw_period(rng: np.random.Generator) -> float:
    """A period [s] log-uniform over the supported range (``MIN_PERIOD`` … ``MAX_PERIOD``)."""
    return _log_uniform(rng, MIN_PERIOD, MAX_PERIOD)


def draw_case(rng: np.random.Generator, faults: bool = True) -> Case:
    """One random :class:`Case` (:mod:`viability.lab.campaign`).

    ``h`` uniform in ``2..50``, the period log-uniform over the supported range
    (:data:`~viability.certify.tolerance.MIN_PERIOD` … ``MAX_PERIOD``), either scheme; the
    start is drawn later from the case's seed (:func:`start_state`), and a deceleration
    limit from the seed's own stream (:func:`decel_stream`, :func:`draw_deceleration`), so
    the other draws are those of a campaign without deceleration limits.
    """
    lim = draw_limits(rng)
    fault = str(rng.choice(FAULTS)) if faults and rng.uniform() < 0.5 else "none"
    period = draw_period(rng)
    sides = int(rng.integers(2, MAX_CAMPAIGN_SIDES + 1))
    integration = str(rng.choice(["acceleration", "velocity"]))
    ref = str(rng.choice(REFERENCES))
    seed = int(rng.integers(0, 2**31))
    return Case(limits=lim, period=period, sides=sides, integration=integration,
                reference=ref, fault=fault, seed=seed,
                deceleration=draw_deceleration(decel_stream(seed), lim))


def reference(kind: str, lim: JointLimits, T: float, steps: int,
              rng: np.random.Generator) -> NDArray[np.float64]:
    """Desired positions [rad] at steps ``1..steps`` (shape (steps,)) that push at the limits.

    ``"steps"``: targets up to half a range beyond either limit, jumping every 20–100 steps;
    ``"sine"`` and ``"ramp"``: peak speeds of 0.5–3 times the velocity limits and amplitudes
    past the limits; ``"bang"``: alternating targets ten ranges beyond the limits.
    """
    L, mid = lim.q_range, 0.5 * (lim.q_min + lim.q_max)
    t = T * np.arange(1, steps + 1)
    if kind == "steps":
        out, k = np.empty(steps), 0
        while k < steps:
            n = int(rng.integers(20, 101))
            out[k:k + n] = mid + L * rng.uniform(-1.0, 1.0)
            k += n
        return out
    speed = max(lim.v_max, -lim.v_min) * rng.uniform(0.5, 3.0)
    amp = 0.5 * L * rng.uniform(0.8, 1.5)
    if kind == "sine":
        w = speed / amp
        return np.asarray(mid + amp * np.sin(w * t + rng.uniform(0, 2 * np.pi)), dtype=float)
    if kind == "ramp":
        period = 4 * amp / speed
        phase = np.mod(t / period + rng.uniform(), 1.0)
        return np.asarray(mid + amp * (4 * np.abs(phase - 0.5) - 1.0), dtype=float)
    flips = np.floor(t / (T * rng.integers(5, 60)))
    return np.asarray(mid + 10 * L * np.where(flips % 2 == 0, 1.0, -1.0), dtype=float)


def inject(fault: str, wish: float, lim: JointLimits, rng: np.random.Generator) -> float:
    """The wish, replaced on a fifth of the steps by the fault's value."""
    if fault == "none" or rng.uniform() >= 0.2:
        return wish
    if fault == "nan":
        return math.nan
    if fault == "inf":
        return math.inf * float(rng.choice([-1.0, 1.0]))
    if fault == "huge":
        return HUGE_WISH * float(rng.choice([-1.0, 1.0]))
    return float(rng.uniform(lim.a_min, lim.a_max)) * 3.0  # plausible, wrong


def certified_vertices(poly: Any, limits: JointLimits, period: float,
                       tol: float = REL_TOL) -> list[tuple[Fraction, Fraction]]:
    """The vertices of the certified set ``{A x <= b + 2h}`` of ``poly``, exactly.

    Vertex ``i`` is where the relaxed rows ``i - 1`` and ``i`` meet (edge ``i`` of a
    :class:`~viability.sets.ConvexPolygon` runs from ``vertices[i]`` to ``vertices[i + 1]``,
    normal ``A[i]``), solved in rational arithmetic; where two rows are parallel, the
    polygon's vertex pushed out along the row's normal by its allowance.
    """
    A = np.asarray(poly.A, dtype=float)
    V = np.asarray(poly.vertices, dtype=float)
    rhs = ExactSet(poly, limits, period, tol).rhs
    out = []
    m = len(A)
    for i in range(m):
        (a, b), (c, d) = ([Fraction(float(z)) for z in A[(i - 1) % m]],
                          [Fraction(float(z)) for z in A[i]])
        e, f = rhs[(i - 1) % m], rhs[i]
        det = a * d - b * c
        if det == 0:
            h = joint_tolerance(limits, period, tol).rows(A[i:i + 1])[0] * INSIDE
            out.append((Fraction(float(V[i, 0])) + Fraction(float(h)) * c,
                        Fraction(float(V[i, 1])) + Fraction(float(h)) * d))
            continue
        out.append(((e * d - b * f) / det, (a * f - e * c) / det))
    return out


def boundary_state(poly: Any, limits: JointLimits, period: float, edge: int, t: float,
                   tol: float = REL_TOL, exact_only: bool = False) -> NDArray[np.float64]:
    """A state on edge ``edge`` of the certified set, at ``t`` in ``[0, 1]`` along it.

    The exact point, rounded to the nearest doubles, then moved towards the polygon's centre
    one unit in the last place at a time until :func:`~viability.certify.inside` and the
    exact membership (:class:`~viability.lab.campaign.oracle.ExactSet`) both accept it: on
    the boundary of the certified set as far as doubles allow. Where another row cuts the
    point off (a relaxed row that no longer bounds the set), the last point of the segment
    from the centre to it that both accept, by bisection: on the boundary all the same.
    With ``exact_only`` the exact membership alone decides, so the state may be one the float
    predicate rejects (the range sweep probes those too, :mod:`viability.lab.campaign.sweep`).
    """
    return boundary_states(poly, limits, period, [(edge, t)], tol, exact_only)[0]


def boundary_states(poly: Any, limits: JointLimits, period: float,
                    where: list[tuple[int, float]], tol: float = REL_TOL,
                    exact_only: bool = False) -> list[NDArray[np.float64]]:
    """:func:`boundary_state` at each ``(edge, t)`` of ``where``, the set's vertices solved once.

    Args:
        poly: The polygon.
        limits: The joint's limits.
        period: Its period [s].
        where: ``(edge, t)`` pairs: ``t = 0`` is vertex ``edge`` of the certified set.
        tol: Relative tolerance of the allowance.
        exact_only: Accept on the exact membership alone (see :func:`boundary_state`).

    Returns:
        One state ``(q, q̇)`` of shape (2,) per pair, in order.
    """
    W = certified_vertices(poly, limits, period, tol)
    m = len(W)
    centre = np.asarray(poly.vertices, dtype=float).mean(axis=0)
    exact = ExactSet(poly, limits, period, tol)

    def accepted(y: NDArray[np.float64]) -> bool:
        if not exact.contains(y[0], y[1]):
            return False
        return exact_only or bool(inside(poly, limits, y, period, tol=tol))

    out = []
    for edge, t in where:
        (q0, v0), (q1, v1) = W[edge % m], W[(edge + 1) % m]
        tt = Fraction(float(t))
        x = np.array([float(q0 + tt * (q1 - q0)), float(v0 + tt * (v1 - v0))])
        out.append(_settle(x, centre, accepted))
    return out


def _settle(x: NDArray[np.float64], centre: NDArray[np.float64],
            accepted: Callable[[NDArray[np.float64]], bool]) -> NDArray[np.float64]:
    """The first of ``x`` stepped towards ``centre`` ulp by ulp that is accepted, else bisection."""
    y = x
    for _ in range(64):
        if accepted(y):
            return y
        y = np.nextafter(y, centre)
    lo, hi = 0.0, 1.0  # the centre is accepted, x is not
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if accepted(centre + mid * (x - centre)):
            lo = mid
        else:
            hi = mid
    return np.asarray(centre + lo * (x - centre), dtype=float)


def start_state(poly: Any, rng: np.random.Generator, limits: JointLimits | None = None,
                period: float | None = None, kind: str | int | tuple[float, float] | None = None,
                tol: float = REL_TOL) -> NDArray[np.float64]:
    """A start in the certified set of ``poly``: on its boundary half of the time.

    Args:
        poly: The polygon.
        rng: The run's random stream.
        limits: The joint's limits (needed for the certified set's boundary).
        period: Its period [s] (likewise).
        kind: One of :data:`STARTS`; ``None`` draws one (a quarter each; without ``limits``
            and ``period`` a vertex a third of the time, else inside); a vertex index; an
            explicit state.
        tol: Relative tolerance of the allowance.

    Returns:
        ``(q, q̇)``, shape (2,).
    """
    V = np.asarray(poly.vertices, dtype=float)
    if isinstance(kind, tuple):
        return np.asarray(kind, dtype=float)
    if isinstance(kind, (int, np.integer)) and not isinstance(kind, bool):
        return np.asarray(V[int(kind) % len(V)], dtype=float)
    can_relax = limits is not None and period is not None
    if kind is None:
        if can_relax:
            kind = STARTS[int(rng.integers(len(STARTS)))]
        else:
            kind = "vertex" if rng.uniform() < 1 / 3 else "interior"
    if kind == "vertex":
        return np.asarray(V[int(rng.integers(len(V)))], dtype=float)
    if kind in ("set_vertex", "set_edge") and limits is not None and period is not None:
        edge = int(rng.integers(len(V)))
        t = 0.0 if kind == "set_vertex" else float(rng.uniform())
        return boundary_state(poly, limits, period, edge, t, tol)
    return np.asarray(rng.dirichlet(np.full(len(V), 0.3)) @ V, dtype=float)
