r"""The compiled step of :class:`~viability.mpc.JointSpaceMPC`: one numba call per step, DAQP in C.

One call of :func:`step_kernel` does what the Python path's four stages do
(:mod:`viability.mpc.controller`), for every joint, with no Python object made in between:

1. the exact first-input interval of each joint (the controller's
   :meth:`~viability.certify.StepBounds.acceleration_box` itself: its compiled body,
   :func:`viability.certify.compiled.joint_box`, on the tables of its
   :class:`~viability.certify.compiled.StepCore`), or the acceleration limits in
   ``box``/``none`` mode;
2. the QP vectors (:meth:`~viability.mpc.build.CondensedQP.vectors`), written in place into
   the buffers each joint's DAQP problem points at;
3. DAQP's own ``daqp_update_ldp`` and ``daqp_solve`` on each joint's workspace, called from
   the compiled code through the C interface of :mod:`viability.mpc.daqp_c` (DAQP stays the
   solver; its working set is the hot start between steps, reset after a failed solve, as
   :class:`~viability.mpc.daqp_.DAQPBackend` does);
4. the plan check (:data:`~viability.mpc.controller.PLAN_TOL`, absolute then relative), the
   clip to the interval, the last guard and the braking fallback.

A joint that starts outside its set in a viable mode (an empty interval) needs the braking law's
least-violation input (:func:`~viability.certify.braking_acceleration`): the kernel says so and
the controller computes it in Python, the only step that leaves the compiled code.

**How the C functions are called.** Each is declared to numba as an external function
(``numba.types.ExternalFunction``) whose symbol is registered with LLVM
(``llvmlite.binding.add_symbol``) at the address ``ctypes`` finds in daqp's shared object,
under a name of our own. The compiled code refers to the symbol by name, so the kernels are
cached on disk (``cache=True``: no compilation in a later process) and resolved against the
address of this process when they are loaded; pointers are made from the buffers' addresses by
an ``inttoptr`` intrinsic (:func:`_ptr`). Importing this module registers the symbols; it is
imported only once :func:`viability.mpc.daqp_c.load` has checked the installed daqp.

**Time.** The kernel reads ``clock_gettime(CLOCK_MONOTONIC)`` around each joint's update and
solve; their sum is the step's ``solver_time_s``: DAQP's own C time, the floor of a step.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

import llvmlite.binding as llb
import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic
from numpy.typing import NDArray

from viability._numeric import FREE
from viability.certify.compiled import _XHI_Q, _XHI_V, _XLO_Q, _XLO_V, StepCore, joint_box
from viability.certify.step import StepBounds
from viability.errors import SolverError
from viability.limits import RobotLimits
from viability.mpc import daqp_c
from viability.mpc.build import CondensedQP

__all__ = ["CODES", "CompiledCore", "step_kernel"]

#: Joint status codes of the kernel, in the order of their names (``CODES[code]``).
CODES: tuple[str, ...] = ("solved", "infeasible", "iteration_limit", "failed", "plan_check",
                          "outside", "guard", "braking")
_SOLVED, _INFEASIBLE, _ITER, _FAILED, _PLAN, _OUTSIDE, _GUARD, _BRAKING = range(8)
#: Columns of the per-joint scalars ``par``: input limits in ``z``, the input scale, the
#: acceleration limits.
_ZLO, _ZHI, _AS, _ALO, _AHI = range(5)
#: Columns of the per-joint integers ``idx``: the DAQP workspace, problem and result
#: addresses, the real row count, the hot-start flag.
_WORK, _PROB, _RES, _ROWS, _CLEAR = range(5)
#: Entries of ``glob``: T, the plan tolerance, viable (1.0/0.0), clock id, then t (N).
_T, _TOL, _VIABLE, _CLOCK, _TIMES = range(5)
#: Entries of ``meta`` (int64): C time [ns], braking latch in/out, a joint needs Python braking,
#: the input was not finite, joints outside, joints that fell back, largest iteration count,
#: joints DAQP called infeasible.
_NS, _LATCH, _PYBRAKE, _NAN, _NOUT, _NFB, _MAXIT, _NINF = range(8)
_HUGE = 1e150

# -- the C functions, by names of our own --------------------------------------------------

_NAMES = {"daqp_update_ldp": "viability_daqp_update_ldp", "daqp_solve": "viability_daqp_solve"}
_update_ldp: Any = types.ExternalFunction(_NAMES["daqp_update_ldp"],
                                     types.int32(types.int32, types.voidptr, types.voidptr))
_solve: Any = types.ExternalFunction(_NAMES["daqp_solve"], types.void(types.voidptr, types.voidptr))
_clock: Any = types.ExternalFunction("viability_clock_gettime",
                                types.int32(types.int32, types.voidptr))
_dgemv: Any = types.ExternalFunction("viability_dgemv", types.void(
    types.int32, types.int32, types.int64, types.int64, types.float64, types.voidptr,
    types.int64, types.voidptr, types.int64, types.float64, types.voidptr, types.int64))


def _register() -> None:
    """Give LLVM the addresses of the C functions (idempotent; after a passed check only)."""
    lib = daqp_c.load()
    if isinstance(lib, str):
        return
    for c_name, our_name in _NAMES.items():
        llb.add_symbol(our_name, lib.addresses[c_name])
    llb.add_symbol("viability_clock_gettime", lib.addresses["clock_gettime"])
    llb.add_symbol("viability_dgemv", lib.addresses["dgemv"])


_register()


def _ptr_typer(typingctx: Any, address: Any) -> Any:
    """``(void *) address``: a C pointer from an integer address (no check, no cost)."""
    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        return builder.inttoptr(args[0], ir.IntType(8).as_pointer())

    return types.voidptr(types.intp), codegen


_ptr: Any = intrinsic(_ptr_typer)


@njit(cache=True, nogil=True)
def _now(clock: NDArray[np.int64], which: int) -> int:
    """``clock_gettime`` [ns] into the two-word buffer ``clock``."""
    _clock(np.int32(which), _ptr(clock.ctypes.data))
    return int(clock[0] * 1_000_000_000 + clock[1])


@njit(cache=True, nogil=True)
def _matvec(A: NDArray[np.float64], rows: int, x: NDArray[np.float64],
            y: NDArray[np.float64]) -> None:
    """``y[:rows] = A[:rows] @ x`` by numpy's own ``cblas_dgemv``, as ``np.matmul`` calls it.

    ``A`` row-major (unit column stride) or column-major (unit row stride): numpy's BLAS gives
    ``np.matmul``'s result bit for bit either way (checked at load, :mod:`viability.mpc.daqp_c`).
    """
    cols = x.shape[0]
    item = A.itemsize
    if A.strides[1] == item:
        order, ld = daqp_c.ROW_MAJOR, A.strides[0] // item
    else:
        order, ld = daqp_c.COL_MAJOR, A.strides[1] // item
    _dgemv(np.int32(order), np.int32(daqp_c.NO_TRANS), rows, cols, 1.0,
           _ptr(A.ctypes.data), ld, _ptr(x.ctypes.data), 1, 0.0, _ptr(y.ctypes.data), 1)


@njit(cache=True, nogil=True)
def _fmin(a: float, b: float) -> float:
    """``np.minimum``: NaN if either is NaN."""
    if a != a or b < a:
        return b if a == a else a
    return a


@njit(cache=True, nogil=True)
def _fmax(a: float, b: float) -> float:
    """``np.maximum``: NaN if either is NaN."""
    if a != a or b > a:
        return b if a == a else a
    return a


@njit(cache=True, nogil=True)
def interval_kernel(x: NDArray[np.float64], par: NDArray[np.float64],
                    SF: NDArray[np.float64], SK: NDArray[np.intp],
                    glob: NDArray[np.float64], lo: NDArray[np.float64],
                    hi: NDArray[np.float64]) -> None:
    """The exact first-input interval of every joint into ``lo``, ``hi`` (n,) [rad/s²].

    Viable modes: :class:`~viability.certify.StepBounds`' own box, its compiled body
    (:func:`viability.certify.compiled.joint_box` on the tables ``SF``, ``SK`` of its
    :class:`~viability.certify.compiled.StepCore`) at each joint's stand-in; otherwise the
    acceleration limits.
    """
    n = x.shape[0] // 2
    for i in range(n):
        if glob[_VIABLE] == 0.0:
            lo[i], hi[i] = par[i, _ALO], par[i, _AHI]
            continue
        q, v = _stand_in(x, SF, n, i)
        lo[i], hi[i] = joint_box(SF, 0, SK, 0, q, v, i, -1.0)


@njit(cache=True, nogil=True)
def _stand_in(x: NDArray[np.float64], SF: NDArray[np.float64], n: int,
              i: int) -> tuple[float, float]:
    """Joint ``i``'s ``(q, q̇)`` at its stand-in (a far state clipped to its reach box)."""
    q = min(max(x[i], SF[1 + _XLO_Q * n + i]), SF[1 + _XHI_Q * n + i])
    v = min(max(x[n + i], SF[1 + _XLO_V * n + i]), SF[1 + _XHI_V * n + i])
    return q, v


@njit(cache=True, nogil=True)
def step_kernel(x: NDArray[np.float64], ref: NDArray[np.float64], F: NDArray[np.float64],
                FG: NDArray[np.float64], rowc: NDArray[np.float64], par: NDArray[np.float64],
                SF: NDArray[np.float64], SK: NDArray[np.intp], idx: NDArray[np.int64],
                glob: NDArray[np.float64], vb: NDArray[np.float64],
                vn: NDArray[np.float64], ib: NDArray[np.int32], out: NDArray[np.float64],
                codes: NDArray[np.int64], flags: NDArray[np.bool_], meta: NDArray[np.int64],
                clock: NDArray[np.int64]) -> None:
    """One step of every joint (module docstring); results in ``out``, ``codes``, ``meta``.

    Args:
        x: Stacked state (2 n,).
        ref: Reference positions (N, n).
        F: The cost maps ``f = F[i] e``, (n, N, N) (the Python path's own array).
        FG: Per joint ``[F; G]``: the cost map (N rows) then the padded rows (m), (n, N + m, N).
        rowc: Per joint ``cl, cu, cq, cv``, (n, 4, m).
        par: Per-joint scalars (columns ``_ZLO`` ...), (n, 5).
        SF: The float table of the controller's ``StepBounds`` (``StepCore.F``).
        SK: Its integer table (``StepCore.K``).
        idx: Per-joint integers (columns ``_WORK`` ...), (n, 5).
        glob: ``T, tol, viable, clock id, t_1..t_N``.
        vb: Per joint DAQP's ``bupper``, ``blower``, ``lam``, then ``G z``, (n, 4, N + m).
        vn: Per joint DAQP's ``f``, its solution ``x``, then ``e`` and ``z``, (n, 3, N).
        ib: Per joint DAQP's ``sense`` then its ``DAQPResult`` (int32 words), (n, w).
        out: Rows ``u, violation, lo, hi``, then the plans ``z`` (N rows), (4 + N, n) (written).
        codes: Rows: status code (``CODES``), iterations, (2, n) (written).
        flags: Rows: fell back, DAQP said infeasible, (2, n) (written).
        meta: C time [ns], the braking latch (read and written), a joint needs Python's
            braking, the input is not finite (nothing else is done then), joints outside,
            joints that fell back, the largest iteration count, joints DAQP called infeasible
            (``_NS`` ...).
        clock: Two int64 words for ``clock_gettime``.
    """
    n = x.shape[0] // 2
    N = vn.shape[2]
    meta[_NAN] = 0
    for k in range(2 * n):
        if not np.isfinite(x[k]):
            meta[_NAN] = 1
    for k in range(N):
        for i in range(n):
            if not np.isfinite(ref[k, i]):
                meta[_NAN] = 1
    if meta[_NAN]:
        return
    T, tol = glob[_T], glob[_TOL]
    viable = glob[_VIABLE] != 0.0
    which = int(glob[_CLOCK])
    res0 = ib.shape[1] - daqp_c.RESULT_WORDS
    lo, hi = out[2], out[3]
    interval_kernel(x, par, SF, SK, glob, lo, hi)
    ns = 0
    any_infeasible = False
    for i in range(n):
        q, v = x[i], x[n + i]
        if not lo[i] <= hi[i]:  # outside its set: not solved
            codes[0, i], codes[1, i], flags[1, i] = _OUTSIDE, 0, False
            out[1, i] = np.inf  # its plan is NaN
            out[4:, i] = np.nan
            out[0, i] = _fmin(_fmax(0.0, lo[i]), _fmax(lo[i], hi[i]))
            continue
        # 2. vectors, into the buffers DAQP reads
        f, xs, e = vn[i, 0], vn[i, 1], vn[i, 2]
        bu, bl = vb[i, 0], vb[i, 1]
        for k in range(N):  # the free response's position error, then f = F e (as numpy)
            e[k] = (q + glob[_TIMES + k] * v) - ref[k, i]
        _matvec(F[i], N, e, f)
        a_s = par[i, _AS]
        bl[0], bu[0] = lo[i] / a_s, hi[i] / a_s
        for j in range(1, N):
            bl[j], bu[j] = par[i, _ZLO], par[i, _ZHI]
        r_i = idx[i, _ROWS]
        for r in range(r_i):
            off = rowc[i, 2, r] * q + rowc[i, 3, r] * v
            bl[N + r] = rowc[i, 0, r] - off
            bu[N + r] = rowc[i, 1, r] - off
        # 3. DAQP, hot-started from its own working set (reset after a failure)
        mask = daqp_c.UPDATE_V | daqp_c.UPDATE_D
        if idx[i, _CLEAR]:
            mask |= daqp_c.UPDATE_SENSE
            idx[i, _CLEAR] = 0
        t0 = _now(clock, which)
        _update_ldp(np.int32(mask), _ptr(idx[i, _WORK]), _ptr(idx[i, _PROB]))
        _solve(_ptr(idx[i, _RES]), _ptr(idx[i, _WORK]))
        ns += _now(clock, which) - t0
        flag = ib[i, res0 + daqp_c.RESULT_EXITFLAG]
        codes[1, i] = ib[i, res0 + daqp_c.RESULT_ITER]
        flags[1, i] = flag == -1
        code = (_SOLVED if flag == 1 or flag == 2 else _INFEASIBLE if flag == -1
                else _ITER if flag == -4 else _FAILED)
        finite = True
        for j in range(N):
            if not np.isfinite(xs[j]):
                finite = False
        z = e  # e is spent: the plan, contiguous
        for j in range(N):
            z[j] = xs[j] if code == _SOLVED or finite else np.nan
            out[4 + j, i] = z[j]
        if code != _SOLVED:
            idx[i, _CLEAR] = 1  # the next solve starts from an empty working set
            ib[i, :N + r_i] = 0
            any_infeasible |= code == _INFEASIBLE
        # 4. the plan check: [I; G] z against the bounds, absolute, then relative
        bad = False
        for j in range(N):
            if not abs(z[j]) <= _HUGE:  # NaN, inf, huge: fails, not multiplied out
                bad = True
        worst, scale = np.inf, 1.0
        if not bad:  # every term finite: plain comparisons
            gz = vb[i, 3]
            if r_i:
                _matvec(FG[i, N:], r_i, z, gz)
            worst = -np.inf
            for j in range(N):
                w = max(z[j] - bu[j], bl[j] - z[j])
                if w > worst:
                    worst = w
            for r in range(r_i):
                w = max(gz[r] - bu[N + r], bl[N + r] - gz[r])
                if w > worst:
                    worst = w
            if worst > tol:  # the relative test, ``1 + max |[I; G] z|``
                top = 0.0
                for j in range(N):
                    top = max(top, abs(z[j]))
                for r in range(r_i):
                    top = max(top, abs(gz[r]))
                scale = 1.0 + top
        ok = worst <= tol or worst <= tol * scale
        if code == _SOLVED and not ok:
            code = _PLAN
        out[1, i] = worst
        u0 = (z[0] if ok else 0.0) * a_s
        out[0, i] = _fmin(_fmax(u0, lo[i]), _fmax(lo[i], hi[i]))
        codes[0, i] = code
    # the last guard, the braking latch, the fallback
    latch = meta[_LATCH] != 0 or (any_infeasible and not viable)
    meta[_LATCH] = 1 if latch else 0
    meta[_NS] = ns
    meta[_PYBRAKE], meta[_NOUT], meta[_NFB], meta[_MAXIT], meta[_NINF] = 0, 0, 0, 0, 0
    for i in range(n):
        meta[_NINF] += flags[1, i]
        meta[_MAXIT] = max(meta[_MAXIT], codes[1, i])
        if not lo[i] <= hi[i]:
            meta[_NOUT] += 1
        flags[0, i] = codes[0, i] != _SOLVED or latch
        meta[_NFB] += flags[0, i]
        u = out[0, i]
        if codes[0, i] == _SOLVED and not (u >= lo[i] and u <= hi[i]):
            codes[0, i] = _GUARD
        if latch:
            codes[0, i] = _BRAKING
        if codes[0, i] != _SOLVED:
            if viable:
                if not lo[i] <= hi[i]:
                    meta[_PYBRAKE] = 1  # the least-violation input: Python's
                    continue
                vb_ = _stand_in(x, SF, n, i)[1]
            else:
                vb_ = x[n + i]
            out[0, i] = _fmin(_fmax(-vb_ / T, lo[i]), hi[i])


class CompiledCore:
    """The compiled step of one controller: its QP data, its DAQP workspaces, its buffers.

    Args:
        qp: The controller's condensed QPs.
        limits: Its limits.
        bounds: Its exact one-step bounds (viable modes; ``None`` in ``box``/``none`` mode):
            the first-input interval is their compiled box.
        period: ``T`` [s].
        plan_tol: The plan check's tolerance.
        settings: DAQP settings (the controller's, as :class:`~viability.mpc.daqp_.DAQPBackend`
            takes them).

    Raises:
        SolverError: DAQP rejected a QP or a setting; the core cannot run here.
    """

    def __init__(self, qp: CondensedQP, limits: RobotLimits,
                 bounds: StepBounds | None, period: float, plan_tol: float,
                 settings: Mapping[str, Any]) -> None:
        lib = daqp_c.load()
        if isinstance(lib, str):
            raise SolverError(f"the compiled MPC core cannot run: {lib}")
        from viability.mpc.daqp_ import ITER_LIMIT, ITER_PER_STAGE

        self._lib = lib
        n, N, m = qp.n, qp.horizon, qp.m
        self.n, self.horizon = n, N
        viable = bounds is not None
        L = N + m
        self.F = qp.F  # the Python path's own array: the same memory, the same BLAS path
        self.FG = np.ascontiguousarray(np.concatenate([qp.F, qp.G], axis=1))
        self.rowc = np.ascontiguousarray(np.stack([qp.cl, qp.cu, qp.cq, qp.cv], axis=1))
        if bounds is not None:  # StepBounds' own tables, compiled or not
            step = bounds._core if bounds._core is not None else StepCore(bounds)
            self.SF, self.SK = step.F, step.K
        else:
            self.SF, self.SK = np.zeros(1), np.zeros(1, np.intp)
        self.par = np.zeros((n, 5))
        self.par[:, _ZLO], self.par[:, _ZHI], self.par[:, _AS] = qp.z_lo, qp.z_hi, qp.a_scale
        self.par[:, _ALO], self.par[:, _AHI] = limits.a_min, limits.a_max
        self.idx = np.zeros((n, 5), np.int64)
        self.idx[:, _ROWS] = qp.rows
        self.glob = np.concatenate([[period, plan_tol,
                                     1.0 if viable else 0.0, float(time.CLOCK_MONOTONIC)],
                                    qp.t]).astype(np.float64)
        opts: dict[str, Any] = {"primal_tol": 1e-10}
        opts.update({k: v for k, v in settings.items() if k not in ("shift", "max_iter")})
        if "max_iter" in settings:
            opts["iter_limit"] = int(settings["max_iter"])
        opts.setdefault("iter_limit", max(ITER_LIMIT, ITER_PER_STAGE * N))
        self._opts = opts
        self._qp = qp
        words = (L + 1) // 2 * 2 + daqp_c.RESULT_WORDS  # the result 8-byte aligned
        self.vb = np.zeros((n, 4, L))
        self.vn = np.zeros((n, 3, N))
        self.ib = np.zeros((n, words), np.int32)
        self.out = np.zeros((4 + N, n))
        self.codes = np.zeros((2, n), np.int64)
        self.flags = np.zeros((2, n), np.bool_)
        self.meta = np.zeros(8, np.int64)
        self.clock = np.zeros(2, np.int64)
        self._workspaces: list[daqp_c.Workspace] = []
        self._setup()
        #: The kernel's arguments after ``x`` and ``ref``, in order.
        self.args = (self.F, self.FG, self.rowc, self.par, self.SF, self.SK, self.idx, self.glob,
                     self.vb, self.vn, self.ib, self.out, self.codes, self.flags, self.meta,
                     self.clock)
        self.warm_up(limits)

    def _setup(self) -> None:
        """Fresh DAQP workspaces (one per joint) on the buffers; empty working sets."""
        for ws in self._workspaces:
            ws.close()
        qp, N = self._qp, self.horizon
        res0 = self.ib.shape[1] - daqp_c.RESULT_WORDS
        self._workspaces = []
        self.ib[:] = 0
        for i in range(self.n):
            r = N + int(qp.rows[i])
            bu, bl, lam = self.vb[i, 0, :r], self.vb[i, 1, :r], self.vb[i, 2, :r]
            bu[:N], bl[:N] = qp.z_hi[i], qp.z_lo[i]
            bu[N:], bl[N:] = FREE, -FREE
            self.vn[i, 0] = 0.0
            try:
                ws = daqp_c.Workspace(self._lib, np.array(qp.H[i]),
                                      np.array(qp.G[i, :r - N]), self.vn[i, 0], bu, bl,
                                      self.ib[i, :r], self.vn[i, 1], lam,
                                      result=self.ib[i, res0:], settings=self._opts)
            except ValueError as e:
                raise SolverError(f"DAQP rejected the QP of joint {i}: {e}") from e
            except TypeError as e:
                raise SolverError(f"DAQP rejected solver_settings {self._opts}: {e}") from e
            self._workspaces.append(ws)
            self.idx[i, _WORK] = ws.work_address
            self.idx[i, _PROB] = ws.problem_address
            self.idx[i, _RES] = ws.result_address
        self.idx[:, _CLEAR] = 0
        self.meta[:] = 0

    def warm_up(self, limits: RobotLimits) -> None:
        """Load (or compile) the kernels and solve once, then forget that solve.

        The solve is at rest at the middle of every joint's range, towards its upper limit
        (every joint constrained); then every working set is reset (:meth:`reset`), which
        leaves each workspace as a fresh one would be (a test checks it), with its memory
        already in the caches.
        """
        x = np.concatenate([0.5 * (limits.q_min + limits.q_max), np.zeros(self.n)])
        ref = np.ascontiguousarray(np.broadcast_to(limits.q_max, (self.horizon, self.n)))
        self.run(x, ref)
        self.reset()
        self.meta[:] = 0

    def reset(self, joints: NDArray[np.intp] | None = None) -> None:
        """Forget the hot starts of ``joints`` (default all): their next solve starts empty."""
        sel = slice(None) if joints is None else joints
        self.idx[sel, _CLEAR] = 1
        self.ib[sel, :self.ib.shape[1] - daqp_c.RESULT_WORDS] = 0

    def run(self, x: NDArray[np.float64], ref: NDArray[np.float64], latch: bool = False
            ) -> bool:
        """One compiled step (results in :attr:`out`, :attr:`codes`, :attr:`meta`).

        Args:
            x: State, float64 (2 n,), C-contiguous.
            ref: Reference, float64 (N, n), C-contiguous.
            latch: The braking latch before the step (``box``/``none`` modes).

        Returns:
            False where ``x`` or ``ref`` is not finite (nothing was done).
        """
        self.meta[_LATCH] = 1 if latch else 0
        step_kernel(x, ref, *self.args)
        return not self.meta[_NAN]

    def interval(self, x: NDArray[np.float64]) -> tuple[NDArray[np.float64],
                                                        NDArray[np.float64]]:
        """The first-input interval alone (for tests): ``(lo, hi)``, each (n,)."""
        lo, hi = np.empty(self.n), np.empty(self.n)
        interval_kernel(x, self.par, self.SF, self.SK, self.glob, lo, hi)
        return lo, hi

    def close(self) -> None:
        """Free the DAQP workspaces now."""
        for ws in self._workspaces:
            ws.close()
        self._workspaces = []

