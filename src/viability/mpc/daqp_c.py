"""DAQP's C interface, declared here for the one release it was checked against (``daqp`` 0.11.0).

The ``daqp`` wheel is a Cython extension whose shared object also exports DAQP's C functions
(``setup_daqp``, ``daqp_update_ldp``, ``daqp_solve``, ``daqp_extract_result``, ...), but it
ships no C headers. The compiled MPC core (:mod:`viability.mpc.core`) drives one DAQP
workspace per joint through these functions, so the structures they take are declared here
with :mod:`ctypes`: :class:`DAQPProblem`, :class:`DAQPSettings`, :class:`DAQPResult`, and the
few fields of the workspace this module reads (:data:`WORKSPACE_SIZE`, :data:`SETTINGS_AT`).
They follow DAQP's ``types.h``/``api.h`` of that release, and the offsets the installed shared
object itself uses (its ``allocate_daqp_settings`` allocates 136 bytes of settings and stores
the pointer at byte 224 of the workspace, ``calloc(1, 328)`` allocates a workspace,
``daqp_extract_result`` writes the 64 bytes of a result).

**The check** (:func:`load`, once per process, at the first construction that asks for the
compiled core, never at import): the installed version is :data:`DAQP_VERSION`; every function
used is exported; ``daqp_default_settings`` writes exactly ``sizeof(DAQPSettings)`` bytes (a
guard band after them is untouched) and the defaults it writes, read through our declaration,
are the ones ``daqp.Model().settings`` reports, field by field; a known QP with simple bounds
and rows, solved cold, then hot after an update of its vectors, then after a reset of its
working set, gives through our declarations the solution, multipliers, exit flag and
iteration count that ``daqp.Model`` gives for the same sequence (to 1e-12), writes nothing
beyond the declared workspace and result, and leaves the workspace's ``n``, ``m``, ``ms``,
problem and settings pointers where they are declared. Any mismatch is a reason, a string,
and the core does not run (:func:`viability._compiled.compiled_core` says why, once).
"""

from __future__ import annotations

import ctypes
import time
import weakref
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["DAQP_VERSION", "FUNCTIONS", "SETTINGS_AT", "UPDATE_D", "UPDATE_SENSE", "UPDATE_V",
           "WORKSPACE_SIZE", "DAQPLibrary", "DAQPProblem", "DAQPResult", "DAQPSettings",
           "Workspace", "installed_version", "load", "why_not"]

#: The daqp release whose C interface is declared here (the ``fast`` extra pins it).
DAQP_VERSION = "0.11.0"
#: ``sizeof(DAQPWorkspace)`` of that release [bytes].
WORKSPACE_SIZE = 0x148
#: Offset of ``DAQPWorkspace.settings`` (a ``DAQPSettings*``) [bytes].
SETTINGS_AT = 0xE0
#: Offsets of ``DAQPWorkspace.qp`` (``DAQPProblem*``), ``.n``, ``.m``, ``.ms`` [bytes].
_QP_AT, _N_AT, _M_AT, _MS_AT = 0x0, 0x8, 0xC, 0x10
#: ``daqp_update_ldp`` masks: the linear cost (``v``), the bounds (``d``), the sense flags.
UPDATE_V, UPDATE_D, UPDATE_SENSE = 4, 8, 16
#: Bytes of guard band written after each structure during the check.
_GUARD = 64
_SENTINEL = 0xA5

_dbl_p = ctypes.POINTER(ctypes.c_double)
_int_p = ctypes.POINTER(ctypes.c_int)


class DAQPProblem(ctypes.Structure):
    """``DAQPProblem``: ``min ½xᵀHx + fᵀx`` s.t. ``blower ≤ [x_{:ms}; A x] ≤ bupper`` (80 bytes)."""

    _fields_ = [("n", ctypes.c_int), ("m", ctypes.c_int), ("ms", ctypes.c_int),
                ("H", _dbl_p), ("f", _dbl_p), ("A", _dbl_p), ("bupper", _dbl_p),
                ("blower", _dbl_p), ("sense", _int_p), ("break_points", _int_p),
                ("nh", ctypes.c_int), ("problem_type", ctypes.c_int)]


class DAQPSettings(ctypes.Structure):
    """``DAQPSettings`` of daqp 0.11.0 (136 bytes)."""

    _fields_ = [("primal_tol", ctypes.c_double), ("dual_tol", ctypes.c_double),
                ("zero_tol", ctypes.c_double), ("pivot_tol", ctypes.c_double),
                ("progress_tol", ctypes.c_double), ("cycle_tol", ctypes.c_int),
                ("iter_limit", ctypes.c_int), ("fval_bound", ctypes.c_double),
                ("eps_prox", ctypes.c_double), ("eta_prox", ctypes.c_double),
                ("rho_soft", ctypes.c_double), ("rel_subopt", ctypes.c_double),
                ("abs_subopt", ctypes.c_double), ("sing_tol", ctypes.c_double),
                ("refactor_tol", ctypes.c_double), ("time_limit", ctypes.c_double),
                ("w_soft", ctypes.c_double), ("eq_reduction", ctypes.c_int),
                ("presolve", ctypes.c_int)]


class DAQPResult(ctypes.Structure):
    """``DAQPResult`` (64 bytes): ``x`` and ``lam`` point at the caller's buffers."""

    _fields_ = [("x", _dbl_p), ("lam", _dbl_p), ("fval", ctypes.c_double),
                ("soft_slack", ctypes.c_double), ("exitflag", ctypes.c_int),
                ("iter", ctypes.c_int), ("nodes", ctypes.c_int),
                ("solve_time", ctypes.c_double), ("setup_time", ctypes.c_double)]


#: Where ``exitflag`` and ``iter`` sit in a :class:`DAQPResult` seen as int32 words.
RESULT_EXITFLAG, RESULT_ITER = DAQPResult.exitflag.offset // 4, DAQPResult.iter.offset // 4
#: int32 words of a :class:`DAQPResult`.
RESULT_WORDS = ctypes.sizeof(DAQPResult) // 4
_SETTINGS: tuple[str, ...] = tuple(str(field[0]) for field in DAQPSettings._fields_)

#: name -> (restype, argtypes) of every C function the core calls.
FUNCTIONS: dict[str, tuple[Any, tuple[Any, ...]]] = {
    "setup_daqp": (ctypes.c_int, (ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p)),
    "daqp_update_ldp": (ctypes.c_int, (ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p)),
    "daqp_solve": (None, (ctypes.c_void_p, ctypes.c_void_p)),
    "daqp_default_settings": (None, (ctypes.c_void_p,)),
    "free_daqp_workspace": (None, (ctypes.c_void_p,)),
    "free_daqp_ldp": (None, (ctypes.c_void_p,)),
}


@dataclass(frozen=True)
class DAQPLibrary:
    """The installed daqp's shared object, checked (:func:`load`).

    Attributes:
        cdll: The library, its functions typed as :data:`FUNCTIONS`.
        path: Its file.
        addresses: name -> address of each function of :data:`FUNCTIONS`, of libc's
            ``clock_gettime`` (the compiled core's clock) and of numpy's ``cblas_dgemv``
            (``"dgemv"``: the core computes the cost vectors with the BLAS routine numpy's
            ``matmul`` uses, so that they are the Python path's, bit for bit).
        gemv: numpy's ``cblas_dgemv``, typed (:data:`GEMV_ARGS`).
    """

    cdll: ctypes.CDLL
    path: str
    addresses: Mapping[str, int]
    gemv: Any = None


def installed_version() -> str:
    """The installed daqp's version (``""`` when it is not installed)."""
    from importlib import metadata

    try:
        return metadata.version("daqp")
    except metadata.PackageNotFoundError:
        return ""


def _open() -> DAQPLibrary:
    """The shared object of daqp, :data:`FUNCTIONS` typed (raises where one is missing)."""
    import daqp

    path = str(daqp.__file__)
    lib = ctypes.CDLL(path)
    addresses = {}
    for name, (restype, argtypes) in FUNCTIONS.items():
        fn = getattr(lib, name)  # AttributeError: not exported
        fn.restype, fn.argtypes = restype, list(argtypes)
        addresses[name] = int(ctypes.cast(fn, ctypes.c_void_p).value or 0)
    addresses["clock_gettime"] = _clock_address()
    gemv, _ = _gemv()
    addresses["dgemv"] = int(ctypes.cast(gemv, ctypes.c_void_p).value or 0) if gemv else 0
    return DAQPLibrary(cdll=lib, path=path, addresses=addresses, gemv=gemv)


#: Names numpy's BLAS may export its ``cblas_dgemv`` under (scipy-openblas ILP64 and LP64, the
#: openblas64_ of numpy 1.x, a plain CBLAS).
GEMV_NAMES = ("scipy_cblas_dgemv64_", "cblas_dgemv64_", "scipy_cblas_dgemv", "cblas_dgemv")
#: ``cblas_dgemv``'s argument types (integers passed as 64-bit words: what an ILP64 BLAS takes,
#: and what an LP64 one reads the low half of on x86-64; the check below decides).
GEMV_ARGS = (ctypes.c_int, ctypes.c_int, ctypes.c_int64, ctypes.c_int64, ctypes.c_double,
             ctypes.c_void_p, ctypes.c_int64, ctypes.c_void_p, ctypes.c_int64, ctypes.c_double,
             ctypes.c_void_p, ctypes.c_int64)
#: ``CblasRowMajor``, ``CblasColMajor``, ``CblasNoTrans``.
ROW_MAJOR, COL_MAJOR, NO_TRANS = 101, 102, 111


def _gemv() -> tuple[Any, str]:
    """The ``cblas_dgemv`` numpy's ``matmul`` calls, and its name (or ``(None, "")``)."""
    try:
        from numpy._core import _multiarray_umath as umath  # type: ignore[attr-defined]
    except ImportError:  # numpy 1.x
        from numpy.core import _multiarray_umath as umath  # type: ignore[no-redef]

    lib = ctypes.CDLL(umath.__file__)  # dlsym searches the module's own dependencies
    for name in GEMV_NAMES:
        fn = getattr(lib, name, None)
        if fn is not None:
            fn.restype, fn.argtypes = None, list(GEMV_ARGS)
            return fn, name
    return None, ""


def _check_gemv(fn: Any) -> str:
    """``fn`` gives ``np.matmul``'s products bit for bit, row- and column-major matrices."""
    rng = np.random.default_rng(20181010)
    for rows, cols in ((20, 20), (7, 13), (33, 5)):
        for A in (rng.normal(size=(3, rows, cols)),
                  np.swapaxes(rng.normal(size=(3, cols, rows)), 1, 2)):
            x = rng.normal(size=(3, cols)) * 10.0
            want = np.matmul(A, x[:, :, None])[:, :, 0]
            y = np.empty(rows)
            for i in range(3):
                row = A[i].strides[1] == 8
                fn(ROW_MAJOR if row else COL_MAJOR, NO_TRANS, rows, cols, 1.0,
                   A[i].ctypes.data, A[i].strides[0 if row else 1] // 8, x[i].ctypes.data, 1,
                   0.0, y.ctypes.data, 1)
                if not np.array_equal(y, want[i]):
                    return "numpy's cblas_dgemv does not reproduce np.matmul bit for bit"
    return ""


def _clock_address() -> int:
    """Address of libc's ``clock_gettime`` (the core's clock; 0 where there is none)."""
    try:
        return int(ctypes.cast(ctypes.CDLL(None).clock_gettime, ctypes.c_void_p).value or 0)
    except (AttributeError, OSError, TypeError):
        return 0


class Workspace:
    """One DAQP workspace (one QP) set up and driven through the C functions.

    The problem's vectors live in arrays the caller may share (the compiled core packs every
    joint's into one array per kind): after :meth:`update`'s caller writes ``f``, ``bupper``
    and ``blower`` in place, ``daqp_update_ldp`` reads them from there.

    Args:
        lib: The checked library.
        H: Cost Hessian, (n, n), positive definite.
        A: Rows, (mA, n).
        f: Linear cost buffer, (n,), contiguous float64 (kept, written by the caller).
        bupper: Upper bounds ``[simple; rows]``, (m,) with ``m = ms + mA`` (kept).
        blower: Lower bounds, (m,) (kept).
        sense: Sense flags, (m,) int32 (kept; zeros: no constraint active).
        x: Solution buffer, (n,) (kept).
        lam: Multiplier buffer, (m,) (kept).
        result: Memory of the :class:`DAQPResult`, at least :data:`RESULT_WORDS` int32,
            8-byte aligned (default: its own).
        settings: DAQP settings to set after the setup (names of :class:`DAQPSettings`;
            unknown names are ignored, as ``daqp.Model.settings`` does).

    Raises:
        ValueError: DAQP rejected the QP at setup (its exit flag in the message).
        TypeError: A setting of the wrong type.
    """

    def __init__(self, lib: DAQPLibrary, H: NDArray[np.float64], A: NDArray[np.float64],
                 f: NDArray[np.float64], bupper: NDArray[np.float64],
                 blower: NDArray[np.float64], sense: NDArray[np.int32],
                 x: NDArray[np.float64], lam: NDArray[np.float64],
                 result: NDArray[np.int32] | None = None,
                 settings: Mapping[str, Any] | None = None, guard: int = 0) -> None:
        self.lib = lib
        n, mA = H.shape[0], A.shape[0]
        m = bupper.shape[0]
        self._H = np.ascontiguousarray(H, dtype=np.float64)
        self._A = np.ascontiguousarray(A, dtype=np.float64)
        for name, arr, size, dt in (("f", f, n, np.float64), ("bupper", bupper, m, np.float64),
                                    ("blower", blower, m, np.float64),
                                    ("sense", sense, m, np.int32), ("x", x, n, np.float64),
                                    ("lam", lam, m, np.float64)):
            if arr.shape != (size,) or arr.dtype != dt or not arr.flags.c_contiguous:
                raise ValueError(f"{name} must be a contiguous {np.dtype(dt)} array of shape "
                                 f"({size},), got {arr.dtype} {arr.shape}")
        self.f, self.bupper, self.blower, self.sense, self.x, self.lam = (
            f, bupper, blower, sense, x, lam)
        words = RESULT_WORDS + guard // 4
        self.result = np.zeros(words, np.int32) if result is None else result
        if self.result.ctypes.data % 8 or self.result.shape[0] < RESULT_WORDS:
            raise ValueError("result must be 8-byte aligned and hold a DAQPResult")
        res = DAQPResult.from_address(self.result.ctypes.data)
        res.x = self.x.ctypes.data_as(_dbl_p)
        res.lam = self.lam.ctypes.data_as(_dbl_p)
        self.problem = DAQPProblem(
            n, m, m - mA, self._H.ctypes.data_as(_dbl_p), f.ctypes.data_as(_dbl_p),
            self._A.ctypes.data_as(_dbl_p) if mA else None, bupper.ctypes.data_as(_dbl_p),
            blower.ctypes.data_as(_dbl_p), sense.ctypes.data_as(_int_p), None, 0, 0)
        # calloc'd like daqp.Model's: settings NULL, so setup_daqp allocates the defaults.
        self.work = np.zeros(WORKSPACE_SIZE + guard, np.uint8)
        if guard:
            self.work[WORKSPACE_SIZE:] = _SENTINEL
        self.work_address = int(self.work.ctypes.data)
        self.problem_address = ctypes.addressof(self.problem)
        self.result_address = int(self.result.ctypes.data)
        flag = lib.cdll.setup_daqp(self.problem_address, self.work_address, None)
        if flag < 0:
            raise ValueError(f"DAQP rejected the QP at setup (exit flag {flag})")
        self._finalizer = weakref.finalize(self, _free, lib, self.work, self.problem)
        if settings:
            self.set(settings)

    def field(self, offset: int, kind: Any) -> Any:
        """A field of the workspace at ``offset``, as the ctypes ``kind``."""
        return kind.from_address(self.work_address + offset).value

    @property
    def settings(self) -> DAQPSettings:
        """The workspace's settings (DAQP's own, allocated by ``setup_daqp``)."""
        ptr = self.field(SETTINGS_AT, ctypes.c_void_p)
        if not ptr:
            raise ValueError("the DAQP workspace has no settings")
        return DAQPSettings.from_address(ptr)

    def set(self, settings: Mapping[str, Any]) -> None:
        """Set DAQP settings by name (unknown names ignored, as ``daqp.Model`` does)."""
        s = self.settings
        for key, value in settings.items():
            if key in _SETTINGS:
                setattr(s, key, value)

    def update(self, mask: int) -> int:
        """``daqp_update_ldp(mask)`` after the caller wrote the vectors: DAQP's exit flag."""
        return int(self.lib.cdll.daqp_update_ldp(mask, self.work_address,
                                                 self.problem_address))

    def solve(self) -> tuple[int, int]:
        """``daqp_solve``: ``(exitflag, iterations)``; the solution is in :attr:`x`."""
        self.lib.cdll.daqp_solve(self.result_address, self.work_address)
        res = DAQPResult.from_address(self.result_address)
        return int(res.exitflag), int(res.iter)

    def close(self) -> None:
        """Free DAQP's memory now (else when the workspace is collected)."""
        self._finalizer()


def _free(lib: DAQPLibrary, work: NDArray[np.uint8], problem: DAQPProblem) -> None:
    """Free what ``setup_daqp`` allocated (``problem`` kept alive until here)."""
    address = int(work.ctypes.data)
    lib.cdll.free_daqp_workspace(address)
    lib.cdll.free_daqp_ldp(address)


def _check_settings(lib: DAQPLibrary) -> str:
    """``daqp_default_settings`` against our :class:`DAQPSettings` and ``daqp.Model``."""
    import daqp

    size = ctypes.sizeof(DAQPSettings)
    buf = np.full(size + _GUARD, _SENTINEL, np.uint8)
    lib.cdll.daqp_default_settings(int(buf.ctypes.data))
    if (buf[size:] != _SENTINEL).any():
        return f"daqp_default_settings writes beyond the declared {size} bytes of DAQPSettings"
    ours = DAQPSettings.from_address(int(buf.ctypes.data))
    theirs = dict(daqp.Model().settings)
    if set(theirs) != set(_SETTINGS):
        return (f"the DAQPSettings fields differ from daqp.Model's: ours "
                f"{sorted(set(_SETTINGS) - set(theirs))} not theirs, theirs "
                f"{sorted(set(theirs) - set(_SETTINGS))} not ours")
    for key, value in theirs.items():
        if getattr(ours, key) != value:
            return (f"DAQPSettings.{key} reads {getattr(ours, key)!r} through our declaration, "
                    f"daqp.Model says {value!r}")
    return ""


def _known_qp() -> dict[str, NDArray[Any]]:
    """A small QP with simple bounds and rows, some active at the optimum (check data)."""
    H = np.array([[4.0, 1.0, 0.0], [1.0, 3.0, 0.5], [0.0, 0.5, 2.0]])
    A = np.array([[1.0, 1.0, 1.0], [1.0, -1.0, 0.0]])
    return {"H": H, "A": A, "f": np.array([-8.0, -3.0, 1.0]),
            "bu": np.array([0.7, 2.0, 2.0, 1.0, 0.5]),
            "bl": np.array([-2.0, -2.0, -2.0, -1.0, -0.5]),
            "f2": np.array([3.0, -6.0, -2.0]),
            "bu2": np.array([1.0, 0.4, 2.0, 0.9, 0.3])}


def _check_solve(lib: DAQPLibrary) -> str:
    """A known QP through our declarations and through ``daqp.Model``, step by step."""
    import daqp

    d = _known_qp()
    n, m = 3, 5
    f, bu, bl = d["f"].copy(), d["bu"].copy(), d["bl"].copy()
    sense = np.zeros(m, np.int32)
    x, lam = np.zeros(n), np.zeros(m)
    opts = {"primal_tol": 1e-10, "iter_limit": 100}
    ws = Workspace(lib, d["H"], d["A"], f, bu, bl, sense, x, lam, settings=opts, guard=_GUARD)
    try:
        for name, at, kind, want in (("n", _N_AT, ctypes.c_int, n), ("m", _M_AT, ctypes.c_int, m),
                                     ("ms", _MS_AT, ctypes.c_int, n),
                                     ("qp", _QP_AT, ctypes.c_void_p, ws.problem_address)):
            got = ws.field(at, kind)
            if got != want:
                return f"DAQPWorkspace.{name} at byte {at} holds {got}, expected {want}"
        s = ws.settings
        if s.primal_tol != 1e-10 or s.iter_limit != 100:
            return "DAQPWorkspace.settings does not hold the settings set through it"
        model = daqp.Model()
        flag, _ = model.setup(d["H"].copy(), d["f"].copy(), d["A"].copy(), d["bu"].copy(),
                              d["bl"].copy(), np.zeros(m, np.int32))
        if flag < 0:
            return f"daqp.Model rejected the known QP (exit flag {flag})"
        model.settings = opts
        steps: list[tuple[str, dict[str, Any], int]] = [
            ("cold", {}, 0),
            ("hot", {"f": d["f2"], "bupper": d["bu2"]}, UPDATE_V | UPDATE_D),
            ("reset", {"f": d["f"], "bupper": d["bu"]}, UPDATE_V | UPDATE_D | UPDATE_SENSE),
        ]
        for label, new, mask in steps:
            if mask:
                f[:] = new["f"]
                bu[:] = new["bupper"]
                sense[:] = 0
                upd = dict(f=new["f"].copy(), bupper=new["bupper"].copy(), blower=bl.copy())
                if mask & UPDATE_SENSE:
                    upd["sense"] = np.zeros(m, np.int32)
                if ws.update(mask) < 0 or model.update(**upd) < 0:
                    return f"daqp_update_ldp failed on the known QP ({label})"
            flag_c, it_c = ws.solve()
            x_py, _, flag_py, info = model.solve()
            if (flag_c, it_c) != (int(flag_py), int(info["iterations"])):
                return (f"the known QP ({label}): exit flag and iterations {(flag_c, it_c)} "
                        f"through C, {(int(flag_py), int(info['iterations']))} by daqp.Model")
            if not (np.allclose(x, x_py, rtol=0, atol=1e-12)
                    and np.allclose(lam, info["lam"], rtol=0, atol=1e-12)):
                return (f"the known QP ({label}): solution {x.tolist()} through C, "
                        f"{np.asarray(x_py).tolist()} by daqp.Model")
            if flag_c != 1:
                return f"the known QP ({label}) was not solved (exit flag {flag_c})"
        if (ws.work[WORKSPACE_SIZE:] != _SENTINEL).any():
            return f"DAQP writes beyond the declared {WORKSPACE_SIZE} bytes of DAQPWorkspace"
        guard = ws.result[RESULT_WORDS:].view(np.uint8)
        if guard.size and (guard != 0).any():
            return "daqp_solve writes beyond the declared 64 bytes of DAQPResult"
    finally:
        ws.close()
    return ""


@cache
def load() -> DAQPLibrary | str:
    """The installed daqp's C interface, checked (module docstring), once per process.

    Returns:
        The :class:`DAQPLibrary`, or why it cannot be used (a message naming what failed).
    """
    version = installed_version()
    if not version:
        return "daqp is not installed; pip install 'viability[fast]'"
    if version != DAQP_VERSION:
        return (f"the installed daqp is {version}; its C interface is declared for "
                f"{DAQP_VERSION} only (pip install daqp=={DAQP_VERSION})")
    if not hasattr(time, "CLOCK_MONOTONIC"):
        return "this platform has no CLOCK_MONOTONIC for the compiled core's clock"
    try:
        lib = _open()
        if not lib.addresses["clock_gettime"]:
            return "this platform's C library has no clock_gettime for the compiled core"
        if lib.gemv is None:
            return (f"numpy's BLAS exports none of {', '.join(GEMV_NAMES)} (the compiled core "
                    f"computes its cost vectors with numpy's own BLAS)")
        why = _check_gemv(lib.gemv) or _check_settings(lib) or _check_solve(lib)
    except Exception as e:  # a missing symbol, a failed setup: the core does not run
        return f"daqp's C interface failed its check ({type(e).__name__}: {e})"
    return f"daqp's C interface failed its check: {why}" if why else lib


def why_not() -> str:
    """Why the compiled MPC steps cannot drive the installed daqp (:func:`load`); '' if they can."""
    lib = load()
    return lib if isinstance(lib, str) else ""
