"""Baselines our solvers are measured against: the paper's NLP (Eq. 23) and a cvxpy MPC (Eq. 34).

**Polygon.** The paper solves Eq. 23 for the upper bound of a joint with a multi-start local
NLP solver. :func:`slsqp_polygon` does the same with scipy's SLSQP from ``starts`` random
initial points, keeping the best feasible local solution, or (``parabola=True``, the *fair*
baseline) from one good start: the free vertices on the braking parabola at evenly spaced
speeds. It is given exact gradients of the
cost and of every constraint (which only makes it faster and more reliable) and sane settings
(:data:`SLSQP_OPTIONS`). Variables are the ``h - 1`` free vertices ``P_1 … P_{h-1}`` between
the fixed ``P_0 = (q_mean, q̇_max)`` and ``P_h = (q_max, 0)``; the viability condition (22) is
imposed on every edge (``j = 0 … h-1``, as our closed form does) or, with
``paper_variant=True``, on ``j = 1 … h-1`` only, as printed in Eq. 23.

**MPC.** :class:`~viability.lab.bench.cvxpy_mpc.CvxpyMPC` (its own module) writes the MPC's QP in
cvxpy, in the sparse state-space form a cvxpy user writes.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability._validate import check_int
from viability.errors import SetError
from viability.limits import JointLimits
from viability.sets import MaximalSet

__all__ = [
    "SLSQP_OPTIONS",
    "SlsqpPolygon",
    "eq23_area",
    "eq23_violation",
    "slsqp_polygon",
]

#: Settings given to :func:`scipy.optimize.minimize` (method ``"SLSQP"``) for Eq. 23.
SLSQP_OPTIONS: dict[str, Any] = {"ftol": 1e-10, "maxiter": 500}

#: Largest constraint violation [rad, rad/s, rad²/s²] accepted in a local solution.
FEAS_TOL = 1e-8


def eq23_area(px: ArrayLike, py: ArrayLike) -> float:
    """Area under the chain ``P_0 … P_h`` down to ``q̇ = 0`` [rad²/s]: ``-ψ`` of Eq. 11.

    Args:
        px: Vertex positions [rad], shape (h + 1,), increasing.
        py: Vertex velocities [rad/s], shape (h + 1,), decreasing.

    Examples:
        >>> eq23_area([0.0, 1.0], [1.0, 0.0])
        0.5
    """
    x, y = np.asarray(px, float), np.asarray(py, float)
    return float(-0.5 * np.sum((x[:-1] - x[1:]) * (y[:-1] + y[1:])))


def _viability(x: NDArray[np.float64], y: NDArray[np.float64], a_min: float,
               first: int) -> NDArray[np.float64]:
    """Condition (22) for edges ``j = first … h-1`` (>= 0 when viable)."""
    j = np.arange(first, x.size - 1)
    return np.asarray(y[j] * (y[j + 1] - y[j]) + a_min * (x[j] - x[j + 1]))


def eq23_violation(limits: JointLimits, px: ArrayLike, py: ArrayLike, first: int = 0) -> float:
    """Largest violation of Eq. 23's constraints by a chain (<= 0 when feasible).

    Args:
        limits: The joint's limits (upper bound: ``q_mean``, ``q_max``, ``q̇_max``, ``q̈_min``).
        px: Vertex positions [rad], shape (h + 1,).
        py: Vertex velocities [rad/s], shape (h + 1,).
        first: First edge on which condition (22) is checked (0: every edge; 1: the paper's).

    Returns:
        The largest violation [mixed units], ``<= 0`` when every constraint holds.
    """
    x, y = np.asarray(px, float), np.asarray(py, float)
    ends = np.array([x[0] - limits.q_mean, y[0] - limits.v_max, x[-1] - limits.q_max, y[-1]])
    parts = [
        np.abs(ends),
        limits.q_mean - x, x - limits.q_max, -y, y - limits.v_max,
        x[:-1] - x[1:], y[1:] - y[:-1],
        -_viability(x, y, limits.a_min, first),
    ]
    return float(np.max(np.concatenate(parts)))


@dataclass(frozen=True)
class SlsqpPolygon:
    """The best local solution of Eq. 23 found by :func:`slsqp_polygon`.

    Attributes:
        px: Vertex positions [rad], shape (h + 1,), from ``q_mean`` to ``q_max``.
        py: Vertex velocities [rad/s], shape (h + 1,), from ``q̇_max`` to 0.
        area: Area under the chain in the first quarter [rad²/s] (``-ψ``).
        quarter_ratio: ``area`` over the maximal set's there (Tables 1–2's figure).
        violation: Largest constraint violation of the kept solution (<= ``FEAS_TOL``).
        starts: Number of random starts.
        feasible_starts: Starts that ended at a feasible point.
        nfev: Cost evaluations summed over the starts.
        wall_s: Wall time of the whole multistart [s].
    """

    px: NDArray[np.float64]
    py: NDArray[np.float64]
    area: float
    quarter_ratio: float
    violation: float
    starts: int
    feasible_starts: int
    nfev: int
    wall_s: float


class _Eq23:
    """Cost, constraints and their exact gradients on the free vertices ``z = (x_1.., y_1..)``."""

    def __init__(self, limits: JointLimits, sides: int, first: int) -> None:
        self.lim, self.h, self.first = limits, sides, first
        self.k = sides - 1

    def full(self, z: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        lim, k = self.lim, self.k
        x = np.concatenate([[lim.q_mean], z[:k], [lim.q_max]])
        y = np.concatenate([[lim.v_max], z[k:], [0.0]])
        return x, y

    def cost(self, z: NDArray[np.float64]) -> float:
        x, y = self.full(z)
        return -eq23_area(x, y)

    def cost_grad(self, z: NDArray[np.float64]) -> NDArray[np.float64]:
        x, y = self.full(z)
        gx = 0.5 * (y[2:] - y[:-2])
        gy = 0.5 * (x[:-2] - x[2:])
        return np.concatenate([gx, gy])

    def ineq(self, z: NDArray[np.float64]) -> NDArray[np.float64]:
        x, y = self.full(z)
        return np.concatenate([np.diff(x), -np.diff(y), _viability(x, y, self.lim.a_min,
                                                                   self.first)])

    def ineq_jac(self, z: NDArray[np.float64]) -> NDArray[np.float64]:
        _, y = self.full(z)
        h, k = self.h, self.k
        d = np.zeros((h, h + 1))
        d[np.arange(h), np.arange(h)] = -1.0
        d[np.arange(h), np.arange(1, h + 1)] = 1.0
        j = np.arange(self.first, h)
        vx = np.zeros((j.size, h + 1))
        vy = np.zeros((j.size, h + 1))
        r = np.arange(j.size)
        vx[r, j] = self.lim.a_min
        vx[r, j + 1] = -self.lim.a_min
        vy[r, j] = y[j + 1] - 2.0 * y[j]
        vy[r, j + 1] = y[j]
        zero = np.zeros((h, h + 1))
        full = np.block([[d, zero], [zero, -d], [vx, vy]])
        cols = np.r_[1:k + 1, h + 2:h + 2 + k]
        return np.asarray(full[:, cols])

    def parabola_start(self) -> NDArray[np.float64]:
        """The fair start: free vertices on the braking parabola, evenly spaced in speed.

        ``q = q_max - q̇² / (2 |q̈_min|)`` at ``q̇ = q̇_max (1 - j / h)``, ``j = 1 … h-1``
        (positions kept in ``[q_mean, q_max]``).
        """
        lim, h = self.lim, self.h
        y = lim.v_max * (1.0 - np.arange(1, h) / h)
        x = np.clip(lim.q_max - y * y / (-2.0 * lim.a_min), lim.q_mean, lim.q_max)
        return np.concatenate([x, y])

    def random_start(self, rng: np.random.Generator) -> NDArray[np.float64]:
        lim, k = self.lim, self.k
        x = np.sort(rng.uniform(lim.q_mean, lim.q_max, k))
        y = np.sort(rng.uniform(0.0, lim.v_max, k))[::-1]
        return np.concatenate([x, y])


def slsqp_polygon(limits: JointLimits, sides: int, starts: int = 20, seed: int = 0,
                  paper_variant: bool = False,
                  options: dict[str, Any] | None = None, parabola: bool = False) -> SlsqpPolygon:
    """Solve Eq. 23 (upper bound) by multistart SLSQP, as the paper does with a local solver.

    Args:
        limits: The joint's limits; the upper bound uses ``q_mean``, ``q_max``, ``q̇_max`` and
            ``q̈_min``.
        sides: ``h >= 2``, the number of edges ``P_0 P_1 … P_h``.
        starts: Random initial points, >= 1 (ignored with ``parabola``).
        seed: Seed of the random starts.
        paper_variant: Impose condition (22) on ``j = 1 … h-1`` only (Eq. 23 as printed)
            instead of on every edge.
        options: SLSQP options; default :data:`SLSQP_OPTIONS`.
        parabola: One start only, the good one a competent user would pick: the free vertices
            on the braking parabola at evenly spaced speeds (the *fair* baseline).

    Returns:
        The best feasible local solution.

    Raises:
        SetError: If ``sides`` or ``starts`` is out of range, or no start ended feasible.

    Examples:
        >>> from viability.paper import ur10_joint1
        >>> res = slsqp_polygon(ur10_joint1(6.0), sides=3, starts=5)
        >>> round(res.quarter_ratio, 4), res.violation <= 1e-8
        (0.9636, True)
    """
    from scipy.optimize import minimize

    h = check_int("sides", sides, 2)
    n_starts = check_int("starts", starts, 1)
    first = 1 if paper_variant else 0
    prob = _Eq23(limits, h, first)
    lim = limits
    bounds = [(lim.q_mean, lim.q_max)] * (h - 1) + [(0.0, lim.v_max)] * (h - 1)
    cons = {"type": "ineq", "fun": prob.ineq, "jac": prob.ineq_jac}
    opts = dict(SLSQP_OPTIONS if options is None else options)
    rng = np.random.default_rng(seed)
    best: tuple[float, NDArray[np.float64]] | None = None
    n_feasible = nfev = 0
    n_starts = 1 if parabola else n_starts
    t0 = time.perf_counter()
    for _ in range(n_starts):
        z0 = prob.parabola_start() if parabola else prob.random_start(rng)
        res = minimize(prob.cost, z0, jac=prob.cost_grad, method="SLSQP",
                       bounds=bounds, constraints=[cons], options=opts)
        nfev += int(res.nfev)
        x, y = prob.full(np.asarray(res.x, float))
        if eq23_violation(lim, x, y, first) > FEAS_TOL:
            continue
        n_feasible += 1
        if best is None or res.fun < best[0]:
            best = (float(res.fun), np.asarray(res.x, float))
    wall = time.perf_counter() - t0
    if best is None:
        raise SetError(f"slsqp_polygon found no feasible point in {n_starts} starts (h={h})")
    x, y = prob.full(best[1])
    area = eq23_area(x, y)
    return SlsqpPolygon(px=x, py=y, area=area, quarter_ratio=area / MaximalSet(lim).quarter_area,
                        violation=eq23_violation(lim, x, y, first), starts=n_starts,
                        feasible_starts=n_feasible, nfev=nfev, wall_s=wall)
