r"""How the controller integrates: the two sampled joint models a certificate can be about.

``"acceleration"`` (constant acceleration over a period; MPCs of the paper's Eq. 34, TSID,
acceleration-level QP-IK):

.. math::

    q(t) = q + t\,\dot q + \tfrac{t^2}{2} u, \quad \dot q(t) = \dot q + t u, \quad t \in [0, T],

so ``x⁺ = (q + T q̇ + T²/2 u, q̇ + T u)`` and the position must stay within its limits *between*
samples as well (the peak of the parabola can fall inside the period).

``"velocity"`` (semi-implicit Euler, what pink and mink do: the QP's step is a velocity
``v⁺ = q̇ + T u``, held over the period, and the configuration integrates ``q⁺ = q + T v⁺``):

.. math::

    \dot q^+ = \dot q + T u, \qquad q^+ = q + T \dot q^+ = q + T \dot q + T^2 u,

the position is affine in ``t`` over the period, so the samples decide the position limits;
``u = (v⁺ - q̇)/T`` is the acceleration the step implies and must stay within its limits.

In both, ``x⁺ = F x + g u`` with ``F = [[1, T], [0, 1]]`` and ``g = (g_q, T)``,
``g_q = T²/2`` or ``T²``; every constraint of one step is convex in ``(x, u)``, which is what
makes the vertex certificate exact for either.
"""

from __future__ import annotations

from typing import Any

from viability.errors import SetError

__all__ = ["INTEGRATIONS", "position_gain"]

#: The supported integration schemes (module docstring).
INTEGRATIONS: tuple[str, ...] = ("acceleration", "velocity")


def check_integration(value: Any) -> str:
    """``value`` if it names a scheme of :data:`INTEGRATIONS`, else a :class:`SetError`."""
    if not isinstance(value, str) or value not in INTEGRATIONS:
        raise SetError(f"integration must be one of {', '.join(INTEGRATIONS)}, got {value!r}")
    return str(value)


def position_gain(period: float, integration: str) -> float:
    """``g_q``: how much one period of input ``u`` moves the next position, [s²].

    Examples:
        >>> position_gain(0.1, "acceleration"), position_gain(0.1, "velocity")
        (0.005000000000000001, 0.010000000000000002)
    """
    return 0.5 * period * period if integration == "acceleration" else period * period
