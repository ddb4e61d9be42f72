r"""The optimal braking chain: the globally optimal solution of the paper's Eq. 23.

The upper position bound of a joint is guarded by a *chain* of ``m = h - 1`` sloped edges
from ``(q_max, 0)`` up to a top height ``v_top`` plus the horizontal velocity cap (the paper's
``h`` counts that horizontal edge too, so ``h = 2`` is Eq. 8). Write the chain as the distance
``D(q̇)`` it keeps from ``q_max`` at velocity ``q̇`` (``q ≤ q_max - D(q̇)``), with breakpoint heights
``0 = w_0 < w_1 < … < w_m = v_top`` and braking deceleration ``a = |q̈_min|``.

**Reduction.** Viability of an edge is the paper's condition (22) at its upper end, i.e. the
edge may be no steeper than the braking parabola there: ``D' ≥ w_k / a`` on ``(w_{k-1}, w_k]``.
We impose it on *every* edge (the paper does for ``j = 1…h-1`` only). For fixed breakpoints the
area only grows when ``D`` shrinks pointwise, so every edge sits at its steepest viable slope,
``D' = w_k / a``. With ``s = w / v_top`` the area of the upper half of the set
(``0 ≤ q̇ ≤ v_top``, ``L = q_max - q_min``) becomes

.. math::

    \mathcal{A}(s, v_{top}) = L\,v_{top} - \frac{v_{top}^3}{a}\,E(s), \qquad
    E(s) = \sum_{k=1}^m s_k (s_k - s_{k-1}) - \tfrac12 s_k (s_k^2 - s_{k-1}^2),

a sum of terms over consecutive pairs of breakpoints; the optimal *shape* ``s`` is therefore
universal (it depends on ``m`` only) and scales with ``v_top`` and ``a``.

**Closed form.** Stationarity of ``E`` in ``s_k`` reads, with ``y = 1 - s``,
``y_{k+1} y_k = (3 y_k^2 - y_{k-1}^2) / 2``: the ratios ``r_k = y_k / y_{k-1}`` obey
``r_{k+1} = 3/2 - 1/(2 r_k^2)``, an increasing map. The end condition ``y_m = 0`` gives
``r_m = 0`` and, backwards, ``r_k = 1/\sqrt{3 - 2 r_{k+1}}``: no iteration, ``O(m)``.

**Global optimality.** (i) ``E`` is continuous on the compact set of ordered breakpoints, so a
minimiser exists; (ii) it has distinct breakpoints, because splitting any edge strictly lowers
``E`` (``E = Σ ∫ (1-x)(s_k - x) dx`` over the pieces); (iii) an interior minimiser is
stationary, and a stationary sequence is fixed by ``r_1`` through the increasing ratio map, so
``r_m`` is strictly increasing in ``r_1`` and exactly one stationary point meets ``r_m = 0``.
Hence the closed form is the global minimiser of ``E``. (iv) For that shape, ``𝒜`` is concave
in ``v_top``; its maximiser on ``(0, v_cap]`` is ``v_top = min(v_cap, sqrt(a L / (3 E)))``.
(v) The one remaining constraint, that the chain fits in the range (``D(v_top) ≤ L``), holds
there because ``3 E(s) ≥ c(s) = Σ s_k (s_k - s_{k-1})`` for the optimal shape (checked for
``m ≤ 2000`` by the test-suite): the relaxation is tight, so this is the global optimum of the
constrained problem too. There is no gap to bound.

**Short ranges.** When ``v_cap`` cannot be reached (``a L < 3 E v_cap²``, the analogue of
``q̇_max²/(2|q̈_min|) > q_max - q_min``), the optimum lowers its horizontal edge to
``v_top < v_cap`` instead of splitting the range at ``q_mean`` as the paper does: the chain may
use the whole range ``[q_min, q_max]`` (the lower chain lives in ``q̇ ≤ 0`` and never meets
it). When the chain fits in ``[q_mean, q_max]`` this is exactly the paper's polygon.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

__all__ = ["BrakingChain", "optimal_chain", "optimal_chains", "unit_shape"]


@lru_cache(maxsize=256)
def _unit_shape(m: int) -> tuple[tuple[float, ...], float, float]:
    r = [0.0] * (m + 1)
    sqrt = math.sqrt
    for k in range(m - 1, 0, -1):
        r[k] = 1.0 / sqrt(3.0 - 2.0 * r[k + 1])
    s, y, prev, c, b = [0.0], 1.0, 0.0, 0.0, 0.0
    for k in range(1, m + 1):
        y *= r[k]
        sk = 1.0 - y if k < m else 1.0
        c += sk * (sk - prev)
        b += 0.5 * sk * (sk * sk - prev * prev)
        s.append(sk)
        prev = sk
    return tuple(s), c, c - b


def unit_shape(m: int) -> tuple[NDArray[np.float64], float, float]:
    """The universal optimal breakpoint shape for ``m`` sloped edges.

    Args:
        m: Number of sloped edges (``h - 1``), ``>= 1``.

    Returns:
        ``(s, c, E)``: normalised breakpoint heights ``s`` of shape (m + 1,), from 0 to 1;
        ``c`` such that the chain's width is ``D(v_top) = c v_top² / a``; and the
        normalised excluded area ``E`` (``E → 1/6``, the maximal set's, as ``m → ∞``).

    Examples:
        >>> s, c, e = unit_shape(1)
        >>> s.tolist(), c, e
        ([0.0, 1.0], 1.0, 0.5)
    """
    s, c, e = _unit_shape(m)
    return np.array(s), c, e


class BrakingChain(NamedTuple):
    """One bound's chain of sloped edges, in the bound's own frame.

    Attributes:
        heights: Breakpoint speeds ``w_k`` [rad/s] towards the bound, shape (m + 1,), from 0
            (at the bound) up to ``v_top``.
        offsets: Distances ``D(w_k)`` [rad] from the bound, shape (m + 1,), from 0.
        v_top: Speed of the horizontal edge [rad/s] (``= v_cap`` unless the range is short).
        v_cap: Velocity limit towards the bound [rad/s].
        decel: Braking deceleration [rad/s²] (``|q̈_min|`` for the upper bound).
        q_range: Position range ``q_max - q_min`` [rad].
    """

    heights: NDArray[np.float64]
    offsets: NDArray[np.float64]
    v_top: float
    v_cap: float
    decel: float
    q_range: float

    @property
    def reaches_cap(self) -> bool:
        """Whether the chain's horizontal edge is the velocity limit itself."""
        return self.v_top >= self.v_cap


def optimal_chain(q_range: float, v_cap: float, decel: float, n_sloped: int) -> BrakingChain:
    """The maximal-area viable chain with ``n_sloped`` edges (see the module docstring).

    Args:
        q_range: ``q_max - q_min`` [rad], > 0.
        v_cap: Velocity limit towards the bound [rad/s], > 0.
        decel: Braking deceleration magnitude [rad/s²], > 0.
        n_sloped: Number of sloped edges ``m = h - 1``, >= 1.

    Returns:
        The chain; its heights and offsets are read-only.
    """
    s, _, e = _unit_shape(n_sloped)
    v_top = min(v_cap, math.sqrt(decel * q_range / (3.0 * e)))
    # Plain floats: for a few dozen breakpoints numpy's per-call overhead would dominate.
    w_list = [v_top * sk for sk in s]
    d_list, acc = [0.0], 0.0
    for k in range(1, len(w_list)):
        acc += w_list[k] * (w_list[k] - w_list[k - 1]) / decel
        d_list.append(acc)
    d_list[-1] = min(acc, q_range)
    w, d = np.array(w_list), np.array(d_list)
    w.flags.writeable = d.flags.writeable = False
    return BrakingChain(heights=w, offsets=d, v_top=v_top, v_cap=v_cap, decel=decel,
                        q_range=q_range)


def optimal_chains(q_range: NDArray[np.float64], v_cap: NDArray[np.float64],
                   decel: NDArray[np.float64],
                   n_sloped: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Vectorised :func:`optimal_chain` for many joints at once (same ``n_sloped``).

    Args:
        q_range: Position ranges [rad], shape (n,).
        v_cap: Velocity limits towards the bound [rad/s], shape (n,).
        decel: Braking decelerations [rad/s²], shape (n,).
        n_sloped: Number of sloped edges ``m``.

    Returns:
        ``(heights, offsets)``, each of shape (n, m + 1), as in :class:`BrakingChain`.
    """
    s, _, e = _unit_shape(n_sloped)
    v_top = np.minimum(v_cap, np.sqrt(decel * q_range / (3.0 * e)))
    w = v_top[:, None] * np.array(s)[None, :]
    d = np.zeros_like(w)
    np.cumsum(w[:, 1:] * np.diff(w, axis=1) / decel[:, None], axis=1, out=d[:, 1:])
    np.minimum(d, q_range[:, None], out=d)
    return w, d
