r"""Closed-loop fuzz campaigns: the guarantee tried as an adversary would.

The promise of the library is one sentence: a joint whose state is in a certified set stays
inside its limits for ever, at and between samples, whatever the reference and whatever the
solver returns. A campaign draws random closed loops and checks it at every step:

* **limits** over many orders of magnitude (:func:`draw_limits`: ranges 1e-4…10 rad, some too
  short to reach their velocity cap, offsets up to ±1e3 rad, speeds 1e-3…10 rad/s,
  accelerations 1e-1…1e3 rad/s², each side asymmetric by up to 100×), periods 1…200 ms,
  ``h = 2…12`` sides, both integration schemes;
* **references** that push at the limits (:func:`reference`): steps to targets up to half a
  range beyond the limits, sines and ramps faster than the velocity limits allow, and
  bang-bang demands of ten times the acceleration limits;
* **a start** anywhere in the certified set, its boundary often (vertices of the set);
* **an exact plant**: the double integrator of the scheme, stepped in floating point as a
  user's simulator would;
* **faults**: the controller's wish is replaced, on random steps, by NaN, ±inf, ±1e300 or a
  plausible but wrong value.

The oracle is independent of the library's closed forms: the position's extremes over a
period are those of the explicit parabola (or of the segment, velocity scheme), and a
violation is any excess over a limit, however small (``> 0``, no tolerance). A run also
counts the steps where its state was inside the certified set with an empty admissible
interval (must be 0) and every exception (must be 0). :func:`one_step_run` tries the one-step
recipe (:func:`~viability.certify.safe_input` on a saturated-PD wish); :func:`mpc_run` tries
:class:`~viability.mpc.JointSpaceMPC` (two joints, every position mode, sampled and
continuous polygons, terminal-only, both backends) with a :class:`FaultyBackend` that makes
the solver raise, return NaN, stop at its iteration cap, claim infeasibility, or return
plausible garbage marked "solved"; :func:`run_campaign` runs many, in parallel processes, and
sums them up.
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
from viability.limits import JointLimits, RobotLimits
from viability.mpc import BatchSolution, JointSpaceMPC, MPCConfig, QPBackend, load_backend
from viability.mpc.build import CondensedQP, QPVectors

__all__ = [
    "FAULTS",
    "MPC_VARIANTS",
    "REFERENCES",
    "SOLVER_FAULTS",
    "Case",
    "FaultyBackend",
    "Outcome",
    "draw_case",
    "draw_limits",
    "excursion",
    "mpc_campaign",
    "mpc_run",
    "one_step_run",
    "reference",
    "run_campaign",
]

#: Reference kinds of :func:`reference`.
REFERENCES: tuple[str, ...] = ("steps", "sine", "ramp", "bang")
#: Faults injected into the controller's wish (one-step runs).
FAULTS: tuple[str, ...] = ("none", "nan", "inf", "huge", "garbage")
#: The magnitude of the ``"huge"`` fault: a finite wish near the top of double precision, far
#: beyond :data:`viability._numeric.FREE` on purpose (a fault, not a "no bound" sentinel).
HUGE_WISH = 1e300
#: Faults a :class:`FaultyBackend` injects into the solver (MPC runs).
SOLVER_FAULTS: tuple[str, ...] = ("none", "raise", "nan", "iteration_limit", "infeasible",
                                  "garbage")
#: MPC variants of :func:`mpc_run`: position mode, polygon kind, terminal-only.
MPC_VARIANTS: tuple[tuple[str, str, bool], ...] = (
    ("polygon", "sampled", False), ("polygon", "sampled", True),
    ("polygon", "continuous", False), ("eq8", "sampled", False), ("box", "sampled", False),
    ("none", "sampled", False))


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


def _log_uniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(10 ** rng.uniform(math.log10(lo), math.log10(hi)))


def draw_limits(rng: np.random.Generator) -> JointLimits:
    """Adversarial joint limits (module docstring).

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
    """One random :class:`Case` (module docstring)."""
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


def excursion(q: float, v: float, u: float, T: float, integration: str) -> tuple[float, float]:
    """Highest and lowest position [rad] over one period, from the explicit trajectory.

    Acceleration scheme: the parabola ``q + t v + t² u / 2``, its vertex counted when inside
    ``(0, T)``; velocity scheme: the segment from ``q`` to ``q + T (v + T u)``.
    """
    if integration == "velocity":
        end = q + T * (v + T * u)
        return max(q, end), min(q, end)
    end = q + T * v + 0.5 * T * T * u
    hi, lo = max(q, end), min(q, end)
    if u != 0.0:
        ts = -v / u
        if 0.0 < ts < T:
            peak = q - v * v / (2.0 * u)
            hi, lo = max(hi, peak), min(lo, peak)
    return hi, lo


def plant_step(q: float, v: float, u: float, T: float, integration: str) -> tuple[float, float]:
    """The exact sampled joint of the scheme, in floating point as a user would write it."""
    if integration == "velocity":
        v1 = v + T * u
        return q + T * v1, v1
    return q + T * v + 0.5 * T * T * u, v + T * u


def violation(lim: JointLimits, q: float, v: float, u: float, v1: float, T: float,
              integration: str) -> float:
    """The largest excess over a limit in one step (0 when none) [rad, rad/s, rad/s²]."""
    hi, lo = excursion(q, v, u, T, integration)
    excess = max(hi - lim.q_max, lim.q_min - lo, v1 - lim.v_max, lim.v_min - v1,
                 u - lim.a_max, lim.a_min - u, 0.0)
    return excess if math.isfinite(excess) else math.inf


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


def one_step_run(case: Case, steps: int) -> Outcome:
    """Run the one-step recipe on one case (module docstring); never raises."""
    out = Outcome(runs=1)
    lim, T, scheme = case.limits, case.period, case.integration
    try:
        poly = sampled_polygon(lim, case.sides, T, integration=scheme)
    except SetError as e:
        out.refused, out.messages = 1, [str(e)[:200]]
        return out
    try:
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
    except Exception as e:
        out.exceptions += 1
        out.messages = [f"{type(e).__name__}: {e} | {case} |"
                        f" {traceback.format_exc(limit=3)[-400:]}"]
    return out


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
    """Run the MPC on a robot of two joints drawn like ``case``'s (module docstring).

    In the viable modes every check of :func:`one_step_run` applies; in ``box``/``none`` mode
    (no viable set) only exceptions are counted — their violations are the paper's point.
    Never raises.
    """
    out = Outcome(runs=1)
    rng = np.random.default_rng(case.seed)
    joints = [case.limits, draw_limits(rng)]
    robot = RobotLimits.from_joints(joints)
    T = case.period
    mode, kind, terminal = variant
    horizon = int(rng.integers(5, 21))
    cfg = MPCConfig(period=T, horizon=horizon, lam=float(_log_uniform(rng, 1e-8, 1e-3)),
                    position_mode=mode, sides=case.sides, polygon_kind=kind,
                    terminal_only=terminal, solver=solver, screen=bool(rng.uniform() < 0.5))
    try:
        base = load_backend(solver)

        def factory(qp: CondensedQP, settings: Any) -> QPBackend:
            return FaultyBackend(base(qp, settings), fault, 0.3, rng)

        mpc = JointSpaceMPC(robot, cfg, backend=factory)
    except SetError as e:
        out.refused, out.messages = 1, [str(e)[:200]]
        return out
    label = (f"{mode}{'-terminal' if terminal else ''}"
             f"{'-' + kind if mode == 'polygon' else ''}/{solver}/{fault}")
    out.ran = {label: 1}
    try:
        viable = mpc.bounds is not None
        sets = [s for s in mpc.sets if s is not None]
        x = (np.concatenate([[float(c) for c in start_state(s, rng)] for s in sets])
             if viable else np.zeros(4))
        x = x.reshape(2, 2).T.reshape(-1) if viable else np.array(
            [j.q_min + 0.5 * j.q_range for j in joints] + [0.0, 0.0])
        refs = np.stack([reference(case.reference, j, T, steps + horizon, rng)
                         for j in joints], axis=1)
        for k in range(steps):
            if viable:
                ins = mpc.bounds.inside(x)  # type: ignore[union-attr]
                lo, hi = mpc.bounds.acceleration_box(x)  # type: ignore[union-attr]
                out.empty_inside += int(np.count_nonzero(ins & ~(lo <= hi)))
            res = mpc.step(x, refs[k:k + horizon])
            nxt = np.empty(4)
            for i, j in enumerate(joints):
                q, v, u = float(x[i]), float(x[2 + i]), float(res.u[i])
                nxt[i], nxt[2 + i] = plant_step(q, v, u, T, "acceleration")
                if viable:
                    excess = violation(j, q, v, u, float(nxt[2 + i]), T, "acceleration")
                    if excess > 0:
                        out.violation_steps += 1
                        out.max_violation = max(out.max_violation, excess)
            x = nxt
            out.steps += 1
            if viable and not mpc.bounds.inside(x).all():  # type: ignore[union-attr]
                out.left_set += 1
    except Exception as e:
        out.exceptions += 1
        out.messages = [f"{type(e).__name__}: {e} | {case} {variant} {solver} {fault} |"
                        f" {traceback.format_exc(limit=4)[-500:]}"]
    return out


def _mpc_job(args: tuple[int, int, int, bool]) -> Outcome:
    seed, count, steps, faults = args
    total = Outcome()
    rng = np.random.default_rng(seed)
    for r in range(count):
        case = draw_case(rng, faults=False)
        variant = MPC_VARIANTS[int(rng.integers(len(MPC_VARIANTS)))]
        solver = "osqp" if rng.uniform() < 0.15 else "daqp"
        fault = str(rng.choice(SOLVER_FAULTS)) if faults and rng.uniform() < 0.6 else "none"
        total.add(mpc_run(case, steps, variant, solver, fault))
        del r
    return total


def _one_step_job(args: tuple[int, int, int, bool]) -> Outcome:
    seed, count, steps, faults = args
    total = Outcome()
    rng = np.random.default_rng(seed)
    for _ in range(count):
        total.add(one_step_run(draw_case(rng, faults), steps))
    return total


def run_campaign(runs: int, steps: int, seed: int = 0, workers: int = 1,
                 job: Callable[[tuple[int, int, int, bool]], Outcome] = _one_step_job,
                 faults: bool = True) -> Outcome:
    """Run ``runs`` random closed loops of ``steps`` steps each and sum their outcomes.

    Args:
        runs: Number of runs.
        steps: Steps per run.
        seed: Master seed (the campaign is reproducible for a given ``seed`` and ``workers``).
        workers: Processes (1 runs in this process).
        job: The per-chunk runner: the one-step recipe (default) or ``_mpc_job`` (see
            :func:`mpc_campaign`).
        faults: Whether to inject faults.

    Returns:
        The summed :class:`Outcome`.
    """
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
    """:func:`run_campaign` with :func:`mpc_run` (random variants, backends and faults)."""
    return run_campaign(runs, steps, seed, workers, job=_mpc_job, faults=faults)


def main(argv: list[str] | None = None) -> int:
    """``python -m viability.sim.campaign``: the long campaign, printed and saved as JSON.

    Returns:
        0 when every count that must be 0 is, else 1.
    """
    import argparse
    import json
    import time

    ap = argparse.ArgumentParser(prog="python -m viability.sim.campaign",
                                 description="Closed-loop fuzz campaign of the guarantee.")
    ap.add_argument("--one-step-runs", type=int, default=10_000)
    ap.add_argument("--mpc-runs", type=int, default=1_000)
    ap.add_argument("--steps", type=int, default=500)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--json", type=str, default=None, help="Write the outcome to this file.")
    args = ap.parse_args(argv)
    report: dict[str, Any] = {"steps_per_run": args.steps, "seed": args.seed}
    for name, runs, fn in (("one_step", args.one_step_runs, run_campaign),
                           ("mpc", args.mpc_runs, mpc_campaign)):
        if runs <= 0:
            continue
        t0 = time.perf_counter()
        out = fn(runs, args.steps, args.seed, args.workers)
        report[name] = {**out.to_dict(), "wall_time_s": time.perf_counter() - t0}
        print(f"{name}: {out.runs} runs, {out.steps} steps, {out.violation_steps} violating "
              f"steps (max {out.max_violation:.3g}), {out.empty_inside} empty intervals inside, "
              f"{out.left_set} steps outside the certified set, {out.exceptions} exceptions, "
              f"{out.refused} refused at construction "
              f"({report[name]['wall_time_s']:.0f} s)", flush=True)
        if out.ran:
            modes: dict[str, int] = {}
            for key, count in out.ran.items():
                modes[key.split("/")[0]] = modes.get(key.split("/")[0], 0) + count
            print("  runs that ran, per mode: " + ", ".join(
                f"{k} {v}" for k, v in sorted(modes.items())), flush=True)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(report, fh, indent=1)
    clean = all(report[k]["violation_steps"] == report[k]["empty_inside"] == report[k][
        "left_set"] == report[k]["exceptions"] == 0 for k in ("one_step", "mpc") if k in report)
    return 0 if clean else 1


if __name__ == "__main__":  # pragma: no cover - the long campaign, run by hand
    raise SystemExit(main())
