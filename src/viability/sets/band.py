"""The viable set of a continuous joint: the velocity band ``q̇_min <= q̇ <= q̇_max``.

A continuous joint has no position limit, so no state is ever forced to brake: its maximal
viable set is the band ``{(q, q̇): q̇_min <= q̇ <= q̇_max}``, unbounded in ``q`` (``q̈ = 0``
keeps any state of it, in discrete and in continuous time). :class:`VelocityBand` represents
it exactly by the two rows ``[0, ±1] (q, q̇)``, so once stacked
(:func:`~viability.sets.stack`) its rows act on ``q̇`` only; no position limit is invented.
Its certificate is :func:`~viability.certify.certify_band`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from viability._validate import check_real, check_states
from viability.errors import SetError
from viability.sets.robot import halfplane_margin

__all__ = ["VelocityBand"]


@dataclass(frozen=True, eq=False)
class VelocityBand:
    """The viable set of a continuous joint: ``q̇_min <= q̇ <= q̇_max``, any ``q``.

    Attributes:
        v_min: Lower velocity limit [rad/s], < 0.
        v_max: Upper velocity limit [rad/s], > 0.

    Examples:
        >>> band = VelocityBand(-2.0, 3.0)
        >>> band.A.tolist(), band.b.tolist(), bool(band.contains([1e6, 2.5]))
        ([[0.0, 1.0], [0.0, -1.0]], [3.0, 2.0], True)
    """

    v_min: float
    v_max: float

    def __post_init__(self) -> None:
        for name in ("v_min", "v_max"):
            object.__setattr__(self, name, check_real(name, getattr(self, name)))
        if not self.v_min < self.v_max:
            raise SetError(f"v_min must be < v_max, got v_min={self.v_min!r}, "
                           f"v_max={self.v_max!r}")

    @property
    def A(self) -> NDArray[np.float64]:
        """Rows on ``(q, q̇)``, shape (2, 2): ``[[0, 1], [0, -1]]``."""
        out = np.array([[0.0, 1.0], [0.0, -1.0]])
        out.setflags(write=False)
        return out

    @property
    def b(self) -> NDArray[np.float64]:
        """Offsets ``[q̇_max, -q̇_min]`` [rad/s], shape (2,)."""
        out = np.array([self.v_max, -self.v_min])
        out.setflags(write=False)
        return out

    @property
    def n_edges(self) -> int:
        """Number of rows (2)."""
        return 2

    @property
    def area(self) -> float:
        """``inf``: the band is unbounded in ``q``."""
        return math.inf

    def margin(self, x: ArrayLike) -> NDArray[np.float64]:
        """``max(A x - b)`` [rad/s] per state ``x`` of shape (..., 2); ``<= 0`` inside."""
        return halfplane_margin(self.A, self.b, check_states(x))

    def contains(self, x: ArrayLike, tol: float = 1e-9) -> NDArray[np.bool_]:
        """Whether each state (shape (..., 2)) is in the band, shape (...,)."""
        return self.margin(x) <= tol

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready ``A``, ``b`` and ``kind``."""
        return {"kind": "velocity_band", "A": self.A.tolist(), "b": self.b.tolist()}
