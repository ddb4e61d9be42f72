"""The maximal-area viable polygon with ``h`` edges per bound (paper Eqs. 23–24, generalised).

The polygon of a joint is the position/velocity box cut by two braking chains (see
:mod:`viability.sets.chain`): the upper chain guards ``q_max`` for ``q̇ ≥ 0`` braking with
``q̈_min`` up to ``q̇_max``; the lower chain guards ``q_min`` for ``q̇ ≤ 0`` braking with
``q̈_max`` down to ``q̇_min``. Each bound gets ``h - 1`` sloped edges and one horizontal edge
(the velocity limit, or a lower one for a joint too short to reach it), so ``h = 2`` is
Eq. 8 and the polygon is viable in continuous time for any ``h``. Unlike the paper, a chain
may extend past ``q_mean`` (the union of Eq. 24 is replaced by an intersection of half-planes),
which is what keeps short joints feasible; where a chain fits in its half-range the result is
the paper's polygon.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from viability._validate import check_int
from viability.errors import SetError
from viability.limits import JointLimits, RobotLimits, as_joint_limits
from viability.sets.chain import BrakingChain, optimal_chain, optimal_chains
from viability.sets.geometry import ConvexPolygon
from viability.sets.maximal import MaximalSet

__all__ = ["MAX_SIDES", "ViablePolygon", "optimal_polygon", "polygon_arrays", "quarter_area_ratio"]

#: Largest ``sides`` accepted (the closed form works for any, this bounds the row count).
MAX_SIDES = 2000


@dataclass(frozen=True, eq=False)
class ViablePolygon(ConvexPolygon):
    """A :class:`ConvexPolygon` that knows the limits and chains it was built from.

    Attributes:
        limits: The joint's limits.
        sides: ``h``, edges per bound (``h - 1`` sloped plus the horizontal one).
        upper: Chain guarding ``q_max`` (frame: speed ``q̇``, distance ``q_max - q``).
        lower: Chain guarding ``q_min`` (frame: speed ``-q̇``, distance ``q - q_min``).
        period: Sampling period [s] the polygon was certified for, or None (continuous time).
        integration: The integration scheme it was certified for (``"acceleration"`` or
            ``"velocity"``), or None (continuous time, or not certified).
        tol: The relative tolerance of the round-off allowance it was certified with, or None.

    :func:`~viability.certify.sampled_polygon` sets ``period``, ``integration`` and ``tol``;
    every function that promises the guarantee (:func:`~viability.certify.safe_input`,
    :class:`~viability.certify.StepBounds`, ...) refuses a polygon recorded for another period
    or scheme, and certifies one without that record on first use
    (:mod:`viability.certify.trust`).
    """

    limits: JointLimits
    sides: int
    upper: BrakingChain
    lower: BrakingChain
    period: float | None = None
    integration: str | None = None
    tol: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: the :class:`ConvexPolygon` keys plus limits, sides, ratio.

        Also what it was certified for: ``period`` [s], ``integration`` and ``tol`` (each None
        for a continuous-time polygon).
        """
        out = super().to_dict()
        out.update(limits=self.limits.to_dict(), sides=self.sides, period=self.period,
                   integration=self.integration, tol=self.tol,
                   quarter_area_ratio=quarter_area_ratio(self))
        return out


def _chain_rows(chain: BrakingChain, sign: float, bound: float,
                rows: list[tuple[float, float, float]]) -> None:
    """Append the rows of one chain as ``(a_q, a_qd, b)``, unit-normalised.

    Edge ``k`` has the steepest viable slope ``κ = w_k / a`` through ``(D_{k-1}, w_{k-1})``:
    in the chain frame (distance ``d`` from the bound, speed ``w`` towards it) it reads
    ``-d + κ w <= κ w_{k-1} - D_{k-1}``. Rows are written from the chain's data directly, not
    from vertex differences, so thin chains keep full precision. ``sign`` is +1 for the upper
    bound (``d = q_max - q``, ``w = q̇``) and -1 for the lower (``d = q - q_min``, ``w = -q̇``).
    """
    w, d, a = chain.heights.tolist(), chain.offsets.tolist(), chain.decel
    for k in range(1, len(w)):
        kap = w[k] / a
        norm = math.hypot(1.0, kap)
        rows.append((sign / norm, sign * kap / norm,
                     (kap * w[k - 1] - d[k - 1] + sign * bound) / norm))


def _assemble(limits: JointLimits, up: BrakingChain,
              lo: BrakingChain) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vertices CCW from ``(q_max, 0)`` and the matching edge rows (edge i: vertex i → i+1)."""
    qmax, qmin = limits.q_max, limits.q_min
    verts = [(qmax - d, w) for d, w in zip(up.offsets.tolist(), up.heights.tolist(), strict=True)]
    verts.append((qmin, up.v_top))
    verts += [(qmin + d, -w) for d, w in zip(lo.offsets.tolist(), lo.heights.tolist(),
                                             strict=True)]
    verts.append((qmax, -lo.v_top))
    rows: list[tuple[float, float, float]] = []
    _chain_rows(up, 1.0, qmax, rows)
    rows += [(0.0, 1.0, up.v_top), (-1.0, 0.0, -qmin)]
    _chain_rows(lo, -1.0, qmin, rows)
    rows += [(0.0, -1.0, lo.v_top), (1.0, 0.0, qmax)]
    arr = np.array(rows)
    return arr[:, :2], arr[:, 2], np.array(verts)


def optimal_polygon(limits: JointLimits, sides: int) -> ViablePolygon:
    """The globally optimal viable polygon with ``sides`` edges per bound.

    Args:
        limits: Joint limits (asymmetric allowed).
        sides: ``h >= 2``, the paper's number of edges of ``P1`` including the horizontal one.

    Returns:
        The polygon; ``A @ (q, q̇) <= b`` has at most ``2 h + 2`` rows.

    Examples:
        >>> from viability.limits import JointLimits
        >>> p = optimal_polygon(JointLimits.symmetric(3.14, 2.16, 6.0), sides=3)
        >>> round(quarter_area_ratio(p), 4)
        0.9636
    """
    h = check_int("sides", sides, 2, MAX_SIDES)
    limits = as_joint_limits(limits)
    up = optimal_chain(limits.q_range, limits.v_max, -limits.a_min, h - 1)
    lo = optimal_chain(limits.q_range, -limits.v_min, limits.a_max, h - 1)
    A, b, vertices = _assemble(limits, up, lo)
    return ViablePolygon(A=A, b=b, vertices=vertices, limits=limits, sides=h, upper=up, lower=lo)


def quarter_area_ratio(polygon: ConvexPolygon, limits: JointLimits | None = None) -> float:
    """Area inside ``[q_mean, q_max] × [0, q̇_max]`` relative to the maximal set's there.

    This is the normalisation of the paper's Tables 1–2 (``P1`` against Eq. 7).

    Args:
        polygon: Any convex polygon; a :class:`ViablePolygon` brings its own limits.
        limits: Required when ``polygon`` is not a :class:`ViablePolygon`.
    """
    lim = limits if limits is not None else getattr(polygon, "limits", None)
    if lim is None:
        raise SetError("limits must be given for a polygon that does not carry them")
    lim = as_joint_limits(lim)
    part = polygon.clip_box(lim.q_mean, lim.q_max, 0.0, lim.v_max)
    return part / MaximalSet(lim).quarter_area


def polygon_arrays(limits: RobotLimits, sides: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The optimal polygons of many joints at once, as stacked arrays (vectorised).

    Every joint gets ``2 h + 2`` rows in the order of :func:`optimal_polygon` (upper chain,
    velocity cap, ``q >= q_min``, lower chain, lower cap, ``q <= q_max``), so the arrays are
    rectangular.

    Args:
        limits: Limits of ``n`` joints.
        sides: ``h >= 2``.

    Returns:
        ``(A, b, vertices)`` of shapes (n, 2 h + 2, 2), (n, 2 h + 2), (n, 2 h + 2, 2); row
        ``k`` of joint ``i`` is the edge from ``vertices[i, k]`` to ``vertices[i, k + 1]``.

    Examples:
        >>> from viability.limits import RobotLimits
        >>> A, b, v = polygon_arrays(RobotLimits.symmetric(3, [2, 3], 3), sides=4)
        >>> A.shape, b.shape
        ((2, 10, 2), (2, 10))
    """
    h = check_int("sides", sides, 2, MAX_SIDES)
    wu, du = optimal_chains(limits.q_max - limits.q_min, limits.v_max, -limits.a_min, h - 1)
    wl, dl = optimal_chains(limits.q_max - limits.q_min, -limits.v_min, limits.a_max, h - 1)
    n, m1 = wu.shape
    qmax, qmin = limits.q_max[:, None], limits.q_min[:, None]
    verts = np.concatenate([
        np.stack([qmax - du, wu], axis=2),
        np.stack([limits.q_min, wu[:, -1]], axis=1)[:, None, :],
        np.stack([qmin + dl, -wl], axis=2),
        np.stack([limits.q_max, -wl[:, -1]], axis=1)[:, None, :]], axis=1)
    ku = wu[:, 1:] / (-limits.a_min)[:, None]
    kl = wl[:, 1:] / limits.a_max[:, None]
    cu = ku * wu[:, :-1] - du[:, :-1]
    cl = kl * wl[:, :-1] - dl[:, :-1]
    one = np.ones((n, m1 - 1))
    zero, unit = np.zeros((n, 1)), np.ones((n, 1))
    A = np.concatenate([
        np.stack([one, ku], axis=2), np.stack([zero, unit], axis=2),
        np.stack([-unit, zero], axis=2), np.stack([-one, -kl], axis=2),
        np.stack([zero, -unit], axis=2), np.stack([unit, zero], axis=2)], axis=1)
    b = np.concatenate([qmax + cu, wu[:, -1:], -qmin, cl - qmin, wl[:, -1:], qmax], axis=1)
    norm = np.linalg.norm(A, axis=2)
    return A / norm[:, :, None], b / norm, verts
