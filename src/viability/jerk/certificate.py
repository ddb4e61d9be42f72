r"""The exact discrete-time certificate of a jerk-limited joint's polytope, with a witness.

**Vertex certificate (exact).** The set ``G`` of pairs ``(x, j)`` meeting all of the above is
convex (an intersection of half-spaces of ``(x, j)``, one per row and per ``t``), so a polytope
``P`` has an admissible jerk at every state iff every *vertex* has one: a state
``x = Σ λ_k s_k`` takes ``j = Σ λ_k j_k``. The certificate (:func:`certify_polytope`) computes
each vertex's interval in closed form; the margin is its width ``hi - lo`` [rad/s³], the
witness the vertex with the most negative one and the two requirements that conflict there.

**Round-off allowance** (:mod:`viability.jerk.tolerance`): the certificate checks the vertices
of ``{A x ≤ b + 2.125 h}`` (:func:`expanded_vertices`) landing in ``{A x⁺ ≤ b + h}`` within
the limits ``⊖ ε``, with the exact intervals of :mod:`viability.jerk.intervals`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from viability.certify.kernels import intersect
from viability.certify.tolerance import CERT_LAND, CERT_LIMIT, CERT_STATES, REL_TOL, check_tol
from viability.errors import SetError
from viability.jerk.intervals import (
    Interval,
    landing_interval,
    limit_arrays,
    limit_intervals,
    polytope_period,
)
from viability.jerk.polytope import JerkPolytope, axis_scale
from viability.jerk.tolerance import JerkTolerance, jerk_tolerance

__all__ = ["JerkCertificate", "JerkWitness", "certify_polytope", "expanded_vertices"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class JerkWitness:
    """A checked state with no admissible jerk, and the two requirements that conflict.

    Attributes:
        state: ``(q, q̇, q̈)`` [rad, rad/s, rad/s²].
        reason: Human-readable explanation.
        vertex: Index of the checked vertex.
    """

    state: tuple[float, float, float]
    reason: str
    vertex: int

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {"state": list(self.state), "reason": self.reason, "vertex": self.vertex}


@dataclass(frozen=True, eq=False)
class JerkCertificate:
    """The verdict of :func:`certify_polytope`.

    Attributes:
        viable: Whether every checked vertex has an admissible jerk.
        margins: Per-vertex width ``hi - lo`` [rad/s³], shape (k,).
        lo: Lower ends, shape (k,).
        hi: Upper ends, shape (k,).
        vertices: The states checked (vertices of ``A x ≤ b + 2.125h``), shape (k, 3).
        worst_vertex: Index of the smallest margin.
        witness: None when viable, else the worst vertex and why.
        period: ``T`` [s].
        tol: Relative tolerance ``ρ``.
        tolerance: The allowance ``ε``.
    """

    viable: bool
    margins: Array
    lo: Array
    hi: Array
    vertices: Array
    worst_vertex: int
    witness: JerkWitness | None
    period: float
    tol: float
    tolerance: JerkTolerance = field(default_factory=lambda: JerkTolerance(0.0, 0.0, 0.0))

    def __bool__(self) -> bool:
        return self.viable

    @property
    def worst_margin(self) -> float:
        """Smallest margin [rad/s³]."""
        return float(self.margins[self.worst_vertex])

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        wm = self.worst_margin
        return {"viable": self.viable, "worst_margin": wm if math.isfinite(wm) else None,
                "vertices_checked": int(self.vertices.shape[0]), "period": self.period,
                "tol": self.tol, "witness": None if self.witness is None
                else self.witness.to_dict(),
                "tolerance": {"q": self.tolerance.q, "v": self.tolerance.v,
                              "a": self.tolerance.a}}


def expanded_vertices(polytope: JerkPolytope, offset: Array) -> Array:
    """Vertices of ``{A x ≤ b + offset}`` (shape (k, 3)), by half-space intersection.

    The polytope expanded by ``offset`` (shape (m,)), vertices in no particular order (the
    polygon counterpart, :func:`viability.certify.kernels.offset_vertices`, keeps the
    polygon's order, which a 3-D polytope has not).
    """
    from scipy.spatial import HalfspaceIntersection, QhullError

    if not np.any(offset):
        return np.array(polytope.vertices, dtype=float)
    scale = axis_scale(polytope.limits)
    As = polytope.A * scale
    nrm = np.linalg.norm(As, axis=1)
    hs = np.hstack([As / nrm[:, None], (-(polytope.b + offset) / nrm)[:, None]])
    centre = polytope.vertices.mean(axis=0) / scale
    try:
        hsi = HalfspaceIntersection(hs, centre)
    except (QhullError, ValueError) as e:
        raise SetError(f"the polytope's expanded vertices cannot be computed: {e}") from e
    pts = np.asarray(hsi.intersections, dtype=float) * scale
    return np.asarray(np.unique(np.round(pts, 15), axis=0), dtype=float)


def certify_polytope(polytope: JerkPolytope, period: float | None = None,
                     tol: float = REL_TOL) -> JerkCertificate:
    """The exact discrete-time certificate of a polytope (module docstring).

    Args:
        polytope: ``A x ≤ b`` with its vertices and limits.
        period: ``T`` [s]; default the polytope's own.
        tol: Relative tolerance ``ρ`` of the allowance (0: the exact mathematical check).

    Returns:
        The :class:`JerkCertificate`.
    """
    T = polytope_period(polytope, period)
    rho = check_tol(tol)
    lim = polytope.limits
    eps = jerk_tolerance(lim, T, rho)
    h = eps.rows(polytope.A)
    X = expanded_vertices(polytope, CERT_STATES * h)
    groups = limit_intervals(limit_arrays(lim, eps, CERT_LIMIT), X, T)
    beta = polytope.b + CERT_LAND * h
    groups["polytope"] = landing_interval(np.broadcast_to(polytope.A, (len(X), *polytope.A.shape)),
                                          np.broadcast_to(beta, (len(X), beta.size)), X, T)
    lo, hi = intersect(*groups.values())
    with np.errstate(invalid="ignore"):
        margins = np.where(np.isfinite(hi - lo), hi - lo, -np.inf)
    k = int(np.argmin(margins))
    viable = bool(margins[k] >= 0)
    witness = None if viable else JerkWitness(
        state=(float(X[k, 0]), float(X[k, 1]), float(X[k, 2])),
        reason=_reason(groups, k), vertex=k)
    return JerkCertificate(viable=viable, margins=margins, lo=lo, hi=hi, vertices=X,
                           worst_vertex=k, witness=witness, period=T, tol=rho, tolerance=eps)


def _reason(groups: dict[str, Interval], k: int) -> str:
    lo_name = max(groups, key=lambda g: float(groups[g][0][k]))
    hi_name = min(groups, key=lambda g: float(groups[g][1][k]))
    return (f"{lo_name} needs j >= {float(groups[lo_name][0][k]):.6g} rad/s^3 but {hi_name} "
            f"needs j <= {float(groups[hi_name][1][k]):.6g} rad/s^3")

