"""Small validation helpers shared by every layer (internal)."""

from __future__ import annotations

import math
from numbers import Integral, Real
from typing import Any

import numpy as np
from numpy.typing import NDArray

from viability.errors import SetError


def check_real(name: str, value: Any, exc: type[Exception] = SetError) -> float:
    """Return ``value`` as a finite float, or raise ``exc`` naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, Real):
        raise exc(f"{name} must be a finite number, got {value!r}")
    out = float(value)
    if not math.isfinite(out):
        raise exc(f"{name} must be a finite number, got {out!r}")
    return out


def check_positive(name: str, value: Any, exc: type[Exception] = SetError) -> float:
    """Return ``value`` as a finite float > 0, or raise ``exc`` naming ``name``."""
    out = check_real(name, value, exc)
    if out <= 0.0:
        raise exc(f"{name} must be > 0, got {out!r}")
    return out


def check_int(name: str, value: Any, low: int, high: int | None = None,
              exc: type[Exception] = SetError) -> int:
    """Return ``value`` as an int in ``[low, high]``, or raise ``exc`` naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, Integral):
        raise exc(f"{name} must be an integer, got {value!r}")
    out = int(value)
    if out < low or (high is not None and out > high):
        span = f">= {low}" if high is None else f"in [{low}, {high}]"
        raise exc(f"{name} must be {span}, got {out}")
    return out


def _describe(value: Any, arr: NDArray[Any] | None) -> str:
    """A short description of a rejected value (its dtype for arrays, else its repr)."""
    if isinstance(arr, np.ndarray) and arr.ndim > 0:
        return f"an array of dtype {arr.dtype} and shape {arr.shape}"
    return f"{value!r:.80}"


def check_reals(name: str, value: Any, what: str = "an array of numbers",
                exc: type[Exception] = SetError) -> NDArray[np.float64]:
    """``value`` as a float array, refusing what is not real numbers (any shape, NaN allowed).

    Integers and floats of any width are accepted; booleans, complex numbers, strings, ragged
    sequences and objects other than real numbers are an ``exc`` naming ``name``.

    Examples:
        >>> check_reals("desired", [1, 2.5]).tolist()
        [1.0, 2.5]
        >>> check_reals("desired", 1j)
        Traceback (most recent call last):
        ...
        viability.errors.SetError: desired must be an array of numbers, got 1j
    """
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError) as e:  # ragged nested sequences
        raise exc(f"{name} must be {what}, got {value!r:.80}") from e
    kind = arr.dtype.kind
    if kind == "f":
        return arr.astype(np.float64, copy=False)
    if kind in "iu":
        return arr.astype(np.float64)
    if kind == "O" and all(isinstance(v, Real) and not isinstance(v, bool) for v in arr.flat):
        return arr.astype(np.float64)
    raise exc(f"{name} must be {what}, got {_describe(value, arr)}")


def first_non_finite(arr: NDArray[np.float64]) -> str | None:
    """``"nan at index (0, 1)"`` for the first non-finite entry of ``arr``, or None."""
    bad = ~np.isfinite(arr)
    if not bad.any():
        return None
    idx = tuple(int(i) for i in np.unravel_index(int(np.argmax(bad)), arr.shape))
    return f"{float(arr[idx])!r} at index {idx if len(idx) != 1 else idx[0]}"


def check_states(x: Any, name: str = "x", width: int = 2) -> NDArray[np.float64]:
    """``x`` as a finite float array of shape (..., width), or a :class:`SetError` naming ``name``.

    Examples:
        >>> check_states([0.0, 0.0, 99.0])
        Traceback (most recent call last):
        ...
        viability.errors.SetError: x must have shape (..., 2) as (q, qd), got shape (3,)
        >>> check_states([0.0, float("nan")])
        Traceback (most recent call last):
        ...
        viability.errors.SetError: x must hold finite numbers (q, qd), got nan at index 1
    """
    what = "(q, qd)" if width == 2 else f"{width} columns"
    arr = check_reals(name, x, f"an array of numbers {what}")
    if arr.ndim == 0 or arr.shape[-1] != width:
        raise SetError(f"{name} must have shape (..., {width}) as {what}, got shape {arr.shape}")
    bad = first_non_finite(arr)
    if bad is not None:
        raise SetError(f"{name} must hold finite numbers {what}, got {bad}")
    return arr


def check_stacked(x: Any, n: int, name: str = "x") -> NDArray[np.float64]:
    """``x`` as finite stacked states ``(q_1..q_n, qd_1..qd_n)``, shape (..., 2 n), or a SetError.

    Examples:
        >>> check_stacked([[0.0, 1.0, 2.0, 3.0]], 2).shape
        (1, 4)
    """
    arr = check_reals(name, x, "an array of numbers (q_1..q_n, qd_1..qd_n)")
    if arr.ndim == 0 or arr.shape[-1] != 2 * n:
        raise SetError(f"{name} must have shape (..., {2 * n}) as (q_1..q_n, qd_1..qd_n) for "
                       f"{n} joints, got shape {arr.shape}")
    bad = first_non_finite(arr)
    if bad is not None:
        raise SetError(f"{name} must hold finite numbers (q_1..q_n, qd_1..qd_n), got {bad}")
    return arr
