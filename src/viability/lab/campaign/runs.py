"""The campaign's runs: the one-step recipe and the MPC on random cases, summed in processes.

:func:`one_step_run` and :func:`mpc_run` run one :class:`~viability.lab.campaign.cases.Case`
and never raise: what they see is an :class:`Outcome`. :func:`run_campaign` draws ``runs``
cases of one kind (:data:`KINDS`) — case ``i`` is a pure function of ``(seed, kind, i)``, so a
campaign's counts do not depend on how many processes ran it — runs them in chunks (in
parallel processes with ``workers > 1``) and sums the outcomes.

**Refusals.** A case the library refuses at construction with a
:class:`~viability.errors.ViabilityError` (a clear refusal of a combination it does not
support) is *refused*, counted apart with the time the refusal took (one that takes more than
:data:`SLOW_REFUSAL_S` is counted as slow: a refusal must be fast). Any other exception, at
construction or in the loop, is an *exception*.

**Faults in the MPC.** The solver faults (:data:`SOLVER_FAULTS`, :class:`FaultyBackend`) go
into the QP backend, so they reach the controller's plan check and the clip of its first input
to the exact admissible interval: they test the check, the clip and the fallback, and by
design the plant never sees them. The faults after the clip (:data:`AFTER_CLIP_FAULTS`)
corrupt the first inputs the clip stage hands on (the value
``JointSpaceMPC._check_plans`` returns, before the fallback stage ``_finish`` and the
plant): a fault between the last check of the controller and its output (a bit flip, a
defect in the code that follows the clip). Whatever guards the output after the clip must
catch them; where nothing does, they reach the plant, and the campaign counts what they do
there, per fault (:attr:`Outcome.violations_by`).
"""

from __future__ import annotations

import math
import multiprocessing
import time
import traceback
import warnings
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from functools import partial
from itertools import pairwise
from typing import Any

import numpy as np
from numpy.typing import NDArray

from viability.certify import StepBounds, admissible_interval, safe_input, sampled_polygon
from viability.errors import ViabilityError
from viability.lab.campaign.cases import (
    Case,
    _log_uniform,
    decel_stream,
    draw_case,
    draw_deceleration,
    draw_limits,
    inject,
    reference,
    start_state,
)
from viability.lab.campaign.oracle import ExactJoint, ExactSet, plant_step, to_float
from viability.limits import JointLimits, RobotLimits, with_deceleration
from viability.mpc import BatchSolution, JointSpaceMPC, MPCConfig, QPBackend, load_backend
from viability.mpc.build import CondensedQP, QPVectors
from viability.sets import ConvexPolygon

__all__ = ["AFTER_CLIP_FAULTS", "KINDS", "MPC_FAULTS", "MPC_VARIANTS", "SLOW_REFUSAL_S",
           "SOLVER_FAULTS", "FaultyBackend", "Outcome", "corrupt_after_clip", "mpc_campaign",
           "mpc_run", "one_step_run", "run_campaign"]

#: Faults a :class:`FaultyBackend` injects into the solver (MPC runs): it raises, returns
#: NaN marked solved, stops at its iteration cap, claims infeasibility, returns plausible
#: garbage marked solved, a plan of the wrong shape, a plan of ±1e308 marked solved, or a
#: status no backend defines.
SOLVER_FAULTS: tuple[str, ...] = ("none", "raise", "nan", "iteration_limit", "infeasible",
                                  "garbage", "wrong_shape", "huge", "bad_status")
#: Faults injected after the clip of the first input (:func:`corrupt_after_clip`): NaN,
#: ±1e300, or a plausible value within the acceleration limits but not necessarily
#: admissible.
AFTER_CLIP_FAULTS: tuple[str, ...] = ("after_clip_nan", "after_clip_huge", "after_clip_garbage")
#: Every fault of an MPC run.
MPC_FAULTS: tuple[str, ...] = SOLVER_FAULTS + AFTER_CLIP_FAULTS
#: MPC variants of :func:`mpc_run`: position mode, set kind, terminal-only. Every viable
#: position mode (``polygon``, ``eq8``) with every set kind it can be built with
#: (``sampled``: :func:`~viability.certify.sampled_polygon`; ``continuous``: the paper's
#: optimum; ``user``: user polygons, certified at construction; ``eq8`` has one set), on
#: every state and on the terminal one only; then the paper's baselines.
MPC_VARIANTS: tuple[tuple[str, str, bool], ...] = (
    ("polygon", "sampled", False), ("polygon", "sampled", True),
    ("polygon", "continuous", False), ("polygon", "continuous", True),
    ("polygon", "user", False), ("polygon", "user", True),
    ("eq8", "sampled", False), ("eq8", "sampled", True),
    ("box", "sampled", False), ("none", "sampled", False))
#: A refusal at construction slower than this [s] is counted as slow (a finding).
SLOW_REFUSAL_S = 1.0
#: Share of the joint solves a :class:`FaultyBackend` spoils, and of the joint-steps a fault
#: after the clip corrupts.
SOLVER_FAULT_RATE, AFTER_CLIP_RATE = 0.3, 0.05


@dataclass
class Outcome:
    """What one run (or, summed, a campaign) saw.

    Every count in :data:`MUST_BE_ZERO` must be 0.

    Attributes:
        runs: Runs counted.
        steps: Steps taken.
        violation_steps: Steps whose input, velocity or position (at the samples and between
            them, judged exactly) broke a limit (any excess > 0), or were not finite.
        max_violation: Largest excess seen [rad or rad/s or rad/s²].
        empty_inside: Steps whose state was exactly inside the certified set while its
            admissible interval (or :class:`~viability.certify.StepBounds` box) was empty.
        left_set: Steps after which the state was exactly outside the certified set.
        exceptions: Runs that raised anything but a refusal at construction.
        refused: Runs the library refused at construction with a ViabilityError.
        refusal_max_s: The slowest refusal [s].
        slow_refusals: Refusals that took more than :data:`SLOW_REFUSAL_S`.
        build_max_s: The slowest construction that succeeded [s].
        warnings: Warnings raised in the runs (e.g. overflow ``RuntimeWarning``s: exceptions
            under ``-W error``).
        joint_steps: Joint-steps of the MPC runs in the viable modes without injected faults.
        fallback_steps: Those of them where the MPC fell back to the braking law (no fault
            caused it: a solver or formulation defect that costs tracking; reported, not a
            violation), per joint status in ``fallbacks_by``.
        fallbacks_by: ``fallback_steps`` per joint status (``"infeasible"``,
            ``"iteration_limit"``, ``"plan_check"``…).
        backend_steps: ``joint_steps`` per backend (``"daqp"``, ``"osqp"``).
        backend_fallbacks: ``fallback_steps`` per backend.
        decel_runs: Runs that ran with a deceleration limit ``d != a`` on a joint
            (:attr:`~viability.lab.campaign.cases.Case.deceleration`).
        decel_steps: Steps of those runs.
        decel_violation_steps: Their violating steps (of ``violation_steps``), judged
            against both bounds: ``a`` speeding up, ``d`` slowing down.
        messages: The first few exception, violation and warning messages.
        refusal_messages: The first few refusal messages (with their times).
        ran: Runs that ran (were not refused), per label (one-step: scheme and fault; MPC:
            position mode, set kind, terminal-only, backend, fault).
        violations_by: Violating steps per label (as in ``ran``).
        left_by: Steps outside the certified set per label.
    """

    runs: int = 0
    steps: int = 0
    violation_steps: int = 0
    max_violation: float = 0.0
    empty_inside: int = 0
    left_set: int = 0
    exceptions: int = 0
    refused: int = 0
    refusal_max_s: float = 0.0
    slow_refusals: int = 0
    build_max_s: float = 0.0
    warnings: int = 0
    joint_steps: int = 0
    fallback_steps: int = 0
    decel_runs: int = 0
    decel_steps: int = 0
    decel_violation_steps: int = 0
    messages: list[str] = field(default_factory=list)
    refusal_messages: list[str] = field(default_factory=list)
    ran: dict[str, int] = field(default_factory=dict)
    violations_by: dict[str, int] = field(default_factory=dict)
    left_by: dict[str, int] = field(default_factory=dict)
    fallbacks_by: dict[str, int] = field(default_factory=dict)
    backend_steps: dict[str, int] = field(default_factory=dict)
    backend_fallbacks: dict[str, int] = field(default_factory=dict)

    def add(self, other: Outcome) -> None:
        """Accumulate ``other`` into this outcome."""
        for name in ("runs", "steps", "violation_steps", "empty_inside", "left_set",
                     "exceptions", "refused", "slow_refusals", "warnings", "joint_steps",
                     "fallback_steps", "decel_runs", "decel_steps", "decel_violation_steps"):
            setattr(self, name, getattr(self, name) + getattr(other, name))
        for name in ("max_violation", "refusal_max_s", "build_max_s"):
            setattr(self, name, max(getattr(self, name), getattr(other, name)))
        self.note(*other.messages)
        self.refusal_messages = [*self.refusal_messages, *other.refusal_messages][:5]
        for mine, theirs in ((self.ran, other.ran), (self.violations_by, other.violations_by),
                             (self.left_by, other.left_by),
                             (self.fallbacks_by, other.fallbacks_by),
                             (self.backend_steps, other.backend_steps),
                             (self.backend_fallbacks, other.backend_fallbacks)):
            for key, count in theirs.items():
                mine[key] = mine.get(key, 0) + count

    def note(self, *messages: str) -> None:
        """Keep ``messages`` among the first ten."""
        self.messages = [*self.messages, *messages][:10]

    def refuse(self, seconds: float, error: BaseException) -> None:
        """Count a refusal at construction that took ``seconds``."""
        self.refused += 1
        self.refusal_max_s = max(self.refusal_max_s, seconds)
        self.slow_refusals += int(seconds > SLOW_REFUSAL_S)
        self.refusal_messages = [f"({seconds:.2f} s) {type(error).__name__}: {error}"[:300]]

    def violate(self, label: str, excess: float, what: str, decel: bool = False) -> None:
        """Count a violating step (``what`` says where, for the first message of a run).

        ``decel``: the step's joint has a deceleration limit (counted apart too).
        """
        if not self.violation_steps:
            self.note(f"violation {excess:.3g} {what}"[:600])
        self.violation_steps += 1
        self.decel_violation_steps += int(decel)
        self.max_violation = max(self.max_violation, excess)
        self.violations_by[label] = self.violations_by.get(label, 0) + 1

    def leave(self, label: str, what: str) -> None:
        """Count a step that ends outside the certified set."""
        if not self.left_set:
            self.note(f"left the set {what}"[:600])
        self.left_set += 1
        self.left_by[label] = self.left_by.get(label, 0) + 1

    def fail(self, error: BaseException, where: str) -> None:
        """Count an exception."""
        self.exceptions += 1
        self.note(f"{type(error).__name__}: {error} | {where} |"
                  f" {traceback.format_exc(limit=5)[-500:]}")

    @property
    def clean(self) -> bool:
        """Whether the guarantee held: no violation, empty interval, exit, exception, warning."""
        return not any(getattr(self, name) for name in MUST_BE_ZERO)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready counts."""
        return asdict(self)


#: The counts of an :class:`Outcome` that must be 0.
MUST_BE_ZERO: tuple[str, ...] = ("violation_steps", "empty_inside", "left_set", "exceptions",
                                  "warnings")


def _lost(lim: JointLimits, q: float, v: float) -> bool:
    """Whether a state is not finite or further outside the limits than their own spans.

    A run ends there: the guarantee is already broken (counted), and what follows says
    nothing more about it.
    """
    V = lim.v_max - lim.v_min
    return not (lim.q_min - lim.q_range <= q <= lim.q_max + lim.q_range
                and lim.v_min - V <= v <= lim.v_max + V)


@contextmanager
def _counting_warnings(out: Outcome) -> Iterator[None]:
    """Record every warning raised inside into ``out`` (counted, first ones kept)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        yield
    if caught:
        out.warnings += len(caught)
        out.note(*(f"{w.category.__name__}: {w.message} ({w.filename}:{w.lineno})"
                   for w in caught[:2]))


def _build(out: Outcome, make: Callable[[], Any], where: str) -> Any:
    """``make()``, timed: a ViabilityError is a refusal, anything else an exception (None)."""
    t0 = time.perf_counter()
    try:
        with _counting_warnings(out):
            made = make()
    except ViabilityError as e:
        out.refuse(time.perf_counter() - t0, e)
        return None
    except Exception as e:
        out.fail(e, where)
        return None
    out.build_max_s = time.perf_counter() - t0
    return made


def one_step_run(case: Case, steps: int) -> Outcome:
    """Run the one-step recipe on one case (:mod:`viability.lab.campaign`); never raises."""
    out = Outcome(runs=1)
    T, scheme = case.period, case.integration
    poly = _build(out, lambda: sampled_polygon(case.controlled, case.sides, T,
                                               integration=scheme), str(case))
    if poly is None:
        return out
    out.ran = {f"{scheme}/{case.fault}": 1}
    out.decel_runs = int(case.deceleration is not None)
    try:
        with _counting_warnings(out):
            _one_step_loop(case, poly, steps, out)
    except Exception as e:
        out.fail(e, str(case))
    return out


def _one_step_loop(case: Case, poly: ConvexPolygon, steps: int, out: Outcome) -> None:
    """The closed loop of :func:`one_step_run`: a saturated PD (or bang-bang) wish, made safe.

    Every step is judged exactly (:class:`~viability.lab.campaign.oracle.ExactJoint`, with
    both bounds of a deceleration limit), and both the one-joint interval and the robot-wide
    :class:`~viability.certify.StepBounds` box of the state are checked for emptiness where
    the state is exactly inside the set. The controller sees :attr:`Case.controlled`.
    """
    lim, T, scheme = case.controlled, case.period, case.integration
    label = f"{scheme}/{case.fault}"
    rng = np.random.default_rng(case.seed)
    joint = ExactJoint(case.limits, T, scheme, case.deceleration)
    cert = ExactSet(poly, lim, T)
    bounds = StepBounds([poly], RobotLimits.from_joints([lim]), T, integration=scheme)
    q, v = (float(c) for c in start_state(poly, rng, lim, T, case.start))
    ref = reference(case.reference, lim, T, steps, rng)
    a_abs = max(-lim.a_min, lim.a_max)
    w = min(math.sqrt(a_abs / lim.q_range) * rng.uniform(0.3, 3.0), 0.5 / T)
    zeta = rng.uniform(0.2, 2.0)
    for k in range(steps):
        x = np.array([q, v])
        if cert.contains(q, v):
            lo, hi = admissible_interval(poly, lim, x, T, integration=scheme)
            b_lo, b_hi = bounds.acceleration_box(x)
            if not (lo <= hi and b_lo[0] <= b_hi[0]):
                if not out.empty_inside:
                    out.note(f"empty inside at step {k}, x = ({q!r}, {v!r}): interval "
                             f"[{float(lo)!r}, {float(hi)!r}], StepBounds [{float(b_lo[0])!r}, "
                             f"{float(b_hi[0])!r}] | {case}")
                out.empty_inside += 1
        wish = (10 * a_abs * math.copysign(1.0, ref[k] - q) if case.reference == "bang"
                else w * w * (ref[k] - q) - 2 * zeta * w * v)
        u = float(safe_input(poly, lim, x, T, inject(case.fault, wish, lim, rng),
                             integration=scheme))
        q1, v1 = plant_step(q, v, u, T, scheme)
        out.steps += 1
        out.decel_steps += out.decel_runs
        excess = joint.excess(q, v, u, q1, v1)
        if excess is None or excess > 0:
            out.violate(label, to_float(excess), f"at step {k}, x = ({q!r}, {v!r}), "
                        f"u = {u!r} | {case}", case.deceleration is not None)
            if _lost(lim, q1, v1):
                return  # nothing more to judge (see _lost)
        if not cert.contains(q1, v1):
            out.leave(label, f"at step {k}: x = ({q!r}, {v!r}), u = {u!r} -> ({q1!r}, "
                      f"{v1!r}) | {case}")
        q, v = q1, v1


class FaultyBackend:
    """A backend that, on a share of its solves, fails the way real solvers do.

    Args:
        inner: The real backend.
        fault: One of :data:`SOLVER_FAULTS`.
        rate: Share of the joint solves that fail (of the calls, for ``"raise"`` and
            ``"wrong_shape"``).
        rng: Random stream.

    Each faulty joint solve either raises (``"raise"``, the whole call), returns NaN marked
    solved, stops at the iteration cap, claims infeasibility, returns plausible garbage —
    inputs drawn within the acceleration limits, marked solved (``"garbage"``) — returns
    ±1e308 marked solved (``"huge"``), or a status no backend defines (``"bad_status"``);
    ``"wrong_shape"`` returns the whole call's plans one stage short (or one long, for a
    horizon of 1).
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
        if self.fault == "wrong_shape":
            if self.rng.uniform() < self.rate:
                z = z[:, :-1] if z.shape[1] > 1 else np.hstack([z, z])
            return BatchSolution(z=z, status=tuple(status), iterations=sol.iterations,
                                 solve_time_s=sol.solve_time_s,
                                 screened=np.zeros(len(joints), bool))
        for k, i in enumerate(joints.tolist()):
            if self.rng.uniform() >= self.rate:
                continue
            if self.fault == "nan":
                z[k], status[k] = np.nan, "solved"
            elif self.fault == "iteration_limit":
                status[k] = "iteration_limit"
            elif self.fault == "infeasible":
                status[k] = "infeasible"
            elif self.fault == "huge":
                z[k], status[k] = 1e308 * float(self.rng.choice([-1.0, 1.0])), "solved"
            elif self.fault == "bad_status":
                status[k] = "optimal_inaccurate?"
            else:
                z[k] = self.rng.uniform(self.qp.z_lo[i], self.qp.z_hi[i], z.shape[1])
                status[k] = "solved"
        return BatchSolution(z=z, status=tuple(status), iterations=sol.iterations,
                             solve_time_s=sol.solve_time_s, screened=np.zeros(len(joints), bool))


def corrupt_after_clip(mpc: JointSpaceMPC, fault: str, rate: float,
                       rng: np.random.Generator) -> None:
    """Corrupt, on a share of the joint-steps, the first inputs ``mpc``'s clip stage hands on.

    Wraps the controller's plan check and clip (``JointSpaceMPC._check_plans``) on this
    instance: what it returns for a joint — its first input, clipped to the exact admissible
    interval — becomes NaN (``"after_clip_nan"``), ±1e300 (``"after_clip_huge"``) or a value
    drawn within the acceleration limits (``"after_clip_garbage"``), as a fault between the
    clip and the controller's output would make it. What follows (the fallback stage, and
    any guard of the output) sees the corrupted value.

    Raises:
        RuntimeError: The controller no longer has that stage (the seam must be found again).
    """
    stage = getattr(mpc, "_check_plans", None)
    if stage is None:
        raise RuntimeError("JointSpaceMPC has no _check_plans stage: the seam after the clip "
                           "moved; see viability.lab.campaign.runs")
    lo_a, hi_a = mpc.limits.a_min, mpc.limits.a_max

    def corrupted(*args: Any, **kwargs: Any) -> Any:
        u, *rest = stage(*args, **kwargs)
        u = np.array(u, dtype=float)
        for i in range(len(u)):
            if rng.uniform() >= rate:
                continue
            if fault == "after_clip_nan":
                u[i] = np.nan
            elif fault == "after_clip_huge":
                u[i] = 1e300 * float(rng.choice([-1.0, 1.0]))
            else:
                u[i] = rng.uniform(lo_a[i], hi_a[i])
        return (u, *rest)

    mpc._check_plans = corrupted  # type: ignore[method-assign]


def mpc_run(case: Case, steps: int, variant: tuple[str, str, bool], solver: str = "daqp",
            fault: str = "none", other: JointLimits | None = None,
            other_deceleration: float | None = None) -> Outcome:
    """Run the MPC on a robot of two joints: ``case``'s and ``other`` (drawn when None).

    In the viable modes every check of :func:`one_step_run` applies (exactly); in
    ``box``/``none`` mode (no viable set) only exceptions are counted — their violations are
    the paper's point. ``fault`` is one of :data:`MPC_FAULTS`. ``other_deceleration`` is
    the second joint's deceleration limit [rad/s²] (as :attr:`Case.deceleration`); the
    controller gets :func:`~viability.limits.with_deceleration` of each joint, the oracle
    judges both bounds. Never raises.
    """
    out = Outcome(runs=1)
    rng = np.random.default_rng(case.seed)
    drawn = draw_limits(rng)
    given = [case.limits, drawn if other is None else other]
    decels = [case.deceleration, other_deceleration]
    joints = _build(out, lambda: [case.controlled, given[1] if other_deceleration is None
                                  else with_deceleration(given[1], other_deceleration)],
                    str(case))
    if joints is None:
        return out
    mode, kind, terminal = variant
    horizon = int(rng.integers(5, 21))
    lam, screen = float(_log_uniform(rng, 1e-8, 1e-3)), bool(rng.uniform() < 0.5)
    where = f"{case} {variant} {solver} {fault}"
    mpc = _build(out, lambda: _faulty_mpc(joints, case, variant, horizon, lam, screen, solver,
                                          fault, rng), where)
    if mpc is None:
        return out
    label = (f"{mode}{'-terminal' if terminal else ''}"
             f"{'-' + kind if mode == 'polygon' else ''}/{solver}/{fault}")
    out.ran = {label: 1}
    out.decel_runs = int(any(d is not None for d in decels))
    exact = [ExactJoint(j, case.period, "acceleration", d)
             for j, d in zip(given, decels, strict=True)]
    try:
        with _counting_warnings(out):
            _mpc_loop(mpc, joints, exact, case, steps, horizon, rng, out, label)
    except Exception as e:
        out.fail(e, where)
    return out


def _faulty_mpc(joints: list[JointLimits], case: Case, variant: tuple[str, str, bool],
                horizon: int, lam: float, screen: bool, solver: str, fault: str,
                rng: np.random.Generator) -> JointSpaceMPC:
    """The MPC of the variant on a faulty ``solver``, or corrupted after its clip.

    Solver faults go through :class:`FaultyBackend`, faults after the clip through
    :func:`corrupt_after_clip`.
    """
    mode, kind, terminal = variant
    robot = RobotLimits.from_joints(joints)
    polygons = None
    if mode == "polygon" and kind == "user":  # plain polygons, certified by the MPC itself
        polygons = [ConvexPolygon(A=p.A, b=p.b, vertices=p.vertices) for p in
                    (sampled_polygon(j, case.sides, case.period) for j in joints)]
    cfg = MPCConfig(period=case.period, horizon=horizon, lam=lam, position_mode=mode,
                    sides=case.sides, polygon_kind="continuous" if kind == "continuous"
                    else "sampled", terminal_only=terminal, solver=solver, screen=screen,
                    polygons=polygons)
    base = load_backend(solver)
    solver_fault = fault if fault in SOLVER_FAULTS else "none"

    def factory(qp: CondensedQP, settings: Any) -> QPBackend:
        return FaultyBackend(base(qp, settings), solver_fault, SOLVER_FAULT_RATE, rng)

    mpc = JointSpaceMPC(robot, cfg, backend=factory)
    if fault in AFTER_CLIP_FAULTS:
        corrupt_after_clip(mpc, fault, AFTER_CLIP_RATE, rng)
    return mpc


def _mpc_start(mpc: JointSpaceMPC, joints: list[JointLimits], case: Case,
               rng: np.random.Generator) -> NDArray[np.float64]:
    """The stacked start ``(q_1, q_2, q̇_1, q̇_2)``: in the sets, else mid-range at rest.

    Joint 0 starts at ``case.start`` when it is given.
    """
    if mpc.bounds is None:
        return np.array([j.q_min + 0.5 * j.q_range for j in joints] + [0.0, 0.0])
    T, tol = mpc.config.period, mpc.config.tol
    starts = [start_state(s, rng, j, T, case.start if i == 0 else None, tol)
              for i, (s, j) in enumerate(zip(mpc.sets, joints, strict=True))]
    return np.array([float(starts[0][0]), float(starts[1][0]),
                     float(starts[0][1]), float(starts[1][1])])


def _mpc_loop(mpc: JointSpaceMPC, joints: list[JointLimits], exact: list[ExactJoint],
              case: Case, steps: int, horizon: int, rng: np.random.Generator, out: Outcome,
              label: str) -> None:
    """The closed loop of :func:`mpc_run`, counted into ``out`` (judged exactly by ``exact``).

    ``joints`` are the limits the controller was given.
    """
    T, bounds = case.period, mpc.bounds
    x = _mpc_start(mpc, joints, case, rng)
    refs = np.stack([reference(case.reference, j, T, steps + horizon, rng)
                     for j in joints], axis=1)
    certs = ([ExactSet(s, j, T, mpc.config.tol) for s, j in zip(mpc.sets, joints, strict=True)]
             if bounds is not None else [])
    for k in range(steps):
        if bounds is not None:
            lo, hi = bounds.acceleration_box(x)
            for i, c in enumerate(certs):
                if not lo[i] <= hi[i] and c.contains(float(x[i]), float(x[2 + i])):
                    if not out.empty_inside:
                        out.note(f"empty inside: joint {i} at step {k}, x = {x.tolist()}, "
                                 f"StepBounds [{float(lo[i])!r}, {float(hi[i])!r}] | {case} "
                                 f"{label}")
                    out.empty_inside += 1
        res = mpc.step(x, refs[k:k + horizon])
        if bounds is not None and label.endswith("/none"):
            out.joint_steps += 2
            solver = label.split("/")[1]
            out.backend_steps[solver] = out.backend_steps.get(solver, 0) + 2
            for st, fb in zip(res.joint_status, res.joint_fallback.tolist(), strict=True):
                if fb:
                    out.fallback_steps += 1
                    out.fallbacks_by[st] = out.fallbacks_by.get(st, 0) + 1
                    out.backend_fallbacks[solver] = out.backend_fallbacks.get(solver, 0) + 1
        nxt = np.empty(4)
        lost = False
        for i in range(2):
            q, v, u = float(x[i]), float(x[2 + i]), float(res.u[i])
            nxt[i], nxt[2 + i] = plant_step(q, v, u, T, "acceleration")
            if bounds is not None:
                excess = exact[i].excess(q, v, u, float(nxt[i]), float(nxt[2 + i]))
                if excess is None or excess > 0:
                    out.violate(label, to_float(excess), f"joint {i} at step {k}, "
                                f"x = {x.tolist()}, u = {u!r} | {case} {label}",
                                exact[i].d is not None)
                    lost = lost or _lost(joints[i], float(nxt[i]), float(nxt[2 + i]))
        out.steps += 1
        out.decel_steps += out.decel_runs
        if not np.isfinite(nxt).all():
            if bounds is None and label.rsplit("/", 1)[-1] not in AFTER_CLIP_FAULTS:
                out.fail(FloatingPointError(f"the state is not finite after step {k}"), label)
            return  # the controller refuses a state that is not finite: nothing more to run
        if lost:
            return  # nothing more to judge (see _lost)
        x = nxt
        if certs and not all(c.contains(float(x[i]), float(x[2 + i]))
                             for i, c in enumerate(certs)):
            out.leave(label, f"after step {k}: x = {x.tolist()}, u = {res.u.tolist()} | "
                      f"{case} {label}")


#: Tags that make the cases of each kind a stream of their own.
_TAGS = {"onestep": 1, "mpc": 2}


def _cases(seed: int, kind: str, start: int, stop: int) -> Iterator[np.random.Generator]:
    """The random stream of each case ``start..stop-1`` of a campaign: ``(seed, kind, i)``."""
    for i in range(start, stop):
        yield np.random.default_rng([seed, _TAGS[kind], i])


def _mpc_job(args: tuple[int, int, int, int, bool]) -> Outcome:
    seed, start, stop, steps, faults = args
    total = Outcome()
    for rng in _cases(seed, "mpc", start, stop):
        case = draw_case(rng, faults=False)
        variant = MPC_VARIANTS[int(rng.integers(len(MPC_VARIANTS)))]
        solver = "osqp" if rng.uniform() < 0.15 else "daqp"
        fault = str(rng.choice(MPC_FAULTS)) if faults and rng.uniform() < 0.6 else "none"
        other = draw_limits(np.random.default_rng(case.seed))  # the joint mpc_run draws
        total.add(mpc_run(case, steps, variant, solver, fault, other,
                          draw_deceleration(decel_stream(case.seed, 1), other)))
    return total


def _one_step_job(args: tuple[int, int, int, int, bool]) -> Outcome:
    seed, start, stop, steps, faults = args
    total = Outcome()
    for rng in _cases(seed, "onestep", start, stop):
        total.add(one_step_run(draw_case(rng, faults), steps))
    return total


#: The kinds of campaign, and the runner of one chunk of each (a picklable module function).
_JOBS: dict[str, Callable[[tuple[int, int, int, int, bool]], Outcome]] = {
    "onestep": _one_step_job, "mpc": _mpc_job}
#: Kinds of :func:`run_campaign`: the one-step recipe (:func:`one_step_run`) or the MPC
#: (:func:`mpc_run`, random variants, backends and faults).
KINDS: tuple[str, ...] = tuple(_JOBS)


def run_campaign(runs: int, steps: int, seed: int = 0, workers: int = 1,
                 kind: str = "onestep", faults: bool = True, batch: int = 0) -> Outcome:
    """Run ``runs`` random closed loops of ``steps`` steps each and sum their outcomes.

    Args:
        runs: Number of runs (>= 1).
        steps: Steps per run (>= 1).
        seed: Master seed: case ``i`` is drawn from ``(seed, kind, i)`` alone, so the counts
            do not depend on ``workers``.
        workers: Processes (1 runs in this process).
        kind: ``"onestep"`` (:func:`one_step_run`, faults in the wish) or ``"mpc"``
            (:func:`mpc_run`: random variants and backends, faults in the solver and after
            the clip).
        faults: Whether to inject faults.
        batch: 0: each one-step loop on its own; ``R >= 1``: the one-step cases' loops
            through the batch filter, ``R`` loops per case
            (:func:`~viability.lab.campaign.batched.batched_one_step_run`; ``runs`` then
            counts loops).

    Returns:
        The summed :class:`Outcome`.

    Raises:
        ValueError: ``kind`` is not one of :data:`KINDS`, ``runs`` or ``steps`` is < 1, or
            ``batch`` is negative or given for the MPC.
    """
    if kind not in _JOBS:
        raise ValueError(f"kind must be one of {', '.join(map(repr, KINDS))}, got {kind!r}")
    if runs < 1 or steps < 1:
        raise ValueError(f"runs and steps must be >= 1, got runs={runs!r}, steps={steps!r}")
    if isinstance(batch, bool) or not isinstance(batch, int) or batch < 0 or (
            batch and kind != "onestep"):
        raise ValueError(f"batch must be an integer >= 0 (replicas per case), and only for "
                         f"kind='onestep', got batch={batch!r}, kind={kind!r}")
    job = _JOBS[kind]
    if batch:
        from viability.lab.campaign.batched import batched_job

        job = partial(batched_job, replicas=batch)
    chunks = min(runs, max(1, workers) * 16)
    edges = [runs * i // chunks for i in range(chunks + 1)]
    args = [(seed, a, b, steps, faults) for a, b in pairwise(edges) if b > a]
    total = Outcome()
    if workers <= 1:
        for a in args:
            total.add(job(a))
        return total
    # Workers from a fresh server process, not forks of this one: a fork of a process that
    # has started threads (JAX's, PyTorch's, a BLAS pool) can deadlock.
    methods = multiprocessing.get_all_start_methods()
    ctx = multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        for part in pool.map(job, args):
            total.add(part)
    return total


def mpc_campaign(runs: int, steps: int, seed: int = 0, workers: int = 1,
                 faults: bool = True) -> Outcome:
    """:func:`run_campaign` of kind ``"mpc"`` (random variants, backends and faults)."""
    return run_campaign(runs, steps, seed, workers, kind="mpc", faults=faults)
