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


def check_states(x: Any, name: str = "x", width: int = 2) -> NDArray[np.float64]:
    """``x`` as a float array of shape (..., width), or a :class:`SetError` naming ``name``.

    Examples:
        >>> check_states([0.0, 0.0, 99.0])
        Traceback (most recent call last):
        ...
        viability.errors.SetError: x must have shape (..., 2) as (q, qd), got shape (3,)
    """
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as e:
        raise SetError(f"{name} must be an array of numbers (q, qd), got {x!r:.80}") from e
    if arr.ndim == 0 or arr.shape[-1] != width:
        what = "(q, qd)" if width == 2 else f"{width} columns"
        raise SetError(f"{name} must have shape (..., {width}) as {what}, got shape {arr.shape}")
    return arr
