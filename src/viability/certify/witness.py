"""Why a certificate fails: its :class:`Witness` and the sentences a witness carries.

The reasons are built by :func:`~viability.certify.certify_polygon` for the worst vertex only
(internal helpers: they take validated values).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from viability.certify.intervals import GROUPS
from viability.certify.kernels import row_terms
from viability.certify.scheme import position_gain
from viability.limits import JointLimits
from viability.sets.geometry import ConvexPolygon

__all__ = ["Witness"]


@dataclass(frozen=True)
class Witness:
    """A state of the certified set from which no admissible input exists, and why.

    Attributes:
        state: The state checked ``(q, q̇)`` [rad, rad/s]: the polygon's vertex, moved out by
            the round-off allowance unless ``tol=0``.
        reason: Human-readable explanation naming the conflicting requirements.
        vertex: Index of the vertex in ``polygon.vertices``.
    """

    state: tuple[float, float]
    reason: str
    vertex: int = -1

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready ``{"state": [q, qd], "reason": ..., "vertex": ...}``."""
        return {"state": [float(self.state[0]), float(self.state[1])], "reason": self.reason,
                "vertex": int(self.vertex)}


def fmt(x: float) -> str:
    """A number as the messages print it (6 significant digits)."""
    return f"{x:.6g}"


def outside_reason(k: int, x: NDArray[np.float64], limits: JointLimits, moved: bool) -> str:
    """Why vertex ``k`` at ``x`` fails: it lies outside the (tightened) limits."""
    q, v = float(x[0]), float(x[1])
    if not limits.q_min <= q <= limits.q_max:
        what = f"position limits [{fmt(limits.q_min)}, {fmt(limits.q_max)}] rad"
    else:
        what = f"velocity limits [{fmt(limits.v_min)}, {fmt(limits.v_max)}] rad/s"
    extra = (" once moved out by its round-off allowance (limits tightened by it too; "
             "a certified polygon must keep a few allowances from the limits, as "
             "sampled_polygon does, or certify with tol=0 for the exact check)" if moved else "")
    return f"vertex {k} (q = {fmt(q)}, qd = {fmt(v)}) lies outside the {what}{extra}"


def discrete_reason(k: int, groups: dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]],
                     x: NDArray[np.float64], polygon: ConvexPolygon, limits: JointLimits,
                     period: float, integration: str) -> str:
    """Why vertex ``k`` fails in discrete time: the two requirements that conflict."""
    los = [float(groups[n][0][k]) for n in GROUPS]
    his = [float(groups[n][1][k]) for n in GROUPS]
    eps = 1e-9 * (1.0 + limits.a_max - limits.a_min)
    # On ties name the physical limit first (groups are ordered: acceleration, velocity, ...).
    i_lo = next(i for i, val in enumerate(los) if val >= max(los) - eps)
    i_hi = next(i for i, val in enumerate(his) if val <= min(his) + eps)
    names = list(GROUPS)
    if integration == "velocity":
        names[2] = "position limits at the next sample"
    lo_name, hi_name = names[i_lo], names[i_hi]
    if GROUPS[3] in (lo_name, hi_name):
        rows = _binding_rows(polygon, x[k], period, integration)
        lo_name = lo_name.replace("set constraints", f"constraints of edge {rows[0]}")
        hi_name = hi_name.replace("set constraints", f"constraints of edge {rows[1]}")
    return (f"no admissible acceleration at vertex {k} (q = {fmt(float(x[k, 0]))}, "
            f"qd = {fmt(float(x[k, 1]))}): the {lo_name} require u >= {fmt(los[i_lo])} but "
            f"the {hi_name} require u <= {fmt(his[i_hi])} rad/s^2")


def _binding_rows(polygon: ConvexPolygon, x: NDArray[np.float64], period: float,
                  integration: str) -> tuple[int, int]:
    """Rows of ``A`` giving the polygon's lower and upper bounds on ``u`` at state ``x``."""
    T = period
    gq = position_gain(T, integration)
    A, b = np.asarray(polygon.A), np.asarray(polygon.b)
    c, r = row_terms(A[:, 0], A[:, 1], b, x[0], x[1], T, gq)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = r / c
    lo = np.where(c < 0, ratio, -np.inf)
    hi = np.where(c > 0, ratio, np.inf)
    return int(np.argmax(lo)), int(np.argmin(hi))


def nagumo_reason(k: int, x: NDArray[np.float64], polygon: ConvexPolygon,
                   limits: JointLimits) -> str:
    """Why vertex ``k`` at ``x`` fails in continuous time: no input points into the polygon."""
    where = (f"no admissible acceleration points into the polygon at vertex {k} "
             f"(q = {fmt(float(x[0]))}, qd = {fmt(float(x[1]))}): ")
    lo, hi = -np.inf, np.inf
    m = polygon.n_edges
    for i in ((k - 1) % m, k):
        nq, nv = float(polygon.A[i, 0]), float(polygon.A[i, 1])
        if abs(nv) <= 1e-14:
            if nq * float(x[1]) > 0:
                return where + (f"the velocity carries the state out through edge {i} "
                                "whatever the acceleration")
        elif nv > 0:
            hi = min(hi, -nq * float(x[1]) / nv)
        else:
            lo = max(lo, -nq * float(x[1]) / nv)
    return where + (f"staying inside edges {(k - 1) % m} and {k} requires u in "
                    f"[{fmt(lo)}, {fmt(hi)}] rad/s^2, which misses the acceleration limits "
                    f"[{fmt(limits.a_min)}, {fmt(limits.a_max)}]")
