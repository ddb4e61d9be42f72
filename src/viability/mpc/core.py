r"""The compiled step of :class:`~viability.mpc.JointSpaceMPC`: one numba call per step, DAQP in C.

One call of :func:`step_kernel` does what the Python path's four stages do
(:mod:`viability.mpc.controller`), for every joint, with no Python object made in between:

1. the exact first-input interval of each joint (the controller's
   :meth:`~viability.certify.StepBounds.acceleration_box` itself: its compiled body,
   :func:`viability.certify.compiled.joint_box`, on the tables of its
   :class:`~viability.certify.compiled.StepCore`), or the acceleration limits in
   ``box``/``none`` mode;
2. the QP vectors, DAQP's own C update and solve, the plan check and the clip of every joint
   (:func:`viability.mpc.kernel.solve_joints`, shared with the jerk MPC's compiled step);
3. the last guard and the braking latch (:func:`viability.mpc.kernel.settle`), then the braking
   fallback: maximum deceleration towards rest, clipped to the interval.

A joint that starts outside its set in a viable mode (an empty interval) needs the braking law's
least-violation input (:func:`~viability.certify.braking_acceleration`): the kernel says so and
the controller computes it in Python, the only step that leaves the compiled code.

How DAQP's C functions are called and timed: :mod:`viability.mpc.kernel`.
"""

from __future__ import annotations

import sys
from collections.abc import Mapping
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from viability.certify import compiled
from viability.certify.compiled import _XHI_Q, _XHI_V, _XLO_Q, _XLO_V, StepCore, joint_box
from viability.certify.step import StepBounds
from viability.limits import RobotLimits
from viability.mpc import buffers, config, daqp_c, kernel
from viability.mpc.buffers import f1, i1, source_stamp
from viability.mpc.build import CondensedQP
from viability.mpc.config import RECORD_TAIL
from viability.mpc.kernel import (
    _HI,
    _LATCH,
    _LO,
    _NAN,
    _PYBRAKE,
    _SOLVED,
    _T,
    _U,
    _UHI,
    _ULO,
    _VIABLE,
    CODES,
    DAQPCore,
    _fmax,
    _fmin,
    finite_inputs,
    settle,
    shared_buffers,
    solve_joints,
)

__all__ = ["CODES", "OWN", "CompiledCore", "step_body", "step_kernel"]

#: Rows of ``out`` after the plans (:data:`~viability.mpc.config.RECORD_TAIL`): with them
#: ``out`` is the step's whole record, which the controller copies once.
_ITERS, _FELL, _INFEAS, _APPLIED, _XQ, _XV = range(len(RECORD_TAIL))
_TAIL = len(RECORD_TAIL)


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
            lo[i], hi[i] = par[i, _ULO], par[i, _UHI]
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


#: The step's own buffers, after :data:`~viability.mpc.kernel.TABLE`'s in its address table:
#: the tables of its ``StepBounds``.
OWN: tuple[tuple[str, type, int], ...] = (("SF", np.float64, 1), ("SK", np.int64, 1))
#: The sources :func:`step_kernel` is compiled from (:func:`~viability.mpc.buffers.source_stamp`):
#: a constant in the compiled code, compared with its table's at every call.
_STAMP = source_stamp(sys.modules[__name__], kernel, buffers, compiled, daqp_c, config)


@njit(cache=True, nogil=True)
def step_kernel(x: NDArray[np.float64], ref: NDArray[np.float64],
                tab: NDArray[np.int64]) -> bool:
    """One step of every joint: :func:`step_body` on the buffers of the address table ``tab``.

    Args:
        x: Stacked state (2 n,).
        ref: Reference positions (N, n).
        tab: :attr:`CompiledCore.table` (:data:`~viability.mpc.kernel.TABLE`, then :data:`OWN`,
            then the stamp; :mod:`viability.mpc.buffers`).

    Returns:
        False, having touched nothing, where the table's stamp is not the one this kernel was
        compiled with (:meth:`~viability.mpc.kernel.DAQPCore.load_kernel`); else True.
    """
    if tab[tab.shape[0] - 1, 0] != _STAMP:  # compiled from other sources: touch nothing
        return False
    step_body(x, ref, *shared_buffers(tab), f1(tab, 18), i1(tab, 19))  # type: ignore[call-arg]
    return True


@njit(cache=True, nogil=True)
def step_body(x: NDArray[np.float64], ref: NDArray[np.float64], W: NDArray[np.float64],
              F: NDArray[np.float64], Hinv: NDArray[np.float64], G: NDArray[np.float64],
              fit: NDArray[np.float64], basis: NDArray[np.float64], rowc: NDArray[np.float64],
              par: NDArray[np.float64], idx: NDArray[np.int64], glob: NDArray[np.float64],
              vb: NDArray[np.float64], vn: NDArray[np.float64], ib: NDArray[np.int32],
              out: NDArray[np.float64], codes: NDArray[np.int64], flags: NDArray[np.bool_],
              meta: NDArray[np.int64], clock: NDArray[np.int64], SF: NDArray[np.float64],
              SK: NDArray[np.intp]) -> None:
    """One step of every joint (module docstring); results in ``out``, ``codes``, ``meta``.

    :func:`step_kernel` calls it on the buffers of a :class:`CompiledCore`.

    Args:
        x: Stacked state (2 n,).
        ref: Reference positions (N, n).
        W: The prediction times ``t`` as (1, N).
        F: The cost maps, (n, N, N).
        Hinv: The inverse Hessians, (n, N, N) (the far-reference test).
        G: The rows, (n, m, N).
        fit: Their stage combinations (:mod:`viability.mpc.stages`), (n, m, 5).
        basis: The position and velocity maps, scaled, (2, N, N).
        rowc: Per joint ``cl, cu, cq, cv``, (n, 4, m).
        par: Per-joint scalars (columns of :mod:`viability.mpc.kernel`), (n, 7).
        idx: Per-joint integers, (n, 6).
        glob: ``T, tol, viable, clock id, F transposed``.
        vb: DAQP's bound buffers (:func:`~viability.mpc.kernel.solve_joints`).
        vn: DAQP's vector buffers.
        ib: DAQP's ``sense`` and result words.
        out: Rows ``u, violation, lo, hi``, then the plans ``z`` (N rows), then the rows of
            :data:`~viability.mpc.config.RECORD_TAIL`, (4 + N + 6, n) (written): the step's
            whole record, in one array.
        codes: Rows: status code (``CODES``), iterations, (2, n) (written).
        flags: Rows: fell back, DAQP said infeasible, (2, n) (written).
        meta: C time [ns], the braking latch (read and written), a joint needs Python's
            braking, the input is not finite (nothing else is done then), joints outside,
            joints that fell back, the largest iteration count, joints DAQP called infeasible,
            joints to retry on the Python path (:func:`~viability.mpc.kernel.settle`).
        clock: Two int64 words for ``clock_gettime``.
        SF: The float table of the controller's ``StepBounds`` (``StepCore.F``).
        SK: Its integer table (``StepCore.K``).
    """
    n = x.shape[0] // 2
    if not finite_inputs(x, ref):
        meta[_NAN] = 1
        return
    meta[_NAN] = 0
    T = glob[_T]
    viable = glob[_VIABLE] != 0.0
    lo, hi = out[_LO], out[_HI]
    interval_kernel(x, par, SF, SK, glob, lo, hi)
    ns, any_infeasible = solve_joints(x.reshape((2, n)), ref, W, F, Hinv, G, fit, basis, rowc,
                                      par, idx, glob, vb, vn, ib, out, codes, flags, clock)
    settle(out, codes, flags, meta, ns, meta[_LATCH] != 0 or (any_infeasible and not viable),
           viable)
    for i in range(n):  # the fallback: maximum deceleration towards rest
        if codes[0, i] == _SOLVED:
            continue
        if viable:
            if not lo[i] <= hi[i]:
                meta[_PYBRAKE] = 1  # the least-violation input: Python's
                continue
            vb_ = _stand_in(x, SF, n, i)[1]
        else:
            vb_ = x[n + i]
        out[_U, i] = _fmin(_fmax(-vb_ / T, lo[i]), hi[i])
    tail = out.shape[0] - _TAIL
    for i in range(n):  # the rest of the record
        out[tail + _ITERS, i] = codes[1, i]
        out[tail + _FELL, i] = flags[0, i]
        out[tail + _INFEAS, i] = flags[1, i]
        out[tail + _APPLIED, i] = out[_U, i]
        out[tail + _XQ, i] = x[i]
        out[tail + _XV, i] = x[n + i]


class CompiledCore(DAQPCore):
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
        super().__init__(qp, np.stack([qp.cq, qp.cv], axis=2), qp.t[None, :],
                         np.stack([qp.Gq, qp.Gv]), limits.a_min, limits.a_max,
                         bounds is not None, period, plan_tol, settings, tail=_TAIL)
        if bounds is not None:  # StepBounds' own tables, compiled or not
            step = bounds._core if bounds._core is not None else StepCore(bounds)
            self.SF, self.SK = step.F, step.K
        else:
            self.SF, self.SK = np.zeros(1), np.zeros(1, np.intp)
        #: The kernel's one argument after ``x`` and ``ref``: its buffers' address table.
        self.table = self.table_of(OWN, _STAMP)
        self.warm_up(limits)

    def warm_up(self, limits: RobotLimits) -> None:
        """Load (or compile) the kernels and solve once, then forget that solve.

        The solve is at rest at the middle of every joint's range, towards its upper limit
        (every joint constrained); then every working set is reset (:meth:`reset`), which
        leaves each workspace as a fresh one would be (a test checks it), with its memory
        already in the caches.
        """
        x = np.concatenate([0.5 * (limits.q_min + limits.q_max), np.zeros(self.n)])
        ref = np.ascontiguousarray(np.broadcast_to(limits.q_max, (self.horizon, self.n)))
        self.meta[_LATCH] = 0
        self.load_kernel(step_kernel, x, ref)
        self.reset()
        self.meta[:] = 0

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
        step_kernel(x, ref, self.table)
        return not self.meta[_NAN]

    def interval(self, x: NDArray[np.float64]) -> tuple[NDArray[np.float64],
                                                        NDArray[np.float64]]:
        """The first-input interval alone (for tests): ``(lo, hi)``, each (n,)."""
        lo, hi = np.empty(self.n), np.empty(self.n)
        interval_kernel(x, self.par, self.SF, self.SK, self.glob, lo, hi)
        return lo, hi
