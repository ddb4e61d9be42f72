"""The benchmark scenarios: the MPC stress test and the paper's two experiments.

**Stress** (:func:`stress_reference`): every joint's reference jumps every ``0.4 s`` (all
joints at once) to a random target drawn uniformly in ``±1.5 q_max`` around the range's
midpoint (for the UR10's ±3 rad: ±4.5 rad, so a third of the targets lie beyond the position
limits), for 1,500 steps of ``T = 8 ms`` from rest at the midpoint, fixed seed. With
``beyond=True`` every target lies beyond a limit (``1.05…1.5`` half-ranges from the midpoint,
on a random side): every joint is then constrained at almost every step (the "all joints
constrained" case of the scaling benchmark).

**Experiments 1–2** (:func:`experiment_reference`): the paper's Eq. 33 with ``t_end`` 2.07 s
and 2.65 s, plus the one second of settling of :func:`viability.lab.paper.run_experiment`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from viability.limits import RobotLimits
from viability.paper import (
    MPC_HORIZON,
    MPC_PERIOD,
    Q_END,
    Q_START,
    T_END_EXP1,
    T_END_EXP2,
    ur10_limits,
)

__all__ = [
    "EXPERIMENT_T_END",
    "JUMP_S",
    "SETTLE_S",
    "STRESS_SEED",
    "STRESS_STEPS",
    "experiment_reference",
    "replicated",
    "stress_reference",
]

#: Steps of the stress run.
STRESS_STEPS = 1500
#: Seconds between two jumps of the stress reference.
JUMP_S = 0.4
#: Seed of the stress targets.
STRESS_SEED = 20_181_010
#: Experiment name -> ``t_end`` [s].
EXPERIMENT_T_END: dict[str, float] = {"exp1": T_END_EXP1, "exp2": T_END_EXP2}
#: Settling time after ``t_end`` [s], as :data:`viability.lab.paper.experiments.SETTLE`.
SETTLE_S = 1.0


def replicated(copies: int) -> RobotLimits:
    """The UR10 limits (Eqs. 31–32) repeated ``copies`` times (``6 copies`` joints)."""
    base = ur10_limits()
    names = tuple(f"{name}_{c}" for c in range(copies) for name in base.names)
    return RobotLimits(**{f: np.tile(getattr(base, f), copies) for f in (
        "q_min", "q_max", "v_min", "v_max", "a_min", "a_max")}, names=names)


def stress_reference(limits: RobotLimits, steps: int = STRESS_STEPS,
                     horizon: int = MPC_HORIZON, period: float = MPC_PERIOD,
                     seed: int = STRESS_SEED, beyond: bool = False) -> NDArray[np.float64]:
    """Reference positions at ``t = k T``, ``k = 0 … steps + horizon`` (module docstring).

    Args:
        limits: Robot limits, ``n`` joints.
        steps: ``K``.
        horizon: ``N``.
        period: ``T`` [s].
        seed: Seed of the targets.
        beyond: Every target beyond a limit (otherwise uniform in ±1.5 half-ranges).

    Returns:
        Shape (K + N + 1, n); row 0 is the start (the midpoints, at rest).

    Examples:
        >>> from viability.paper import ur10_limits
        >>> ref = stress_reference(ur10_limits(), steps=100)
        >>> ref.shape, bool(abs(ref).max() <= 4.5)
        ((121, 6), True)
    """
    rng = np.random.default_rng(seed)
    n, total = limits.n, steps + horizon + 1
    jump = max(1, round(JUMP_S / period))
    count = total // jump + 1
    mid = 0.5 * (limits.q_min + limits.q_max)
    half = 0.5 * (limits.q_max - limits.q_min)
    if beyond:
        scale = rng.uniform(1.05, 1.5, (count, n)) * rng.choice([-1.0, 1.0], (count, n))
    else:
        scale = rng.uniform(-1.5, 1.5, (count, n))
    targets = mid + scale * half
    out = np.repeat(targets, jump, axis=0)[:total]
    out[0] = mid
    return np.asarray(out, dtype=float)


def experiment_reference(name: str, horizon: int = MPC_HORIZON,
                         period: float = MPC_PERIOD) -> NDArray[np.float64]:
    """The paper's reference (Eq. 33) at ``t = k T``, ``k = 0 … K + N``, shape (K + N + 1, 6).

    ``K = round((t_end + 1 s) / T)``, as :func:`viability.lab.paper.run_experiment`.
    """
    from viability.lab.paper.trajectory import LineReference

    t_end = EXPERIMENT_T_END[name]
    K = round((t_end + SETTLE_S) / period)
    ref = LineReference(Q_START, Q_END, t_end)
    return np.asarray(ref(period * np.arange(K + horizon + 1))[0], dtype=float)
