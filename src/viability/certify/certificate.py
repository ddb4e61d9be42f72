"""Exact viability certificates for convex polygons, in discrete and in continuous time.

**Discrete time** (sampling period ``T``, input held over each period, either integration
scheme of :mod:`viability.certify.scheme`). Let ``G`` be the set of pairs ``(x, u)`` such that
``u ∈ [q̈_min, q̈_max]``, the next state ``x⁺`` lies in a polygon ``{A x ≤ b'}`` with its
velocity within limits, and the position stays within its limits over the period. Each
requirement is a half-space in ``(x, u)`` (the inter-sample one of the acceleration scheme is
a family of half-spaces, one per ``t``), so ``G`` is convex. A polygon ``S`` has an admissible
input at every point iff every vertex ``s_j`` has some ``u_j`` with ``(s_j, u_j) ∈ G``: a point
``x = Σ λ_j s_j`` (convex weights) gets ``u = Σ λ_j u_j`` and ``(x, u) ∈ G`` by convexity; the
converse is trivial. So checking the vertices is exact, and at a vertex the admissible ``u``
form an interval in closed form (:mod:`viability.certify.intervals`): no LP is needed.

**With the round-off allowance** (:mod:`viability.certify.tolerance`, default): the vertices
checked are those of ``{A x ≤ b + 2.125h}`` (a little more than the certified set
``S = {A x ≤ b + 2h}``), and each must reach
``{A x⁺ ≤ b + h}`` while keeping its position and velocity within the limits tightened by
``ε``. That is the statement the runtime interval, the braking law and the MPC's guard rely
on, so that round-off never breaks the guarantee in closed loop. With ``tol=0`` the check is
the exact mathematical one (``S = P``, target ``P``, the true limits).

**Continuous time** (Nagumo / Aubin viability theorem, the dynamics ``ẋ = (q̇, u)`` being
Lipschitz with a convex compact input set): ``P`` is viable iff at every boundary point some
``u`` points into the tangent cone. At a vertex the cone is ``{d : n_i · d ≤ 0}`` for its two
edges' outward normals ``n_i``; along an edge the condition ``n_q q̇ + min_u n_q̇ u ≤ 0`` is
affine in ``x``, so the vertices decide it again. This check is about the paper's
continuous-time object; there ``tol`` (relative) *loosens* the limits, so that a polygon
touching them after a round trip through text is not rejected for a ``1e-15`` excess.

**Margin** of a vertex: the width ``u_hi - u_lo`` [rad/s²] of its admissible interval;
negative when no ``u`` exists (then ``u_lo - u_hi`` is how far apart the conflicting
requirements are), ``-inf`` for a vertex outside the (tightened) position or velocity limits.
In discrete time a polygon is viable iff every margin is ``≥ 0``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from viability._deprecation import moved_names
from viability.certify.intervals import step_groups
from viability.certify.kernels import frame, frame_vertices, outside, relaxed
from viability.certify.maximal import polygon_in_maximal
from viability.certify.scheme import check_integration
from viability.certify.tolerance import (
    CERT_LAND,
    CERT_LIMIT,
    CERT_STATES,
    REL_TOL,
    Tolerance,
    allowance,
    check_period,
    check_tol,
    room_error,
)
from viability.certify.witness import (
    Witness,
    discrete_reason,
    fmt,
    nagumo_reason,
    outside_reason,
)
from viability.errors import LimitsError, SetError
from viability.limits import JointLimits, as_joint_limits
from viability.sets.geometry import ConvexPolygon

__all__ = ["Certificate", "Witness", "certify_polygon", "worst_margin"]

#: Names that moved to :mod:`viability.certify.maximal` (old paths kept for one release).
__getattr__ = moved_names(__name__, {"contained_in_maximal": "viability.certify.maximal",
                                     "greedy_peak": "viability.certify.maximal"})


@dataclass(frozen=True, eq=False)
class Certificate:
    """The verdict of :func:`certify_polygon`, with its evidence.

    Attributes:
        viable: Whether the polygon is viable (every vertex has an admissible input).
        margins: Per-vertex margin [rad/s²], shape (m,) (see the module docstring).
        lo: Lower ends of the vertices' admissible intervals [rad/s²], shape (m,).
        hi: Upper ends [rad/s²], shape (m,); ``lo > hi`` at a failing vertex.
        vertices: The states checked, shape (m, 2): the polygon's vertices, moved out by the
            round-off allowance in discrete time (``vertices[k]`` belongs to vertex ``k``).
        worst_vertex: Index of the vertex with the smallest margin.
        witness: None when viable, else the worst vertex and the reason it fails.
        period: The sampling period [s], or None for the continuous-time (Nagumo) check.
        in_maximal: Whether every vertex lies in the maximal set (Eq. 7 for continuous time,
            the discrete-time one of the scheme otherwise) — a necessary condition for
            viability, reported as a cross-check.
        tol: Relative tolerance used.
        integration: The integration scheme certified (``"acceleration"`` or ``"velocity"``).
        tolerance: The round-off allowance ``ε`` (zero for ``tol=0`` and continuous time).
    """

    viable: bool
    margins: NDArray[np.float64]
    lo: NDArray[np.float64]
    hi: NDArray[np.float64]
    vertices: NDArray[np.float64]
    worst_vertex: int
    witness: Witness | None
    period: float | None
    in_maximal: bool
    tol: float = REL_TOL
    integration: str = "acceleration"
    tolerance: Tolerance = field(default_factory=lambda: Tolerance(0.0, 0.0))

    def __post_init__(self) -> None:
        for name in ("margins", "lo", "hi", "vertices"):
            arr = np.array(getattr(self, name), dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    def __bool__(self) -> bool:
        return self.viable

    @property
    def worst_margin(self) -> float:
        """The smallest per-vertex margin [rad/s²] (``-inf`` for a vertex outside the limits)."""
        return float(self.margins[self.worst_vertex])

    @property
    def worst_state(self) -> tuple[float, float]:
        """The worst vertex as ``(q, q̇)``."""
        v = self.vertices[self.worst_vertex]
        return float(v[0]), float(v[1])

    @property
    def vertices_checked(self) -> int:
        """Number of vertices checked."""
        return int(self.vertices.shape[0])

    @property
    def mode(self) -> str:
        """``"discrete"`` or ``"continuous"``."""
        return "continuous" if self.period is None else "discrete"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: viable, worst_margin (None if infinite), vertices_checked, witness.

        Also ``worst_vertex``, ``mode``, ``period``, ``in_maximal``, ``margins``,
        ``integration`` and ``tolerance`` (``{"q": ε_q, "v": ε_v}``).
        """

        def fin(x: float) -> float | None:
            return float(x) if math.isfinite(x) else None

        out = verdict_dict(
            viable=self.viable, worst_margin=fin(self.worst_margin),
            vertices_checked=self.vertices_checked,
            witness=None if self.witness is None else self.witness.to_dict(),
            worst_vertex=self.worst_vertex, period=self.period, in_maximal=self.in_maximal,
            margins=[fin(float(m)) for m in self.margins])
        out.update(integration=self.integration,
                   tolerance={"q": self.tolerance.q, "v": self.tolerance.v})
        return out

    def __str__(self) -> str:
        what = ("continuous time (Nagumo)" if self.period is None
                else f"sampling period T = {self.period:g} s, {self.integration} integration")
        head = f"{'VIABLE' if self.viable else 'NOT VIABLE'} for {what}"
        q, v = self.worst_state
        maximal = "maximal set (Eq. 7)" if self.period is None else "discrete-time maximal set"
        checked = f"  vertices checked: {self.vertices_checked}"
        if not self.tolerance.is_zero:
            checked += (f" (each moved out by the round-off allowance {self.tolerance.q:.3g} "
                        f"rad, {self.tolerance.v:.3g} rad/s)")
        margin = self.worst_margin
        lines = [head, checked,
                 f"  worst margin: {fmt(margin)} "
                 f"rad/s^2 at vertex {self.worst_vertex} (q = {q:.6g} rad, qd = {v:.6g} rad/s)",
                 f"  inside the {maximal}: {'yes' if self.in_maximal else 'no'}"]
        if self.witness is not None:
            lines.append(f"  witness: {self.witness.reason}")
        return "\n".join(lines)


def verdict_dict(*, viable: bool, worst_margin: float | None, vertices_checked: int,
                  witness: Any, worst_vertex: int, period: float | None, in_maximal: bool,
                  margins: Sequence[float | None]) -> dict[str, Any]:
    """The JSON layout shared by every certificate's ``to_dict`` (keys in this order).

    Values are taken as given (a caller maps non-finite margins to None if it wants to);
    ``mode`` is derived from ``period``.

    Args:
        viable: The verdict.
        worst_margin: The smallest margin [rad/s²], or None.
        vertices_checked: Number of boundary points (vertices, lines) checked.
        witness: JSON-ready witness (None when viable).
        worst_vertex: Index of the smallest margin.
        period: Sampling period [s], or None for continuous time.
        in_maximal: Whether the set lies in the maximal viable set.
        margins: Per-point margins [rad/s²] (or None), length ``vertices_checked``.

    Returns:
        ``{"viable", "worst_margin", "vertices_checked", "witness", "worst_vertex", "mode",
        "period", "in_maximal", "margins"}``.
    """
    return {
        "viable": bool(viable),
        "worst_margin": worst_margin,
        "vertices_checked": int(vertices_checked),
        "witness": witness,
        "worst_vertex": int(worst_vertex),
        "mode": "continuous" if period is None else "discrete",
        "period": period,
        "in_maximal": bool(in_maximal),
        "margins": list(margins),
    }


def _nagumo(polygon: ConvexPolygon, limits: JointLimits, x: NDArray[np.float64],
            tol: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Per-vertex interval of ``u`` pointing into the tangent cone (both incident edges).

    Edge ``i`` needs ``n_q q̇ + n_q̇ u ≤ tol (|n_q| v_s + |n_q̇| a_s)`` (``v_s``, ``a_s`` the
    velocity and acceleration scales): the slack keeps an edge made a hair off-vertical by
    rounding (``n_q̇ ~ 1e-14``) from turning a ``1e-16`` velocity into a bound on ``u``.
    """
    A = polygon.A
    lo, hi = np.full(len(x), limits.a_min), np.full(len(x), limits.a_max)
    v_s = max(1.0, -limits.v_min, limits.v_max)
    a_s = max(1.0, -limits.a_min, limits.a_max)
    for normals in (np.roll(A, 1, axis=0), A):  # edge ending at vertex k, edge starting at k
        nq, nv = normals[:, 0], normals[:, 1]
        rhs = -nq * x[:, 1] + tol * (np.abs(nq) * v_s + np.abs(nv) * a_s)
        tiny = np.abs(nv) <= 1e-14
        ratio = rhs / np.where(tiny, 1.0, nv)
        hi = np.where(~tiny & (nv > 0), np.minimum(hi, ratio), hi)
        lo = np.where(~tiny & (nv < 0), np.maximum(lo, ratio), lo)
        hi = np.where(tiny & (rhs < 0), -np.inf, hi)
    return lo, hi


@dataclass(frozen=True)
class _Check:
    """The raw outcome of the vertex check (shared by the certificate and the fast margin)."""

    points: NDArray[np.float64]
    margins: NDArray[np.float64]
    lo: NDArray[np.float64]
    hi: NDArray[np.float64]
    out: NDArray[np.bool_]
    limits: JointLimits
    eps: Tolerance
    groups: dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]] | None
    note: str | None = None


def _discrete_check(polygon: ConvexPolygon, limits: JointLimits, T: float, tol: float,
                    integration: str) -> _Check:
    eps = allowance(limits, T, tol)
    try:
        tight = eps.inset(limits, CERT_LIMIT)
    except LimitsError as e:  # an allowance as wide as the range: outside the supported range
        raise SetError(f"cannot certify at period {T:g} s: "
                       f"{room_error(limits, T, eps) or e}") from e
    fr = frame(polygon)
    try:  # the vertices in the polygon's frame (no rounding at the scale of |q|)
        ys = frame_vertices(fr, polygon, CERT_STATES * eps.rows(fr.A))
    except SetError:  # so thin that its moved-out edges cannot be intersected in doubles
        n = len(polygon.vertices)
        inf = np.full(n, -np.inf)
        return _Check(np.asarray(polygon.vertices, dtype=float), inf, inf, inf,
                      np.ones(n, bool), tight, eps, None,
                      note="the polygon is too thin for its edges, moved out by the round-off "
                           "allowance, to be intersected in double precision")
    groups = step_groups(polygon, limits, ys, T, integration, eps, CERT_LAND, CERT_LIMIT, fr)
    lo = np.maximum.reduce([g[0] for g in groups.values()])
    hi = np.minimum.reduce([g[1] for g in groups.values()])
    out = outside(ys, tight, fr.qc)
    with np.errstate(invalid="ignore"):
        margins = np.where(out, -np.inf, hi - lo)
    margins = np.where(np.isnan(margins), -np.inf, margins)
    pts = np.array(ys, dtype=float)
    pts[:, 0] += fr.qc  # reported in absolute coordinates (rounded to the grid at |q|)
    return _Check(pts, margins, lo, hi, out, tight, eps, groups)


def _continuous_check(polygon: ConvexPolygon, limits: JointLimits, tol: float) -> _Check:
    x = np.asarray(polygon.vertices, dtype=float)
    loose = relaxed(limits, tol)
    out = outside(x, loose)
    lo, hi = _nagumo(polygon, loose, x, tol)
    with np.errstate(invalid="ignore"):
        margins = np.where(out, -np.inf, hi - lo)
    margins = np.where(np.isnan(margins), -np.inf, margins)
    return _Check(x, margins, lo, hi, out, loose, Tolerance(0.0, 0.0), None)


def worst_margin(polygon: ConvexPolygon, limits: JointLimits, period: float | None,
                 tol: float = REL_TOL, integration: str = "acceleration") -> float:
    """The certificate's worst margin [rad/s²] alone (no witness, no cross-checks): fast.

    Args:
        polygon: Any convex polygon.
        limits: Joint limits.
        period: Sampling period [s], or None for continuous time.
        tol: Relative tolerance (module docstring).
        integration: ``"acceleration"`` or ``"velocity"``.

    Returns:
        ``min`` over the vertices of the admissible-interval width.
    """
    lim = as_joint_limits(limits)
    if period is None:
        return float(np.min(_continuous_check(polygon, lim, check_tol(tol)).margins))
    return discrete_margin(polygon, lim, check_period(period), check_tol(tol),
                           check_integration(integration))


def discrete_margin(polygon: ConvexPolygon, lim: JointLimits, T: float, rho: float,
                    integration: str) -> float:
    """:func:`worst_margin` for a period, on validated values (internal)."""
    return float(np.min(_discrete_check(polygon, lim, T, rho, integration).margins))


def certify_polygon(polygon: ConvexPolygon, limits: JointLimits, period: float | None = 0.008,
                    tol: float = REL_TOL, *, integration: str = "acceleration") -> Certificate:
    """Certify that a convex polygon is viable for the sampled (or continuous) joint.

    Exact, by the vertex argument of the module docstring, for the certified set with its
    round-off allowance (``tol=0``: the polygon itself, no allowance).

    Args:
        polygon: Any :class:`~viability.sets.ConvexPolygon` ``A [q, q̇] ≤ b`` (ours or a
            user's), in the joint's phase plane.
        limits: The joint's limits.
        period: Sampling period ``T`` [s]; None for the continuous-time (Nagumo) check.
        tol: Relative tolerance in ``[0, 1e-3]`` (module docstring).
        integration: ``"acceleration"`` (constant acceleration over a period, the position
            checked between samples) or ``"velocity"`` (``q⁺ = q + T q̇⁺``, pink and mink).

    Returns:
        The :class:`Certificate`.

    Examples:
        >>> from viability.limits import JointLimits
        >>> from viability.sets import optimal_polygon
        >>> from viability.certify import sampled_polygon
        >>> lim = JointLimits.symmetric(3.14, 2.16, 6.0)
        >>> cert = certify_polygon(sampled_polygon(lim, 4, 0.008), lim, 0.008)
        >>> cert.viable, cert.vertices_checked, cert.witness
        (True, 10, None)
        >>> certify_polygon(optimal_polygon(lim, 4), lim, 0.008, tol=0).viable  # exact check
        True
        >>> slow = JointLimits.symmetric(1.0, 0.05, 20.0)
        >>> certify_polygon(optimal_polygon(slow, 4), slow, 0.008, tol=0).viable
        False
    """
    if not isinstance(polygon, ConvexPolygon):
        raise SetError(f"polygon must be a ConvexPolygon, got {type(polygon).__name__}")
    lim = as_joint_limits(limits)
    rho = check_tol(tol)
    scheme = check_integration(integration)
    T = None if period is None else check_period(period)
    return certify_unchecked(polygon, lim, T, rho, scheme)


def certify_unchecked(polygon: ConvexPolygon, lim: JointLimits, T: float | None, rho: float,
                      integration: str) -> Certificate:
    """:func:`certify_polygon` on validated values (internal): polygon, limits, ``T``, ``ρ``."""
    chk = (_continuous_check(polygon, lim, rho) if T is None
           else _discrete_check(polygon, lim, T, rho, integration))
    worst = int(np.argmin(chk.margins))
    if T is None:
        viable = bool(chk.margins[worst] >= -rho * (lim.a_max - lim.a_min))
    else:
        viable = bool(chk.margins[worst] >= 0.0)
    witness = None if viable else _witness(chk, worst, polygon, lim, T, integration)
    in_max = polygon_in_maximal(polygon, lim, T, rho if T is None else 0.0, integration)
    return Certificate(viable=viable, margins=chk.margins, lo=chk.lo, hi=chk.hi,
                       vertices=chk.points, worst_vertex=worst, witness=witness, period=T,
                       in_maximal=in_max, tol=rho, integration=integration, tolerance=chk.eps)


def _witness(chk: _Check, worst: int, polygon: ConvexPolygon, lim: JointLimits,
             T: float | None, integration: str) -> Witness:
    x = chk.points
    if chk.note is not None:
        reason = chk.note
    elif chk.out[worst]:
        reason = outside_reason(worst, x[worst], chk.limits, not chk.eps.is_zero)
    elif T is None:
        reason = nagumo_reason(worst, x[worst], polygon, lim)
    else:
        assert chk.groups is not None
        reason = discrete_reason(worst, chk.groups, x, polygon, lim, T, integration)
    return Witness(state=(float(x[worst, 0]), float(x[worst, 1])), reason=reason, vertex=worst)
