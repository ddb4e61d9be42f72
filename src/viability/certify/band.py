"""Exact viability certificate of a continuous joint's velocity band.

The band :class:`~viability.sets.VelocityBand` is bounded by the two lines ``q̇ = q̇_max``
and ``q̇ = q̇_min``; position plays no part, so checking one state on each line is exact
(the admissible interval of ``u`` is affine in ``q̇`` and independent of ``q``). In discrete
time (period ``T``) the admissible ``u`` keep ``q̇ + u T`` in the band; in continuous time
(Nagumo) ``u`` must point inwards (``u <= 0`` on the top line, ``u >= 0`` on the bottom one).
Either integration scheme gives the same velocity update, so the certificate covers both.

Given the joint's velocity limits, the discrete check uses the round-off allowance of
:mod:`viability.certify.tolerance` (:func:`band_allowance`): the lines moved out by
``2.125 ε_v`` must reach the band widened by ``ε_v`` within the velocity limits tightened by
``ε_v``, which holds for the band of :func:`sampled_band` (the velocity limits moved in by
``4 ε_v``). Without them the band is checked exactly against its own lines.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from viability._validate import check_real
from viability.certify.certificate import verdict_dict
from viability.certify.tolerance import (
    CERT_LAND,
    CERT_LIMIT,
    CERT_STATES,
    REL_TOL,
    SHRINK,
    ULPS,
    check_period,
    check_tol,
)
from viability.errors import LimitsError, SetError
from viability.sets.band import VelocityBand

__all__ = ["BandCertificate", "band_allowance", "certify_band", "sampled_band"]


@dataclass(frozen=True, eq=False)
class BandCertificate:
    """Viability certificate of a :class:`~viability.sets.VelocityBand`.

    It answers like :class:`~viability.certify.Certificate` (``viable``, ``margins``,
    ``worst_margin``, ``vertices_checked``, ``witness``, ``in_maximal``, ``to_dict`` with the
    same keys), but its two "vertices" are the band's boundary lines, which have no position,
    so its witness is a sentence rather than a :class:`~viability.certify.Witness` state.

    Attributes:
        viable: Whether both lines have an admissible acceleration.
        lo: Lower ends of the admissible intervals at ``q̇_max``, ``q̇_min`` [rad/s²], (2,).
        hi: Upper ends [rad/s²], shape (2,).
        period: Sampling period [s], or None for continuous time.
        allowance: The velocity allowance ``ε_v`` used [rad/s] (0: exact check). Either
            integration scheme has the same velocity update, so the verdict holds for both.
    """

    viable: bool
    lo: NDArray[np.float64]
    hi: NDArray[np.float64]
    period: float | None
    allowance: float = 0.0

    @property
    def margins(self) -> NDArray[np.float64]:
        """Interval widths ``hi - lo`` [rad/s²], shape (2,)."""
        return np.asarray(self.hi - self.lo)

    @property
    def worst_margin(self) -> float:
        """The smaller width [rad/s²]."""
        return float(np.min(self.margins))

    @property
    def vertices_checked(self) -> int:
        """Boundary lines checked (2)."""
        return 2

    @property
    def witness(self) -> str | None:
        """None when viable, else which line lacks an admissible acceleration."""
        if self.viable:
            return None
        k = int(np.argmin(self.margins))
        return f"no admissible acceleration on the line qd = {'qd_max' if k == 0 else 'qd_min'}"

    @property
    def in_maximal(self) -> bool:
        """True: the band is the maximal viable set of a continuous joint."""
        return True

    def __bool__(self) -> bool:
        return self.viable

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict with the keys of ``Certificate.to_dict`` (witness a string)."""
        margins = self.margins
        out = verdict_dict(viable=self.viable, worst_margin=self.worst_margin,
                            vertices_checked=self.vertices_checked, witness=self.witness,
                            worst_vertex=int(np.argmin(margins)), period=self.period,
                            in_maximal=self.in_maximal, margins=[float(m) for m in margins])
        out.update(integration="acceleration", tolerance={"q": 0.0, "v": self.allowance})
        return out


def _check_limits(v_min: Any, v_max: Any, a_min: Any, a_max: Any) -> tuple[float, ...]:
    """The four limits as floats: finite, ``v_min < v_max`` and ``a_min < a_max``."""
    vals = tuple(check_real(n, x, LimitsError) for n, x in
                 (("v_min", v_min), ("v_max", v_max), ("a_min", a_min), ("a_max", a_max)))
    if not vals[0] < vals[1]:
        raise LimitsError(f"v_min must be < v_max, got v_min={vals[0]!r}, v_max={vals[1]!r}")
    if not vals[2] < vals[3]:
        raise LimitsError(f"a_min must be < a_max, got a_min={vals[2]!r}, a_max={vals[3]!r}")
    return vals


def band_allowance(v_min: float, v_max: float, a_min: float, a_max: float, period: float,
                   tol: float = REL_TOL) -> float:
    """The velocity allowance ``ε_v`` [rad/s] of a continuous joint (no position limits).

    As in :func:`~viability.certify.joint_tolerance`: ``max(64 ulp(v̄), min(ρ V, a T / 32))``, with
    ``V = q̇_max - q̇_min``, ``a = min(|q̈_min|, q̈_max)`` and ``v̄ = max(|q̇|, T |q̈|)``.
    """
    rho = check_tol(tol)
    v_min, v_max, a_min, a_max = _check_limits(v_min, v_max, a_min, a_max)
    if rho == 0.0:
        return 0.0
    return band_eps(v_min, v_max, a_min, a_max, check_period(period), rho)


def band_eps(v_min: float, v_max: float, a_min: float, a_max: float, T: float,
             rho: float) -> float:
    """:func:`band_allowance` on validated values (internal): the period ``T``, ``ρ``."""
    if rho == 0.0:
        return 0.0
    a_abs, a_brake = max(-a_min, a_max), min(-a_min, a_max)
    v_bar = max(-v_min, v_max, T * a_abs)
    return max(ULPS * math.ulp(v_bar), min(rho * (v_max - v_min), a_brake * T / 32.0))


def sampled_band(v_min: float, v_max: float, a_min: float, a_max: float, period: float,
                 tol: float = REL_TOL) -> VelocityBand:
    """The velocity band of a continuous joint, ``4 ε_v`` inside its velocity limits.

    Args:
        v_min: Lower velocity limit [rad/s], < 0.
        v_max: Upper velocity limit [rad/s], > 0.
        a_min: Lower acceleration limit [rad/s²], < 0.
        a_max: Upper acceleration limit [rad/s²], > 0.
        period: Sampling period ``T`` [s].
        tol: Relative tolerance of the allowance.

    Examples:
        >>> band = sampled_band(-2.0, 2.0, -3.0, 3.0, 0.008)
        >>> band.v_max < 2.0
        True
        >>> certify_band(band, -3.0, 3.0, 0.008, v_limits=(-2.0, 2.0)).viable
        True
    """
    ev = SHRINK * band_allowance(v_min, v_max, a_min, a_max, period, tol)
    return VelocityBand(v_min + ev, v_max - ev)


def certify_band(band: VelocityBand, a_min: float, a_max: float, period: float | None, *,
                 v_limits: tuple[float, float] | None = None,
                 tol: float = REL_TOL) -> BandCertificate:
    """Certify a velocity band for accelerations in ``[a_min, a_max]`` [rad/s²].

    Args:
        band: The band.
        a_min: Lower acceleration limit [rad/s²].
        a_max: Upper acceleration limit [rad/s²].
        period: Sampling period ``T`` [s], or None for continuous time.
        v_limits: The joint's velocity limits ``(q̇_min, q̇_max)`` [rad/s], for the check with
            the round-off allowance (module docstring); None checks the band exactly against
            its own lines.
        tol: Relative tolerance of the allowance (used with ``v_limits``).

    Returns:
        The certificate (see :class:`BandCertificate`).

    Raises:
        SetError: ``band`` not a band, or ``period`` not a supported number (nor None).

    Examples:
        >>> from viability.sets import VelocityBand
        >>> c = certify_band(VelocityBand(-3.0, 3.0), -3.0, 3.0, 0.008)
        >>> c.viable, c.worst_margin
        (True, 3.0)
    """
    if not isinstance(band, VelocityBand):
        raise SetError(f"band must be a VelocityBand, got {type(band).__name__}")
    a_min, a_max = _check_limits(band.v_min, band.v_max, a_min, a_max)[2:]
    v = np.array([band.v_max, band.v_min])
    if period is None:  # tangent cone: u <= 0 on the top line, u >= 0 on the bottom one
        lo = np.array([a_min, max(a_min, 0.0)])
        hi = np.array([min(a_max, 0.0), a_max])
        return BandCertificate(viable=bool(np.all(hi >= lo)), lo=lo, hi=hi, period=period)
    T = check_period(period)
    v_lo, v_hi = band.v_min, band.v_max
    inside_lim, ev = True, 0.0
    if v_limits is not None:
        lo_lim, hi_lim = float(v_limits[0]), float(v_limits[1])
        ev = band_allowance(lo_lim, hi_lim, a_min, a_max, T, tol)
        v = v + np.array([CERT_STATES, -CERT_STATES]) * ev
        v_lo = max(v_lo - CERT_LAND * ev, lo_lim + CERT_LIMIT * ev)
        v_hi = min(v_hi + CERT_LAND * ev, hi_lim - CERT_LIMIT * ev)
        inside_lim = bool(np.all((v >= lo_lim + CERT_LIMIT * ev)
                                 & (v <= hi_lim - CERT_LIMIT * ev)))
    lo = np.maximum(a_min, (v_lo - v) / T)
    hi = np.minimum(a_max, (v_hi - v) / T)
    return BandCertificate(viable=inside_lim and bool(np.all(hi >= lo)), lo=lo, hi=hi,
                           period=T, allowance=0.0 if v_limits is None else ev)
