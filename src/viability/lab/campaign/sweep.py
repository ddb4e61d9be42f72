"""The range sweep: the one-step guarantee over the whole supported numeric range, exactly.

Where a campaign run (:mod:`viability.lab.campaign.runs`) follows one closed loop from one
start, a sweep case (:func:`check_case`) probes a polygon everywhere on the boundary of its
certified set ``{A x <= b + 2h}``: at every vertex and at a point on every edge
(:func:`~viability.lab.campaign.cases.boundary_states`, exactly inside as far as doubles
allow, whether or not the float predicate :func:`~viability.certify.inside` accepts them),
it takes both ends and the midpoint of :func:`~viability.certify.admissible_interval` and
judges each with :func:`~viability.lab.campaign.oracle.judge_input`; then it runs closed loops
of :func:`~viability.certify.safe_input` from those states, with random wishes (a quarter
below, a quarter above the acceleration limits), the plant the exact step rounded to the
nearest doubles. Cases are drawn as the campaign draws them
(:func:`~viability.lab.campaign.cases.draw_limits`,
:func:`~viability.lab.campaign.cases.draw_period`). ``benchmarks/range_sweep.py`` runs it;
``tests/test_certify_range.py`` runs a slice.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from viability.certify import admissible_interval, safe_input, sampled_polygon
from viability.errors import SetError
from viability.lab.campaign.cases import boundary_states
from viability.lab.campaign.oracle import ExactJoint, ExactSet, judge_input
from viability.lab.campaign.runs import SLOW_REFUSAL_S
from viability.limits import JointLimits

__all__ = ["Counts", "check_case", "probe_states"]


@dataclass
class Counts:
    """What a sweep counts (each a number of events).

    Attributes:
        cases: Cases tried.
        built: Polygons built.
        refused: Constructions refused with a :class:`~viability.errors.SetError`.
        refused_slow: Refusals that took more than
            :data:`~viability.lab.campaign.runs.SLOW_REFUSAL_S` of CPU.
        other_errors: Any other exception at construction.
        states: Boundary states probed.
        empty: Probed states whose admissible interval was empty.
        bad_ends: Interval ends and midpoints that broke the guarantee.
        loop_steps: Closed-loop steps taken.
        bad_steps: Closed-loop steps that broke a limit or left the certified set.
        build_cpu: CPU time of each construction [s].
        refuse_cpu: CPU time of each refusal [s].
        messages: The refusals' and errors' messages (truncated).
    """

    cases: int = 0
    built: int = 0
    refused: int = 0
    refused_slow: int = 0
    other_errors: int = 0
    states: int = 0
    empty: int = 0
    bad_ends: int = 0
    loop_steps: int = 0
    bad_steps: int = 0
    build_cpu: list[float] = field(default_factory=list)
    refuse_cpu: list[float] = field(default_factory=list)
    messages: list[str] = field(default_factory=list)

    def merge(self, other: Counts) -> None:
        """Add ``other``'s counts to these (lists are concatenated)."""
        for k, v in vars(other).items():
            if isinstance(v, list):
                getattr(self, k).extend(v)
            else:
                setattr(self, k, getattr(self, k) + v)

    def summary(self) -> dict[str, Any]:
        """The counts, and the median and largest CPU times, as a JSON-ready dict."""
        out = {k: v for k, v in vars(self).items() if not isinstance(v, list)}
        for k in ("build_cpu", "refuse_cpu"):
            vals = getattr(self, k)
            out[k + "_median"] = float(np.median(vals)) if vals else None
            out[k + "_max"] = float(np.max(vals)) if vals else None
        return out


def probe_states(poly: Any, lim: JointLimits, T: float, rng: np.random.Generator,
                 max_states: int = 60) -> list[tuple[float, float]]:
    """Up to ``max_states`` states on the certified set's boundary: vertices and edge points.

    Every vertex of the certified set and one random point on each of its edges, a random
    subset of ``max_states`` of them when there are more, each placed by
    :func:`~viability.lab.campaign.cases.boundary_states` with ``exact_only``.

    Args:
        poly: The polygon.
        lim: Its joint's limits.
        T: The period [s].
        rng: Random stream (the edge points and the subset).
        max_states: The most states returned.

    Returns:
        ``(q, q̇)`` pairs, exactly in the certified set.
    """
    m = len(np.asarray(poly.A))
    where = [(k, 0.0) for k in range(m)] + [(k, float(rng.uniform())) for k in range(m)]
    if len(where) > max_states:
        idx = rng.choice(len(where), max_states, replace=False)
        where = [where[i] for i in sorted(idx.tolist())]
    xs = boundary_states(poly, lim, T, where, exact_only=True)
    return [(float(x[0]), float(x[1])) for x in xs]


def check_case(lim: JointLimits, h: int, T: float, scheme: str, rng: np.random.Generator, *,
               loops: int = 2, steps: int = 200, max_states: int = 60) -> Counts:
    """Build, probe the boundary states' intervals and run closed loops; count failures.

    Args:
        lim: The joint's limits.
        h: Sides of :func:`~viability.certify.sampled_polygon`.
        T: The period [s].
        scheme: ``"acceleration"`` or ``"velocity"``.
        rng: The case's random stream.
        loops: Closed loops to run, each from a random probed state.
        steps: Steps per loop.
        max_states: The most boundary states probed (:func:`probe_states`).

    Returns:
        This case's :class:`Counts`.
    """
    c = Counts(cases=1)
    t0 = time.process_time()
    try:
        poly = sampled_polygon(lim, h, T, integration=scheme)
    except SetError as e:
        dt = time.process_time() - t0
        c.refused, c.refused_slow = 1, int(dt > SLOW_REFUSAL_S)
        c.refuse_cpu.append(dt)
        c.messages.append(str(e)[:160])
        return c
    except Exception as e:  # counted: any other exception is a finding
        c.other_errors = 1
        c.messages.append(f"{type(e).__name__}: {str(e)[:160]}")
        return c
    c.built = 1
    c.build_cpu.append(time.process_time() - t0)
    joint, cert = ExactJoint(lim, T, scheme), ExactSet(poly, lim, T)
    states = probe_states(poly, lim, T, rng, max_states)
    if not states:
        return c
    lo, hi = admissible_interval(poly, lim, np.array(states), T, integration=scheme)
    for (q, v), a, bb in zip(states, lo.tolist(), hi.tolist(), strict=True):
        c.states += 1
        if not a <= bb:
            c.empty += 1
            continue
        for u in (a, bb, 0.5 * (a + bb)):
            if not judge_input(joint, cert, q, v, u):
                c.bad_ends += 1
    span = lim.a_max - lim.a_min
    for _ in range(loops):
        q, v = states[int(rng.integers(len(states)))]
        for _ in range(steps):
            r = rng.random()
            wish = (lim.a_min - span if r < 0.25 else lim.a_max + span if r < 0.5
                    else float(rng.uniform(lim.a_min, lim.a_max)))
            u = float(safe_input(poly, lim, [q, v], T, wish, integration=scheme))
            c.loop_steps += 1
            if not math.isfinite(u):
                c.bad_steps += 1
                break
            ok = judge_input(joint, cert, q, v, u)
            q1, v1 = joint.step(q, v, u)
            q, v = float(q1), float(v1)
            if not ok or not cert.contains(q, v):
                c.bad_steps += 1
    return c
