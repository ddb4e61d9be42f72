"""Exceptions raised by :mod:`viability`.

Every error the library raises on bad input derives from :class:`ViabilityError`, so a caller
can catch one type. The subclasses also derive from :class:`ValueError` where the cause is a
bad value, so code that already catches ``ValueError`` keeps working.
"""

from __future__ import annotations

__all__ = ["DescriptionError", "LimitsError", "SetError", "SolverError", "TrajectoryError",
           "ViabilityError"]


class ViabilityError(Exception):
    """Base class of every error raised by :mod:`viability`."""


class LimitsError(ViabilityError, ValueError):
    """Joint or robot limits are invalid (non-finite, wrongly ordered or of the wrong shape)."""


class DescriptionError(LimitsError):
    """A URDF or ``joint_limits.yaml`` is missing, malformed or inconsistent.

    Raised by :mod:`viability.io`. The message names the file and, where one is at fault, the
    joint. It derives from :class:`LimitsError` (hence from ``ValueError`` and
    :class:`ViabilityError`), so the CLI reports it as one line, exit 2.
    """


class TrajectoryError(DescriptionError):
    """A joint trajectory file is missing, malformed, or does not match the robot.

    Raised by :mod:`viability.io.trajectory` and the trajectory check; the message names the
    file, the field and the value.
    """


class SetError(ViabilityError, ValueError):
    """A set cannot be built from the given arguments (bad ``sides``, empty or unbounded set)."""


class SolverError(ViabilityError, RuntimeError):
    """A numerical solver could not be set up (a failed solve is reported as a status instead)."""
