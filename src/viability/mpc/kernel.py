r"""What the compiled MPC steps share: DAQP's C calls, the per-joint solve, the workspaces.

The acceleration MPC's step (:mod:`viability.mpc.core`) and the jerk MPC's
(:mod:`viability.mpc.jerk_core`) differ in three things only: the first input's exact interval,
the braking law a joint falls back to, and the state (``(q, q̇)`` or ``(q, q̇, q̈)``). Everything
between, for every joint, is here, written once:

* :func:`solve_joints` — the QP vectors (:meth:`~viability.mpc.qp.BatchQP.vectors`: the free
  response's position error, ``f = F e``, the row bounds ``c - C x₀``, the first input's
  interval in ``z``) written in place into the buffers each joint's DAQP problem points at; DAQP's
  own ``daqp_update_ldp`` and ``daqp_solve`` on each joint's workspace, hot-started from its own
  working set (reset after a failed solve, as :class:`~viability.mpc.daqp_.DAQPBackend` does);
  the plan check (the plan's largest violation of ``[I; G] z`` against its bounds, absolute, then
  relative to ``1 + max |[I; G] z|``; ``G z`` from each row's stage combination,
  :mod:`viability.mpc.stages`: a few numbers per row instead of its ``N`` entries, or ``G``
  itself for a joint whose rows do not all fit); the first input clipped to its interval;
* :func:`settle` — the last guard, the braking latch and the step's counts;
* :class:`DAQPCore` — one DAQP workspace per joint on buffers packed for the kernels, their
  reset, the settings (:class:`~viability.mpc.daqp_.DAQPBackend`'s, so that both paths take the
  same iterations).

**How the C functions are called.** Each is declared to numba as an external function
(``numba.types.ExternalFunction``) whose symbol is registered with LLVM
(``llvmlite.binding.add_symbol``) at the address ``ctypes`` finds in daqp's shared object,
under a name of our own. The compiled code refers to the symbol by name, so the kernels are
cached on disk (``cache=True``: no compilation in a later process) and resolved against the
address of this process when they are loaded; pointers are made from the buffers' addresses by
an ``inttoptr`` intrinsic (:func:`_ptr`). Importing this module registers the symbols; it is
imported only once :func:`viability.mpc.daqp_c.load` has checked the installed daqp.

**Time.** :func:`solve_joints` reads ``clock_gettime(CLOCK_MONOTONIC)`` around each joint's
update and solve; their sum is the step's ``solver_time_s``: DAQP's own C time, the floor of a
step.

**One argument.** The step kernels take the state, the reference and one table of their
buffers' addresses (:mod:`viability.mpc.buffers`), not the buffers themselves: numba's
dispatcher types every argument of every call.

Numba's disk cache keys a kernel on its own file only. The step kernels compare a checksum of
the sources they were compiled from (this module among them) with their table's and are
compiled afresh at construction where the two differ (:meth:`DAQPCore.load_kernel`); other
kernels that call into an edited module run the old code until its callers' ``__pycache__`` is
cleared (an installed release rewrites every file).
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
from viability.errors import SolverError
from viability.mpc import daqp_c
from viability.mpc.buffers import address_table, b2, f1, f2, f3, i1, i2, w2
from viability.mpc.config import CORE_STATUSES
from viability.mpc.qp import BatchQP
from viability.mpc.rescale import FAR_RATIO, far_test
from viability.mpc.stages import stage_rows

__all__ = ["CODES", "TABLE", "DAQPCore", "settle", "shared_buffers", "solve_joints"]

#: Joint status codes of the kernels, in the order of their names (``CODES[code]``).
CODES = CORE_STATUSES
_SOLVED, _INFEASIBLE, _ITER, _FAILED, _PLAN, _OUTSIDE, _GUARD, _BRAKING, _FAR = range(9)
#: Columns of the per-joint scalars ``par``: input limits in ``z``, the input scale ``s``
#: (``u = s z``), the input limits [rad/s² or rad/s³], ``‖H⁻¹‖∞ / box`` and the box (the
#: far-reference test of :class:`~viability.mpc.daqp_.DAQPBackend`); a step's own columns
#: follow (from ``SHARED``).
_ZLO, _ZHI, _S, _ULO, _UHI, _HN, _BOX = range(7)
SHARED = 7
#: Columns of the per-joint integers ``idx``: the DAQP workspace, problem and result
#: addresses, the real row count, the hot-start flag, whether the rows are stage combinations
#: (:mod:`viability.mpc.stages`).
_WORK, _PROB, _RES, _ROWS, _CLEAR, _FIT = range(6)
#: Entries of ``glob``: T, the plan tolerance, viable (1.0/0.0), clock id, whether ``F`` holds
#: each cost map's transpose (1.0: the map is column-major, as the Python path's array is).
_T, _TOL, _VIABLE, _CLOCK, _FCOLS = range(5)
#: Entries of ``meta`` (int64): C time [ns], braking latch in/out, a joint needs Python braking,
#: the input was not finite, joints outside, joints that fell back, largest iteration count,
#: joints DAQP called infeasible, joints to retry on the Python path (a failed solve or a far
#: reference, :func:`settle`).
_NS, _LATCH, _PYBRAKE, _NAN, _NOUT, _NFB, _MAXIT, _NINF, _NRETRY = range(9)
#: Rows of ``out`` before the plans: the applied input, the plan's violation, the interval.
_U, _VIOL, _LO, _HI, _PLANS = range(5)
_HUGE = 1e150

# -- the C functions, by names of our own --------------------------------------------------

_NAMES = {"daqp_update_ldp": "viability_daqp_update_ldp", "daqp_solve": "viability_daqp_solve"}
_update_ldp: Any = types.ExternalFunction(_NAMES["daqp_update_ldp"],
                                          types.int32(types.int32, types.voidptr, types.voidptr))
_solve: Any = types.ExternalFunction(_NAMES["daqp_solve"],
                                     types.void(types.voidptr, types.voidptr))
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
def finite_inputs(x: NDArray[np.float64], ref: NDArray[np.float64]) -> bool:
    """Whether every entry of the state and the reference is finite."""
    for v in x.ravel():
        if not np.isfinite(v):
            return False
    for v in ref.ravel():
        if not np.isfinite(v):
            return False
    return True


@njit(cache=True, nogil=True)
def _stage_values(fit: NDArray[np.float64], basis: NDArray[np.float64], rows: int,
                  z: NDArray[np.float64], resp: NDArray[np.float64],
                  gz: NDArray[np.float64]) -> None:
    """``gz[:rows] = G z`` of one joint from its stage combinations.

    Args:
        fit: Per row ``[s, c_1, c_2, c_3, c_next]``, (m, 5) (``DAQPCore.fit``).
        basis: The maps ``B_b``, (nb, N, N), nb ≤ 3, lower triangular.
        rows: The joint's real rows.
        z: The plan (N,).
        resp: Scratch (4, N): the responses ``B_b z`` (zero past ``nb``), then ``z[s + 1]``.
        gz: ``G z`` (written).
    """
    nb, N = basis.shape[0], z.shape[0]
    if rows == 0:
        return
    for b in range(3):
        for k in range(N):
            acc = 0.0
            if b < nb:
                for j in range(k + 1):
                    acc += basis[b, k, j] * z[j]
            resp[b, k] = acc
    for k in range(N - 1):
        resp[3, k] = z[k + 1]
    resp[3, N - 1] = 0.0
    for r in range(rows):
        s = int(fit[r, 0])
        gz[r] = (fit[r, 1] * resp[0, s] + fit[r, 2] * resp[1, s] + fit[r, 3] * resp[2, s]
                 + fit[r, 4] * resp[3, s])


@njit(cache=True, nogil=True)
def _row_violation(worst: float, gz: NDArray[np.float64], bl: NDArray[np.float64],
                   bu: NDArray[np.float64], N: int, rows: int) -> float:
    """``max(worst, max_r max(gz_r - ru_r, rl_r - gz_r))`` (``bl``, ``bu``: ``[lb, rl]``, ...)."""
    for r in range(rows):
        w = max(gz[r] - bu[N + r], bl[N + r] - gz[r])
        if w > worst:
            worst = w
    return worst


@njit(cache=True, nogil=True)
def _not_solved(out: NDArray[np.float64], codes: NDArray[np.int64], flags: NDArray[np.bool_],
                i: int, code: int, N: int) -> None:
    """Joint ``i`` left unsolved with status ``code``.

    No iterations, plan NaN, violation inf, ``u`` the Python path's clip of 0 to its interval
    (the braking law replaces it).
    """
    codes[0, i], codes[1, i], flags[1, i] = code, 0, False
    out[_VIOL, i] = np.inf
    out[_PLANS:_PLANS + N, i] = np.nan
    lo, hi = out[_LO, i], out[_HI, i]
    out[_U, i] = _fmin(_fmax(0.0, lo), _fmax(lo, hi))


@njit(cache=True, nogil=True)
def solve_joints(xs: NDArray[np.float64], ref: NDArray[np.float64], W: NDArray[np.float64],
                 F: NDArray[np.float64], Hinv: NDArray[np.float64], G: NDArray[np.float64],
                 fit: NDArray[np.float64], basis: NDArray[np.float64], rowc: NDArray[np.float64],
                 par: NDArray[np.float64], idx: NDArray[np.int64], glob: NDArray[np.float64],
                 vb: NDArray[np.float64], vn: NDArray[np.float64], ib: NDArray[np.int32],
                 out: NDArray[np.float64], codes: NDArray[np.int64], flags: NDArray[np.bool_],
                 clock: NDArray[np.int64]) -> tuple[int, bool]:
    """Vectors, DAQP, plan check and clip of every joint whose interval ``out[2:4]`` is not empty.

    Args:
        xs: The state, one row per component, (d, n): ``q``, ``q̇`` (and ``q̈``).
        ref: Reference positions (N, n).
        W: Free-response weights of the components after ``q``, (d - 1, N): the position
            error is ``e_k = ((q + W[0, k] q̇) + W[1, k] q̈) - ref[k]``, in that order.
        F: The cost maps ``f = F[i] e``, (n, N, N) (the Python path's own array), or their
            transposes where ``glob`` says so.
        Hinv: The inverse Hessians, (n, N, N): a joint whose unconstrained minimiser lies more
            than :data:`~viability.mpc.rescale.FAR_RATIO` input boxes away is ``"far"``, not
            solved here (the caller hands the step to the Python path, which solves it
            exactly; the test is :class:`~viability.mpc.daqp_.DAQPBackend`'s).
        G: The padded rows, (n, m, N) (the Python path's own array): the plan check of a
            joint whose rows are not stage combinations (``idx[i, _FIT]`` 0).
        fit: Per joint and row ``[s, c_1, c_2, c_3, c_next]``
            (:class:`~viability.mpc.stages.StageRows`), (n, m, 5): the plan check of the
            other joints, ``g_r z = Σ_b c_b (B_b z)[s] + c_next z[s + 1]``.
        basis: The maps ``B_b``, (nb, N, N), nb ≤ 3, lower triangular.
        rowc: Per joint ``cl, cu`` then the state coefficients ``C`` of each component,
            (n, 2 + d, m): rows read ``cl - C x₀ ≤ G z ≤ cu - C x₀``, ``C x₀`` summed in
            component order.
        par: Per-joint scalars (columns ``_ZLO`` ...).
        idx: Per-joint integers (columns ``_WORK`` ...).
        glob: ``T, tol, viable, clock id, F transposed``.
        vb: Per joint DAQP's ``bupper``, ``blower``, ``lam``, then ``G z``, (n, 4, N + m).
        vn: Per joint DAQP's ``f``, its solution ``x``, then ``e`` (the plan after), then
            scratch for the plan check (4 rows), (n, 7, N).
        ib: Per joint DAQP's ``sense`` then its ``DAQPResult`` (int32 words), (n, w).
        out: Rows ``u, violation, lo, hi``, then the plans ``z`` (N rows), then a step's own
            rows (left alone), (4 + N + tail, n): ``lo`` and ``hi`` (the first input's
            interval, in the input's units) are read, ``u``, the violation and the plans
            written. A joint with an empty interval is ``"outside"``: plan NaN, violation inf,
            ``u`` the Python path's clip of 0 (its braking law replaces it).
        codes: Rows: status code (:data:`CODES`), iterations, (2, n) (written).
        flags: Row 1: DAQP said infeasible, (2, n) (written).
        clock: Two int64 words for ``clock_gettime``.

    Returns:
        ``(DAQP's C time [ns], whether some joint was called infeasible)``.
    """
    d, n = xs.shape
    N = vn.shape[2]
    tol = glob[_TOL]
    which = int(glob[_CLOCK])
    res0 = ib.shape[1] - daqp_c.RESULT_WORDS
    lo, hi = out[_LO], out[_HI]
    ns = 0
    any_infeasible = False
    for i in range(n):
        q = xs[0, i]
        if not lo[i] <= hi[i]:  # outside its set: not solved
            _not_solved(out, codes, flags, i, _OUTSIDE, N)
            continue
        # vectors, into the buffers DAQP reads
        f, xsol, e = vn[i, 0], vn[i, 1], vn[i, 2]
        bu, bl = vb[i, 0], vb[i, 1]
        for k in range(N):  # the free response's position error, then f = F e (as numpy)
            s = q
            for c in range(1, d):
                s = s + W[c - 1, k] * xs[c, i]
            e[k] = s - ref[k, i]
        if glob[_FCOLS] != 0.0:  # column-major maps: the dgemv numpy's matmul calls on them
            _matvec(F[i].T, N, e, f)
        else:
            _matvec(F[i], N, e, f)
        top = 0.0
        for k in range(N):
            top = max(top, abs(f[k]))
        if par[i, _HN] * top > FAR_RATIO:  # the bound first, then the exact ratio
            hf = vb[i, 3]
            _matvec(Hinv[i], N, f, hf)
            top = 0.0
            for k in range(N):
                top = max(top, abs(hf[k]))
            if top / par[i, _BOX] > FAR_RATIO:
                _not_solved(out, codes, flags, i, _FAR, N)
                continue
        scale = par[i, _S]
        bl[0], bu[0] = lo[i] / scale, hi[i] / scale
        for j in range(1, N):
            bl[j], bu[j] = par[i, _ZLO], par[i, _ZHI]
        r_i = idx[i, _ROWS]
        for r in range(r_i):
            off = rowc[i, 2, r] * q
            for c in range(1, d):
                off += rowc[i, 2 + c, r] * xs[c, i]
            bl[N + r] = rowc[i, 0, r] - off
            bu[N + r] = rowc[i, 1, r] - off
        if idx[i, _WORK] == 0:  # its workspace was freed (DAQPCore.close): no solve
            _not_solved(out, codes, flags, i, _FAILED, N)
            continue
        # DAQP, hot-started from its own working set (reset after a failure)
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
            if not np.isfinite(xsol[j]):
                finite = False
        z = e  # e is spent: the plan, contiguous
        for j in range(N):
            z[j] = xsol[j] if code == _SOLVED or finite else np.nan
            out[_PLANS + j, i] = z[j]
        if code != _SOLVED:
            idx[i, _CLEAR] = 1  # the next solve starts from an empty working set
            ib[i, :N + r_i] = 0
            any_infeasible |= code == _INFEASIBLE
        # the plan check: [I; G] z against the bounds, absolute, then relative
        bad = False
        for j in range(N):
            if not abs(z[j]) <= _HUGE:  # NaN, inf, huge: fails, not multiplied out
                bad = True
        worst, size = np.inf, 1.0
        if not bad:  # every term finite: plain comparisons
            gz = vb[i, 3]
            worst = -np.inf
            for j in range(N):
                w = max(z[j] - bu[j], bl[j] - z[j])
                if w > worst:
                    worst = w
            if idx[i, _FIT]:  # G z from the stage combinations
                _stage_values(fit[i], basis, r_i, z, vn[i, 3:], gz)
            elif r_i:
                _matvec(G[i], r_i, z, gz)
            worst = _row_violation(worst, gz, bl, bu, N, r_i)
            if worst > tol:  # the relative test, ``1 + max |[I; G] z|``
                top = 0.0
                for j in range(N):
                    top = max(top, abs(z[j]))
                for r in range(r_i):
                    top = max(top, abs(gz[r]))
                size = 1.0 + top
        ok = worst <= tol or worst <= tol * size
        if code == _SOLVED and not ok:
            code = _PLAN
        out[_VIOL, i] = worst
        u0 = (z[0] if ok else 0.0) * scale
        out[_U, i] = _fmin(_fmax(u0, lo[i]), _fmax(lo[i], hi[i]))
        codes[0, i] = code
    return ns, any_infeasible


#: The buffers every step kernel's address table starts with (:class:`DAQPCore`'s), in the
#: order its body takes them after ``x`` and ``ref``: ``(name, dtype, ndim)``
#: (:mod:`viability.mpc.buffers`); a step's own tables follow.
TABLE: tuple[tuple[str, type, int], ...] = (
    ("W", np.float64, 2), ("F", np.float64, 3), ("Hinv", np.float64, 3), ("G", np.float64, 3),
    ("fit", np.float64, 3), ("basis", np.float64, 3), ("rowc", np.float64, 3),
    ("par", np.float64, 2), ("idx", np.int64, 2), ("glob", np.float64, 1),
    ("vb", np.float64, 3), ("vn", np.float64, 3), ("ib", np.int32, 2), ("out", np.float64, 2),
    ("codes", np.int64, 2), ("flags", np.bool_, 2), ("meta", np.int64, 1),
    ("clock", np.int64, 1))


@njit(cache=True, nogil=True)
def shared_buffers(tab: NDArray[np.int64]) -> tuple[Any, ...]:
    """The arrays of the first rows of an address table (:data:`TABLE`), in its order."""
    return (f2(tab, 0), f3(tab, 1), f3(tab, 2), f3(tab, 3), f3(tab, 4), f3(tab, 5), f3(tab, 6),
            f2(tab, 7), i2(tab, 8), f1(tab, 9), f3(tab, 10), f3(tab, 11), w2(tab, 12),
            f2(tab, 13), i2(tab, 14), b2(tab, 15), i1(tab, 16), i1(tab, 17))


@njit(cache=True, nogil=True)
def settle(out: NDArray[np.float64], codes: NDArray[np.int64], flags: NDArray[np.bool_],
           meta: NDArray[np.int64], ns: int, latch: bool, viable: bool) -> None:
    """The last guard, the braking latch and the counts, after :func:`solve_joints`.

    A solved joint whose ``u`` is not inside its interval (a fault between the clip and here)
    becomes ``"guard"``; with the latch on, every joint is ``"braking"``. ``flags[0]``: which
    joints fall back (not solved, or the latch); the caller puts its braking law there (every
    joint whose code is not ``"solved"``). ``meta[_NRETRY]``: joints whose reference is far,
    and in a viable mode (``viable``) joints whose solve failed, counted before the latch
    renames them: the caller hands such a step to the Python path, whose DAQP adapter solves
    them with a scaled cost and certifies the answer. (In ``box``/``none`` modes a failed
    solve stands as DAQP reported it; the Python path would first try that scaled solve.)
    """
    n = out.shape[1]
    lo, hi = out[_LO], out[_HI]
    meta[_LATCH] = 1 if latch else 0
    meta[_NS] = ns
    meta[_PYBRAKE], meta[_NOUT], meta[_NFB], meta[_MAXIT], meta[_NINF] = 0, 0, 0, 0, 0
    meta[_NRETRY] = 0
    for i in range(n):
        c = codes[0, i]
        meta[_NRETRY] += c == _FAR or (viable and (c == _INFEASIBLE or c == _ITER
                                                   or c == _FAILED or c == _PLAN))
        meta[_NINF] += flags[1, i]
        meta[_MAXIT] = max(meta[_MAXIT], codes[1, i])
        if not lo[i] <= hi[i]:
            meta[_NOUT] += 1
        u = out[_U, i]
        if c == _SOLVED and not (u >= lo[i] and u <= hi[i]):
            codes[0, i] = _GUARD
        flags[0, i] = codes[0, i] != _SOLVED or latch
        meta[_NFB] += flags[0, i]
        if latch:
            codes[0, i] = _BRAKING


class DAQPCore:
    """One DAQP workspace per joint on buffers packed for the kernels, and the step's tables.

    Args:
        qp: The controller's condensed QPs (any :class:`~viability.mpc.qp.BatchQP`).
        C: Per joint and row the coefficients of each state component, (n, m, d).
        W: Free-response weights of the components after ``q``, (d - 1, N)
            (:func:`solve_joints`).
        maps: The horizon's maps of the predicted states from the inputs (position,
            velocity ...), (nb, N, N): the plan check evaluates each row from them
            (:mod:`viability.mpc.stages`), each scaled to a largest entry of 1.
        u_lo: Input limits per joint, lower (n,) [rad/s² or rad/s³].
        u_hi: Upper.
        viable: Whether the first input's interval is a set's (else the input limits).
        period: ``T`` [s].
        plan_tol: The plan check's tolerance.
        settings: DAQP settings (the controller's, as :class:`~viability.mpc.daqp_.DAQPBackend`
            takes them).
        tail: Rows of ``out`` after the plans (a step's own record).
        extra: Columns of ``par`` after the shared ones (``SHARED`` on: a step's own
            per-joint scalars).

    Raises:
        SolverError: DAQP rejected a QP or a setting; the core cannot run here.
    """

    def __init__(self, qp: BatchQP, C: NDArray[np.float64], W: NDArray[np.float64],
                 maps: NDArray[np.float64], u_lo: NDArray[np.float64],
                 u_hi: NDArray[np.float64], viable: bool, period: float, plan_tol: float,
                 settings: Mapping[str, Any], tail: int = 0, extra: int = 0) -> None:
        lib = daqp_c.load()
        if isinstance(lib, str):
            raise SolverError(f"the compiled MPC core cannot run: {lib}")
        from viability.mpc.daqp_ import ITER_LIMIT, ITER_PER_STAGE

        self._lib = lib
        n, N, m = qp.n, qp.horizon, qp.m
        self.n, self.horizon = n, N
        #: The shapes of a step's state (stacked components, ``(d n,)``) and reference.
        self.x_shape: tuple[int, ...] = (C.shape[2] * n,)
        self.ref_shape: tuple[int, ...] = (N, n)
        L = N + m
        # The Python path's own cost maps, the same memory and the same BLAS call: each map
        # column-major (both builders') is handed to the kernel as its C-contiguous transpose.
        cols = not qp.F.flags.c_contiguous and qp.F.transpose(0, 2, 1).flags.c_contiguous
        self.F = qp.F.transpose(0, 2, 1) if cols else np.ascontiguousarray(qp.F)
        self.G = qp.G  # the Python path's own rows (a joint the stage fit does not cover)
        if not 1 <= len(maps) <= 3:
            raise ValueError(f"maps must hold 1 to 3 maps (the plan check's), got {len(maps)}")
        self.basis = np.ascontiguousarray([b / np.abs(b).max() for b in maps], dtype=np.float64)
        stages = stage_rows(qp.G, qp.rows, self.basis)
        nb = len(self.basis)
        #: Per joint and row ``[s, c_1, c_2, c_3, c_next]`` (:func:`_stage_values`), (n, m, 5).
        self.fit = np.zeros((n, m, 5))
        self.fit[:, :, 0] = stages.stage
        self.fit[:, :, 1:1 + nb] = stages.coef[:, :, :nb]
        self.fit[:, :, 4] = stages.coef[:, :, nb]
        self.rowc = np.ascontiguousarray(np.concatenate(
            [qp.cl[:, None, :], qp.cu[:, None, :], np.moveaxis(C, 2, 1)], axis=1))
        self.W = np.ascontiguousarray(W, dtype=np.float64)
        self.par = np.zeros((n, SHARED + extra))
        self.par[:, _ZLO], self.par[:, _ZHI], self.par[:, _S] = qp.z_lo, qp.z_hi, qp.input_scale
        self.par[:, _ULO], self.par[:, _UHI] = u_lo, u_hi
        far = far_test(qp.H, qp.z_lo, qp.z_hi)  # DAQPBackend's own test
        self.Hinv = far.hinv
        self.par[:, _HN], self.par[:, _BOX] = far.hinv_norm, far.box
        self.idx = np.zeros((n, 6), np.int64)
        self.idx[:, _ROWS] = qp.rows
        self.idx[:, _FIT] = stages.ok
        self.glob = np.array([period, plan_tol, 1.0 if viable else 0.0,
                              float(time.CLOCK_MONOTONIC), 1.0 if cols else 0.0],
                             dtype=np.float64)
        opts: dict[str, Any] = {"primal_tol": 1e-10}
        opts.update({k: v for k, v in settings.items() if k not in ("shift", "max_iter")})
        if "max_iter" in settings:
            opts["iter_limit"] = int(settings["max_iter"])
        opts.setdefault("iter_limit", max(ITER_LIMIT, ITER_PER_STAGE * N))
        self._opts = opts
        self._qp = qp
        words = (L + 1) // 2 * 2 + daqp_c.RESULT_WORDS  # the result 8-byte aligned
        self.vb = np.zeros((n, 4, L))
        self.vn = np.zeros((n, 7, N))
        self.ib = np.zeros((n, words), np.int32)
        self.out = np.zeros((_PLANS + N + tail, n))
        self.codes = np.zeros((2, n), np.int64)
        self.flags = np.zeros((2, n), np.bool_)
        self.meta = np.zeros(9, np.int64)
        self.clock = np.zeros(2, np.int64)
        self._workspaces: list[daqp_c.Workspace] = []
        self._setup()
        #: The step kernel's address table (:meth:`table_of`; made by the step's own core).
        self.table = np.zeros((0, 4), np.int64)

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

    def table_of(self, own: tuple[tuple[str, type, int], ...], stamp: int
                 ) -> NDArray[np.int64]:
        """The kernel's one argument: :data:`TABLE`'s buffers, the step's ``own``, ``stamp``."""
        return address_table([(name, getattr(self, name), dtype, ndim)
                              for name, dtype, ndim in TABLE + own], stamp)

    def load_kernel(self, kernel: Any, x: NDArray[np.float64], ref: NDArray[np.float64]
                    ) -> None:
        """Run ``kernel`` once on ``x``, ``ref`` and :attr:`table`, recompiling it if it must.

        A kernel returns False, touching nothing, where it was compiled from other sources than
        the table's stamp says (:mod:`viability.mpc.buffers`: numba's cache held one built
        before a module it calls was edited); it is then compiled afresh from the sources
        loaded (and cached again).

        Raises:
            SolverError: The kernel still refuses the table.
        """
        if kernel(x, ref, self.table):
            return
        kernel.recompile()
        if not kernel(x, ref, self.table):
            raise SolverError(f"the compiled step {kernel.__name__} refuses its buffers' table "
                              "even compiled afresh")

    def reset(self, joints: NDArray[np.intp] | None = None) -> None:
        """Forget the hot starts of ``joints`` (default all): their next solve starts empty."""
        sel = slice(None) if joints is None else joints
        self.idx[sel, _CLEAR] = 1
        self.ib[sel, :self.ib.shape[1] - daqp_c.RESULT_WORDS] = 0

    def close(self) -> None:
        """Free the DAQP workspaces now; a later step solves nothing (every joint ``"failed"``)."""
        self.idx[:, _WORK:_RES + 1] = 0  # no address of freed memory stays behind
        for ws in self._workspaces:
            ws.close()
        self._workspaces = []
