r"""Many robots at once: the one-step filter of :class:`StepBounds` on a batch of states.

Robot learning steps thousands of simulated robots together and clips their actions to the
acceleration or velocity limits; a clip does not stop a joint in time. :class:`BatchStepBounds`
gives every robot of a batch its certified box instead, from stacked states of shape
``(..., 2 n)`` (any leading batch shape, each row ``(q_1..q_n, q̇_1..q̇_n)`` as
:class:`StepBounds` takes it), in numpy, PyTorch or JAX (through the Python array API and
``array_api_compat``, the ``batch`` extra): a step is a fixed sequence of elementwise
operations and reductions over the rows of every joint, with no Python loop over robots or
joints, so tensors stay on their device and the step traces under ``jax.jit`` and
``torch.compile`` (where the branch below is a graph break).

**The same arithmetic.** The tables are those :class:`StepBounds` builds (each set's rows in
its frame, with the round-off allowance, the velocity and acceleration rows, the position
limits), padded to the same number of rows per joint with rows that never bind (``±inf``),
and every end is the same expression of :mod:`viability.certify.kernels` evaluated in the
same order: every result is bit for bit what :class:`StepBounds` gives the robot alone
(``tests/test_batch*.py`` check it on random states inside, on the boundary of and outside
the certified sets). The braking law outside the set (the least-violation input of
:mod:`viability.certify.braking`) is the same bisection, run on every joint that needs it.

**Many environments.** Built from one robot's sets and limits, the tables serve every state
of the batch. Built from one robot per environment (domain randomisation: other limits,
other sets, the same joints, period and scheme), the tables carry a leading environment
axis ``E`` and a batch of states of shape ``(..., E, 2 n)`` gets each environment's bounds.

**Precision.** The certificate's round-off allowance (:mod:`viability.certify.tolerance`)
is sized for double precision: a float32 state rounds by far more than the allowance, so
nothing is promised for it. Every step computes in float64 (an input of another dtype is
converted); a namespace without float64 (JAX without ``jax_enable_x64``) is refused.

**One branch.** The braking law's search (2 × 64 evaluations of the rows) runs only when
some joint needs it: numpy and PyTorch test it (in PyTorch, one boolean read from the device
per step), JAX under ``jax.jit`` with ``lax.cond`` (no round-trip to the host).

**Compiled on numpy.** Where numba loads (the ``fast`` extra) and
:func:`viability._compiled.compiled_core` says so (``VIABILITY_CORE``), numpy states take
the kernels of :mod:`viability.certify.batch_compiled` instead, chosen at construction
(:attr:`BatchStepBounds.compiled`): one pass over the states per joint, the same
operations in the same order, so every result has the array-API path's bits (NaN
included); the least-violation search of the joints outside their set still runs on the
array-API path, for just those joints. An action broadcasting beyond the states' shape
takes the array-API path. PyTorch and JAX always take the array-API path.

**No checks in the step.** A step checks shapes (static, so free under a tracer) but not
values: a check of values would need a round-trip to the host. A non-finite state gives NaN
ends (an empty box: ``lo <= hi`` is False), ``inside`` False and a NaN braking input; a
non-finite action is replaced by the braking input (:meth:`BatchStepBounds.project_acceleration`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from viability._compiled import compiled_core
from viability.certify import kernels
from viability.certify.scheme import position_gain
from viability.certify.step import StepBounds
from viability.certify.tolerance import REL_TOL, RUN_LAND, RUN_LIMIT, allowance
from viability.errors import SetError
from viability.limits import RobotLimits
from viability.sets.band import VelocityBand
from viability.sets.geometry import ConvexPolygon

if TYPE_CHECKING:
    from viability.certify.batch_compiled import BatchCore

__all__ = ["BatchStepBounds"]

_BISECT = 64
#: What a box or a projection is of: the acceleration, the next velocity or the position delta
#: (the codes the compiled kernels of :mod:`viability.certify.batch_compiled` take).
_ACCELERATION, _VELOCITY, _DELTA = 0, 1, 2
_INF = math.inf

#: Tables of one environment, ``{name: array}``; the row tables have a last axis of rows.
_Tables = dict[str, NDArray[np.float64]]


def _grouped(starts: NDArray[np.intp], end: int, cols: Sequence[NDArray[np.float64]],
             pads: Sequence[float]) -> list[NDArray[np.float64]]:
    """Rows grouped by joint (``starts`` (n,), the last group ending at ``end``) as (n, K)."""
    bounds = np.r_[starts, end]
    counts = np.diff(bounds)
    out = [np.full((len(starts), int(counts.max(initial=1))), p) for p in pads]
    for i in range(len(starts)):  # construction only
        for o, c in zip(out, cols, strict=True):
            o[i, :counts[i]] = c[bounds[i]:bounds[i + 1]]
    return out


def _by_joint(rows: Sequence[tuple[NDArray[np.float64], ...]],
              pads: Sequence[float]) -> list[NDArray[np.float64]]:
    """Per-joint rows (one tuple of equal-length columns per joint) padded to (n, K)."""
    counts = [len(r[0]) for r in rows]
    starts = np.cumsum([0, *counts[:-1]]).astype(np.intp)
    cols = [np.concatenate([r[k] for r in rows]) for k in range(len(pads))]
    return _grouped(starts, int(sum(counts)), cols, pads)


def _tables(sb: StepBounds) -> _Tables:
    """The tables of one robot: :class:`StepBounds`' arrays, grouped per joint and padded."""
    n, T = sb.n, sb.period
    total = len(sb._rj)
    up = _grouped(sb._sp, sb._split_at, [sb._rAq, sb._rAv, sb._rbeta, sb._rc],
                  [0.0, 0.0, _INF, 1.0])
    low = _grouped(sb._sn, total, [sb._rAq, sb._rAv, sb._rbeta, sb._rc], [0.0, 0.0, -_INF, 1.0])
    ins = _grouped(sb._starts, len(sb._Aq), [sb._Aq, sb._Av, sb._inside_b], [0.0, 0.0, _INF])
    t: _Tables = {"x_lo": sb._x_lo, "x_hi": sb._x_hi, "qc": sb._qc,
                  "bound": sb._bound.reshape(2, n), "q_lo": sb._q_lo, "q_hi": sb._q_hi,
                  "sign": np.array([[1.0], [-1.0]])}
    for pre, cols in (("u", up), ("l", low)):
        for name, c in zip(("Aq", "Av", "beta", "c"), cols, strict=True):
            t[pre + name] = c
    for name, c in zip(("iAq", "iAv", "ib"), ins, strict=True):
        t[name] = c
    t.update(_recovery(sb, T))
    return t


def _recovery(sb: StepBounds, T: float) -> _Tables:
    """The constants of the braking law's least-violation search (``braking._recover``)."""
    gq = position_gain(T, sb.integration)
    joint: dict[str, list[float]] = {k: [] for k in (
        "qlo0", "qhi0", "vlo0", "vhi0", "L", "V", "a_abs", "mid", "Ta", "TTa", "a_min",
        "a_max", "fqc")}
    pos: list[tuple[NDArray[np.float64], ...]] = []
    neg: list[tuple[NDArray[np.float64], ...]] = []
    every: list[tuple[NDArray[np.float64], ...]] = []
    for s, lim in zip(sb.sets, sb.limits, strict=True):
        eps = allowance(lim, T, sb.tol)
        L, V = lim.q_range, lim.v_max - lim.v_min
        a_abs = max(-lim.a_min, lim.a_max)
        kq, kv = RUN_LIMIT * eps.q, RUN_LIMIT * eps.v
        fr = kernels.frame(s)
        A, b = fr.A, fr.b
        for k, val in (("qlo0", lim.q_min + kq), ("qhi0", lim.q_max - kq),
                       ("vlo0", lim.v_min + kv), ("vhi0", lim.v_max - kv), ("L", L), ("V", V),
                       ("a_abs", a_abs), ("mid", 0.5 * (lim.q_min + lim.q_max)),
                       ("Ta", T * a_abs), ("TTa", T * T * a_abs), ("a_min", lim.a_min),
                       ("a_max", lim.a_max), ("fqc", fr.qc)):
            joint[k].append(float(val))
        unit = L * np.abs(A[:, 0]) + V * np.abs(A[:, 1])
        bb0 = b + RUN_LAND * eps.rows(A)
        c = kernels.input_gain(A[:, 0], A[:, 1], T, gq)
        p, m = kernels.row_limits(c, np.linalg.norm(A, axis=1), T)
        pos.append((A[p, 0], A[p, 1], bb0[p], unit[p], c[p]))
        neg.append((A[m, 0], A[m, 1], bb0[m], unit[m], c[m]))
        every.append((np.abs(A[:, 0]), np.abs(A[:, 1]), np.abs(b), unit))
    out: _Tables = {k: np.array(v) for k, v in joint.items()}
    names = ("Aq", "Av", "bb", "unit", "c")
    for pre, rows, pad_b in (("rp", pos, _INF), ("rn", neg, -_INF)):
        cols = _by_joint(rows, [0.0, 0.0, pad_b, 1.0, 1.0])
        out.update({pre + k: c for k, c in zip(names, cols, strict=True)})
    cols = _by_joint(every, [0.0, 0.0, -_INF, 1.0])
    out.update({"e" + k: c for k, c in zip(("Aq", "Av", "b", "unit"), cols, strict=True)})
    return out


def _stack(tables: Sequence[_Tables]) -> _Tables:
    """One table per environment stacked on a leading axis, rows padded to the longest."""
    pads = {"u": (0.0, 0.0, _INF, 1.0), "l": (0.0, 0.0, -_INF, 1.0),
            "i": (0.0, 0.0, _INF), "rp": (0.0, 0.0, _INF, 1.0, 1.0),
            "rn": (0.0, 0.0, -_INF, 1.0, 1.0), "e": (0.0, 0.0, -_INF, 1.0)}
    order = {"u": ("Aq", "Av", "beta", "c"), "l": ("Aq", "Av", "beta", "c"),
             "i": ("Aq", "Av", "b"), "rp": ("Aq", "Av", "bb", "unit", "c"),
             "rn": ("Aq", "Av", "bb", "unit", "c"), "e": ("Aq", "Av", "b", "unit")}
    out: _Tables = {}
    for pre, names in order.items():
        K = max(t[pre + names[0]].shape[-1] for t in tables)
        for name, pad in zip(names, pads[pre], strict=True):
            key = pre + name
            out[key] = np.stack([np.pad(t[key], ((0, 0), (0, K - t[key].shape[-1])),
                                        constant_values=pad) for t in tables])
    for key in tables[0]:
        if key not in out:
            out[key] = np.stack([t[key] for t in tables])
    return out


def _namespace(x: Any) -> Any:
    """The array namespace of ``x``: numpy for numpy arrays and anything array-like."""
    if isinstance(x, (np.ndarray, np.generic, list, tuple, int, float)):
        return np
    try:
        from array_api_compat import array_namespace
    except ImportError as e:  # pragma: no cover - the extra is missing
        raise SetError(f"a {type(x).__name__} state needs array-api-compat (the 'batch' "
                       "extra: pip install viability[batch])") from e
    return array_namespace(x)


def _device_key(xp: Any, x: Any) -> Any:
    """Where ``x`` lives (a hashable key), None where it cannot be told (a tracer)."""
    try:
        from array_api_compat import device

        return str(device(x))
    except Exception:  # a JAX tracer has no device to tell
        return None


class BatchStepBounds:
    """Admissible one-step inputs of a batch of ``n``-joint robots (module docstring).

    Args:
        sets: One certified set per joint, as for :class:`StepBounds`; or, with one
            :class:`~viability.limits.RobotLimits` per environment, one such sequence per
            environment.
        limits: The robot's limits, or a sequence of ``E`` of them (one per environment:
            the same number of joints in each).
        period: Sampling period ``T`` [s], shared by every environment.
        integration: ``"acceleration"`` or ``"velocity"`` (:mod:`viability.certify.scheme`).
        tol: Relative tolerance of the round-off allowance.

    Raises:
        SetError: Bad arguments (the message names the parameter, and the environment when
            one of them is at fault), as :class:`StepBounds` raises them.

    Every method takes stacked states ``x`` of shape ``(..., 2 n)`` (``(..., E, 2 n)``, or
    any shape broadcasting to it, with ``E`` environments) as a numpy array, a torch tensor or
    a JAX array, and answers in the same library, on the same device, in float64.

    Examples:
        >>> import numpy as np
        >>> from viability.certify import sampled_polygon
        >>> from viability.limits import RobotLimits
        >>> robot = RobotLimits.symmetric([1.0, 2.0], [1.0, 1.0], [10.0, 5.0])
        >>> bb = BatchStepBounds([sampled_polygon(j, 4, 0.01) for j in robot], robot, 0.01)
        >>> lo, hi = bb.acceleration_box(np.zeros((1000, 3, 4)))  # 1000 steps of 3 robots
        >>> lo.shape, hi[0, 0].tolist(), bb.inside(np.zeros(4)).tolist()
        ((1000, 3, 2), [10.0, 5.0], [True, True])
    """

    def __init__(self, sets: Sequence[ConvexPolygon | VelocityBand]
                 | Sequence[Sequence[ConvexPolygon | VelocityBand]],
                 limits: RobotLimits | Sequence[RobotLimits], period: float, *,
                 integration: str = "acceleration", tol: float = REL_TOL) -> None:
        if isinstance(limits, RobotLimits):
            bounds: StepBounds | list[StepBounds] = StepBounds(
                sets, limits, period, integration=integration, tol=tol)  # type: ignore[arg-type]
        else:
            envs = _env_list("limits", limits, RobotLimits, "a RobotLimits or a sequence of "
                             "them (one per environment)")
            per = _env_list("sets", sets, Sequence, "one sequence of sets per environment")
            if len(per) != len(envs):
                raise SetError(f"sets must hold one sequence of sets per environment "
                               f"({len(envs)}), got {len(per)}")
            bounds = []
            for e, (s, lim) in enumerate(zip(per, envs, strict=True)):
                try:
                    bounds.append(StepBounds(s, lim, period, integration=integration, tol=tol))
                except SetError as err:
                    raise SetError(f"environment {e}: {err}") from err
        self._setup(bounds)

    @classmethod
    def from_bounds(cls, bounds: StepBounds | Sequence[StepBounds]) -> BatchStepBounds:
        """The batch filter of one :class:`StepBounds`, or of one per environment.

        Args:
            bounds: A :class:`StepBounds`, or a sequence of ``E`` of them with the same number
                of joints, period, scheme and tolerance.

        Raises:
            SetError: Not StepBounds, an empty sequence, or environments that differ in
                joints, period, scheme or tolerance (the message names both).
        """
        out = cls.__new__(cls)
        out._setup(bounds if isinstance(bounds, StepBounds)
                   else _env_list("bounds", bounds, StepBounds,
                                  "a StepBounds or a sequence of them (one per environment)"))
        return out

    def _setup(self, bounds: StepBounds | Sequence[StepBounds]) -> None:
        many = not isinstance(bounds, StepBounds)
        every: list[StepBounds] = [bounds] if isinstance(bounds, StepBounds) else list(bounds)
        first = every[0]
        for e, sb in enumerate(every[1:], 1):
            for what, a, b in (("joints", sb.n, first.n), ("period", sb.period, first.period),
                               ("integration", sb.integration, first.integration),
                               ("tol", sb.tol, first.tol)):
                if a != b:
                    raise SetError(f"every environment must share the joints, period, scheme "
                                   f"and tolerance: environment {e} has {what} {a!r}, "
                                   f"environment 0 {b!r}")
        self.bounds: tuple[StepBounds, ...] = tuple(every)
        self.period: float = first.period
        self.integration: str = first.integration
        self.tol: float = first.tol
        self._n = first.n
        self.envs: int | None = len(every) if many else None
        tables = [_tables(sb) for sb in every]
        stacked = _stack(tables) if many else tables[0]
        # The step's row tables rows first, (K, [E,] n): a reduction over rows is then one
        # elementwise minimum per row of contiguous arrays (numpy's fast case).
        self._np: _Tables = {k: np.ascontiguousarray(np.moveaxis(a, -1, 0))
                             if k[0] in "uli" else a for k, a in stacked.items()}
        self._cache: dict[Any, dict[str, Any]] = {}
        self._core: BatchCore | None = None
        if compiled_core("BatchStepBounds"):
            from viability.certify.batch_compiled import BatchCore

            self._core = BatchCore(every)
            self._core.warm_up()

    @property
    def n(self) -> int:
        """Number of joints of each robot."""
        return self._n

    @property
    def compiled(self) -> bool:
        """Whether numpy states run on the compiled core (:mod:`viability.certify.batch_compiled`).

        PyTorch and JAX always take the array-API path; so does numpy where the compiled
        core is off (``VIABILITY_CORE=python``, or numba missing) or an action's shape
        broadcasts beyond the states'.
        """
        return self._core is not None

    # -- the compiled numpy path -----------------------------------------------------------

    def _flat(self, xs: NDArray[np.float64]
              ) -> tuple[NDArray[np.float64], tuple[int, ...]] | None:
        """States as (M, 2 n) C-contiguous rows and the leading shape of the results.

        With ``E`` environments the leading shape is broadcast to end in ``E`` (robot ``m``
        of the rows is then in environment ``m mod E``); None where it does not broadcast
        (the array-API path raises numpy's error).
        """
        lead = tuple(xs.shape[:-1])
        full = lead
        if self.envs is not None:
            try:
                full = tuple(np.broadcast_shapes(lead, (self.envs,)))
            except ValueError:
                return None
            if full != lead:
                xs = np.broadcast_to(xs, (*full, 2 * self._n))
        return np.ascontiguousarray(xs).reshape(-1, 2 * self._n), full

    def _recover_at(self, X: NDArray[np.float64], mask: NDArray[np.bool_]
                    ) -> NDArray[np.float64]:
        """The least-violation braking input of the ``mask`` joints of rows ``X`` (M, 2 n).

        The array-API path's search (:func:`_recover`) on just those joints, their tables
        gathered per joint and environment as :func:`_where_needed` gathers them.
        """
        from viability.certify.batch_compiled import gathered

        rows, joints = np.nonzero(mask)
        env = None if self.envs is None else rows % self.envs
        t = self._np
        n = self._n
        with np.errstate(all="ignore"):
            q = np.minimum(np.maximum(X[rows, joints], gathered(t["x_lo"], env, joints)),
                           gathered(t["x_hi"], env, joints))
            v = np.minimum(np.maximum(X[rows, n + joints], gathered(t["x_lo"], env, n + joints)),
                           gathered(t["x_hi"], env, n + joints))
            sub = {k: gathered(t[k], env, joints) for k in _RECOVERY}
            T = self.period
            return np.asarray(_recover(np, q, v, sub, T, position_gain(T, self.integration),
                                       self.integration), dtype=float)

    def _compiled_box(self, xs: NDArray[np.float64], mode: int) -> tuple[Any, Any] | None:
        assert self._core is not None
        flat = self._flat(xs)
        if flat is None:
            return None
        X, full = flat
        lo, hi = self._core.boxes(X, mode)
        shape = (*full, self._n)
        return lo.reshape(shape), hi.reshape(shape)

    def _compiled_project(self, xs: NDArray[np.float64], ws: NDArray[np.float64], mode: int
                          ) -> tuple[Any, Any, Any] | None:
        assert self._core is not None
        flat = self._flat(xs)
        if flat is None:
            return None
        X, full = flat
        n = self._n
        shape = (*full, n)
        if ws.shape != shape:
            try:
                if tuple(np.broadcast_shapes(tuple(ws.shape), shape)) != shape:
                    return None  # an action broadcasting beyond the states: array-API path
            except ValueError:
                return None
            ws = np.broadcast_to(ws, shape)
        W = np.ascontiguousarray(ws).reshape(-1, n)
        out, moved, braked, pending, count = self._core.project(X, W, mode)
        if count:
            s = self._recover_at(X, pending)
            if mode != _ACCELERATION:  # the next velocity q̇ + T u (times T for a position delta)
                rows, joints = np.nonzero(pending)
                s = X[rows, n + joints] + self.period * s
                if mode == _DELTA:
                    s = self.period * s
            out[pending] = s
            r = np.flatnonzero(pending.any(axis=1))
            with np.errstate(all="ignore"):
                moved[r] = np.max(np.where(np.isfinite(W[r]), np.abs(out[r] - W[r]), _INF),
                                  axis=-1)
        return out.reshape(shape), moved.reshape(full)[()], braked.reshape(shape)

    # -- the step --------------------------------------------------------------------------

    def _prepare(self, x: Any, name: str = "x") -> tuple[Any, Any, dict[str, Any]]:
        """``(xp, x as float64, tables in xp on x's device)`` after the shape check."""
        xp = _namespace(x)
        if xp is np:
            xs: Any = _real_array(x, name, " (q_1..q_n, qd_1..qd_n)")
        else:
            xs = x if x.dtype == xp.float64 else xp.astype(x, xp.float64)
            if xs.dtype != xp.float64:
                raise SetError(f"{name} must be convertible to float64 in its library, got "
                               f"{x.dtype} (for JAX: jax.config.update('jax_enable_x64', "
                               "True)); the certificate's allowance needs double precision")
        shape = tuple(xs.shape)
        if len(shape) < 1 or shape[-1] != 2 * self._n:
            raise SetError(f"{name} must be stacked states (q_1..q_n, qd_1..qd_n) of shape "
                           f"(..., {2 * self._n}), got shape {shape}")
        return xp, xs, self._tables_in(xp, xs)

    def _tables_in(self, xp: Any, x: Any) -> dict[str, Any]:
        if xp is np:
            return self._np
        traced = _is_jax(xp) and _traced(x)
        key = (xp.__name__, None if traced else _device_key(xp, x))
        found = self._cache.get(key)
        if found is None:
            dev = None if key[1] is None else _device_of(x)
            found = {k: (xp.asarray(v, dtype=xp.float64) if dev is None
                         else xp.asarray(v, dtype=xp.float64, device=dev))
                     for k, v in self._np.items()}
            if key[1] is not None:
                self._cache[key] = found
        return found

    def _split(self, xp: Any, xs: Any, t: dict[str, Any]) -> tuple[Any, Any]:
        """``(q, q̇)`` (..., n) each, far states at their stand-in (``StepBounds._split``)."""
        xs = xp.minimum(xp.maximum(xs, t["x_lo"]), t["x_hi"])
        n = self._n
        return xs[..., :n], xs[..., n:]

    def _box(self, xp: Any, xs: Any, t: dict[str, Any]) -> tuple[Any, Any]:
        """``StepBounds.acceleration_box`` on validated float64 states (..., 2 n)."""
        q, v = self._split(xp, xs, t)
        T = self.period
        y = q - t["qc"]
        p = y + T * v
        u = [_rows(xp, t[k], p) for k in ("uAq", "uAv", "ubeta", "uc")]
        low = [_rows(xp, t[k], p) for k in ("lAq", "lAv", "lbeta", "lc")]
        hi = xp.min(_row_values(xp, *u, p, v), axis=0)
        lo = xp.max(_row_values(xp, *low, p, v), axis=0)
        if self.integration == "acceleration":
            sign = t["sign"]
            U = _cap(xp, t["bound"] - sign * y[..., None, :], sign * v[..., None, :], T)
            hi = xp.minimum(hi, U[..., 0, :])
            lo = xp.maximum(lo, -U[..., 1, :])
        else:
            p_lo, p_hi = _velocity_position(xp, y, v, t["q_lo"], t["q_hi"], T)
            hi = xp.minimum(hi, p_hi)
            lo = xp.maximum(lo, p_lo)
        return lo, hi

    def acceleration_box(self, x: Any) -> tuple[Any, Any]:
        """Per-joint ``[u_lo, u_hi]`` [rad/s²] of states ``x`` (..., 2 n): two (..., n) arrays.

        ``u_lo > u_hi`` (or NaN) marks a joint outside its certified set. Bit for bit
        :meth:`StepBounds.acceleration_box` of each robot.
        """
        xp, xs, t = self._prepare(x)
        if self._core is not None and xp is np:
            got = self._compiled_box(xs, _ACCELERATION)
            if got is not None:
                return got
        lo, hi = _quiet(xp, lambda: self._box(xp, xs, t))
        return lo, hi

    def velocity_box(self, x: Any) -> tuple[Any, Any]:
        """Per-joint ``[v⁺_lo, v⁺_hi]`` [rad/s], (..., n) each: :meth:`StepBounds.velocity_box`."""
        xp, xs, t = self._prepare(x)
        if self._core is not None and xp is np:
            got = self._compiled_box(xs, _VELOCITY)
            if got is not None:
                return got
        lo, hi = _quiet(xp, lambda: self._vbox(xp, xs, t))
        return lo, hi

    def _vbox(self, xp: Any, xs: Any, t: dict[str, Any]) -> tuple[Any, Any]:
        lo, hi = self._box(xp, xs, t)
        v = xs[..., self._n:]
        return v + self.period * lo, v + self.period * hi

    def position_delta_box(self, x: Any) -> tuple[Any, Any]:
        """Per-joint ``[Δq_lo, Δq_hi]`` [rad] of one step, (..., n) each (velocity scheme).

        ``Δq = T v⁺`` (``q⁺ = q + T v⁺``): the box of a position-delta action, ``T`` times
        :meth:`velocity_box` (what :class:`~viability.integrations.VelocityStep` writes as
        the rows ``G Δq ≤ h``).

        Raises:
            SetError: The filter is for the acceleration scheme (a position delta means the
                velocity one).
        """
        self._need_velocity("position_delta_box")
        if self._core is not None:
            xp, xs, _ = self._prepare(x)
            if xp is np:
                got = self._compiled_box(xs, _DELTA)
                if got is not None:
                    return got
        lo, hi = self.velocity_box(x)
        return self.period * lo, self.period * hi

    def inside(self, x: Any) -> Any:
        """Whether each joint's state is in its certified set, (..., n) booleans.

        :meth:`StepBounds.inside` of each robot (``A x ≤ b + 2h``, finite states only).
        """
        xp, xs, t = self._prepare(x)
        if self._core is not None and xp is np:
            flat = self._flat(xs)
            if flat is not None:
                return self._core.inside(flat[0]).reshape(*flat[1], self._n)

        def run() -> Any:
            q, v = self._split(xp, xs, t)
            y = q - t["qc"]
            Aq, Av, b = (_rows(xp, t[k], y) for k in ("iAq", "iAv", "ib"))
            worst = xp.max(Aq * y + Av * v - b, axis=0)
            return (worst <= 0) & xp.isfinite(q) & xp.isfinite(v)

        return _quiet(xp, run)

    def braking(self, x: Any) -> Any:
        """The braking law per joint [rad/s²], (..., n): :meth:`StepBounds.braking` of each robot.

        Inside the set, ``clip(-q̇/T, u_lo, u_hi)``; outside it, the least-violation input of
        :mod:`viability.certify.braking` (a bisection of 2 × 64 evaluations, run only on the
        joints that need it where the library allows a data-dependent branch).
        """
        xp, xs, t = self._prepare(x)
        if self._core is not None and xp is np:
            flat = self._flat(xs)
            if flat is not None:
                X, full = flat
                u, bad, count = self._core.braking(X)
                if count:
                    u[bad] = self._recover_at(X, bad)
                return u.reshape(*full, self._n)
        return _quiet(xp, lambda: self._brake(xp, xs, t, *self._box(xp, xs, t)))

    def _brake(self, xp: Any, xs: Any, t: dict[str, Any], lo: Any, hi: Any) -> Any:
        q, v = self._split(xp, xs, t)
        T = self.period
        u = xp.minimum(xp.maximum(-v / T, lo), hi)
        bad = ~(lo <= hi)
        return _where_needed(xp, bad, u, lambda qq, vv, r: _recover(
            xp, qq, vv, r, T, position_gain(T, self.integration), self.integration),
            q, v, t)

    def project_acceleration(self, x: Any, u: Any) -> tuple[Any, Any, Any]:
        """Actions clipped to :meth:`acceleration_box`: the safety filter of a batch.

        Args:
            x: Stacked states ``(..., 2 n)`` [rad, rad/s].
            u: Wished accelerations [rad/s²], shape ``(..., n)`` broadcasting to the states'.

        Returns:
            ``(u_safe, moved, braked)``: ``u_safe`` [rad/s²], (..., n), each joint's ``u``
            clipped to its box (:meth:`StepBounds.project_acceleration` bit for bit on finite
            actions); ``moved`` = ``max |u_safe - u|`` over the joints, (...,) [rad/s²];
            ``braked`` (..., n), True where the box is empty, whose ``u_safe`` is the
            braking law's input (:meth:`braking`), as is that of a non-finite action.

        Raises:
            SetError: ``x`` or ``u`` of the wrong shape.
        """
        return self._projection(x, u, "u", _ACCELERATION)

    def project_velocity(self, x: Any, v_next: Any) -> tuple[Any, Any, Any]:
        """Next velocities clipped to :meth:`velocity_box`: :meth:`project_acceleration`'s twin.

        Args:
            x: Stacked states ``(..., 2 n)`` [rad, rad/s].
            v_next: Wished next velocities ``v⁺`` [rad/s], ``(..., n)``.

        Returns:
            ``(v_safe, moved, braked)`` as :meth:`StepBounds.project_velocity` gives them per
            robot (``moved`` (...,) [rad/s]); a braked joint gets ``q̇ + T u_brake``.
        """
        return self._projection(x, v_next, "v_next", _VELOCITY)

    def project_position_delta(self, x: Any, dq: Any) -> tuple[Any, Any, Any]:
        """Position deltas ``Δq = T v⁺`` [rad] clipped to :meth:`position_delta_box`.

        For an action space of joint-position increments under the velocity scheme.

        Returns:
            ``(dq_safe, moved, braked)``: ``dq_safe`` (..., n) [rad], each ``Δq`` clipped
            to ``[T v⁺_lo, T v⁺_hi]``; ``moved`` (...,) [rad]; a braked joint (or a
            non-finite ``Δq``) gets ``T (q̇ + T u_brake)``.

        Raises:
            SetError: The filter is for the acceleration scheme, or bad shapes.
        """
        self._need_velocity("project_position_delta")
        return self._projection(x, dq, "dq", _DELTA)

    def _projection(self, x: Any, w: Any, name: str, mode: int) -> tuple[Any, Any, Any]:
        """The three projections: the compiled path where it takes them, else the array API.

        ``mode``: :data:`_ACCELERATION`, :data:`_VELOCITY` or :data:`_DELTA` (the action is
        ``u``, ``v⁺`` or ``T v⁺``).
        """
        xp, xs, t = self._prepare(x)
        if self._core is not None and xp is np:
            got = self._compiled_project(xs, self._action(np, w, name, xs), mode)
            if got is not None:
                return got
        out, moved, braked = _quiet(xp, lambda: self._project(
            xp, xs, w, name, t, velocity=mode != _ACCELERATION, delta=mode == _DELTA))
        return out, moved, braked

    def _need_velocity(self, what: str) -> None:
        if self.integration != "velocity":
            raise SetError(f"{what} needs integration='velocity' (q+ = q + T v+), this filter "
                           f"is for integration={self.integration!r}")

    def _project(self, xp: Any, xs: Any, w: Any, name: str, t: dict[str, Any], *,
                 velocity: bool, delta: bool = False) -> tuple[Any, Any, Any]:
        ws = self._action(xp, w, name, xs)
        lo_a, hi_a = lo, hi = self._box(xp, xs, t)
        T = self.period
        if velocity:
            v = xs[..., self._n:]
            lo, hi = v + T * lo, v + T * hi
            if delta:
                lo, hi = T * lo, T * hi
        out = xp.minimum(xp.maximum(ws, lo), hi)
        braked = ~(lo <= hi)
        fallback = braked | ~xp.isfinite(ws)

        def stop() -> Any:
            s = self._brake(xp, xs, t, lo_a, hi_a)
            if velocity:
                s = xs[..., self._n:] + T * s
                if delta:
                    s = T * s
            return s

        out = _where_any(xp, fallback, out, stop)
        moved = xp.max(xp.where(xp.isfinite(ws), xp.abs(out - ws), _INF), axis=-1)
        return out, moved, braked

    def _action(self, xp: Any, w: Any, name: str, xs: Any) -> Any:
        if xp is np:
            ws: Any = _real_array(w, name)
        else:
            ws = w if w.dtype == xp.float64 else xp.astype(w, xp.float64)
        want = (*tuple(xs.shape[:-1]), self._n)
        shape = tuple(ws.shape)
        if len(shape) < 1 or shape[-1] != self._n or not _broadcasts(shape, want):
            raise SetError(f"{name} must have shape (..., {self._n}) broadcasting to the "
                           f"states' {want}, got shape {shape}")
        return ws


def _row_values(xp: Any, *args: Any) -> Any:
    """:func:`~viability.certify.kernels.row_value`; in numpy, its operations in place.

    The same operations in the same order, ``((β - A_q p) - A_q̇ q̇) / c``, into one buffer
    (half the memory traffic of the expression on a batch).
    """
    Aq, Av, beta, c, p, v = args
    if xp is not np:
        return kernels.row_value(Aq, Av, beta, c, p, v)
    out = np.multiply(Aq, p)
    np.subtract(beta, out, out=out)
    out -= np.multiply(Av, v)
    out /= c
    return out


def _real_array(value: Any, name: str, what: str = "") -> NDArray[np.float64]:
    """``value`` as a float64 numpy array, or a :class:`SetError` naming ``name``."""
    try:
        if np.iscomplexobj(value):
            raise TypeError("complex")
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError) as e:
        raise SetError(f"{name} must be an array of real numbers{what}, got "
                       f"{value!r:.60}") from e


def _rows(xp: Any, table: Any, like: Any) -> Any:
    """A rows-first table (K, [E,] n) shaped to broadcast against ``like`` (..., [E,] n)."""
    pad = len(like.shape) + 1 - len(table.shape)
    if pad <= 0:
        return table
    return xp.reshape(table, (table.shape[0], *([1] * pad), *table.shape[1:]))


def _broadcasts(a: tuple[int, ...], b: tuple[int, ...]) -> bool:
    return all(x == y or x == 1 or y == 1 for x, y in zip(a[::-1], b[::-1], strict=False))


def _env_list(name: str, value: Any, kind: Any, what: str) -> list[Any]:
    """``value`` as a non-empty list of ``kind``, or a :class:`SetError` naming ``name``."""
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence) or not value:
        raise SetError(f"{name} must be {what}, got {value!r:.60}")
    for e, item in enumerate(value):
        if not isinstance(item, kind) or isinstance(item, (str, bytes)):
            raise SetError(f"{name}[{e}] must be {what.split(' or ')[0].removeprefix('one ')}"
                           f", got {type(item).__name__}")
    return list(value)


def _traced(x: Any) -> bool:
    """Whether ``x`` is a JAX tracer (tables made under a trace must not outlive it)."""
    try:
        import jax
    except ImportError:  # pragma: no cover
        return False
    return isinstance(x, jax.core.Tracer)


def _device_of(x: Any) -> Any:
    from array_api_compat import device

    return device(x)


def _quiet(xp: Any, fn: Callable[[], Any]) -> Any:
    """``fn()``, numpy's floating-point warnings off (``inf - inf`` of a far or NaN state)."""
    if xp is np:
        with np.errstate(all="ignore"):
            return fn()
    return fn()


def _cap(xp: Any, d: Any, v: Any, T: float) -> Any:
    """:func:`~viability.certify.kernels.position_cap` without its data-dependent branch.

    The branch only skips selections that change nothing when no element is near a bound,
    so evaluating them always gives the same elements. numpy takes the kernel itself.
    """
    if xp is np:
        return kernels.position_cap(d, v, T)
    tv = T * v
    out = (d - tv) * (2.0 / (T * T))
    peak = tv > 2.0 * d
    pos = d > 0
    ratio = xp.where(pos, (v * v) / xp.where(pos, 2.0 * d, 1.0), _INF)
    out = xp.where(peak, -ratio, out)
    return xp.where(d < 0, -_INF, out)


def _velocity_position(xp: Any, y: Any, v: Any, q_lo: Any, q_hi: Any,
                       T: float) -> tuple[Any, Any]:
    """``position_bounds(..., "velocity")`` of :mod:`viability.certify.kernels` (numpy: it)."""
    if xp is np:
        return kernels.position_bounds(y, v, q_lo, q_hi, T, "velocity")
    d_hi, d_lo = q_hi - y, y - q_lo
    T2 = T * T
    hi = xp.where(d_hi >= 0, (d_hi - T * v) / T2, -_INF)
    lo = xp.where(d_lo >= 0, -(d_lo + T * v) / T2, _INF)
    return lo, hi


def _position(xp: Any, q: Any, v: Any, q_lo: Any, q_hi: Any, T: float,
              integration: str) -> tuple[Any, Any]:
    """``position_bounds`` of :mod:`viability.certify.kernels` (either scheme; numpy: it)."""
    if xp is np:
        return kernels.position_bounds(q, v, q_lo, q_hi, T, integration)
    if integration != "acceleration":
        return _velocity_position(xp, q, v, q_lo, q_hi, T)
    d_hi, d_lo = q_hi - q, q - q_lo

    def upper(d: Any, w: Any) -> Any:  # upper_position_bound: NaN means no input
        out = _cap(xp, d, w, T)
        return xp.where(xp.isnan(out), -_INF, out)

    return -upper(d_lo, -v), upper(d_hi, v)


def _min_relaxation(xp: Any, feasible: Callable[[Any], Any], upper: Any) -> Any:
    """``braking._min_relaxation``: the smallest feasible ``λ ∈ [0, upper]`` per element."""
    need = ~feasible(xp.zeros_like(upper))
    lo = xp.where(need, upper * 1e-30, 0.0)
    hi = xp.where(need, upper, 0.0)
    tiny_ok = feasible(lo) & need
    hi = xp.where(tiny_ok, lo, hi)
    lo = xp.where(tiny_ok, 0.0, lo)

    def step(geometric: bool) -> Callable[[Any, tuple[Any, Any]], tuple[Any, Any]]:
        def body(_k: Any, bracket: tuple[Any, Any]) -> tuple[Any, Any]:
            lo, hi = bracket
            half = 0.5 * (lo + hi)
            mid = xp.where(lo > 0, xp.sqrt(lo * hi), half) if geometric else half
            ok = feasible(mid)
            return xp.where(need & ~ok, mid, lo), xp.where(need & ok, mid, hi)

        return body

    half_way = _BISECT // 2
    lo, hi = _loop(xp, 0, half_way, step(True), (lo, hi))
    lo, hi = _loop(xp, half_way, _BISECT, step(False), (lo, hi))
    return xp.where(need, hi, 0.0)


def _loop(xp: Any, start: int, stop: int, body: Callable[[Any, Any], Any], carry: Any) -> Any:
    """``for k in range(start, stop): carry = body(k, carry)``; a ``fori_loop`` under ``jax.jit``.

    Eager JAX loops in Python: one operation at a time, as numpy computes (a compiled loop
    body fuses multiply-adds, which rounds differently).
    """
    if _is_jax(xp) and _traced(carry[0]):
        import jax

        return jax.lax.fori_loop(start, stop, body, carry)
    for k in range(start, stop):
        carry = body(k, carry)
    return carry


def _is_jax(xp: Any) -> bool:
    return str(xp.__name__).startswith("jax")


def _recover(xp: Any, q: Any, v: Any, r: dict[str, Any], T: float, gq: float,
             integration: str) -> Any:
    """``braking._recover`` for polygons and bands, elementwise (``q``, ``q̇`` of one shape).

    ``r`` holds the joint constants (broadcasting to ``q``) and the row tables (one more,
    last, axis of rows).
    """
    L, V = r["L"], r["V"]

    def physical(lam: Any) -> tuple[Any, Any]:
        p_lo, p_hi = _position(xp, q, v, r["qlo0"] - lam * L, r["qhi0"] + lam * L, T,
                               integration)
        v_lo = (r["vlo0"] - lam * V - v) / T
        v_hi = (r["vhi0"] + lam * V - v) / T
        return (xp.maximum(xp.maximum(p_lo, v_lo), r["a_min"]),
                xp.minimum(xp.minimum(p_hi, v_hi), r["a_max"]))

    av = xp.abs(v)
    reach = xp.abs(q - r["mid"]) + T * av + r["TTa"]
    up1 = 2.0 + reach / L + (av + r["Ta"]) / V
    lam1 = _min_relaxation(xp, lambda lam: _le(*physical(lam)), up1)
    base_lo, base_hi = physical(lam1)
    y = q - r["fqc"]
    term = (r["eAq"] * (xp.abs(y)[..., None] + reach[..., None])
            + r["eAv"] * (av[..., None] + r["Ta"][..., None]) + r["eb"]) / r["eunit"]
    up2 = 2.0 + xp.max(term, axis=-1)
    p, vc = (y + T * v)[..., None], v[..., None]

    def rows(lam: Any) -> tuple[Any, Any]:
        lm = lam[..., None]
        hi = xp.min(kernels.row_value(r["rpAq"], r["rpAv"], r["rpbb"] + lm * r["rpunit"], r["rpc"],
                              p, vc), axis=-1)
        lo = xp.max(kernels.row_value(r["rnAq"], r["rnAv"], r["rnbb"] + lm * r["rnunit"], r["rnc"],
                              p, vc), axis=-1)
        return xp.maximum(base_lo, lo), xp.minimum(base_hi, hi)

    lam2 = _min_relaxation(xp, lambda lam: _le(*rows(lam)), up2)
    lo, hi = rows(lam2)
    return xp.minimum(xp.maximum(-v / T, lo), xp.maximum(lo, hi))


def _le(lo: Any, hi: Any) -> Any:
    return lo <= hi


_RECOVERY = ("qlo0", "qhi0", "vlo0", "vhi0", "L", "V", "a_abs", "mid", "Ta", "TTa", "a_min",
             "a_max", "fqc", "eAq", "eAv", "eb", "eunit", *(
                 pre + k for pre in ("rp", "rn") for k in ("Aq", "Av", "bb", "unit", "c")))


def _where_needed(xp: Any, bad: Any, u: Any, recover: Callable[[Any, Any, dict[str, Any]], Any],
                  q: Any, v: Any, t: dict[str, Any]) -> Any:
    """``u`` with the recovery input where ``bad``, computed only when some joint needs it.

    numpy and PyTorch gather the joints that need it (none, most steps); JAX evaluates it on
    every joint, under ``lax.cond`` when traced (skipped when no joint needs it).
    """
    r = {k: t[k] for k in _RECOVERY}
    if not _gathers(xp):
        return _where_any(xp, bad, u, lambda: recover(q, v, r))
    if not bool(xp.any(bad)):
        return u
    shape = tuple(bad.shape)
    sub = {k: _bcast(xp, a, shape, row=k.startswith(("e", "rp", "rn")))[bad]
           for k, a in r.items()}
    rec = recover(_bcast(xp, q, shape)[bad], _bcast(xp, v, shape)[bad], sub)
    out = np.array(u, dtype=float) if xp is np else xp.asarray(u, copy=True)
    out[bad] = rec
    return out


def _where_any(xp: Any, mask: Any, out: Any, fill: Callable[[], Any]) -> Any:
    """``where(mask, fill(), out)``, ``fill`` evaluated only when some element needs it."""
    if _is_jax(xp) and _traced(mask):
        import jax

        return jax.lax.cond(xp.any(mask), lambda: xp.where(mask, fill(), out), lambda: out)
    return xp.where(mask, fill(), out) if bool(xp.any(mask)) else out


def _gathers(xp: Any) -> bool:
    """Whether data-dependent shapes are fine here: numpy, PyTorch.

    (Under ``torch.compile`` the branch is a graph break: the common step compiles whole.)
    """
    return xp is np or "torch" in str(xp.__name__)


def _bcast(xp: Any, a: Any, shape: tuple[int, ...], row: bool = False) -> Any:
    """``a`` broadcast to ``shape`` (plus its last axis of rows when ``row``)."""
    full = (*shape, a.shape[-1]) if row else shape
    return xp.broadcast_to(a, full)
