"""One joint's limits up to jerk: a triple integrator with input ``j = dq̈/dt``."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from viability._validate import check_real
from viability.errors import LimitsError
from viability.limits.joint import FIELDS, JointLimits
from viability.limits.range import SUPPORTED

__all__ = ["JERK_FIELDS", "JerkLimits"]

#: The eight fields of :class:`JerkLimits`, in the order used by arrays and serialisation.
JERK_FIELDS: tuple[str, ...] = (*FIELDS, "j_min", "j_max")


@dataclass(frozen=True)
class JerkLimits:
    r"""Position, velocity, acceleration and jerk limits of one joint (a triple integrator).

    The state is ``(q, q̇, q̈)``, the input the jerk ``j = dq̈/dt``:

    .. math::

        q_{min} \le q \le q_{max},\ \dot q_{min} \le \dot q \le \dot q_{max},\
        \ddot q_{min} \le \ddot q \le \ddot q_{max},\ j_{min} \le j \le j_{max}.

    The first six fields obey the rules of :class:`JointLimits` (and its supported range);
    ``j_min < 0 < j_max``, each of magnitude in ``[1e-9, 1e9]``.

    Attributes:
        q_min: Lower position limit [rad].
        q_max: Upper position limit [rad].
        v_min: Lower velocity limit [rad/s], ``< 0``.
        v_max: Upper velocity limit [rad/s], ``> 0``.
        a_min: Lower acceleration limit [rad/s²], ``< 0``.
        a_max: Upper acceleration limit [rad/s²], ``> 0``.
        j_min: Lower jerk limit [rad/s³], ``< 0``.
        j_max: Upper jerk limit [rad/s³], ``> 0``.
        name: Optional joint name.

    Examples:
        >>> JerkLimits.symmetric(q=2.9, v=2.175, a=15.0, j=7500.0).j_min
        -7500.0
        >>> JerkLimits.symmetric(q=1, v=1, a=1, j=-1)
        Traceback (most recent call last):
        ...
        viability.errors.LimitsError: j_max must be > 0, got -1.0
    """

    q_min: float
    q_max: float
    v_min: float
    v_max: float
    a_min: float
    a_max: float
    j_min: float
    j_max: float
    name: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        for f in JERK_FIELDS:
            object.__setattr__(self, f, check_real(f, getattr(self, f), LimitsError))
        JointLimits(**{f: getattr(self, f) for f in FIELDS})  # the six-field rules
        lo, hi = SUPPORTED["min_magnitude"], SUPPORTED["max_magnitude"]
        for f, sign in (("j_max", 1.0), ("j_min", -1.0)):
            val = getattr(self, f)
            if not sign * val > 0:
                raise LimitsError(f"{f} must be {'> 0' if sign > 0 else '< 0'}, got {val!r}")
            if not lo <= abs(val) <= hi:
                raise LimitsError(f"{f} must have a magnitude in [{lo:g}, {hi:g}] (the supported "
                                  f"range), got {val!r}")

    @classmethod
    def symmetric(cls, q: float, v: float, a: float, j: float, name: str = "") -> JerkLimits:
        """Limits ``±q``, ``±v``, ``±a``, ``±j`` [rad, rad/s, rad/s², rad/s³]."""
        return cls.from_bounds(q_max=q, v_max=v, a_max=a, j_max=j, name=name)

    @classmethod
    def from_bounds(cls, q_max: float, v_max: float, a_max: float, j_max: float,
                    q_min: float | None = None, v_min: float | None = None,
                    a_min: float | None = None, j_min: float | None = None,
                    name: str = "") -> JerkLimits:
        """Limits whose missing lower bounds default to the negated upper bounds."""
        if check_real("j_max", j_max, LimitsError) <= 0:
            raise LimitsError(f"j_max must be > 0, got {float(j_max)!r}")
        base = JointLimits.from_bounds(q_max, v_max, a_max, q_min, v_min, a_min)
        return cls(**{f: getattr(base, f) for f in FIELDS},
                   j_min=-float(j_max) if j_min is None else j_min, j_max=j_max, name=name)

    @classmethod
    def from_joint(cls, joint: JointLimits, j_max: float, j_min: float | None = None
                   ) -> JerkLimits:
        """A :class:`JointLimits` with jerk limits added (``j_min`` defaults to ``-j_max``)."""
        if check_real("j_max", j_max, LimitsError) <= 0:
            raise LimitsError(f"j_max must be > 0, got {float(j_max)!r}")
        return cls(**{f: getattr(joint, f) for f in FIELDS},
                   j_min=-float(j_max) if j_min is None else j_min, j_max=j_max,
                   name=joint.name)

    @property
    def joint(self) -> JointLimits:
        """The position, velocity and acceleration limits as a :class:`JointLimits`."""
        return JointLimits(**{f: getattr(self, f) for f in FIELDS}, name=self.name)

    @property
    def lifted(self) -> JointLimits:
        """The ``(q̇, q̈)`` subsystem as a double integrator: limits ``(q̇, q̈, j)``.

        Velocity and acceleration with jerk as input obey the same equations as position and
        velocity with acceleration as input, so the second-order sets apply to it unchanged.
        """
        return JointLimits(q_min=self.v_min, q_max=self.v_max, v_min=self.a_min,
                           v_max=self.a_max, a_min=self.j_min, a_max=self.j_max, name=self.name)

    def mirrored(self) -> JerkLimits:
        """The limits of ``-q``: every interval negated and swapped (lower guard ↔ upper)."""
        return JerkLimits(q_min=-self.q_max, q_max=-self.q_min, v_min=-self.v_max,
                          v_max=-self.v_min, a_min=-self.a_max, a_max=-self.a_min,
                          j_min=-self.j_max, j_max=-self.j_min, name=self.name)

    def as_array(self) -> NDArray[np.float64]:
        """The eight limits in :data:`JERK_FIELDS` order, shape (8,)."""
        return np.array([getattr(self, f) for f in JERK_FIELDS])

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: :meth:`JointLimits.to_dict` plus ``j_min``, ``j_max``."""
        return {**self.joint.to_dict(), "j_min": self.j_min, "j_max": self.j_max}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> JerkLimits:
        """Inverse of :meth:`to_dict`."""
        missing = [f for f in JERK_FIELDS if f not in data]
        if missing:
            raise LimitsError(f"jerk limits dict is missing {', '.join(missing)}")
        return cls.from_joint(JointLimits.from_dict(dict(data)), j_max=data["j_max"],
                              j_min=data["j_min"])
