"""Exact viability certificate of a continuous joint's velocity band.

The band :class:`~viability.sets.VelocityBand` is bounded by the two lines ``q̇ = q̇_max``
and ``q̇ = q̇_min``; position plays no part, so checking one state on each line is exact
(the admissible interval of ``u`` is affine in ``q̇`` and independent of ``q``). In discrete
time (period ``T``) the admissible ``u`` keep ``q̇ + u T`` in the band; in continuous time
(Nagumo) ``u`` must point inwards (``u <= 0`` on the top line, ``u >= 0`` on the bottom one).
Either integration scheme gives the same velocity update, so the certificate covers both.

Given the joint's ``limits``, the discrete check uses the round-off allowance of
:mod:`viability.certify.tolerance`: the lines moved out by ``2.125 ε_v`` must reach the band
widened by ``ε_v`` within the velocity limits tightened by ``ε_v``, which holds for the band
of :func:`sampled_band` (the velocity limits moved in by ``4 ε_v``). Without ``limits`` the
band is checked exactly against its own lines.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from viability.certify.certificate import _verdict_dict
from viability.certify.tolerance import (
    CERT_LAND,
    CERT_LIMIT,
    CERT_STATES,
    REL_TOL,
    SHRINK,
    check_period,
    tolerance,
)
from viability.errors import SetError
from viability.limits import JointLimits, as_joint_limits
from viability.sets.band import VelocityBand

__all__ = ["BandCertificate", "certify_band", "sampled_band"]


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
    """

    viable: bool
    lo: NDArray[np.float64]
    hi: NDArray[np.float64]
    period: float | None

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
        return _verdict_dict(viable=self.viable, worst_margin=self.worst_margin,
                             vertices_checked=self.vertices_checked, witness=self.witness,
                             worst_vertex=int(np.argmin(margins)), period=self.period,
                             in_maximal=self.in_maximal, margins=[float(m) for m in margins])


def sampled_band(limits: JointLimits, period: float, tol: float = REL_TOL) -> VelocityBand:
    """The velocity band of a continuous joint, inside its limits by ``4 ε_v`` (certifiable).

    Example:
        >>> from viability.limits import JointLimits
        >>> lim = JointLimits.symmetric(1.0, 2.0, 3.0)
        >>> band = sampled_band(lim, 0.008)
        >>> band.v_max < 2.0, certify_band(band, -3.0, 3.0, 0.008, limits=lim).viable
        (True, True)
    """
    lim = as_joint_limits(limits)
    eps = tolerance(lim, check_period(period), tol)
    return VelocityBand(lim.v_min + SHRINK * eps.v, lim.v_max - SHRINK * eps.v)


def certify_band(band: VelocityBand, a_min: float, a_max: float, period: float | None, *,
                 limits: JointLimits | None = None, tol: float = REL_TOL) -> BandCertificate:
    """Certify a velocity band for accelerations in ``[a_min, a_max]`` [rad/s²].

    Args:
        band: The band.
        a_min: Lower acceleration limit [rad/s²].
        a_max: Upper acceleration limit [rad/s²].
        period: Sampling period ``T`` [s], or None for continuous time.
        limits: The joint's limits, for the check with the round-off allowance (module
            docstring); None checks the band exactly against its own lines.
        tol: Relative tolerance of the allowance (used with ``limits``).

    Returns:
        The certificate (see :class:`BandCertificate`).

    Raises:
        SetError: ``period`` not a supported number (nor None).

    Example:
        >>> from viability.sets import VelocityBand
        >>> c = certify_band(VelocityBand(-3.0, 3.0), -3.0, 3.0, 0.008)
        >>> c.viable, c.worst_margin
        (True, 3.0)
    """
    if not isinstance(band, VelocityBand):
        raise SetError(f"band must be a VelocityBand, got {type(band).__name__}")
    v = np.array([band.v_max, band.v_min])
    if period is None:  # tangent cone: u <= 0 on the top line, u >= 0 on the bottom one
        lo = np.array([a_min, max(a_min, 0.0)])
        hi = np.array([min(a_max, 0.0), a_max])
        return BandCertificate(viable=bool(np.all(hi >= lo)), lo=lo, hi=hi, period=period)
    T = check_period(period)
    v_lo, v_hi = band.v_min, band.v_max
    if limits is not None:
        lim = as_joint_limits(limits)
        ev = tolerance(lim, T, tol).v
        v = v + np.array([CERT_STATES, -CERT_STATES]) * ev
        v_lo = max(v_lo - CERT_LAND * ev, lim.v_min + CERT_LIMIT * ev)
        v_hi = min(v_hi + CERT_LAND * ev, lim.v_max - CERT_LIMIT * ev)
        inside_lim = bool(np.all((v >= lim.v_min + CERT_LIMIT * ev)
                                 & (v <= lim.v_max - CERT_LIMIT * ev)))
    else:
        inside_lim = True
    lo = np.maximum(a_min, (v_lo - v) / T)
    hi = np.minimum(a_max, (v_hi - v) / T)
    return BandCertificate(viable=inside_lim and bool(np.all(hi >= lo)), lo=lo, hi=hi,
                           period=T)
