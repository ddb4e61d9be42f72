"""The campaign's runs: the one-step recipe and the MPC on random cases, summed in processes.

:func:`one_step_run` and :func:`mpc_run` run one :class:`~viability.lab.campaign.cases.Case`
and never raise: what they see is an :class:`Outcome`. :func:`run_campaign` draws ``runs``
cases of one kind (:data:`KINDS`) from a master seed, runs them in chunks (in parallel
processes with ``workers > 1``) and sums the outcomes.
"""

from __future__ import annotations

import math
import traceback
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from viability.certify import admissible_interval, inside, safe_input, sampled_polygon
from viability.errors import SetError
from viability.lab.campaign.cases import (
    Case,
    _log_uniform,
    draw_case,
    draw_limits,
    inject,
    reference,
    start_state,
)
from viability.lab.campaign.oracle import plant_step, violation
from viability.limits import JointLimits, RobotLimits
from viability.mpc import BatchSolution, JointSpaceMPC, MPCConfig, QPBackend, load_backend
from viability.mpc.build import CondensedQP, QPVectors
from viability.sets import ConvexPolygon

__all__ = ["KINDS", "MPC_VARIANTS", "SOLVER_FAULTS", "FaultyBackend", "Outcome", "mpc_campaign",
           "mpc_run", "one_step_run", "run_campaign"]

#: Faults a :class:`FaultyBackend` injects into the solver (MPC runs).
SOLVER_FAULTS: tuple[str, ...] = ("none", "raise", "nan", "iteration_limit", "infeasible",
                                  "garbage")
#: MPC variants of :func:`mpc_run`: position mode, polygon kind, terminal-only.
MPC_VARIANTS: tuple[tuple[str, str, bool], ...] = (
    ("polygon", "sampled", False), ("polygon", "sampled", True),
    ("polygon", "continuous", False), ("eq8", "sampled", False), ("box", "sampled", False),
    ("none", "sampled", False))


@dataclass
class Outcome:
    """What one run (or, summed, a campaign) saw. Every count must be 0 but ``steps``.

    Attributes:
        runs: Runs counted.
        steps: Steps taken.
        violation_steps: Steps whose input, next velocity or position over the period broke
            a limit (any excess > 0).
        max_violation: Largest excess seen [rad or rad/s or rad/s²].
        empty_inside: Steps inside the certified set with an empty admissible interval.
        left_set: Steps after which the state was outside the certified set.
        exceptions: Runs that raised.
        refused: Runs whose limits no polygon could be certified for (a clear error at
            construction; counted, not a failure).
        messages: The first few exception or refusal messages.
        ran: Runs that ran (were not refused), per label (MPC runs: position mode, polygon
            kind, terminal-only, backend, fault).
    """

    runs: int = 0
    steps: int = 0
    violation_steps: int = 0
    max_violation: float = 0.0
    empty_inside: int = 0
    left_set: int = 0
    exceptions: int = 0
    refused: int = 0
    messages: list[str] = field(default_factory=list)
    ran: dict[str, int] = field(default_factory=dict)

    def add(self, other: Outcome) -> None:
        """Accumulate ``other`` into this outcome."""
        for name in ("runs", "steps", "violation_steps", "empty_inside", "left_set",
                     "exceptions", "refused"):
            setattr(self, name, getattr(self, name) + getattr(other, name))
        self.max_violation = max(self.max_violation, other.max_violation)
        self.messages = (self.messages + other.messages)[:10]
        for key, count in other.ran.items():
            self.ran[key] = self.ran.get(key, 0) + count

    @property
    def clean(self) -> bool:
        """Whether the guarantee held: no violation, empty interval, exit or exception."""
        return not (self.violation_steps or self.empty_inside or self.left_set
                    or self.exceptions)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready counts."""
        return asdict(self)


def one_step_run(case: Case, steps: int) -> Outcome:
    """Run the one-step recipe on one case (:mod:`viability.lab.campaign`); never raises."""
    out = Outcome(runs=1)
    lim, T, scheme = case.limits, case.period, case.integration
    try:
        poly = sampled_polygon(lim, case.sides, T, integration=scheme)
    except SetError as e:
        out.refused, out.messages = 1, [str(e)[:200]]
        return out
    try:
        _one_step_loop(case, poly, steps, out)
    except Exception as e:
        out.exceptions += 1
        out.messages = [f"{type(e).__name__}: {e} | {case} |"
                        f" {traceback.format_exc(limit=4)[-400:]}"]
    return out


def _one_step_loop(case: Case, poly: ConvexPolygon, steps: int, out: Outcome) -> None:
    """The closed loop of :func:`one_step_run`: a saturated PD (or bang-bang) wish, made safe."""
    lim, T, scheme = case.limits, case.period, case.integration
    rng = np.random.default_rng(case.seed)
    q, v = (float(c) for c in start_state(poly, rng))
    ref = reference(case.reference, lim, T, steps, rng)
    a_abs = max(-lim.a_min, lim.a_max)
    w = min(math.sqrt(a_abs / lim.q_range) * rng.uniform(0.3, 3.0), 0.5 / T)
    zeta = rng.uniform(0.2, 2.0)
    for k in range(steps):
        x = np.array([q, v])
        ins = bool(inside(poly, lim, x, T))
        lo, hi = admissible_interval(poly, lim, x, T, integration=scheme)
        if ins and not lo <= hi:
            out.empty_inside += 1
        wish = (10 * a_abs * math.copysign(1.0, ref[k] - q) if case.reference == "bang"
                else w * w * (ref[k] - q) - 2 * zeta * w * v)
        u = float(safe_input(poly, lim, x, T, inject(case.fault, wish, lim, rng),
                             integration=scheme))
        q1, v1 = plant_step(q, v, u, T, scheme)
        excess = violation(lim, q, v, u, v1, T, scheme)
        if excess > 0:
            out.violation_steps += 1
            out.max_violation = max(out.max_violation, excess)
        q, v = q1, v1
        out.steps += 1
        if not bool(inside(poly, lim, [q, v], T)):
            out.left_set += 1


class FaultyBackend:
    """A backend that, on a share of its solves, fails the way real solvers do.

    Args:
        inner: The real backend.
        fault: One of :data:`SOLVER_FAULTS`.
        rate: Share of the joint solves that fail.
        rng: Random stream.

    Each faulty joint solve either raises (``"raise"``, the whole call), returns NaN marked
    solved, stops at the iteration cap, claims infeasibility, or returns plausible garbage —
    inputs drawn within the acceleration limits, marked solved (``"garbage"``).
    """

    def __init__(self, inner: QPBackend, fault: str, rate: float,
                 rng: np.random.Generator) -> None:
        self.inner, self.fault, self.rate, self.rng = inner, fault, rate, rng
        self.name = f"faulty({inner.name})"
        self.qp: CondensedQP = inner.qp  # type: ignore[attr-defined]

    def reset(self, joints: NDArray[np.intp] | None = None) -> None:
        """Forget the inner backend's hot starts."""
        self.inner.reset(joints)

    def solve(self, joints: NDArray[np.intp], vec: QPVectors) -> BatchSolution:
        """Solve, then spoil some answers (class docstring)."""
        if self.fault == "raise" and self.rng.uniform() < self.rate:
            raise RuntimeError("injected solver crash")
        sol = self.inner.solve(joints, vec)
        if self.fault in ("none", "raise"):
            return sol
        z, status = sol.z.copy(), list(sol.status)
        for k, i in enumerate(joints.tolist()):
            if self.rng.uniform() >= self.rate:
                continue
            if self.fault == "nan":
                z[k], status[k] = np.nan, "solved"
            elif self.fault == "iteration_limit":
                status[k] = "iteration_limit"
            elif self.fault == "infeasible":
                status[k] = "infeasible"
            else:
                z[k] = self.rng.uniform(self.qp.z_lo[i], self.qp.z_hi[i], z.shape[1])
                status[k] = "solved"
        return BatchSolution(z=z, status=tuple(status), iterations=sol.iterations,
                             solve_time_s=sol.solve_time_s, screened=np.zeros(len(joints), bool))


def mpc_run(case: Case, steps: int, variant: tuple[str, str, bool], solver: str = "daqp",
            fault: str = "none") -> Outcome:
    """Run the MPC on a robot of two joints drawn like ``case``'s (:mod:`viability.lab.campaign`).

    In the viable modes every check of :func:`one_step_run` applies; in ``box``/``none`` mode
    (no viable set) only exceptions are counted — their violations are the paper's point.
    Never raises.
    """
    out = Outcome(runs=1)
    rng = np.random.default_rng(case.seed)
    joints = [case.limits, draw_limits(rng)]
    robot = RobotLimits.from_joints(joints)
    mode, kind, terminal = variant
    horizon = int(rng.integers(5, 21))
    cfg = MPCConfig(period=case.period, horizon=horizon,
                    lam=float(_log_uniform(rng, 1e-8, 1e-3)), position_mode=mode,
                    sides=case.sides, polygon_kind=kind, terminal_only=terminal, solver=solver,
                    screen=bool(rng.uniform() < 0.5))
    try:
        mpc = _faulty_mpc(robot, cfg, solver, fault, rng)
    except SetError as e:
        out.refused, out.messages = 1, [str(e)[:200]]
        return out
    label = (f"{mode}{'-terminal' if terminal else ''}"
             f"{'-' + kind if mode == 'polygon' else ''}/{solver}/{fault}")
    out.ran = {label: 1}
    try:
        _mpc_loop(mpc, joints, case, steps, horizon, rng, out)
    except Exception as e:
        out.exceptions += 1
        out.messages = [f"{type(e).__name__}: {e} | {case} {variant} {solver} {fault} |"
                        f" {traceback.format_exc(limit=5)[-500:]}"]
    return out


def _faulty_mpc(robot: RobotLimits, cfg: MPCConfig, solver: str, fault: str,
                rng: np.random.Generator) -> JointSpaceMPC:
    """The MPC of ``cfg`` on a faulty ``solver`` (:class:`FaultyBackend`, 30 % of the solves)."""
    base = load_backend(solver)

    def factory(qp: CondensedQP, settings: Any) -> QPBackend:
        return FaultyBackend(base(qp, settings), fault, 0.3, rng)

    return JointSpaceMPC(robot, cfg, backend=factory)


def _mpc_start(mpc: JointSpaceMPC, joints: list[JointLimits],
               rng: np.random.Generator) -> NDArray[np.float64]:
    """The stacked start ``(q_1, q_2, q̇_1, q̇_2)``: in the sets, else mid-range at rest."""
    if mpc.bounds is None:
        return np.array([j.q_min + 0.5 * j.q_range for j in joints] + [0.0, 0.0])
    sets = [s for s in mpc.sets if s is not None]
    x = np.concatenate([[float(c) for c in start_state(s, rng)] for s in sets])
    return np.asarray(x.reshape(2, 2).T.reshape(-1), dtype=float)


def _mpc_loop(mpc: JointSpaceMPC, joints: list[JointLimits], case: Case, steps: int,
              horizon: int, rng: np.random.Generator, out: Outcome) -> None:
    """The closed loop of :func:`mpc_run`, counted into ``out``."""
    T, bounds = case.period, mpc.bounds
    x = _mpc_start(mpc, joints, rng)
    refs = np.stack([reference(case.reference, j, T, steps + horizon, rng)
                     for j in joints], axis=1)
    for k in range(steps):
        if bounds is not None:
            ins = bounds.inside(x)
            lo, hi = bounds.acceleration_box(x)
            out.empty_inside += int(np.count_nonzero(ins & ~(lo <= hi)))
        res = mpc.step(x, refs[k:k + horizon])
        nxt = np.empty(4)
        for i, j in enumerate(joints):
            q, v, u = float(x[i]), float(x[2 + i]), float(res.u[i])
            nxt[i], nxt[2 + i] = plant_step(q, v, u, T, "acceleration")
            if bounds is not None:
                excess = violation(j, q, v, u, float(nxt[2 + i]), T, "acceleration")
                if excess > 0:
                    out.violation_steps += 1
                    out.max_violation = max(out.max_violation, excess)
        x = nxt
        out.steps += 1
        if bounds is not None and not bounds.inside(x).all():
            out.left_set += 1


def _mpc_job(args: tuple[int, int, int, bool]) -> Outcome:
    seed, count, steps, faults = args
    total = Outcome()
    rng = np.random.default_rng(seed)
    for _ in range(count):
        case = draw_case(rng, faults=False)
        variant = MPC_VARIANTS[int(rng.integers(len(MPC_VARIANTS)))]
        solver = "osqp" if rng.uniform() < 0.15 else "daqp"
        fault = str(rng.choice(SOLVER_FAULTS)) if faults and rng.uniform() < 0.6 else "none"
        total.add(mpc_run(case, steps, variant, solver, fault))
    return total


def _one_step_job(args: tuple[int, int, int, bool]) -> Outcome:
    seed, count, steps, faults = args
    total = Outcome()
    rng = np.random.default_rng(seed)
    for _ in range(count):
        total.add(one_step_run(draw_case(rng, faults), steps))
    return total


#: The kinds of campaign, and the runner of one chunk of each (a picklable module function).
_JOBS: dict[str, Callable[[tuple[int, int, int, bool]], Outcome]] = {
    "onestep": _one_step_job, "mpc": _mpc_job}
#: Kinds of :func:`run_campaign`: the one-step recipe (:func:`one_step_run`) or the MPC
#: (:func:`mpc_run`, random variants, backends and solver faults).
KINDS: tuple[str, ...] = tuple(_JOBS)


def run_campaign(runs: int, steps: int, seed: int = 0, workers: int = 1,
                 kind: str = "onestep", faults: bool = True) -> Outcome:
    """Run ``runs`` random closed loops of ``steps`` steps each and sum their outcomes.

    Args:
        runs: Number of runs.
        steps: Steps per run.
        seed: Master seed (the campaign is reproducible for a given ``seed`` and ``workers``).
        workers: Processes (1 runs in this process).
        kind: ``"onestep"`` (:func:`one_step_run`, faults in the wish) or ``"mpc"``
            (:func:`mpc_run`: random variants and backends, faults in the solver).
        faults: Whether to inject faults.

    Returns:
        The summed :class:`Outcome`.

    Raises:
        ValueError: ``kind`` is not one of :data:`KINDS`.
    """
    if kind not in _JOBS:
        raise ValueError(f"kind must be one of {', '.join(map(repr, KINDS))}, got {kind!r}")
    job = _JOBS[kind]
    chunks = max(1, workers) * 4
    sizes = [runs // chunks + (1 if i < runs % chunks else 0) for i in range(chunks)]
    args = [(seed * 1_000_003 + i, n, steps, faults) for i, n in enumerate(sizes) if n]
    total = Outcome()
    if workers <= 1:
        for a in args:
            total.add(job(a))
        return total
    with ProcessPoolExecutor(max_workers=workers) as pool:
        for part in pool.map(job, args):
            total.add(part)
    return total


def mpc_campaign(runs: int, steps: int, seed: int = 0, workers: int = 1,
                 faults: bool = True) -> Outcome:
    """:func:`run_campaign` of kind ``"mpc"`` (random variants, backends and faults)."""
    return run_campaign(runs, steps, seed, workers, kind="mpc", faults=faults)
