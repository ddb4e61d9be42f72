"""Receding-horizon joint-space MPC (paper Eq. 34) that never crashes and never leaves its set.

One :meth:`JointSpaceMPC.step` reads as four lines, and so does its code:

1. **build** every joint's QP vectors from the state and the reference, at once
   (:meth:`~viability.mpc.build.CondensedQP.vectors`), the first input bounded by its exact
   admissible interval (:class:`~viability.certify.StepBounds`) in the viable modes;
2. **solve** them on the QP backend (:mod:`viability.mpc.backend`: DAQP by default; with
   ``screen=True``, the joints whose unconstrained minimiser is feasible need no solver);
3. **check** the answer's form (:func:`~viability.mpc.backend.checked_solution`), then every
   plan, every stage and every row, at a relative :data:`PLAN_TOL` (in units of the scaled
   input), and clip the first input to its exact interval — the same test the certificate
   makes, so a first input that passes keeps the joint in its certified set for ever;
4. **fall back**, joint by joint, where a solve failed (infeasible, iteration cap, an
   exception, a malformed answer, NaN) or its plan failed the check: the certified braking law
   (:func:`viability.certify.braking_acceleration`), which also steers a state that starts
   outside its set back in.

**Why the QP is feasible.** In the viable modes (``eq8``, ``polygon``) every row of the QP is
met by the braking law's rollout from any state of the certified set (see
:mod:`viability.mpc.build`), so DAQP finds a solution at every step of a run that starts
inside; an infeasible answer can only be a solver failure, and is counted as one.

**Two implementations, one behaviour.** Where it can run (``MPCConfig.core``, the
``VIABILITY_CORE`` variable, :mod:`viability._compiled`), the four stages run as one compiled
call (:mod:`viability.mpc.core`: numba kernels driving DAQP through its C functions); the
Python path below is the reference and the fallback, and the two give the same first inputs
(to 1e-12) and statuses. The compiled core is loaded and warmed up at construction (one solve),
so that the first step is as fast as the rest.

**Box or no position bound** (the paper's baselines): the rows are the paper's. An infeasible
QP is reported and, from then on, every joint brakes at its maximum deceleration to a stop,
as the paper did; the QP is still solved at every step, so the infeasible steps are counted.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import cached_property, partial
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability.certify import StepBounds
from viability.errors import LimitsError
from viability.limits import RobotLimits
from viability.mpc.backend import (
    BatchSolution,
    QPBackend,
    Screened,
    checked_solution,
    load_backend,
)
from viability.mpc.build import CondensedQP, QPVectors, build_qp, first_bounds, joint_sets
from viability.mpc.config import (
    CORE_STATUSES,
    RECORD_TAIL,
    MPCConfig,
    check_step_inputs,
    kernel_inputs,
)
from viability.sets.geometry import ConvexPolygon

__all__ = ["PLAN_TOL", "JointSpaceMPC", "SecondOrderFactory", "StepResult", "stop_braking"]

#: A backend factory for this controller's QPs: any :data:`~viability.mpc.backend.BackendFactory`
#: (typed on every :class:`~viability.mpc.qp.BatchQP`), or one that takes only a
#: :class:`~viability.mpc.build.CondensedQP` (a wrapper that reads its second-order fields).
SecondOrderFactory = Callable[[CondensedQP, Mapping[str, Any]], QPBackend]

#: A plan passes when no bound or row is violated by more than this times its scale,
#: ``1 + max |[I; G] z|`` (:meth:`~viability.mpc.qp.BatchQP.check`): relative, as a solver's
#: tolerance is. Safety does not rest on it (the applied input is clipped to its exact
#: interval); it keeps garbage and inaccurate plans out of the prediction and the hot start.
PLAN_TOL = 1e-9
#: The compiled step (:func:`viability.mpc.core.step_kernel`), set when a core is first loaded.
_step_kernel: Any = None


_NO_PREDICTION: tuple[NDArray[np.float64], ...] = (np.empty((0, 0)),) * 3


def _made() -> tuple[NDArray[np.float64], ...]:  # a pickled result carries its prediction
    return _NO_PREDICTION


@dataclass(frozen=True, eq=False)
class StepResult:
    """Outcome of one control step.

    Attributes:
        u: Applied accelerations [rad/s²], shape (n,), always within the limits.
        status: ``"solved"`` (every joint's plan passed), ``"fallback"`` (some joint used the
            braking law), ``"outside"`` (some joint started outside its set) or ``"braking"``
            (box/none mode after an infeasible QP).
        joint_status: Per joint: ``"screened"`` (unconstrained optimum, no solver call),
            ``"solved"``, or why it fell back: ``"infeasible"``, ``"iteration_limit"``,
            ``"failed"``, ``"error"`` (the backend raised), ``"invalid"`` (its answer was
            malformed: wrong type, dtype or shape, unknown status), ``"plan_check"`` (a plan
            the solver called solved broke a row, or was NaN, inf or huge), ``"outside"``,
            ``"guard"`` (the first input, after the clip, failed the last check against its
            exact admissible interval: a fault between the clip and the output), ``"braking"``.
        iterations: Largest solver iteration count of the step.
        joint_iterations: Solver iterations per joint, shape (n,).
        step_time_s: Wall time of the whole step [s].
        solver_time_s: The solver's own time, all joints [s].
        n_solved: Joints sent to the solver this step.
        fallback: Whether the braking law replaced the plan on some joint.
        joint_fallback: Per-joint fallback flags, shape (n,).
        infeasible: Whether a QP was reported infeasible.
        joint_infeasible: Per-joint infeasibility flags, shape (n,).
        outside: Whether some joint started outside its certified set.
        plan_violation: Largest violation of each joint's plan (scaled input units; ``<= 0``
            when feasible, ``inf`` for none or a non-finite or huge one), shape (n,).
        error: The message of an exception the backend raised, or what was malformed in its
            answer, else None.

    The predicted trajectory (:attr:`plan`, :attr:`predicted_q`, :attr:`predicted_qd`) is
    computed when first read, not in the step: a controller that only applies ``u`` does
    not pay for it.
    """

    u: NDArray[np.float64]
    status: str
    joint_status: tuple[str, ...]
    iterations: int
    joint_iterations: NDArray[np.int_]
    step_time_s: float
    solver_time_s: float
    n_solved: int
    fallback: bool
    joint_fallback: NDArray[np.bool_]
    infeasible: bool
    joint_infeasible: NDArray[np.bool_]
    outside: bool
    plan_violation: NDArray[np.float64]
    error: str | None = None
    _predict: Callable[[], tuple[NDArray[np.float64], ...]] = field(
        default=lambda: _NO_PREDICTION, repr=False)

    @cached_property
    def _prediction(self) -> tuple[NDArray[np.float64], ...]:
        return self._predict()

    def __getstate__(self) -> dict[str, Any]:
        """Pickle with the prediction made (it needs the controller, which stays behind)."""
        state = dict(self.__dict__)
        state["_prediction"] = self._prediction
        state["_predict"] = _made
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)

    @property
    def plan(self) -> NDArray[np.float64]:
        """Planned accelerations at steps ``0..N-1`` [rad/s²], shape (N, n).

        The applied ``u``, then the rest of the solver's plan; for a joint that fell back,
        ``u`` and then the braking law.
        """
        return self._prediction[0]

    @property
    def predicted_q(self) -> NDArray[np.float64]:
        """Predicted positions at steps ``1..N`` [rad], shape (N, n)."""
        return self._prediction[1]

    @property
    def predicted_qd(self) -> NDArray[np.float64]:
        """Predicted velocities at steps ``1..N`` [rad/s], shape (N, n)."""
        return self._prediction[2]


#: Rows of a compiled step's record (:mod:`viability.mpc.core`), counted from its end.
_ITERS, _FELL, _INFEAS, _APPLIED, _XQ, _XV = range(-len(RECORD_TAIL), 0)
#: The fields a compiled step's result reads from its record when first read.
_RECORDED: dict[str, Callable[[NDArray[np.float64]], NDArray[Any]]] = {
    "joint_iterations": lambda rec: rec[_ITERS].astype(np.int_),
    "joint_fallback": lambda rec: rec[_FELL] != 0.0,
    "joint_infeasible": lambda rec: rec[_INFEAS] != 0.0,
    "plan_violation": lambda rec: rec[1],
}


class _CompiledResult(StepResult):
    """A compiled step's :class:`StepResult`: the same fields, some read when first read.

    The step keeps one copy of the kernel's record (every joint's input, violation, interval,
    plan, iterations and flags in one array); ``joint_iterations``, ``joint_fallback``,
    ``joint_infeasible`` and ``plan_violation`` are made from it on first access (then kept),
    which spares a step that only applies ``u`` their arrays. Pickled or copied, it is a plain
    :class:`StepResult` with every field made.
    """

    def __getattr__(self, name: str) -> Any:  # only for a name not set: a recorded field
        make = _RECORDED.get(name)
        rec = self.__dict__.get("_rec")
        if make is None or rec is None:
            raise AttributeError(f"'StepResult' object has no attribute {name!r}")
        value = make(rec)
        self.__dict__[name] = value
        return value

    def __repr__(self) -> str:
        """As a :class:`StepResult`'s (every field made)."""
        return "StepResult" + super().__repr__()[len(type(self).__qualname__):]

    def __getstate__(self) -> dict[str, Any]:
        """Every field made (the record stays behind)."""
        for name in _RECORDED:
            getattr(self, name)
        state = super().__getstate__()
        state.pop("_rec", None)
        return state

    def __reduce_ex__(self, protocol: Any) -> tuple[Any, ...]:
        """Pickled and copied as a plain :class:`StepResult` with every field made."""
        return _plain_result, (self.__getstate__(),)


def _plain_result(state: dict[str, Any]) -> StepResult:
    """A :class:`StepResult` of ``state`` (a compiled step's, unpickled or copied)."""
    res = object.__new__(StepResult)
    res.__setstate__(state)
    return res


def stop_braking(limits: RobotLimits, qd: ArrayLike, period: float) -> NDArray[np.float64]:
    """Maximum deceleration to a stop, without reversing: ``clip(-q̇/T, q̈_min, q̈_max)``.

    Args:
        limits: Robot limits.
        qd: Velocities [rad/s], shape (n,).
        period: Sampling period [s].

    Returns:
        Accelerations [rad/s²], shape (n,).
    """
    out: NDArray[np.float64] = np.clip(
        -np.asarray(qd, dtype=float) / period, limits.a_min, limits.a_max)
    return out


class JointSpaceMPC:
    """The MPC of Eq. 34 for ``n`` decoupled joints, built once, solved on a QP backend.

    Args:
        limits: Robot limits (Eqs. 31–32 for the paper's UR10).
        config: Horizon, period, weight, position mode, backend and its settings.
        backend: A backend factory to use instead of ``config.solver`` (e.g. a wrapper that
            injects faults, for testing).

    Raises:
        SetError: A set is not viable at ``config.period`` (see
            :func:`~viability.mpc.build.joint_sets`).

    Examples:
        >>> import numpy as np
        >>> from viability.paper import ur10_limits
        >>> mpc = JointSpaceMPC(ur10_limits(), MPCConfig(position_mode="eq8"))
        >>> res = mpc.step(np.zeros(12), np.full((20, 6), 0.1))
        >>> res.status, res.u.shape, bool(res.u[0] > 0)
        ('solved', (6,), True)
    """

    def __init__(self, limits: RobotLimits, config: MPCConfig | None = None,
                 backend: SecondOrderFactory | None = None) -> None:
        if not isinstance(limits, RobotLimits):
            raise LimitsError(f"limits must be a RobotLimits, got {type(limits).__name__}")
        self.limits = limits
        self.config = cfg = config if config is not None else MPCConfig()
        t0 = time.perf_counter()
        self.sets: tuple[ConvexPolygon | None, ...] = joint_sets(limits, cfg)
        self.qp: CondensedQP = build_qp(limits, cfg, self.sets)
        polys = [s for s in self.sets if s is not None]
        self.bounds = StepBounds(polys, limits, cfg.period, tol=cfg.tol) if cfg.viable else None
        settings: dict[str, Any] = dict(cfg.solver_settings or {})
        if cfg.max_iter is not None:
            settings["max_iter"] = cfg.max_iter
        inner: QPBackend = (backend or load_backend(cfg.solver))(self.qp, settings)
        self.backend: QPBackend = Screened(inner, self.qp) if cfg.screen else inner
        self._screened = cfg.screen
        self._all = np.arange(limits.n)
        self.braking = False
        #: Steps the compiled core handed to the Python path (a far reference, a solver failure).
        self.python_steps = 0
        self._core_backend = self.backend  # the compiled core runs while this is the backend
        self._core: Any = self._load_core(backend is not None, settings)
        self._all_solved = ("solved",) * limits.n
        if self._core is not None:  # the whole step once more, then a fresh start
            x = np.concatenate([0.5 * (limits.q_min + limits.q_max), np.zeros(limits.n)])
            ref = np.ascontiguousarray(np.broadcast_to(limits.q_max, (cfg.horizon, limits.n)))
            for _ in range(3):
                self.step(x, ref)
            self.reset()
            self.python_steps = 0  # the warm-up's do not count
        self.setup_time_s = time.perf_counter() - t0

    def _load_core(self, custom: bool, settings: Mapping[str, Any]) -> Any:
        """The compiled core (:mod:`viability.mpc.core`) where it runs, else None.

        The core does not cover another solver, a custom backend, ``screen`` or ``shift``;
        :func:`viability._compiled.load_core` decides the rest (``core``, ``VIABILITY_CORE``,
        one warning naming why where it cannot run, or a :class:`SolverError` where the core
        is required).
        """
        from viability._compiled import load_core
        from viability.mpc import daqp_c

        cfg = self.config
        uncovered = ("a custom backend" if custom else
                     f"solver={cfg.solver!r}" if cfg.solver != "daqp" else
                     "screen=True" if cfg.screen else
                     "solver_settings shift=True" if settings.get("shift") else "")

        def build() -> Any:
            global _step_kernel
            from viability.mpc.core import CompiledCore, step_kernel

            core = CompiledCore(self.qp, self.limits, self.bounds, cfg.period, PLAN_TOL,
                                settings)
            _step_kernel = step_kernel
            return core

        return load_core("JointSpaceMPC", cfg.core, uncovered, daqp_c.why_not, build)

    @property
    def core(self) -> str:
        """Which implementation runs :meth:`step`: ``"compiled"`` or ``"python"``."""
        return "compiled" if self._core is not None and self.backend is self._core_backend \
            else "python"

    @property
    def n(self) -> int:
        """Number of joints."""
        return self.limits.n

    @property
    def viable(self) -> bool:
        """Whether the position mode holds every joint in a certified set."""
        return self.config.viable

    def reset(self) -> None:
        """Forget the hot starts and the braking latch (start a new run)."""
        self.braking = False
        self.backend.reset()
        if self._core is not None:
            self._core.reset()

    def step(self, x0: ArrayLike, q_ref: ArrayLike) -> StepResult:
        """One control step from state ``x0`` towards the reference ``q_ref``.

        Args:
            x0: ``(q_1..q_n, q̇_1..q̇_n)`` [rad, rad/s], shape (2 n,).
            q_ref: Desired positions at steps ``k+1..k+N`` [rad], shape (N, n).

        Returns:
            The :class:`StepResult`; failures are statuses, never exceptions.

        Raises:
            LimitsError: When ``x0`` or ``q_ref`` has the wrong shape or is not finite.
        """
        t0 = time.perf_counter()
        if self._core is not None and self.backend is self._core_backend:
            res = self._compiled_step(t0, x0, q_ref)
            if res is not None:
                return res
            self.python_steps += 1
            # A far reference or a failed solve: the Python path, whose DAQP adapter retries
            # such QPs with a scaled cost and certifies the answer (viability.mpc.rescale),
            # takes this step from the start.
        x, ref = self._check(x0, q_ref)
        first = first_bounds(self.bounds, self.limits, x)
        vec = self.qp.vectors(x, ref, first)                          # 1. build
        sol, error = self._solve(first, vec)                          # 2. solve
        u, joint_status, viol = self._check_plans(sol, first, vec)    # 3. check
        return self._finish(t0, x, u, joint_status, viol, sol, error, first)  # 4. fall back

    def _compiled_step(self, t0: float, x0: ArrayLike, q_ref: ArrayLike) -> StepResult | None:
        """:meth:`step` on the compiled core: one call, then the same :class:`StepResult`.

        The kernel writes the step's whole record into one array (:mod:`viability.mpc.core`);
        the result holds one copy of it, and its per-joint arrays are read from that copy when
        first read (:class:`_CompiledResult`). None where the step goes to the Python path (a
        far reference or a failed solve on some joint: ``meta[8]``), the braking latch left as
        it was.
        """
        core = self._core
        n = core.n
        x, ref = kernel_inputs(x0, q_ref, core.x_shape, core.ref_shape)
        meta = core.meta
        meta[1] = self.braking
        _step_kernel(x, ref, core.table)
        if meta[3]:
            self._check(x, ref)  # not finite: raises, naming what
        if meta[8]:
            return None
        ns, latch, py_brake, _, n_out, n_fb, max_it, n_inf, _ = meta.tolist()
        self.braking = bool(latch)
        rec = core.out.copy()
        u = rec[0]
        if py_brake:  # a joint outside its set: the least-violation braking input (Python)
            outside = ~(rec[2] <= rec[3])
            u[outside] = self.braking_law(x)[outside]
            rec[_APPLIED] = u
        res = object.__new__(_CompiledResult)  # the fields, without the frozen __init__ (4 µs)
        fields = {
            "u": u, "status": ("braking" if self.braking else "outside" if n_out
                               else "fallback" if n_fb else "solved"),
            "joint_status": tuple([CORE_STATUSES[c] for c in core.codes[0].tolist()])
            if n_fb else self._all_solved,
            "iterations": max_it, "step_time_s": 0.0, "solver_time_s": ns * 1e-9,
            "n_solved": n - n_out, "fallback": n_fb > 0, "infeasible": n_inf > 0,
            "outside": n_out > 0, "_rec": rec, "_predict": partial(self._recorded_prediction, rec)}
        object.__setattr__(res, "__dict__", fields)
        fields["step_time_s"] = time.perf_counter() - t0
        return res

    def _recorded_prediction(self, rec: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
        """``(plan, q, q̇)`` of a compiled step from its record (:meth:`_compiled_step`)."""
        N = self.config.horizon
        fb = rec[_FELL] != 0.0
        return self._prediction(np.concatenate([rec[_XQ], rec[_XV]]), rec[4:4 + N].T,
                                rec[_APPLIED], fb if fb.any() else None)

    def _check(self, x0: ArrayLike, q_ref: ArrayLike) -> tuple[NDArray[np.float64], ...]:
        n = self.n
        return check_step_inputs(x0, q_ref, (2 * n,), (self.config.horizon, n))

    def _solve(self, first: tuple[NDArray[np.float64], NDArray[np.float64]],
               vec: QPVectors) -> tuple[BatchSolution, str | None]:
        """Every joint whose first input has an admissible interval goes to the backend.

        Whatever the backend does, the answer is a :class:`BatchSolution` of the documented
        form (:func:`~viability.mpc.backend.checked_solution`): an exception makes its joints
        ``"error"``, a malformed answer ``"invalid"``, and either resets their hot starts.
        """
        n, N = self.n, self.config.horizon
        inside = first[0] <= first[1]
        every = bool(inside.all())
        joints = self._all if every else inside.nonzero()[0]
        sol: BatchSolution | None = None
        error = None
        if joints.size:
            try:
                raw = self.backend.solve(joints, vec)
            except Exception as e:
                error = f"{type(e).__name__}: {e}"
                self._forget(joints)
            else:
                sol, error = checked_solution(raw, joints.size, N)
                if error is not None:
                    self._forget(joints)
        if every and sol is not None:  # the usual case: nothing to scatter
            return sol, error
        z = np.full((n, N), np.nan)
        status = ["outside"] * n
        iters = np.zeros(n, dtype=int)
        screened = np.zeros(n, dtype=bool)
        t_solve = 0.0
        if sol is not None:
            z[joints], iters[joints], t_solve = sol.z, sol.iterations, sol.solve_time_s
            for i, st in zip(joints.tolist(), sol.status, strict=True):
                status[i] = st
            if sol.screened is not None:
                screened[joints] = sol.screened
        elif error is not None:
            for i in joints.tolist():
                status[i] = "error"
        return BatchSolution(z=z, status=tuple(status), iterations=iters,
                             solve_time_s=t_solve, screened=screened), error

    def _forget(self, joints: NDArray[np.intp]) -> None:
        """Reset the hot starts of ``joints`` after a failed call (a raising reset is ignored)."""
        try:
            self.backend.reset(joints)
        except Exception:  # the fallback is already chosen; a broken reset changes nothing
            pass

    def _check_plans(self, sol: BatchSolution,
                     first: tuple[NDArray[np.float64], NDArray[np.float64]],
                     vec: QPVectors) -> tuple[NDArray[np.float64], list[str], NDArray[np.float64]]:
        """The first inputs of the plans that pass, and each joint's verdict.

        A plan passes when its violation is at most ``PLAN_TOL`` times its scale
        (:meth:`~viability.mpc.qp.BatchQP.check`). Only the controller's own
        :class:`~viability.mpc.backend.Screened` is trusted with a violation it measured.
        """
        known = sol.violation if self._screened else None
        if known is not None and not np.isnan(known).any():
            viol = known
        else:
            viol = self.qp.violation(sol.z, vec)
            if known is not None:
                viol = np.where(np.isnan(known), viol, known)
        ok = viol <= PLAN_TOL  # the usual case; the relative test only where this fails
        every = bool(ok.all())
        if not every:
            rest = np.flatnonzero(~ok)
            _, scale = self.qp.check(sol.z[rest], vec, rest)
            ok[rest] = viol[rest] <= PLAN_TOL * scale
        status = list(sol.status)
        passed = ok.tolist()
        screened = sol.screened.tolist() if sol.screened is not None else None
        for i, st in enumerate(status):
            if st == "solved":
                status[i] = "plan_check" if not passed[i] else \
                    "screened" if screened is not None and screened[i] else "solved"
        # a plan that failed is not multiplied out (1e308 would overflow)
        u0 = sol.z[:, 0] * self.qp.a_scale if every else \
            np.where(ok, sol.z[:, 0], 0.0) * self.qp.a_scale
        lo, hi = first
        return np.minimum(np.maximum(u0, lo), np.maximum(lo, hi)), status, viol

    def _finish(self, t0: float, x: NDArray[np.float64], u: NDArray[np.float64],
                joint_status: list[str], viol: NDArray[np.float64], sol: BatchSolution,
                error: str | None,
                first: tuple[NDArray[np.float64], NDArray[np.float64]]) -> StepResult:
        """Fall back where needed and report (the prediction is made when first read).

        The last guard: a first input that is not inside its exact admissible interval
        ``first`` (NaN included) is never applied, whatever happened after the clip; its
        joint falls back (``"guard"``).
        """
        n = self.n
        lo, hi = first
        with np.errstate(invalid="ignore"):
            held = (u >= lo) & (u <= hi)
        if not held.all():
            joint_status = ["guard" if (s == "solved" or s == "screened") and not h else s
                            for s, h in zip(joint_status, held.tolist(), strict=True)]
        infeasible = np.array([s == "infeasible" for s in joint_status])
        any_infeasible = "infeasible" in joint_status
        if any_infeasible and not self.viable:
            self.braking = True
        if self.braking:
            fb = np.ones(n, bool)
            joint_status = ["braking"] * n
        else:
            fb = np.array([s != "solved" and s != "screened" for s in joint_status])
        any_fb = bool(fb.any())
        if any_fb:
            u = np.where(fb, self.braking_law(x), u)
        outside = "outside" in joint_status
        status = ("braking" if self.braking else "outside" if outside
                  else "fallback" if any_fb else "solved")
        screened = sol.screened.sum() if sol.screened is not None else 0
        return StepResult(
            u=u, status=status, joint_status=tuple(joint_status),
            iterations=int(sol.iterations.max(initial=0)), joint_iterations=sol.iterations,
            step_time_s=time.perf_counter() - t0, solver_time_s=sol.solve_time_s,
            n_solved=n - sol.status.count("outside") - int(screened),
            fallback=any_fb, joint_fallback=fb, infeasible=any_infeasible,
            joint_infeasible=infeasible, outside=outside, plan_violation=viol, error=error,
            _predict=partial(self._prediction, x.copy(), sol.z.copy(), u.copy(),
                             fb.copy() if any_fb else None))

    def _prediction(self, x: NDArray[np.float64], z: NDArray[np.float64],
                    u0: NDArray[np.float64], fb: NDArray[np.bool_] | None
                    ) -> tuple[NDArray[np.float64], ...]:
        """``(plan, q, q̇)`` of a step (:class:`StepResult`), each (N, n)."""
        plan = np.where(np.abs(z) <= 1e150, z, 0.0).T * self.qp.a_scale  # NaN, inf, 1e308: 0
        plan[0] = u0  # what was applied (the plan's first input, clipped to its interval)
        q_pred, qd_pred = self.qp.predict(x, plan.T)
        if fb is not None:
            self._rollout(x, u0, fb, plan, q_pred, qd_pred)
        return plan, q_pred, qd_pred

    def braking_law(self, x: ArrayLike) -> NDArray[np.float64]:
        """The fallback input [rad/s²], shape (n,), for the stacked state ``x`` (2 n,).

        Viable modes: the certified braking law of each joint's set (admissible wherever an
        admissible input exists, least violation elsewhere). ``none``/``box``: maximum
        deceleration to a stop.
        """
        xs = np.asarray(x, dtype=float)
        if self.bounds is None:
            return stop_braking(self.limits, xs[self.n:], self.config.period)
        return self.bounds.braking(xs)

    def _rollout(self, x: NDArray[np.float64], u0: NDArray[np.float64],
                 mask: NDArray[np.bool_], plan: NDArray[np.float64],
                 q_pred: NDArray[np.float64], qd_pred: NDArray[np.float64]) -> None:
        """Overwrite the plan and prediction of the joints in ``mask`` (``u0``, then brake)."""
        n, T = self.n, self.config.period
        q, qd = x[:n].copy(), x[n:].copy()
        u = u0
        for j in range(self.config.horizon):
            plan[j, mask] = u[mask]
            q, qd = q + T * qd + 0.5 * T * T * u, qd + T * u
            q_pred[j, mask], qd_pred[j, mask] = q[mask], qd[mask]
            u = self.braking_law(np.concatenate([q, qd]))
