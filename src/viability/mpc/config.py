"""Configuration of the joint-space MPC of the paper's Eq. 34 (validated, immutable)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from numbers import Real
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability._validate import check_int, check_real
from viability.certify.tolerance import REL_TOL, check_period, check_tol
from viability.errors import LimitsError, SetError
from viability.sets.geometry import ConvexPolygon

__all__ = ["CORES", "CORE_STATUSES", "POLYGON_KINDS", "POSITION_MODES", "RECORD_TAIL",
           "MPCConfig", "kernel_inputs"]

#: Position modes: no position bound, the box of Eq. 35, Eq. 8 (Eq. 36), a viable polygon.
POSITION_MODES: tuple[str, ...] = ("none", "box", "eq8", "polygon")
#: Which polygons ``position_mode="polygon"`` uses: the largest one certified for the sampled
#: system at ``period`` (:func:`viability.certify.sampled_polygon`, the default), or the
#: paper's continuous-time optimum (refused at construction when it is not viable at ``period``).
POLYGON_KINDS: tuple[str, ...] = ("sampled", "continuous")
#: Which implementation runs a step: ``auto`` (the compiled core where it can run, as the
#: ``VIABILITY_CORE`` variable allows, else the Python path), ``python`` (the reference path)
#: or ``compiled`` (the compiled core, or a :class:`~viability.errors.SolverError` saying why
#: not). See :mod:`viability.mpc.core`.
CORES: tuple[str, ...] = ("auto", "python", "compiled")
#: The compiled steps' joint statuses, by code (:mod:`viability.mpc.kernel`; here so that a
#: step reads them without importing the kernels).
CORE_STATUSES: tuple[str, ...] = ("solved", "infeasible", "iteration_limit", "failed",
                                  "plan_check", "outside", "guard", "braking", "far")
#: The last rows of a compiled acceleration step's record (:mod:`viability.mpc.core`), after
#: ``u``, the plan violation, the interval and the plans: iterations, fell back, DAQP said
#: infeasible (0/1), the applied input again (the prediction's own copy), the state ``q``,
#: ``q̇``.
RECORD_TAIL: tuple[str, ...] = ("iterations", "fell_back", "infeasible", "applied", "q", "qd")


def _check_choice(name: str, value: object, choices: tuple[str, ...]) -> str:
    if value not in choices:
        raise SetError(f"{name} must be one of {', '.join(choices)}, got {value!r}")
    return str(value)


@dataclass(frozen=True, eq=False)
class MPCConfig:
    """Settings of :class:`~viability.mpc.JointSpaceMPC` (defaults: the paper's Section 5).

    Attributes:
        period: Sampling period ``T`` [s].
        horizon: Prediction and control horizon ``N`` [steps].
        lam: Weight ``λ`` of the acceleration term of Eq. 34 [s⁴] (position error in rad,
            acceleration in rad/s²).
        position_mode: One of :data:`POSITION_MODES`.
        sides: Edges per bound ``h`` of the polygons when ``position_mode="polygon"``.
        terminal_only: Impose the set (Eq. 36–38) on the terminal state only; the position
            box then still holds on every predicted state, so the plan stays recursively
            feasible. Default: on every predicted state, as in the paper.
        polygons: User polygons, one per joint (implies ``position_mode="polygon"``); each is
            certified for ``period`` at construction.
        polygon_kind: One of :data:`POLYGON_KINDS` (ignored when ``polygons`` is given).
        solver: The QP backend: ``"daqp"`` (default, dual active set) or ``"osqp"`` (ADMM),
            or any name given to :func:`~viability.mpc.register_backend`.
        solver_settings: Settings passed to the backend as they are (e.g.
            ``{"primal_tol": 1e-10}`` for DAQP, ``{"eps_abs": 1e-9}`` for OSQP).
        max_iter: Iteration cap of each joint's solve (``None``: the backend's own, chosen
            from measured worst cases); reaching it is a status, and the joint falls back.
        tol: Relative tolerance of the round-off allowance
            (:mod:`viability.certify.tolerance`).
        screen: Before calling the solver, try each joint's unconstrained minimiser; when it
            meets every bound and row it is that joint's exact optimum and the solver is not
            called for it (:class:`~viability.mpc.backend.Screened`). Off by default: measured
            (``viability bench``), it saves time only where every joint is unconstrained
            (experiment 2, h = 4) and costs 5–10 % at the limits, where this library matters.
        core: One of :data:`CORES`: ``auto`` (default) runs the compiled step core
            (:mod:`viability.mpc.core`: one numba call per step, DAQP through its C
            functions) where it can run, for the configurations it covers (``solver="daqp"``,
            no ``screen``, no ``shift``); ``python`` the Python path; ``compiled`` requires the
            core. Both give the same first inputs (to 1e-12) and statuses (in ``box`` and
            ``none`` modes a failed solve stands as DAQP reported it, where the Python path
            first tries a scaled solve).
    """

    period: float = 0.008
    horizon: int = 20
    lam: float = 1e-6
    position_mode: str = "polygon"
    sides: int = 4
    terminal_only: bool = False
    polygons: Sequence[ConvexPolygon] | None = None
    polygon_kind: str = "sampled"
    solver: str = "daqp"
    solver_settings: Mapping[str, Any] | None = None
    max_iter: int | None = None
    tol: float = REL_TOL
    screen: bool = False
    core: str = "auto"

    def __post_init__(self) -> None:
        object.__setattr__(self, "period", check_period(self.period))
        object.__setattr__(self, "horizon", check_int("horizon", self.horizon, 1, 10_000))
        lam = check_real("lam", self.lam)
        if lam < 0:
            raise SetError(f"lam must be >= 0, got {lam!r}")
        object.__setattr__(self, "lam", lam)
        _check_choice("position_mode", self.position_mode, POSITION_MODES)
        _check_choice("polygon_kind", self.polygon_kind, POLYGON_KINDS)
        _check_choice("core", self.core, CORES)
        object.__setattr__(self, "sides", check_int("sides", self.sides, 2, 2000))
        if not isinstance(self.solver, str) or not self.solver.isidentifier():
            raise SetError(f"solver must be a backend name such as 'daqp' or 'osqp', got "
                           f"{self.solver!r}")
        if self.max_iter is not None:
            object.__setattr__(self, "max_iter", check_int("max_iter", self.max_iter, 1))
        object.__setattr__(self, "tol", check_tol(self.tol))
        if self.polygons is not None:
            polys = tuple(self.polygons)
            for i, p in enumerate(polys):
                if not isinstance(p, ConvexPolygon):
                    raise SetError(f"polygons[{i}] must be a ConvexPolygon, got "
                                   f"{type(p).__name__}")
            object.__setattr__(self, "polygons", polys)
            object.__setattr__(self, "position_mode", "polygon")
        object.__setattr__(self, "terminal_only", bool(self.terminal_only))
        object.__setattr__(self, "screen", bool(self.screen))
        if self.solver_settings is not None:
            if not isinstance(self.solver_settings, Mapping):
                raise SetError(f"solver_settings must be a mapping, got "
                               f"{type(self.solver_settings).__name__}")
            object.__setattr__(self, "solver_settings", dict(self.solver_settings))

    @property
    def viable(self) -> bool:
        """Whether the mode holds the state in a certified viable set (``eq8``, ``polygon``)."""
        return self.position_mode in ("eq8", "polygon")

    @property
    def label(self) -> str:
        """Short name of the position mode: ``none``, ``box``, ``eq8``, ``h4``, ``user``."""
        if self.position_mode != "polygon":
            return self.position_mode
        return "user" if self.polygons is not None else f"h{self.sides}"


def check_step_inputs(x0: ArrayLike, q_ref: ArrayLike, x_shape: tuple[int, ...],
                      ref_shape: tuple[int, ...]
                      ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """An MPC step's state and reference as float arrays of the given shapes, finite.

    Raises:
        LimitsError: Not real numbers (complex, strings, None, objects), the wrong shape, or
            not finite, naming the parameter (``x0`` or ``q_ref``) and what it got.

    Examples:
        >>> check_step_inputs([0.0, float("nan")], [[0.0]], (2,), (1, 1))
        Traceback (most recent call last):
        ...
        viability.errors.LimitsError: x0 must be finite, got x0[1] = nan
    """
    return _real_array("x0", x0, x_shape), _real_array("q_ref", q_ref, ref_shape)


_F8 = np.dtype(np.float64)  # native byte order


def kernel_inputs(x0: ArrayLike, q_ref: ArrayLike, x_shape: tuple[int, ...],
                  ref_shape: tuple[int, ...]
                  ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """A step's state and reference as a compiled step takes them: float64, C-contiguous.

    Native float64 arrays, C-contiguous, aligned and writeable, are returned as they are after
    a few type tests (their finiteness is the kernel's to check); anything else (another dtype
    or byte order, a view, a read-only or unaligned array) goes through
    :func:`check_step_inputs` and is copied into such an array, so that the kernels never
    meet a type they were not compiled for.

    Raises:
        LimitsError: As :func:`check_step_inputs`.
    """
    if (type(x0) is np.ndarray and type(q_ref) is np.ndarray
            and (x0.dtype is _F8 or x0.dtype == _F8) and (q_ref.dtype is _F8 or q_ref.dtype == _F8)
            and x0.shape == x_shape and q_ref.shape == ref_shape
            and x0.flags.carray and q_ref.flags.carray):  # C-contiguous, aligned, writeable
        return x0, q_ref  # the kernels' own type: no other specialisation compiled
    x, ref = check_step_inputs(x0, q_ref, x_shape, ref_shape)
    return np.array(x, dtype=_F8, order="C"), np.array(ref, dtype=_F8, order="C")


def _real_array(name: str, value: ArrayLike, shape: tuple[int, ...]) -> NDArray[np.float64]:
    """``value`` as a finite float64 array of ``shape``, or a :class:`LimitsError` naming it."""
    if type(value) is np.ndarray and value.dtype.char == "d" and value.shape == shape:
        if np.isfinite(value).all():  # the usual case: nothing to convert
            return value
        arr: Any = value
    else:
        arr = value if type(value) is np.ndarray else None
    if arr is None or arr.dtype.kind not in "iuf":
        try:
            arr = np.asarray(value)
            if arr.dtype.kind == "O" and all(  # a mixed sequence: real numbers only
                    isinstance(v, Real) and not isinstance(v, bool) for v in arr.flat):
                arr = arr.astype(float)
        except (TypeError, ValueError, OverflowError) as e:
            raise LimitsError(f"{name} must be an array of real numbers of shape {shape}, got "
                              f"{value!r:.80}") from e
        if arr.dtype.kind not in "iuf":
            raise LimitsError(f"{name} must be an array of real numbers of shape {shape}, got "
                              f"dtype {arr.dtype} ({value!r:.60})")
    if arr.shape != shape:
        raise LimitsError(f"{name} must have shape {shape}, got {arr.shape}")
    out = np.asarray(arr, dtype=np.float64)
    if not np.isfinite(out).all():
        bad = np.argwhere(~np.isfinite(out))[0]
        where = ", ".join(str(int(i)) for i in bad)
        raise LimitsError(f"{name} must be finite, got {name}[{where}] = "
                          f"{float(out[tuple(bad)])!r}")
    return out
