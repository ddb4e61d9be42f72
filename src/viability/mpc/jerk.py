r"""Jerk-input MPC (the paper's Eq. 34 with a triple integrator) on the QP backend protocol.

Each joint is a triple integrator sampled at ``T`` with the jerk held over a period; joints
are decoupled, so each has its own condensed QP in the scaled jerks ``z = j / j_s``
(``j_s = max(|j_min|, j_max)``) over the horizon ``N``:

.. math::

    \ddot q_k = \ddot q_0 + G_a j,\quad \dot q_k = \dot q_0 + t_k \ddot q_0 + G_v j,\quad
    q_k = q_0 + t_k \dot q_0 + \tfrac{t_k^2}{2} \ddot q_0 + G_q j,

with ``G_a[k-1, i] = T``, ``G_v[k-1, i] = T² (k - i - ½)``,
``G_q[k-1, i] = T³ (\tfrac16 + \tfrac n2 + \tfrac{n^2}{2})``, ``n = k - i - 1`` (``i < k``).
The cost is ``‖q_des - q‖² + λ ‖j / j_s‖²`` [rad²] (divided by the largest diagonal
entry of ``j_s² G_qᵀG_q + λ I``, so that the Hessian's largest entry is 1; ``λ = 1e-10`` by
default, a regularisation far below any position error that matters, since
``|j / j_s| ≤ 1``). Rows, each scaled to unit norm: acceleration and velocity limits at
every predicted state; then by ``mode``:

* ``"polytope"``: the joint's certified polytope
  (:func:`~viability.jerk.sampled_polytope`) on every predicted state, or on the last
  one only (``terminal_only``, with the position box on every state). Bounds are the runtime
  column of the allowance (rows ``b + 1.5h``, limits ``⊖ ε/2``) and the first jerk is bounded by
  its exact admissible interval, so the braking law's rollout is a feasible point from every
  state of the certified set: the QP is never infeasible there, and a first jerk within its
  interval keeps the joint in the set for ever;
* ``"box"``: position, velocity and acceleration boxes only (the naive baseline), the first
  jerk bounded by the jerk limits only. An infeasible QP latches a stop (the paper's
  behaviour): from then on the jerk that brings ``(q̇, q̈)`` to rest, ignoring position.

:class:`JerkQP` is a :class:`~viability.mpc.qp.BatchQP`, as the second-order
:class:`~viability.mpc.build.CondensedQP` is: the same vectors, plan check and row stacking
(:func:`~viability.mpc.qp.stack_rows`), so the shipped backends solve it unchanged.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability._validate import check_int
from viability.certify.tolerance import REL_TOL, RUN_LAND, RUN_LIMIT, check_period
from viability.errors import LimitsError, SetError
from viability.jerk import (
    JerkPolytope,
    JerkStepBounds,
    braking_jerk,
    jerk_tolerance,
    sampled_polytope,
)
from viability.limits import JerkLimits
from viability.mpc.backend import BatchSolution, QPBackend, checked_solution, load_backend
from viability.mpc.config import (
    CORE_STATUSES,
    CORES,
    check_step_inputs,
    kernel_inputs,
)
from viability.mpc.qp import FREE, BatchQP, QPVectors, Row, stack_rows

__all__ = ["JERK_MODES", "JerkMPC", "JerkMPCConfig", "JerkQP", "JerkStep", "build_jerk_qp",
           "jerk_maps"]

#: Iteration cap of each joint's solve: twice the worst case measured on the Panda demo
#: (210 iterations, step into the limits at 1 kHz; median 1, p99 16). The acceleration MPC's
#: cap of 100 is too low here: the jerk QPs of a joint braking along its polytope need more.
ITER_LIMIT = 420

Array = NDArray[np.float64]

#: Position modes of the jerk MPC.
JERK_MODES: tuple[str, ...] = ("polytope", "box")
#: A plan passes when no bound or row is violated by more than this times its scale
#: (:meth:`~viability.mpc.qp.BatchQP.check`: ``1 + max |[I; G] z|``, scaled jerk units). The
#: jerk QPs are worse conditioned than the acceleration ones (cond H ≈ 1e7 at T = 10 ms,
#: N = 15), and DAQP's answers meet their rows only to ~2e-9 there, whatever its primal_tol:
#: 1e-9 rejected every plan of a terminal-only run. The first jerk is clipped to its exact
#: interval anyway; this check is for garbage, and 1e-7 of the jerk limit still catches it.
PLAN_TOL = 1e-7


@dataclass(frozen=True)
class JerkMPCConfig:
    """Settings of :class:`JerkMPC`.

    Attributes:
        horizon: ``N`` [steps], ``>= 1``.
        period: ``T`` [s].
        lam: Weight ``λ`` [rad²] of the scaled jerk ``j / j_s`` in the cost.
        mode: ``"polytope"`` (certified) or ``"box"`` (baseline).
        terminal_only: Polytope on the last predicted state only (position box on all).
        sides: ``sides`` of :func:`~viability.jerk.sampled_polytope`.
        rings: ``rings`` of it.
        tol: Relative tolerance of the round-off allowance.
        solver: Backend module name (``"daqp"``, ``"osqp"``).
        solver_settings: Settings handed to the backend.
        polytopes: Per-joint polytopes to use instead of building them.
        core: ``"auto"`` (default: the compiled step, :mod:`viability.mpc.jerk_core`, where it
            runs: DAQP without ``shift``, numba and the checked daqp installed,
            ``VIABILITY_CORE`` not ``python``), ``"python"`` or ``"compiled"`` (required: a
            :class:`~viability.errors.SolverError` naming why where it cannot run). Both give
            the same jerks and statuses (in ``box`` mode a failed solve stands as DAQP
            reported it, where the Python path first tries a scaled solve).
    """

    horizon: int = 20
    period: float = 0.001
    lam: float = 1e-10
    mode: str = "polytope"
    terminal_only: bool = True
    sides: int = 3
    rings: int = 1
    tol: float = REL_TOL
    solver: str = "daqp"
    solver_settings: Mapping[str, Any] | None = None
    polytopes: Sequence[JerkPolytope] | None = None
    core: str = "auto"

    def __post_init__(self) -> None:
        check_int("horizon", self.horizon, 1, 1000)
        check_period(self.period)
        if not (isinstance(self.lam, (int, float)) and self.lam >= 0):
            raise SetError(f"lam must be a number >= 0, got {self.lam!r}")
        if self.mode not in JERK_MODES:
            raise SetError(f"mode must be one of {', '.join(JERK_MODES)}, got {self.mode!r}")
        if self.core not in CORES:
            raise SetError(f"core must be one of {', '.join(CORES)}, got {self.core!r}")


def jerk_maps(period: float, horizon: int) -> tuple[Array, Array, Array, Array]:
    """``(G_q, G_v, G_a, t)`` of the module docstring: shapes (N, N) ×3, (N,).

    Examples:
        >>> Gq, Gv, Ga, t = jerk_maps(1.0, 2)
        >>> Gq.tolist(), Gv.tolist(), Ga.tolist()
        ([[0.16666666666666666, 0.0], [1.1666666666666665, 0.16666666666666666]], \
[[0.5, 0.0], [1.5, 0.5]], [[1.0, 0.0], [1.0, 1.0]])
    """
    T, N = float(period), int(horizon)
    k = np.arange(1, N + 1)[:, None]
    i = np.arange(N)[None, :]
    n = k - i - 1
    on = i < k
    Gq = np.where(on, T**3 * (1.0 / 6.0 + n / 2.0 + n * n / 2.0), 0.0)
    Gv = np.where(on, T * T * (k - i - 0.5), 0.0)
    Ga = np.where(on, T, 0.0)
    return Gq, Gv, Ga, T * np.arange(1, N + 1, dtype=float)


@dataclass(frozen=True, eq=False)
class JerkQP(BatchQP):
    """The condensed QPs of ``n`` jerk-limited joints (module docstring).

    The arrays of :class:`~viability.mpc.qp.BatchQP` (``H``, ``F``, ``G``, ``cl``, ``cu``,
    ``rows``, ``z_lo``, ``z_hi``, ``shift``; ``f = F[i] @ e`` with
    ``e = q_0 + t q̇_0 + t² q̈_0/2 - q_des``), and the state's coefficients: rows of joint ``i``
    read ``rl ≤ G[i] z ≤ ru``, ``ru = cu[i] - C[i] @ x0_i`` (likewise ``rl``) with
    ``x0_i = (q_0, q̇_0, q̈_0)``.

    Attributes:
        C: Row coefficients of the state, shape (n, m, 3).
        j_scale: ``j_s`` per joint [rad/s³], shape (n,).
        Gq: Position map (N, N). Gv: velocity map. Ga: acceleration map.
        t: Prediction times (N,) [s].
    """

    C: Array
    j_scale: Array
    Gq: Array
    Gv: Array
    Ga: Array
    t: Array

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("C", "j_scale", "Gq", "Gv", "Ga", "t"):
            getattr(self, name).setflags(write=False)

    @property
    def input_scale(self) -> Array:
        """``j_s`` per joint [rad/s³]."""
        return self.j_scale

    def error(self, x0: Array, q_ref: Array) -> Array:
        """``q_0 + t q̇_0 + t² q̈_0/2 - q_des`` per joint, shape (n, N); ``x0`` (n, 3)."""
        return np.asarray(x0[:, 0:1] + self.t[None, :] * x0[:, 1:2] + 0.5 * self.t[None, :] ** 2
                          * x0[:, 2:3] - q_ref.T, dtype=float)

    def offsets(self, x0: Array) -> Array:
        """``C[i] @ x0_i`` per joint and row, shape (n, m); ``x0`` (n, 3).

        Summed in component order (``q``, then ``q̇``, then ``q̈``), as the compiled step
        (:mod:`viability.mpc.jerk_core`) sums it.
        """
        C = self.C
        off: Array = C[:, :, 0] * x0[:, 0:1]
        off += C[:, :, 1] * x0[:, 1:2]
        off += C[:, :, 2] * x0[:, 2:3]
        return off

    def predict(self, x0: Array, j: Array) -> Array:
        """Predicted states at steps ``1..N`` from jerks ``j`` (n, N): shape (N, n, 3)."""
        t = self.t[:, None]
        q = x0[None, :, 0] + t * x0[None, :, 1] + 0.5 * t * t * x0[None, :, 2] + self.Gq @ j.T
        v = x0[None, :, 1] + t * x0[None, :, 2] + self.Gv @ j.T
        a = x0[None, :, 2] + self.Ga @ j.T
        return np.stack([q, v, a], axis=2)


def _joint_rows(lim: JerkLimits, cfg: JerkMPCConfig, P: JerkPolytope | None,
                maps: tuple[Array, Array, Array, Array]) -> list[Row]:
    """Rows of one joint, in ``j`` (not yet scaled): ``lo - c·x0 ≤ g j ≤ up - c·x0``.

    Per stage the acceleration, velocity (and position) limits, then the polytope's rows; the
    order and the arithmetic are the jerk model's own (the second-order rows, in
    :mod:`viability.mpc.build`, have other kinds in another order).
    """
    Gq, Gv, Ga, t = maps
    N = cfg.horizon
    eps = jerk_tolerance(lim, cfg.period, cfg.tol) if P is not None else None
    kq, kv, ka = ((RUN_LIMIT * eps.q, RUN_LIMIT * eps.v, RUN_LIMIT * eps.a)
                  if eps is not None else (0.0, 0.0, 0.0))
    rows: list[Row] = []
    for k in range(N):
        tk = float(t[k])
        cq, cv, ca = (np.array([1.0, tk, 0.5 * tk * tk]), np.array([0.0, 1.0, tk]),
                      np.array([0.0, 0.0, 1.0]))
        rows.append(Row(Ga[k], lim.a_min + ka, lim.a_max - ka, ca, (0, k, 0)))
        rows.append(Row(Gv[k], lim.v_min + kv, lim.v_max - kv, cv, (1, k, 0)))
        if P is None or cfg.terminal_only:
            rows.append(Row(Gq[k], lim.q_min + kq, lim.q_max - kq, cq, (2, k, 0)))
    if P is not None and eps is not None:
        beta = P.b + RUN_LAND * eps.rows(P.A)
        stages = [N - 1] if cfg.terminal_only else range(N)
        for k in stages:
            tk = float(t[k])
            for r in range(len(P.b)):
                Aq, Av, Aa = (float(c) for c in P.A[r])
                g = Aq * Gq[k] + Av * Gv[k] + Aa * Ga[k]
                c = np.array([Aq, Aq * tk + Av, 0.5 * Aq * tk * tk + Av * tk + Aa])
                rows.append(Row(g, -FREE, float(beta[r]), c, (3, k, r)))
    return rows


def build_jerk_qp(limits: Sequence[JerkLimits], cfg: JerkMPCConfig,
                  polytopes: Sequence[JerkPolytope | None]) -> JerkQP:
    """The condensed QPs (module docstring), built once (no solver here)."""
    N = cfg.horizon
    maps = jerk_maps(cfg.period, N)
    Gq = maps[0]
    per = [_joint_rows(li, cfg, P, maps) for li, P in zip(limits, polytopes, strict=True)]
    js = np.array([max(-li.j_min, li.j_max) for li in limits])
    blk = stack_rows(per, js, N, 3)
    base = Gq.T @ Gq
    # Each joint's cost divided by its Hessian's largest diagonal entry (no minimiser moves),
    # the weight included: DAQP's pivot tests are absolute.
    Hs = [s * s * base + cfg.lam * np.eye(N) for s in js]
    d = [float(np.max(np.diag(Hi))) for Hi in Hs]
    H = np.stack([Hi / di for Hi, di in zip(Hs, d, strict=True)])
    F = np.stack([s * Gq.T / di for s, di in zip(js, d, strict=True)])
    return JerkQP(H=H, F=F, G=blk.G, cl=blk.cl, cu=blk.cu, C=blk.C, rows=blk.rows, j_scale=js,
                  z_lo=np.array([li.j_min for li in limits]) / js,
                  z_hi=np.array([li.j_max for li in limits]) / js,
                  Gq=Gq, Gv=maps[1], Ga=maps[2], t=maps[3], shift=blk.shift)


@dataclass(frozen=True, eq=False)
class JerkStep:
    """Outcome of one control step.

    Attributes:
        j: Applied jerks [rad/s³], shape (n,), within the jerk limits.
        status: ``"solved"``, ``"fallback"`` (some joint used the braking law), ``"outside"``
            (some joint started outside its certified set) or ``"braking"`` (box mode after
            an infeasible QP).
        joint_status: Per joint (``"solved"``, a backend status, ``"plan_check"``,
            ``"outside"``, ``"braking"``).
        infeasible: Whether some QP was reported infeasible.
        step_time_s: Wall time of the step [s].
        solver_time_s: The solver's own time [s].
        iterations: Largest solver iteration count.
        predicted: Predicted states (N, n, 3).
    """

    j: Array
    status: str
    joint_status: tuple[str, ...]
    infeasible: bool
    step_time_s: float
    solver_time_s: float
    iterations: int
    predicted: Array


class JerkMPC:
    """Jerk-input MPC for ``n`` decoupled joints (module docstring).

    Args:
        limits: One :class:`~viability.limits.JerkLimits` per joint.
        config: The settings.

    Raises:
        SetError: A polytope cannot be certified for these limits and period.

    Where it runs (``config.core``), :meth:`step` is one compiled call
    (:mod:`viability.mpc.jerk_core`: the same jerks and statuses as the Python path); a step
    with a far reference or a failed solve is taken on the Python path (counted in
    ``python_steps``). The constructor ends with :meth:`warm_up` (one step at rest, its working
    sets then forgotten), so that the first real step costs what the others do.
    ``setup_time_s`` holds the construction's parts [s].

    Examples:
        >>> import numpy as np
        >>> lim = [JerkLimits.symmetric(q=1.0, v=1.0, a=5.0, j=500.0)]
        >>> mpc = JerkMPC(lim, JerkMPCConfig(period=0.01, horizon=10, sides=2))
        >>> res = mpc.step(np.zeros((1, 3)), np.full((10, 1), 0.1))
        >>> res.status, bool(res.j[0] > 0)
        ('solved', True)
    """

    def __init__(self, limits: Sequence[JerkLimits], config: JerkMPCConfig | None = None
                 ) -> None:
        self.limits = tuple(limits)
        if not self.limits or not all(isinstance(li, JerkLimits) for li in self.limits):
            raise LimitsError("limits must be a non-empty sequence of JerkLimits")
        self.config = cfg = config if config is not None else JerkMPCConfig()
        t0 = time.perf_counter()
        if cfg.mode == "polytope":
            polys: list[JerkPolytope] = (list(cfg.polytopes) if cfg.polytopes is not None else
                                         [sampled_polytope(li, cfg.sides, cfg.rings, cfg.period,
                                                           tol=cfg.tol) for li in self.limits])
            if len(polys) != len(self.limits):
                raise SetError(f"polytopes must hold one polytope per joint ({len(self.limits)}),"
                               f" got {len(polys)}")
            for i, (P, li) in enumerate(zip(polys, self.limits, strict=True)):
                if not np.array_equal(P.limits.as_array(), li.as_array()):  # braking reads them
                    raise SetError(f"polytopes[{i}] was built for other limits ({P.limits}) "
                                   f"than joint {i}'s ({li})")
                if P.period is not None and P.period != cfg.period:
                    raise SetError(f"polytopes[{i}] was built for period {P.period} s, the MPC "
                                   f"runs at period={cfg.period} s")
            self.polytopes: tuple[JerkPolytope | None, ...] = tuple(polys)
            self.bounds: JerkStepBounds | None = JerkStepBounds(polys, cfg.period, cfg.tol)
        else:
            self.polytopes = (None,) * len(self.limits)
            self.bounds = None
        t1 = time.perf_counter()
        self.qp = build_jerk_qp(self.limits, cfg, self.polytopes)
        settings = dict(cfg.solver_settings or {})
        settings.setdefault("max_iter", ITER_LIMIT)
        self.backend: QPBackend = load_backend(cfg.solver)(self.qp, settings)
        t2 = time.perf_counter()
        self.braking = False
        self._jlo = np.array([li.j_min for li in self.limits])
        self._jhi = np.array([li.j_max for li in self.limits])
        self._all_solved = ("solved",) * len(self.limits)
        #: Steps the compiled core handed to the Python path (a far reference, a solver failure).
        self.python_steps = 0
        self._core_backend = self.backend  # the compiled step runs while this is the backend
        self._core: Any = self._load_core(settings)
        t3 = time.perf_counter()
        self.setup_time_s = {"sets": t1 - t0, "qp_and_backend": t2 - t1, "core": t3 - t2,
                             "warm_up": self.warm_up()}
        self.python_steps = 0  # the warm-up's do not count

    def _load_core(self, settings: Mapping[str, Any]) -> Any:
        """The compiled step (:mod:`viability.mpc.jerk_core`) where it runs, else None.

        It covers DAQP without ``shift``; :func:`viability._compiled.load_core` decides the
        rest (``core``, ``VIABILITY_CORE``, one warning naming why where it cannot run).
        """
        from viability._compiled import load_core
        from viability.mpc import daqp_c

        cfg = self.config
        uncovered = (f"solver={cfg.solver!r}" if cfg.solver != "daqp" else
                     "solver_settings shift=True" if settings.get("shift") else "")

        def build() -> Any:
            from viability.mpc.jerk_core import JerkCompiledCore

            return JerkCompiledCore(self.qp, self.limits, self.bounds, cfg.period, PLAN_TOL,
                                    settings)

        return load_core("JerkMPC", cfg.core, uncovered, daqp_c.why_not, build)

    @property
    def core(self) -> str:
        """Which implementation runs :meth:`step`: ``"compiled"`` or ``"python"``."""
        return "compiled" if self._core is not None and self.backend is self._core_backend \
            else "python"

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.limits)

    def reset(self) -> None:
        """Forget hot starts and the braking latch."""
        self.braking = False
        self._forget()

    def _forget(self) -> None:
        """Forget the solvers' hot starts (both paths')."""
        self.backend.reset()
        if self._core is not None:
            self._core.reset()

    def warm_up(self, x0: ArrayLike | None = None, q_ref: ArrayLike | None = None) -> float:
        """One step's work without its effects, so that the first real step is not slower.

        The first call of every code path pays for what later calls find ready: the compiled
        step (:mod:`viability.mpc.jerk_core`, loaded from numba's cache or compiled), the
        solver's and numpy's first-call costs. The constructor calls this once without
        arguments; call it again with the state and reference of the first step to come to
        start that step hot.

        Args:
            x0: The state the controller will start from, (n, 3). Without it: every joint at
                rest at the middle of its position range, the reference there (a step whose
                plan is at rest), and afterwards the solver's working sets are forgotten
                (:meth:`reset`'s hot-start part), so that the first real step starts from the
                same empty working set as without a warm-up; only the first-call costs are
                gone.
            q_ref: The first step's reference (N, n) [rad] (with ``x0``; default: hold
                ``x0``'s positions). With ``x0``, the working sets this solve leaves are
                kept: the first real step from ``x0`` towards ``q_ref`` then starts from the
                working set it would end with (a few iterations instead of hundreds after a
                reference jump; its jerk equal to the cold one's to the solver's tolerance).

        Returns:
            The time it took [s]. The braking latch (box mode) is left as it was.

        Raises:
            LimitsError: ``x0`` or ``q_ref`` of the wrong shape or not finite.
        """
        t0 = time.perf_counter()
        N, n = self.config.horizon, self.n
        if x0 is None:
            x = np.zeros((n, 3))
            x[:, 0] = [0.5 * (li.q_min + li.q_max) for li in self.limits]
        else:
            x = np.asarray(x0, dtype=float)
        ref = (np.broadcast_to(x[:, 0] if x.shape == (n, 3) else np.zeros(n), (N, n))
               if q_ref is None else q_ref)
        latch = self.braking
        self.step(x, ref)
        self.braking = latch
        if x0 is None:
            self._forget()
        return time.perf_counter() - t0

    def _first(self, x: Array) -> tuple[Array, Array]:
        if self.bounds is None:
            return self._jlo.copy(), self._jhi.copy()
        return self.bounds.interval(x)

    def braking_law(self, x: ArrayLike) -> Array:
        """The fallback jerk per joint [rad/s³] for states ``x`` (n, 3)."""
        xs = np.asarray(x, dtype=float)
        if self.bounds is None:
            return braking_jerk(self.limits, xs, self.config.period, self._jlo, self._jhi)
        return self.bounds.braking(xs)

    def step(self, x0: ArrayLike, q_ref: ArrayLike) -> JerkStep:
        """One control step from states ``x0`` (n, 3) towards ``q_ref`` (N, n) [rad].

        Raises:
            LimitsError: Wrong shapes or non-finite values.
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
        first = self._first(x)
        vec = self.qp.vectors(x, ref, first)
        z, status, iters, t_solve = self._solve(np.flatnonzero(first[0] <= first[1]), vec)
        infeasible = any(s == "infeasible" for s in status)
        if infeasible and self.bounds is None:
            self.braking = True
        j = np.clip(np.nan_to_num(z[:, 0]) * self.qp.j_scale, first[0],
                    np.maximum(first[0], first[1]))
        fb = np.array([s != "solved" for s in status]) | self.braking
        if fb.any():
            j = np.where(fb, self.braking_law(x), j)
        if self.braking:
            status = ["braking"] * self.n
        zz = np.where(np.isfinite(z), z, 0.0) * self.qp.j_scale[:, None]
        zz[:, 0] = j
        top = ("braking" if self.braking else "outside" if "outside" in status
               else "fallback" if fb.any() else "solved")
        return JerkStep(j=np.asarray(j, dtype=float), status=top, joint_status=tuple(status),
                        infeasible=infeasible, step_time_s=time.perf_counter() - t0,
                        solver_time_s=t_solve, iterations=iters,
                        predicted=self.qp.predict(x, zz))

    def _compiled_step(self, t0: float, x0: ArrayLike, q_ref: ArrayLike) -> JerkStep | None:
        """:meth:`step` on the compiled core: one call, then the same :class:`JerkStep`.

        None where the step goes to the Python path (a far reference or a failed solve on some
        joint), the braking latch left as it was.
        """
        core = self._core
        x, ref = kernel_inputs(x0, q_ref, core.x_shape, core.ref_shape)
        if not core.run(x, ref, self.braking):
            self._check(x, ref)  # not finite: raises, naming what
        ns, latch, _, _, n_out, n_fb, max_it, n_inf, retry = core.meta.tolist()
        if retry:
            return None
        self.braking = bool(latch)
        status = ("braking" if self.braking else "outside" if n_out
                  else "fallback" if n_fb else "solved")
        res = object.__new__(JerkStep)  # the fields, without the frozen __init__
        res.__dict__.update(
            j=core.out[0].copy(), status=status,
            joint_status=tuple([CORE_STATUSES[c] for c in core.codes[0].tolist()]) if n_fb
            else self._all_solved,
            infeasible=n_inf > 0, step_time_s=0.0, solver_time_s=ns * 1e-9,
            iterations=max_it, predicted=core.pred.copy())
        res.__dict__["step_time_s"] = time.perf_counter() - t0
        return res

    def _solve(self, joints: NDArray[np.intp], vec: QPVectors
               ) -> tuple[Array, list[str], int, float]:
        """Checked plans ``z`` (n, N) of ``joints`` (NaN for the others and failed solves).

        Returns ``(z, status, iterations, solver time)``; the joints not solved are
        ``"outside"`` (their first jerk has no interval).
        """
        z = np.full((self.n, self.config.horizon), np.nan)
        status = ["outside"] * self.n
        iters, t_solve = 0, 0.0
        if joints.size:
            sol: BatchSolution | None = None
            try:
                sol, why = checked_solution(self.backend.solve(joints, vec), joints.size,
                                            self.config.horizon)
            except Exception:  # a backend failure is a status and the braking law
                why = "error"
            if sol is None or why is not None:
                try:
                    self.backend.reset(joints)
                except Exception:  # the fallback is chosen already
                    pass
            if sol is None:
                for i in joints.tolist():
                    status[i] = "error"
            else:
                z[joints] = sol.z
                for i, st in zip(joints.tolist(), sol.status, strict=True):
                    status[i] = st
                iters, t_solve = int(sol.iterations.max(initial=0)), sol.solve_time_s
        solved = np.array([s == "solved" for s in status])
        z[~solved] = np.nan  # a failed solve's numbers are not a plan
        done = np.flatnonzero(solved)  # the others have no plan to check (nor bounds: outside)
        viol, scale = self.qp.check(z[done], vec, done)
        for k, i in enumerate(done.tolist()):
            if not viol[k] <= PLAN_TOL * scale[k]:
                status[i] = "plan_check"
                z[i] = np.nan  # nor is a plan that failed the check (1e308 is not multiplied)
        return z, status, iters, t_solve

    def _check(self, x0: ArrayLike, q_ref: ArrayLike) -> tuple[Array, Array]:
        n = self.n
        return check_step_inputs(x0, q_ref, (n, 3), (self.config.horizon, n))
