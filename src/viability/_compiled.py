"""Whether the compiled step core runs here: decided once per process, said once when not.

The compiled core (numba kernels; the MPC's also drives DAQP through its C functions) is an
optional extra, ``pip install 'viability[fast]'``. Every public object that has a compiled twin
asks :func:`compiled_core` at construction, never at import: importing :mod:`viability` imports
no numba and compiles nothing.

The environment variable ``VIABILITY_CORE`` chooses: ``auto`` (default: compiled where it
loads, else the Python path with one :class:`CoreWarning` naming why), ``python`` (the Python
path, the reference; no warning) or ``compiled`` (the compiled core or a
:class:`~viability.errors.SolverError` naming why not).
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable
from functools import cache
from types import ModuleType
from typing import TypeVar

from viability.errors import SolverError

__all__ = ["ENV", "CoreWarning", "compiled_core", "core_mode", "load_core", "numba_module"]

_Core = TypeVar("_Core")

#: The environment variable that chooses the core: ``auto``, ``python`` or ``compiled``.
ENV = "VIABILITY_CORE"
_MODES = ("auto", "python", "compiled")
_warned: set[str] = set()


class CoreWarning(UserWarning):
    """The compiled core cannot run here; the Python path (same results, slower) runs instead."""


def core_mode() -> str:
    """The mode ``VIABILITY_CORE`` asks for.

    Returns:
        ``"auto"``, ``"python"`` or ``"compiled"``.

    Raises:
        SolverError: The variable holds anything else.
    """
    mode = os.environ.get(ENV, "auto").strip().lower() or "auto"
    if mode not in _MODES:
        raise SolverError(f"{ENV} must be one of {', '.join(_MODES)}, got {mode!r}")
    return mode


@cache
def numba_module() -> tuple[ModuleType | None, str]:
    """Import numba once.

    Returns:
        ``(numba, "")``, or ``(None, why)`` where it does not import.
    """
    try:
        import numba
    except Exception as e:  # ImportError, or a numba that fails to load its LLVM
        return None, (f"numba does not import ({type(e).__name__}: {e}); "
                      "pip install 'viability[fast]'")
    return numba, ""


def compiled_core(part: str, why_not: str = "") -> bool:
    """Whether ``part`` runs compiled, warning once per part where it cannot.

    Args:
        part: What asks (``"StepBounds"``, ``"JointSpaceMPC"``, ...): named in the warning.
        why_not: A reason of the caller's own why its core cannot run (e.g. an installed daqp
            that failed the check of its C interface); empty when it can.

    Returns:
        True for the compiled core, False for the Python path.

    Raises:
        SolverError: ``VIABILITY_CORE=compiled`` and the core cannot run.
    """
    mode = core_mode()
    if mode == "python":
        return False
    reason = numba_module()[1] or why_not
    if not reason:
        return True
    if mode == "compiled":
        raise SolverError(f"{part}: {ENV}=compiled, but the compiled core cannot run: {reason}")
    if part not in _warned:
        _warned.add(part)
        warnings.warn(f"{part} runs on the Python path (same results, slower): {reason}",
                      CoreWarning, stacklevel=3)
    return False


def load_core(part: str, choice: str, uncovered: str, why_not: Callable[[], str],
              build: Callable[[], _Core]) -> _Core | None:
    """A controller's compiled step core as its ``core`` setting asks, or None (Python path).

    Args:
        part: The controller (``"JointSpaceMPC"``, ``"JerkMPC"``): named in warnings.
        choice: Its ``config.core``: ``"auto"``, ``"python"`` or ``"compiled"``.
        uncovered: What in its configuration the core does not cover (another solver, a
            custom backend, ...); empty when it covers all.
        why_not: Called once the core is wanted: a reason it cannot run (e.g. the check of
            DAQP's C interface failed), empty when it can.
        build: Makes the core (loads or compiles its kernels; may raise).

    Returns:
        The core, or None: ``choice="python"``, an uncovered configuration, ``VIABILITY_CORE``
        says python, or (``"auto"``) the core cannot run or load (one :class:`CoreWarning`
        per part naming why).

    Raises:
        SolverError: ``choice="compiled"`` and the core cannot run, does not cover the
            configuration or fails to load (naming why); or ``VIABILITY_CORE=compiled`` and
            it cannot run.
    """
    if choice == "python":
        return None
    if uncovered:
        if choice == "compiled":
            raise SolverError(f"core='compiled': the compiled core does not cover {uncovered}")
        return None
    if choice == "auto" and core_mode() == "python":
        return None
    why = why_not()
    if choice == "compiled":
        why = numba_module()[1] or why
        if why:
            raise SolverError(f"core='compiled', but the compiled core cannot run: {why}")
    elif not compiled_core(part, why_not=why):
        return None
    try:
        return build()
    except SolverError:
        raise
    except Exception as e:  # the kernels failed to compile or load: the Python path
        why = f"its kernels failed to load ({type(e).__name__}: {e})"
        if choice == "compiled":
            raise SolverError(f"core='compiled', but the compiled core cannot run: "
                              f"{why}") from e
        compiled_core(part, why_not=why)  # warns once (or raises: VIABILITY_CORE=compiled)
        return None
