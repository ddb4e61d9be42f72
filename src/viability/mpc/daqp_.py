"""The DAQP backend: one dual active-set workspace per joint, hot-started every step.

DAQP (D. Arnström, A. Bemporad, D. Axehill, "A dual active-set solver for embedded quadratic
programming using recursive LDLᵀ updates", IEEE TAC 2022) is made for small dense QPs like
these: ``N`` variables, a few hundred rows. :class:`DAQPBackend` sets up one ``daqp.Model`` per
joint once (``H``, ``G``: factorised there) and, each step, only updates ``f`` and the bounds.
The working set of the previous solve is the hot start: DAQP keeps it between solves. It can
also be shifted one stage along the horizon (``solver_settings={"shift": True}``: what is
active at stage ``k`` now was active at stage ``k + 1`` one step ago), passed as the ``sense``
flags (``1`` = active at its upper bound, ``1 + 2`` at its lower one: DAQP's warm-start
convention, the sign of the multiplier telling which). Measured on the stress benchmark the
shift does not reduce the iterations (median 1, p99 9 against 11 without) and costs the time
of building the flags, so it is off by default.

A joint whose unconstrained minimiser lies more than :data:`~viability.mpc.rescale.FAR_RATIO`
input boxes away (a reference far beyond reach) is solved with its linear term scaled down and
its answer certified optimal for the QP as posed, or else solved as usual
(:mod:`viability.mpc.rescale`); so is one whose ordinary solve failed.

Exit flags: 1 (optimal) and 2 (soft optimal) are ``"solved"``, -1 ``"infeasible"``, -4
``"iteration_limit"``, every other one ``"failed"``.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from viability._numeric import FREE
from viability.errors import SolverError
from viability.mpc.backend import BatchSolution
from viability.mpc.kkt import face_optimum
from viability.mpc.qp import BatchQP, QPVectors
from viability.mpc.rescale import FAR_RATIO, LADDER, far_ratio, far_test

__all__ = ["BACKEND", "ITER_LIMIT", "ITER_PER_STAGE", "DAQPBackend"]

#: Iteration cap, the floor: 1.5 times the worst case measured on the stress benchmark (65
#: iterations; medians are 1, p99 9–11, ``viability bench``), so that it only ends solves that
#: would not end and bounds a step: 100 iterations per joint (the performance page gives the
#: measured cost of an iteration and the worst step this cap allows). A longer horizon needs
#: more: the cap is the larger of this and :data:`ITER_PER_STAGE` times the horizon ``N``.
ITER_LIMIT = 100
#: Iterations allowed per stage of the horizon: an ill-conditioned QP (a small ``λ`` at a
#: long period, cond H ≈ 2e7) needed 112 iterations at N = 16 (7 a stage) in random closed
#: loops and ended at a fixed cap of 100; the largest count of ~1.2e5 other solves was 73.
ITER_PER_STAGE = 10
_ACTIVE, _LOWER = 1, 2
_STATUS = {1: "solved", 2: "solved", -1: "infeasible", -4: "iteration_limit"}


class DAQPBackend:
    """DAQP on the condensed per-joint QPs (module docstring).

    Args:
        qp: The QPs; ``H`` and ``G`` are handed to DAQP once, here.
        settings: DAQP settings (``primal_tol``, ``iter_limit``, ...), ``"max_iter"`` (the
            controller's name for ``iter_limit``; default
            ``max(ITER_LIMIT, ITER_PER_STAGE × N)``) and ``"shift"`` (bool, default False:
            shift the hot start along the horizon).

    Raises:
        SolverError: ``daqp`` missing, or a QP rejected at setup.
    """

    name = "daqp"
    #: Whether :meth:`solve` reports which solutions have an active constraint
    #: (``BatchSolution.active``; :class:`~viability.mpc.backend.Screened` turns it on).
    report_active = False

    def __init__(self, qp: BatchQP, settings: Mapping[str, Any]) -> None:
        try:
            import daqp
        except ImportError as e:  # pragma: no cover - daqp is a declared extra
            raise SolverError("the MPC's default backend needs daqp: pip install "
                              "'viability[mpc]'") from e
        opts: dict[str, Any] = {"primal_tol": 1e-10}
        opts.update({k: v for k, v in settings.items() if k not in ("shift", "max_iter")})
        if "max_iter" in settings:
            opts["iter_limit"] = int(settings["max_iter"])
        opts.setdefault("iter_limit", max(ITER_LIMIT, ITER_PER_STAGE * qp.horizon))
        self.shift = bool(settings.get("shift", False))
        self.qp = qp
        N = qp.horizon
        self._models = []
        self._rows = [int(r) for r in qp.rows]
        self._sense = [np.zeros(N + r, dtype=np.int32) for r in self._rows]
        for i, r in enumerate(self._rows):
            model = daqp.Model()
            bu = np.concatenate([qp.z_hi[i] * np.ones(N), np.full(r, FREE)])
            bl = np.concatenate([qp.z_lo[i] * np.ones(N), np.full(r, -FREE)])
            flag, _ = model.setup(np.array(qp.H[i], order="C"), np.zeros(N),
                                  np.array(qp.G[i, :r], order="C"), bu, bl,
                                  self._sense[i].copy())
            if flag < 0:
                raise SolverError(f"DAQP rejected the QP of joint {i} (exit flag {flag})")
            try:
                model.settings = opts
            except (KeyError, TypeError, ValueError) as e:
                raise SolverError(f"DAQP rejected solver_settings {opts}: {e}") from e
            self._models.append(model)
        self._hot = [False] * qp.n
        self._clear = [False] * qp.n
        self._hinv, self._box, self._hinv_norm = far_test(qp.H, qp.z_lo, qp.z_hi)
        #: Steps on which each joint's answer came from a scaled, certified solve.
        self.rescaled = np.zeros(qp.n, dtype=int)

    def reset(self, joints: NDArray[np.intp] | None = None) -> None:
        """Forget the hot starts of ``joints`` (default: all)."""
        for i in range(self.qp.n) if joints is None else joints.tolist():
            self._hot[i] = False
            self._sense[i][:] = 0
            self._clear[i] = True

    def solve(self, joints: NDArray[np.intp], vec: QPVectors) -> BatchSolution:
        """Solve the QPs of ``joints`` (module docstring)."""
        N = self.qp.horizon
        z = np.empty((len(joints), N))
        status: list[str] = []
        iters = np.zeros(len(joints), dtype=int)
        active = np.zeros(len(joints), dtype=bool) if self.report_active else None
        t_solve = 0.0
        bu_all, bl_all = vec.upper, vec.lower  # [simple bounds, rows] of every joint
        shift = self.shift
        # ‖H⁻¹ f‖∞ ≤ ‖H⁻¹‖∞ ‖f‖∞: the exact ratio only where that bound says it may be far.
        rho = self._hinv_norm[joints] * np.abs(vec.f[joints]).max(axis=1)
        maybe = rho > FAR_RATIO
        if maybe.any():
            rho[maybe] = far_ratio(self._hinv[joints[maybe]], vec.f[joints[maybe]],
                                   self._box[joints[maybe]])
        for k, i in enumerate(joints.tolist()):
            r = N + self._rows[i]
            model = self._models[i]
            rescued = None
            if rho[k] > FAR_RATIO:
                t0 = time.perf_counter()
                rescued = self._rescaled(i, vec, r, float(rho[k]))
                t_solve += time.perf_counter() - t0
            if rescued is None:
                if (shift and self._hot[i]) or self._clear[i]:  # the shifted or an empty set
                    model.update(f=vec.f[i], bupper=bu_all[i, :r], blower=bl_all[i, :r],
                                 sense=self._sense[i])
                    self._clear[i] = False
                else:  # DAQP's own working set of the previous solve
                    model.update(f=vec.f[i], bupper=bu_all[i, :r], blower=bl_all[i, :r])
                t0 = time.perf_counter()
                x, _, flag, info = model.solve()
                if _STATUS.get(flag) != "solved" and 1.0 < rho[k] <= FAR_RATIO:
                    exact = far_ratio(self._hinv[i:i + 1], vec.f[i:i + 1], self._box[i:i + 1])
                    retry = self._rescaled(i, vec, r, float(exact[0]))
                    if retry is not None:
                        x, flag, info = retry[0], retry[1], {
                            "iterations": info["iterations"] + retry[2]["iterations"],
                            "lam": retry[2]["lam"]}
                t_solve += time.perf_counter() - t0
            else:
                x, flag, info = rescued
            st = _STATUS.get(flag, "failed")
            status.append(st)
            iters[k] = info["iterations"]
            if st == "solved":
                z[k] = x
                if active is not None:
                    active[k] = info["lam"].any()
                if shift:
                    lam = info["lam"][self.qp.shift[i, :r]]
                    self._sense[i][:] = np.where(lam > 0, _ACTIVE,
                                                 np.where(lam < 0, _ACTIVE | _LOWER, 0))
                    self._hot[i] = True
            else:
                z[k] = x if np.isfinite(x).all() else np.nan
                self._hot[i] = False
                self._sense[i][:] = 0
                self._clear[i] = True
        return BatchSolution(z=z, status=tuple(status), iterations=iters, solve_time_s=t_solve,
                             active=active)

    def _rescaled(self, i: int, vec: QPVectors, r: int,
                  rho: float) -> tuple[NDArray[np.float64], int, dict[str, Any]] | None:
        """Joint ``i``'s QP solved with ``f`` scaled down and certified (module docstring).

        Args:
            i: The joint.
            vec: This step's vectors.
            r: Constraints of joint ``i`` (simple bounds and rows).
            rho: Its :func:`~viability.mpc.rescale.far_ratio`.

        Returns:
            ``(z, exit flag, info)`` of the first scale of
            :data:`~viability.mpc.rescale.LADDER` below ``rho`` whose answer
            :func:`~viability.mpc.kkt.face_optimum` turns into the certified optimum for the
            original ``f``: that optimum, the exit flag and the info of that try
            (``info["iterations"]`` summed over the tries); or None.
        """
        model = self._models[i]
        f = vec.f[i]
        bu, bl = vec.upper[i, :r], vec.lower[i, :r]
        A = self._A(i)
        spent = 0
        for target in LADDER:
            if target >= rho:
                continue
            model.update(f=f * (target / rho), bupper=bu, blower=bl)
            _, _, flag, info = model.solve()
            spent += int(info["iterations"])
            if _STATUS.get(flag) != "solved":
                continue
            z = face_optimum(A, self.qp.H[i], f, bl, bu, info["lam"])
            if z is not None:
                self.rescaled[i] += 1
                return z, int(flag), {"iterations": spent, "lam": info["lam"]}
        self._sense[i][:] = 0
        self._clear[i] = True  # the tries' working set is not the hot start of the next solve
        return None

    def _A(self, i: int) -> NDArray[np.float64]:
        """Joint ``i``'s constraint matrix as DAQP holds it: simple bounds, then rows."""
        N = self.qp.horizon
        return np.vstack([np.eye(N), self.qp.G[i, :self._rows[i]]])


BACKEND = DAQPBackend
