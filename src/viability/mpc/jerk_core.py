r"""The compiled step of :class:`~viability.mpc.JerkMPC`: one numba call per step, DAQP in C.

One call of :func:`jerk_step_kernel` does what :meth:`JerkMPC.step
<viability.mpc.JerkMPC.step>` does on the Python path, for every joint, with no Python object
made in between:

1. the runtime admissible jerk interval of each joint (``polytope`` mode: the compiled body of
   :meth:`JerkStepBounds.interval <viability.jerk.JerkStepBounds.interval>`,
   :func:`viability.jerk.compiled.interval_into`, on the tables of the controller's own
   :class:`~viability.jerk.compiled.JerkCore`), or the jerk limits (``box``);
2. the QP vectors, DAQP's own C update and solve, the plan check
   (:data:`~viability.mpc.jerk.PLAN_TOL`) and the clip of every joint
   (:func:`viability.mpc.kernel.solve_joints`, shared with the acceleration MPC's compiled
   step), the last guard and the braking latch (:func:`viability.mpc.kernel.settle`);
3. the braking law's jerk for every joint that falls back
   (:func:`viability.jerk.compiled.braking_jerk_one`, the numpy
   :func:`~viability.jerk.braking_jerk` of one joint; a joint outside its set included);
4. the predicted states of the plans (:meth:`JerkQP.predict <viability.mpc.JerkQP.predict>`).

The jerks, statuses and iteration counts are the Python path's: the interval, the vectors and
the braking law are its operations in its order (the cost vector by numpy's own BLAS routine),
so the first jerks are equal to the last bit on this project's machine (a test checks them to
1e-12 on closed loops); the predicted states agree to round-off (their sums are in another
order). How DAQP's C functions are called and timed: :mod:`viability.mpc.kernel`.
"""

from __future__ import annotations

import sys
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from viability.jerk import compiled
from viability.jerk.compiled import JerkCore, braking_jerk_one, interval_into
from viability.jerk.step import JerkStepBounds
from viability.limits import JerkLimits
from viability.mpc import buffers, daqp_c, kernel
from viability.mpc.buffers import f1, f2, f3, i1, source_stamp
from viability.mpc.kernel import (
    _HI,
    _LATCH,
    _LO,
    _NAN,
    _PLANS,
    _S,
    _SOLVED,
    _T,
    _U,
    _UHI,
    _ULO,
    _VIABLE,
    SHARED,
    DAQPCore,
    _matvec,
    finite_inputs,
    settle,
    shared_buffers,
    solve_joints,
)

__all__ = ["OWN", "JerkCompiledCore", "jerk_step_body", "jerk_step_kernel"]

#: Columns of ``par`` after the shared ones: the acceleration limits (the braking law's).
_AMIN, _AMAX = SHARED, SHARED + 1


#: The step's own buffers, after :data:`~viability.mpc.kernel.TABLE`'s in its address table:
#: the tables of its ``JerkStepBounds``, the prediction maps, scratch, the predicted states.
OWN: tuple[tuple[str, type, int], ...] = (
    ("JF", np.float64, 1), ("JK", np.int64, 1), ("maps", np.float64, 3), ("xs", np.float64, 2),
    ("plan", np.float64, 1), ("pred", np.float64, 3))
#: The sources :func:`jerk_step_kernel` is compiled from
#: (:func:`~viability.mpc.buffers.source_stamp`): a constant in the compiled code, compared
#: with its table's at every call.
_STAMP = source_stamp(sys.modules[__name__], kernel, buffers, compiled, daqp_c)


@njit(cache=True, nogil=True)
def jerk_step_kernel(x: NDArray[np.float64], ref: NDArray[np.float64],
                     tab: NDArray[np.int64]) -> bool:
    """One step of every joint: :func:`jerk_step_body` on the buffers of the table ``tab``.

    Args:
        x: States (n, 3).
        ref: Reference positions (N, n).
        tab: :attr:`JerkCompiledCore.table` (:data:`~viability.mpc.kernel.TABLE`, then
            :data:`OWN`, then the stamp; :mod:`viability.mpc.buffers`).

    Returns:
        False, having touched nothing, where the table's stamp is not the one this kernel was
        compiled with (:meth:`~viability.mpc.kernel.DAQPCore.load_kernel`); else True.
    """
    if tab[tab.shape[0] - 1, 0] != _STAMP:  # compiled from other sources: touch nothing
        return False
    jerk_step_body(x, ref, *shared_buffers(tab), f1(tab, 18), i1(tab, 19), f3(tab, 20),  # type: ignore[call-arg]
                   f2(tab, 21), f1(tab, 22), f3(tab, 23))
    return True


@njit(cache=True, nogil=True)
def jerk_step_body(x: NDArray[np.float64], ref: NDArray[np.float64], W: NDArray[np.float64],
                   F: NDArray[np.float64], Hinv: NDArray[np.float64],
                   G: NDArray[np.float64], fit: NDArray[np.float64],
                   basis: NDArray[np.float64], rowc: NDArray[np.float64],
                   par: NDArray[np.float64], idx: NDArray[np.int64],
                   glob: NDArray[np.float64], vb: NDArray[np.float64],
                   vn: NDArray[np.float64], ib: NDArray[np.int32], out: NDArray[np.float64],
                   codes: NDArray[np.int64], flags: NDArray[np.bool_],
                   meta: NDArray[np.int64], clock: NDArray[np.int64],
                   JF: NDArray[np.float64], JK: NDArray[np.intp],
                   maps: NDArray[np.float64], xs: NDArray[np.float64],
                   plan: NDArray[np.float64], pred: NDArray[np.float64]) -> None:
    """One step of every joint (module docstring); results in ``out``, ``codes``, ``pred``.

    :func:`jerk_step_kernel` calls it on the buffers of a :class:`JerkCompiledCore`.

    Args:
        x: States (n, 3): ``(q, q̇, q̈)`` per joint.
        ref: Reference positions (N, n).
        W: ``t`` and ``t²/2`` (2, N).
        F: The cost maps, (n, N, N).
        Hinv: The inverse Hessians, (n, N, N) (the far-reference test).
        G: The rows, (n, m, N).
        fit: Their stage combinations (:mod:`viability.mpc.stages`), (n, m, 5).
        basis: The position, velocity and acceleration maps, scaled, (3, N, N).
        rowc: Per joint ``cl, cu, C_q, C_q̇, C_q̈``, (n, 5, m).
        par: Per-joint scalars (columns of :mod:`viability.mpc.kernel`, then ``_AMIN``,
            ``_AMAX``), (n, 9).
        idx: Per-joint integers, (n, 6).
        glob: ``T, tol, viable, clock id, F transposed``.
        vb: DAQP's bound buffers (:func:`~viability.mpc.kernel.solve_joints`).
        vn: DAQP's vector buffers.
        ib: DAQP's ``sense`` and result words.
        out: Rows ``j, violation, lo, hi``, then the plans ``z`` (N rows), (4 + N, n).
        codes: Rows: status code, iterations, (2, n).
        flags: Rows: fell back, DAQP said infeasible, (2, n).
        meta: As :func:`~viability.mpc.kernel.settle` writes it; ``meta[_NAN]`` where the input
            is not finite (nothing else is done then).
        clock: Two int64 words for ``clock_gettime``.
        JF: The float table of the controller's ``JerkStepBounds`` (``JerkCore.F``).
        JK: Its integer table (``JerkCore.K``).
        maps: The prediction maps ``G_q, G_v, G_a``, (3, N, N).
        xs: Scratch (3, n): the state by component.
        plan: Scratch (N,): one joint's planned jerks.
        pred: The predicted states (N, n, 3) (written).
    """
    n = x.shape[0]
    if not finite_inputs(x, ref):
        meta[_NAN] = 1
        return
    meta[_NAN] = 0
    T = glob[_T]
    viable = glob[_VIABLE] != 0.0
    lo, hi = out[_LO], out[_HI]
    if viable:
        interval_into(JF, JK, x, out[_LO:_HI + 1])
    else:
        for i in range(n):
            lo[i], hi[i] = par[i, _ULO], par[i, _UHI]
    for i in range(n):
        xs[0, i], xs[1, i], xs[2, i] = x[i, 0], x[i, 1], x[i, 2]
    ns, any_infeasible = solve_joints(xs, ref, W, F, Hinv, G, fit, basis, rowc, par, idx, glob,
                                      vb, vn, ib, out, codes, flags, clock)
    N = plan.shape[0]
    for i in range(n):  # the plans of the joints solved (before the latch renames them)
        usable = codes[0, i] == _SOLVED
        for k in range(N):
            z = out[_PLANS + k, i]
            out[_PLANS + k, i] = z if usable and np.isfinite(z) else 0.0
    settle(out, codes, flags, meta, ns, meta[_LATCH] != 0 or (any_infeasible and not viable),
           viable)
    for i in range(n):
        if codes[0, i] != _SOLVED:  # the braking law's jerk
            out[_U, i] = braking_jerk_one(x[i, 1], x[i, 2], par[i, _ULO], par[i, _UHI],
                                          par[i, _AMIN], par[i, _AMAX], T, lo[i], hi[i])
        # the prediction: the applied jerk, then the rest of the plan
        s = par[i, _S]
        for k in range(N):
            plan[k] = out[_PLANS + k, i] * s
        plan[0] = out[_U, i]
        q, v, a = x[i, 0], x[i, 1], x[i, 2]
        col = vn[i, 2]  # spent: scratch for G @ plan
        _matvec(maps[0], N, plan, col)
        for k in range(N):
            t = W[0, k]
            pred[k, i, 0] = q + t * v + 0.5 * t * t * a + col[k]
        _matvec(maps[1], N, plan, col)
        for k in range(N):
            pred[k, i, 1] = v + W[0, k] * a + col[k]
        _matvec(maps[2], N, plan, col)
        for k in range(N):
            pred[k, i, 2] = a + col[k]


class JerkCompiledCore(DAQPCore):
    """The compiled step of one :class:`~viability.mpc.JerkMPC`: its tables, workspaces, buffers.

    Args:
        qp: The controller's :class:`~viability.mpc.JerkQP`.
        limits: Its joints' limits.
        bounds: Its jerk step bounds (``polytope`` mode; ``None`` in ``box`` mode): the first
            jerk's interval is their compiled one.
        period: ``T`` [s].
        plan_tol: The plan check's tolerance.
        settings: DAQP settings (the controller's, as
            :class:`~viability.mpc.daqp_.DAQPBackend` takes them).

    Raises:
        SolverError: DAQP rejected a QP or a setting; the core cannot run here.
    """

    def __init__(self, qp: Any, limits: Sequence[JerkLimits], bounds: JerkStepBounds | None,
                 period: float, plan_tol: float, settings: Mapping[str, Any]) -> None:
        jlo = np.array([li.j_min for li in limits])
        jhi = np.array([li.j_max for li in limits])
        W = np.stack([qp.t, 0.5 * qp.t ** 2])  # the Python path's error(): t, then t²/2
        super().__init__(qp, qp.C, W, np.stack([qp.Gq, qp.Gv, qp.Ga]), jlo, jhi,
                         bounds is not None, period, plan_tol, settings, extra=2)
        self.par[:, _AMIN] = [li.a_min for li in limits]
        self.par[:, _AMAX] = [li.a_max for li in limits]
        if bounds is not None:
            table = bounds._core if bounds._core is not None else JerkCore(bounds)
            self.JF, self.JK = table.F, table.K
        else:
            self.JF, self.JK = np.zeros(1), np.zeros(2, np.intp)
        n, N = self.n, self.horizon
        self.maps = np.ascontiguousarray(np.stack([qp.Gq, qp.Gv, qp.Ga]))
        self.x_shape: tuple[int, ...] = (n, 3)  # the jerk MPC's states: a row per joint
        self.xs = np.zeros((3, n))
        self.plan = np.zeros(N)
        self.pred = np.zeros((N, n, 3))
        #: The kernel's one argument after ``x`` and ``ref``: its buffers' address table.
        self.table = self.table_of(OWN, _STAMP)
        # the kernel loaded (compiled afresh where numba's cache is stale), then forgotten
        rest = np.zeros((n, 3))
        rest[:, 0] = [0.5 * (li.q_min + li.q_max) for li in limits]
        self.load_kernel(jerk_step_kernel, rest,
                         np.ascontiguousarray(np.broadcast_to(rest[:, 0], (N, n))))
        self.reset()
        self.meta[:] = 0

    def run(self, x: NDArray[np.float64], ref: NDArray[np.float64], latch: bool = False
            ) -> bool:
        """One compiled step (results in :attr:`out`, :attr:`codes`, :attr:`pred`).

        Args:
            x: States, float64 (n, 3), C-contiguous.
            ref: Reference, float64 (N, n), C-contiguous.
            latch: The braking latch before the step (``box`` mode).

        Returns:
            False where ``x`` or ``ref`` is not finite (nothing was done).
        """
        self.meta[_LATCH] = 1 if latch else 0
        jerk_step_kernel(x, ref, self.table)
        return not self.meta[_NAN]
