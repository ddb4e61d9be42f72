"""One joint's position, velocity and acceleration limits (paper Eqs. 1–3)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability._validate import check_real
from viability.errors import LimitsError
from viability.limits.range import order_error, range_error

__all__ = ["FIELDS", "JointLimits", "as_joint_limits"]

#: The six limit fields, in the order used by arrays and serialisation.
FIELDS: tuple[str, ...] = ("q_min", "q_max", "v_min", "v_max", "a_min", "a_max")

@dataclass(frozen=True)
class JointLimits:
    """Position, velocity and acceleration limits of one joint.

    Attributes:
        q_min: Lower position limit [rad] (or [m] for a prismatic joint).
        q_max: Upper position limit [rad], ``> q_min``.
        v_min: Lower velocity limit [rad/s], ``< 0``.
        v_max: Upper velocity limit [rad/s], ``> 0``.
        a_min: Lower acceleration limit [rad/s²], ``< 0`` (the braking deceleration when
            moving towards ``q_max``).
        a_max: Upper acceleration limit [rad/s²], ``> 0`` (the braking acceleration when
            moving towards ``q_min``).
        name: Optional joint name (kept through stacking and serialisation).
    """

    q_min: float
    q_max: float
    v_min: float
    v_max: float
    a_min: float
    a_max: float
    name: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        for f in FIELDS:
            object.__setattr__(self, f, check_real(f, getattr(self, f), LimitsError))
        msg = order_error(lambda f: getattr(self, f)) or range_error(
            lambda f: getattr(self, f))
        if msg is not None:
            raise LimitsError(msg)

    @classmethod
    def symmetric(cls, q: float, v: float, a: float, name: str = "") -> JointLimits:
        """Limits ``±q``, ``±v``, ``±a`` [rad, rad/s, rad/s²]."""
        return cls.from_bounds(q_max=q, v_max=v, a_max=a, name=name)

    @classmethod
    def from_bounds(cls, q_max: float, v_max: float, a_max: float, q_min: float | None = None,
                    v_min: float | None = None, a_min: float | None = None,
                    name: str = "") -> JointLimits:
        """Limits whose missing lower bounds default to the negated upper bounds."""
        vals = {"q_max": q_max, "v_max": v_max, "a_max": a_max}
        for f in vals:
            if check_real(f, vals[f], LimitsError) <= 0 and f != "q_max":
                raise LimitsError(f"{f} must be > 0, got {float(vals[f])!r}")
        if q_min is None and float(q_max) <= 0:
            raise LimitsError(f"q_max must be > 0 when q_min is omitted, got {float(q_max)!r}")
        return cls(q_min=-float(q_max) if q_min is None else q_min, q_max=q_max,
                   v_min=-float(v_max) if v_min is None else v_min, v_max=v_max,
                   a_min=-float(a_max) if a_min is None else a_min, a_max=a_max, name=name)

    @property
    def q_range(self) -> float:
        """Width of the position range ``q_max - q_min`` [rad]."""
        return self.q_max - self.q_min

    @property
    def q_mean(self) -> float:
        """Mid-range position ``(q_max + q_min) / 2`` [rad] (the paper's ``q_mean``)."""
        return 0.5 * (self.q_max + self.q_min)

    def inset(self, dq: float, dv: float) -> JointLimits:
        """The limits moved inwards (accelerations kept), e.g. to leave a round-off allowance.

        Each position limit moves by ``dq`` [rad], each velocity limit by ``dv`` [rad/s].

        Args:
            dq: Position inset [rad], ``>= 0`` and less than half the range.
            dv: Velocity inset [rad/s], ``>= 0`` and less than each velocity limit.

        Returns:
            The inset limits (the supported-range check is not repeated for them).

        Raises:
            LimitsError: When the inset empties a range.

        Examples:
            >>> JointLimits.symmetric(1.0, 2.0, 3.0).inset(0.25, 0.5).as_array().tolist()
            [-0.75, 0.75, -1.5, 1.5, -3.0, 3.0]
        """
        vals = {"q_min": self.q_min + dq, "q_max": self.q_max - dq,
                "v_min": self.v_min + dv, "v_max": self.v_max - dv,
                "a_min": self.a_min, "a_max": self.a_max}
        if not (dq >= 0 and dv >= 0):
            raise LimitsError(f"dq and dv must be >= 0, got dq={dq!r}, dv={dv!r}")
        msg = order_error(vals.__getitem__)
        if msg is not None:
            raise LimitsError(f"the inset (dq={dq:.3g}, dv={dv:.3g}) leaves no room: {msg}")
        out = object.__new__(JointLimits)
        for f, val in vals.items():
            object.__setattr__(out, f, float(val))
        object.__setattr__(out, "name", self.name)
        return out

    def braking_distance(self, v: ArrayLike) -> NDArray[np.float64]:
        """Distance [rad] needed to stop from velocity ``v`` [rad/s] at full braking.

        Positive velocities brake with ``a_min``, negative ones with ``a_max``; shape of ``v``.
        """
        v = np.asarray(v, dtype=float)
        out: NDArray[np.float64] = np.where(
            v > 0, v**2 / (2 * -self.a_min), v**2 / (2 * self.a_max))
        return out

    def as_array(self) -> NDArray[np.float64]:
        """The six limits in :data:`FIELDS` order, shape (6,)."""
        return np.array([getattr(self, f) for f in FIELDS])

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict of the limits (and the name when set)."""
        out: dict[str, Any] = {f: getattr(self, f) for f in FIELDS}
        if self.name:
            out["name"] = self.name
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> JointLimits:
        """Inverse of :meth:`to_dict`."""
        missing = [f for f in FIELDS if f not in data]
        if missing:
            raise LimitsError(f"limits dict is missing {', '.join(missing)}")
        return cls(**{f: data[f] for f in FIELDS}, name=str(data.get("name", "")))


def as_joint_limits(value: Any, name: str = "limits") -> JointLimits:
    """``value`` as :class:`JointLimits`: itself, or built from a dict of the six fields.

    Raises:
        LimitsError: Anything else, naming ``name`` and the type received.

    Examples:
        >>> as_joint_limits({"q_min": -1, "q_max": 1, "v_min": -1, "v_max": 1, "a_min": -1,
        ...                  "a_max": 1}).q_max
        1.0
        >>> as_joint_limits(None)
        Traceback (most recent call last):
        ...
        viability.errors.LimitsError: limits must be a JointLimits (or a dict with q_min, q_max, \
v_min, v_max, a_min, a_max), got NoneType
    """
    if isinstance(value, JointLimits):
        return value
    if isinstance(value, Mapping):
        return JointLimits.from_dict(dict(value))
    raise LimitsError(f"{name} must be a JointLimits (or a dict with {', '.join(FIELDS)}), got "
                      f"{type(value).__name__}")
