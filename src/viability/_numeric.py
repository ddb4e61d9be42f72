"""Numeric sentinels shared by every layer (the ground floor: imports nothing of the package).

``FREE`` stands for "no bound" wherever an array needs a finite number: the row bounds of a
QP row that binds on one side only, padding rows of per-joint arrays padded to one row count,
the initial row bounds handed to a solver. It is finite on purpose: ``FREE * 0 == 0`` (a
padding row times a zero coefficient contributes nothing), where ``inf * 0`` is NaN; and it is
far above any limit this library accepts (``SUPPORTED`` caps every magnitude at ``1e9``) and
far below overflow, so that dividing or subtracting a bound never reaches ``inf``.
"""

from __future__ import annotations

__all__ = ["FREE"]

#: Magnitude of a bound that does not bind (padding rows, one-sided rows, solver defaults).
FREE = 1e30
