r"""Validated, immutable joint and robot limits.

A joint is a double integrator with state ``(q, q̇)`` and input ``q̈``, bounded by

.. math::

    q_{min} \le q \le q_{max}, \quad \dot q_{min} \le \dot q \le \dot q_{max},
    \quad \ddot q_{min} \le \ddot q \le \ddot q_{max}

(paper Eqs. 1–3). Limits may be asymmetric; the velocity and acceleration intervals must
contain zero strictly (a joint must be able to stand still and to brake both ways).

**Supported range.** Every magnitude the geometry depends on — the range ``q_max - q_min``,
``|q̇_min|``, ``q̇_max``, ``|q̈_min|``, ``q̈_max`` — must lie in ``[1e-9, 1e9]`` (in the joint's
units), the position limits within ``±1e9``, and the range must span at least ``2^20`` units
in the last place of ``max(|q_min|, |q_max|)`` (about six significant digits of the range
survive at that offset: 1 mrad at 1e6 rad is fine, 1e-12 rad at 1e3 rad is not). Outside it,
squares and ratios of the limits over- or underflow double precision; such limits are
rejected with one :class:`~viability.errors.LimitsError` naming the field
(:data:`SUPPORTED`).

Examples:
    >>> from viability.limits import JointLimits
    >>> j = JointLimits.symmetric(q=3.14, v=2.16, a=6.0)
    >>> j.q_min, j.v_max, j.a_min
    (-3.14, 2.16, -6.0)
    >>> JointLimits(q_min=1.0, q_max=0.5, v_min=-1, v_max=1, a_min=-1, a_max=1)
    Traceback (most recent call last):
    ...
    viability.errors.LimitsError: q_min must be < q_max, got q_min=1.0, q_max=0.5
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability._validate import check_real
from viability.errors import LimitsError

__all__ = ["FIELDS", "SUPPORTED", "JointLimits", "RobotLimits", "as_joint_limits"]

#: The six limit fields, in the order used by arrays and serialisation.
FIELDS: tuple[str, ...] = ("q_min", "q_max", "v_min", "v_max", "a_min", "a_max")

#: The supported numeric range (see the module docstring): smallest and largest magnitude of
#: the range, speeds and accelerations, largest ``|q|``, and the fewest units in the last
#: place of ``max(|q_min|, |q_max|)`` that the range must span.
SUPPORTED: dict[str, float] = {"min_magnitude": 1e-9, "max_magnitude": 1e9,
                               "max_position": 1e9, "min_range_ulps": float(2**20)}


def _range_error(get: Any, label: Any = str) -> str | None:
    """The first message for a value outside :data:`SUPPORTED`, or None."""
    lo, hi = SUPPORTED["min_magnitude"], SUPPORTED["max_magnitude"]
    for name in ("q_max", "q_min"):
        if abs(get(name)) > SUPPORTED["max_position"]:
            return (f"{label(name)} must be within ±{SUPPORTED['max_position']:g} (the supported "
                    f"range), got {get(name)!r}")
    span = get("q_max") - get("q_min")
    offset = max(abs(get("q_min")), abs(get("q_max")))
    if not lo <= span <= hi:
        return (f"{label('q_max')} - {label('q_min')} must be in [{lo:g}, {hi:g}] (the supported "
                f"range), got {span!r}")
    if span < SUPPORTED["min_range_ulps"] * math.ulp(offset):
        return (f"{label('q_max')} - {label('q_min')} = {span!r} is below the resolution of "
                f"double precision at |q| = {offset:g} (it must span at least 2^20 units in the "
                f"last place, {SUPPORTED['min_range_ulps'] * math.ulp(offset):.3g})")
    for name in ("v_min", "v_max", "a_min", "a_max"):
        if not lo <= abs(get(name)) <= hi:
            return (f"{label(name)} must have a magnitude in [{lo:g}, {hi:g}] (the supported "
                    f"range), got {get(name)!r}")
    return None


def _order_errors(get: Any, label: Any = str) -> str | None:
    """Return the first ordering error message, or None (scalar or per-index ``get``)."""
    lo, hi = label("q_min"), label("q_max")
    if not get("q_min") < get("q_max"):
        return f"{lo} must be < {hi}, got {lo}={get('q_min')!r}, {hi}={get('q_max')!r}"
    for name, sign in (("v_min", -1), ("v_max", 1), ("a_min", -1), ("a_max", 1)):
        val = get(name)
        if not sign * val > 0:
            rel = "< 0" if sign < 0 else "> 0"
            return f"{label(name)} must be {rel}, got {val!r}"
    return None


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
        msg = _order_errors(lambda f: getattr(self, f)) or _range_error(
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
        msg = _order_errors(vals.__getitem__)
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
            msg = _order_errors(get, label) or _range_error(get, label)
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


__all__ += ["JERK_FIELDS", "JerkLimits"]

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
