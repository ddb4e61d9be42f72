"""What a campaign draws: adversarial limits, references that push at them, starts, faults.

See :mod:`viability.lab.campaign` for the ranges. Every draw comes from the run's own
:class:`numpy.random.Generator`, so a run is reproduced from its :attr:`Case.seed`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from viability.limits import JointLimits

__all__ = ["FAULTS", "HUGE_WISH", "REFERENCES", "Case", "draw_case", "draw_limits", "inject",
           "reference", "start_state"]

#: Reference kinds of :func:`reference`.
REFERENCES: tuple[str, ...] = ("steps", "sine", "ramp", "bang")
#: Faults injected into the controller's wish (one-step runs).
FAULTS: tuple[str, ...] = ("none", "nan", "inf", "huge", "garbage")
#: The magnitude of the ``"huge"`` fault: a finite wish near the top of double precision, far
#: beyond :data:`viability._numeric.FREE` on purpose (a fault, not a "no bound" sentinel).
HUGE_WISH = 1e300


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
    """

    limits: JointLimits
    period: float
    sides: int
    integration: str
    reference: str
    fault: str
    seed: int


def _log_uniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(10 ** rng.uniform(math.log10(lo), math.log10(hi)))


def draw_limits(rng: np.random.Generator) -> JointLimits:
    """Adversarial joint limits (:mod:`viability.lab.campaign`).

    A quarter of them are too short to reach their velocity cap before braking.
    """
    q_range = _log_uniform(rng, 1e-4, 10.0)
    offset = float(rng.choice([0.0, 1.0, -1.0])) * _log_uniform(rng, 1e-2, 1e3)
    a_max = _log_uniform(rng, 1e-1, 1e3)
    v_max = _log_uniform(rng, 1e-3, 10.0)
    if rng.uniform() < 0.25:  # short: the braking distance at v_max exceeds the range
        v_max = math.sqrt(2 * a_max * q_range) * _log_uniform(rng, 1.5, 30.0)
    return JointLimits(q_min=offset - q_range / 2, q_max=offset + q_range / 2,
                       v_min=-v_max * _log_uniform(rng, 1e-2, 1e2), v_max=v_max,
                       a_min=-a_max * _log_uniform(rng, 1e-2, 1e2), a_max=a_max)


def draw_case(rng: np.random.Generator, faults: bool = True) -> Case:
    """One random :class:`Case` (:mod:`viability.lab.campaign`)."""
    lim = draw_limits(rng)
    fault = str(rng.choice(FAULTS)) if faults and rng.uniform() < 0.5 else "none"
    return Case(limits=lim, period=_log_uniform(rng, 1e-3, 0.2), sides=int(rng.integers(2, 13)),
                integration=str(rng.choice(["acceleration", "velocity"])),
                reference=str(rng.choice(REFERENCES)), fault=fault,
                seed=int(rng.integers(0, 2**31)))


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


def start_state(poly: Any, rng: np.random.Generator) -> NDArray[np.float64]:
    """A random start in the polygon: a vertex (its boundary) a third of the time."""
    V = np.asarray(poly.vertices, dtype=float)
    if rng.uniform() < 1 / 3:
        return np.asarray(V[int(rng.integers(len(V)))], dtype=float)
    return np.asarray(rng.dirichlet(np.full(len(V), 0.3)) @ V, dtype=float)
