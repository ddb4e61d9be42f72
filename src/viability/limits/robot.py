"""The limits of ``n`` joints, as read-only arrays of shape (n,)."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability.errors import LimitsError
from viability.limits.joint import FIELDS, JointLimits
from viability.limits.range import order_error, range_error

__all__ = ["RobotLimits"]


def _as_field(name: str, value: ArrayLike, n: int | None) -> NDArray[np.float64]:
    try:
        arr = np.array(value, dtype=float, ndmin=1)
    except (TypeError, ValueError) as e:
        raise LimitsError(f"{name} must be an array of numbers, got {value!r}") from e
    if arr.ndim != 1 or (n is not None and arr.shape != (n,)):
        want = "(n,)" if n is None else f"({n},)"
        raise LimitsError(f"{name} must have shape {want}, got {arr.shape}")
    bad = ~np.isfinite(arr)
    if bad.any():
        i = int(np.argmax(bad))
        raise LimitsError(f"{name}[{i}] must be a finite number, got {float(arr[i])!r}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class RobotLimits:
    """Limits of ``n`` joints as read-only arrays of shape (n,) each.

    Attributes are those of :class:`JointLimits`, vectorised: ``q_min`` [rad], ``q_max``
    [rad], ``v_min``, ``v_max`` [rad/s], ``a_min``, ``a_max`` [rad/s²], plus ``names``.

    Examples:
        >>> r = RobotLimits.symmetric(q=[3, 3], v=[2, 3], a=3)
        >>> r.n, r.joint(1).v_max
        (2, 3.0)
    """

    q_min: NDArray[np.float64]
    q_max: NDArray[np.float64]
    v_min: NDArray[np.float64]
    v_max: NDArray[np.float64]
    a_min: NDArray[np.float64]
    a_max: NDArray[np.float64]
    names: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        first = _as_field("q_min", self.q_min, None)
        n = first.shape[0]
        if n == 0:
            raise LimitsError("q_min must have at least one joint, got shape (0,)")
        for f in FIELDS:
            object.__setattr__(self, f, _as_field(f, getattr(self, f), n))
        names = tuple(str(s) for s in self.names) or tuple(f"joint{i + 1}" for i in range(n))
        if len(names) != n:
            raise LimitsError(f"names must have {n} entries, got {len(names)}")
        object.__setattr__(self, "names", names)
        for i in range(n):
            get, label = (lambda f, i=i: float(getattr(self, f)[i])), (lambda f, i=i: f"{f}[{i}]")
            msg = order_error(get, label) or range_error(get, label)
            if msg is not None:
                raise LimitsError(f"{msg} (joint {names[i]!r})")

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.q_min.shape[0])

    def __len__(self) -> int:
        return self.n

    def __iter__(self) -> Iterator[JointLimits]:
        return (self.joint(i) for i in range(self.n))

    def joint(self, i: int) -> JointLimits:
        """The limits of joint ``i`` as a :class:`JointLimits`."""
        vals = {f: float(getattr(self, f)[i]) for f in FIELDS}
        return JointLimits(**vals, name=self.names[i])

    @classmethod
    def from_joints(cls, joints: Sequence[JointLimits]) -> RobotLimits:
        """Stack single-joint limits, keeping their order and names."""
        if len(joints) == 0:
            raise LimitsError("joints must hold at least one JointLimits, got 0")
        cols = {f: [getattr(j, f) for j in joints] for f in FIELDS}
        names = tuple(j.name or f"joint{i + 1}" for i, j in enumerate(joints))
        return cls(**{f: np.array(v) for f, v in cols.items()}, names=names)

    @classmethod
    def symmetric(cls, q: ArrayLike, v: ArrayLike, a: ArrayLike,
                  names: Sequence[str] = ()) -> RobotLimits:
        """Limits ``±q``, ``±v``, ``±a``, each broadcast to a common shape (n,)."""
        try:
            qa, va, aa = np.broadcast_arrays(*(np.atleast_1d(np.asarray(x, float))
                                               for x in (q, v, a)))
        except ValueError as e:
            raise LimitsError(f"q, v and a must broadcast to one shape (n,), got {e}") from e
        return cls(q_min=-qa, q_max=qa.copy(), v_min=-va, v_max=va.copy(), a_min=-aa,
                   a_max=aa.copy(), names=tuple(names))

    def as_array(self) -> NDArray[np.float64]:
        """The limits as an array of shape (n, 6), columns in :data:`FIELDS` order."""
        return np.stack([getattr(self, f) for f in FIELDS], axis=1)
