"""What a polygon is certified for, and the one check of every function that promises it.

The guarantee of the runtime functions (:func:`~viability.certify.safe_input`,
:func:`~viability.certify.braking_acceleration`, :func:`~viability.certify.admissible_interval`,
:func:`~viability.certify.inside`, :class:`~viability.certify.StepBounds`) holds for a polygon
certified for the joint's limits, the sampling period ``T``, the integration scheme and the
relative tolerance ``tol`` of the call. :func:`check_certified` is the one place that decides
it, for every one of them:

* a :class:`~viability.sets.ViablePolygon` that records a period and a scheme
  (:func:`~viability.certify.sampled_polygon` records ``period``, ``integration`` and
  ``tol``) used with another period or scheme is refused: a :class:`~viability.errors.SetError`
  naming both (a polygon certified for 8 ms is not viable at 200 ms);
* a polygon with a verdict for this ``(limits, T, scheme, tol)`` is trusted: the verdict
  :func:`~viability.certify.sampled_polygon` recorded, or one computed here before;
* any other polygon (a plain :class:`~viability.sets.ConvexPolygon`, a continuous-time polygon
  of :func:`~viability.sets.optimal_polygon`, a polygon used with other limits or another
  ``tol``) is certified on first use by the exact certificate
  (:func:`~viability.certify.certify_polygon`) and the verdict is kept on the polygon (one
  certificate per polygon and call signature); a polygon that fails it is refused, with the
  certificate's witness.

Velocity bands and maximal sets are exact for every period and pass unchecked. The pure
geometry (:func:`~viability.certify.certify_polygon`, the per-requirement intervals of
:mod:`viability.certify.intervals`) is not checked: it is about any polygon.
"""

from __future__ import annotations

import math
from typing import Any, TypeVar

from viability.errors import SetError
from viability.limits import JointLimits
from viability.sets.band import VelocityBand
from viability.sets.geometry import ConvexPolygon
from viability.sets.maximal import MaximalSet

__all__ = ["check_certified", "joint_label", "record_certified"]

#: Attribute of a polygon that holds its verdicts, ``{(limits, T, scheme, tol): reason}``
#: (``reason`` None when viable).
_VERDICTS = "_certified_for"
#: Relative difference of two periods [s] read as the same period (round-off in a caller's
#: arithmetic); such a period is still certified, not trusted, when it is not the recorded one.
PERIOD_RTOL = 1e-9

_P = TypeVar("_P", bound=ConvexPolygon)


def _verdicts(poly: ConvexPolygon) -> dict[tuple[Any, ...], str | None]:
    found: dict[tuple[Any, ...], str | None] | None = poly.__dict__.get(_VERDICTS)
    if found is None:
        found = {}
        object.__setattr__(poly, _VERDICTS, found)  # frozen dataclass: a private cache
    return found


def record_certified(poly: _P, lim: JointLimits, T: float, integration: str,
                     tol: float) -> _P:
    """Record that ``poly`` is certified for ``(lim, T, integration, tol)`` (internal).

    Only for a polygon the exact certificate accepted with exactly these arguments (as
    :func:`~viability.certify.sampled_polygon` does); returns ``poly``.
    """
    _verdicts(poly)[(lim, T, integration, tol)] = None
    return poly


def joint_label(lim: JointLimits, index: int | None = None, param: str = "sets") -> str:
    """``"the polygon for joint 'elbow'"``, or ``"sets[2] (joint 'elbow')"`` for ``n`` sets."""
    name = f"joint {lim.name!r}" if lim.name else None
    if index is None:
        return "the polygon" + (f" for {name}" if name else "")
    return f"{param}[{index}]" + (f" ({name})" if name else "")


def _what(T: float, integration: str) -> str:
    return f"period {T:g} s, {integration} integration"


def check_certified(set_: Any, lim: JointLimits, T: float, integration: str, tol: float,
                    label: str = "the polygon") -> None:
    """Refuse ``set_`` unless it is certified for this call (module docstring); else return.

    Args:
        set_: The set of one joint (validated: a polygon, a velocity band or a maximal set).
        lim: The joint's limits (validated).
        T: The call's sampling period [s] (validated).
        integration: The call's scheme (validated).
        tol: The call's relative tolerance (validated).
        label: How the message names the set (:func:`joint_label`).

    Raises:
        SetError: The set is recorded for another period or scheme (the message names both),
            or it is not viable for this call (the message gives the certificate's witness).
    """
    if isinstance(set_, (VelocityBand, MaximalSet)) or not isinstance(set_, ConvexPolygon):
        return
    period = getattr(set_, "period", None)
    scheme = getattr(set_, "integration", None)
    if period is not None and scheme is not None and (
            scheme != integration or not math.isclose(period, T, rel_tol=PERIOD_RTOL)):
        raise SetError(f"{label} was certified for {_what(period, scheme)}; this call uses "
                       f"{_what(T, integration)}: build the polygon for this period and scheme "
                       f"(sampled_polygon(limits, sides, {T:g}, integration={integration!r}))")
    verdicts = _verdicts(set_)
    key = (lim, T, integration, tol)
    try:
        reason = verdicts[key]
    except KeyError:
        from viability.certify.certificate import certify_unchecked  # it imports the kernels

        cert = certify_unchecked(set_, lim, T, tol, integration)
        reason = None if cert.viable else (
            cert.witness.reason if cert.witness is not None else "not viable")
        verdicts[key] = reason
    if reason is not None:
        raise SetError(f"{label} is not certified for {_what(T, integration)} (tol {tol:g}) and "
                       f"the certificate refuses it there: {reason}; build one with "
                       f"sampled_polygon(limits, sides, {T:g}, integration={integration!r})")
