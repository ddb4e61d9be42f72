"""Random robots and states for the batch filter's tests (``tests/test_batch*.py``).

Robots of random joints over the campaign's supported range (:func:`draw_limits`: limits over
orders of magnitude, large offsets, short joints), ``h`` from 2 to 50, periods from 1 µs to
10 s, either scheme; states inside the certified sets, on their boundary (the vertices of
``{A x <= b + 2h}``, points on its edges, one unit in the last place either side) and outside
(beyond the limits, far beyond them, on the stand-in box).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np

from viability.certify import StepBounds, sampled_polygon
from viability.errors import SetError
from viability.lab.campaign.cases import certified_vertices, draw_limits
from viability.limits import JointLimits, RobotLimits

#: ``(period [s], scheme)`` of the random robots: several periods, both schemes.
CASES = ((1e-3, "acceleration"), (8e-3, "velocity"), (0.1, "velocity"), (1.0, "acceleration"))


@dataclass
class Robot:
    """One random robot: its StepBounds and what the states are drawn from."""

    bounds: StepBounds
    boundary: list[np.ndarray]  # per joint, (k, 2) float states on the certified boundary

    @property
    def limits(self) -> RobotLimits:
        return self.bounds.limits


def draw_robot(rng: np.random.Generator, joints: int, period: float, scheme: str,
               sides: tuple[int, int] = (2, 50)) -> Robot:
    """A robot of ``joints`` random joints whose polygons build at ``period``."""
    sets, lims, edges = [], [], []
    while len(sets) < joints:
        lim = draw_limits(rng)
        h = int(rng.integers(sides[0], sides[1] + 1))
        try:
            poly = sampled_polygon(lim, h, period, integration=scheme)
        except SetError:  # outside the supported range at this period: another joint
            continue
        W = np.array([[float(a), float(b)] for a, b in certified_vertices(poly, lim, period)])
        t = rng.uniform(size=(len(W), 1))
        on_edges = W + t * (np.roll(W, -1, axis=0) - W)
        sets.append(poly)
        lims.append(JointLimits(q_min=lim.q_min, q_max=lim.q_max, v_min=lim.v_min,
                                v_max=lim.v_max, a_min=lim.a_min, a_max=lim.a_max,
                                name=f"j{len(sets)}"))
        edges.append(np.vstack([W, on_edges]))
    robot = RobotLimits.from_joints(lims)
    return Robot(StepBounds(sets, robot, period, integration=scheme), edges)


def draw_states(rng: np.random.Generator, robot: Robot, count: int) -> np.ndarray:
    """``count`` stacked states (count, 2 n): a third inside, a third on the boundary, a
    third outside (some far outside), each joint drawn independently."""
    lim, sb = robot.limits, robot.bounds
    n = lim.n
    q = np.empty((count, n))
    v = np.empty((count, n))
    kind = rng.integers(0, 3, size=(count, n))
    for i in range(n):
        poly = sb.sets[i]
        V = np.asarray(poly.vertices, dtype=float)
        w = rng.dirichlet(np.full(len(V), 0.3), size=count)
        inner = w @ V
        B = robot.boundary[i][rng.integers(0, len(robot.boundary[i]), size=count)]
        nudge = rng.choice([-1.0, 0.0, 1.0], size=(count, 2))
        B = np.where(nudge > 0, np.nextafter(B, np.inf), np.where(nudge < 0,
                                                                np.nextafter(B, -np.inf), B))
        span_q, span_v = lim.q_max[i] - lim.q_min[i], lim.v_max[i] - lim.v_min[i]
        far = 10.0 ** rng.uniform(-3, 8, size=count)
        outer = np.c_[rng.uniform(lim.q_min[i] - span_q, lim.q_max[i] + span_q, size=count),
                      rng.uniform(lim.v_min[i] - span_v, lim.v_max[i] + span_v, size=count)]
        outer[::7, 1] = np.where(rng.uniform(size=outer[::7, 1].shape) < 0.5, -1, 1) \
            * far[::7] * span_v
        pick = np.stack([inner, B, outer], axis=0)[kind[:, i], np.arange(count)]
        q[:, i], v[:, i] = pick[:, 0], pick[:, 1]
    return np.concatenate([q, v], axis=1)


def same_bits(a: object, b: object) -> bool:
    """Equal arrays, bit for bit (NaN payloads and signed zeros included)."""
    x, y = np.asarray(a), np.asarray(b)
    if x.shape != y.shape or x.dtype != y.dtype:
        return False
    if x.dtype == np.bool_:
        return bool((x == y).all())
    return bool((x.view(np.int64) == y.view(np.int64)).all())


@cache
def robots() -> tuple[Robot, ...]:
    """The robots of :data:`CASES`, 3 joints each, seeded (built once per session)."""
    rng = np.random.default_rng(2026)
    return tuple(draw_robot(rng, 3, T, scheme) for T, scheme in CASES)
