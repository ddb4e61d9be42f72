"""Machine and library versions, so every benchmark figure names where it was measured."""

from __future__ import annotations

import datetime
import os
import platform
import sys
from importlib import metadata
from typing import Any

__all__ = ["PACKAGES", "cpu_model", "load_average", "machine_info", "machine_line", "utc_now"]

#: The packages whose versions are recorded (``viability`` itself last).
PACKAGES: tuple[str, ...] = ("numpy", "scipy", "daqp", "osqp", "clarabel", "cvxpy", "casadi",
                             "viability")


def cpu_model() -> str:
    """The CPU model name (from ``/proc/cpuinfo`` on Linux, else :func:`platform.processor`)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown"


def _version(pkg: str) -> str | None:
    try:
        return metadata.version(pkg)
    except metadata.PackageNotFoundError:
        return None


def load_average() -> list[float] | None:
    """The load average over 1, 5 and 15 min (rounded to 0.01), None where unavailable.

    Examples:
        >>> la = load_average()
        >>> la is None or len(la) == 3
        True
    """
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except (AttributeError, OSError):
        return None


def machine_info() -> dict[str, Any]:
    """CPU model, logical cores, OS, Python and the versions of the numerical packages.

    Returns:
        A JSON-ready dict with keys ``cpu``, ``cores``, ``platform``, ``python``,
        ``load_average`` (1, 5 and 15 min, None where unavailable: other work on a shared
        machine inflates every time) and one key per package of
        :data:`PACKAGES` (None when not installed).

    Examples:
        >>> info = machine_info()
        >>> sorted(k for k in ("cpu", "cores", "python", "numpy", "osqp") if k in info)
        ['cores', 'cpu', 'numpy', 'osqp', 'python']
    """
    info: dict[str, Any] = {
        "cpu": cpu_model(),
        "cores": os.cpu_count(),
        "platform": platform.platform(),
        "python": sys.version.split()[0],
        "load_average": load_average(),
    }
    for pkg in PACKAGES:
        info[pkg] = _version(pkg)
    return info


def machine_line(info: dict[str, Any] | None = None) -> str:
    """One line naming the machine: ``"AMD EPYC, 2 cores, Python 3.11.7, numpy 2.4.6, …"``.

    Args:
        info: A :func:`machine_info` dict (default: this machine, now).
    """
    info = machine_info() if info is None else info
    libs = ", ".join(f"{p} {info[p]}" for p in PACKAGES if info.get(p))
    return f"{info['cpu']}, {info['cores']} cores, Python {info['python']}, {libs}"


def utc_now() -> str:
    """The current UTC date-time, ISO 8601 to the second: ``"2026-12-21T19:22:39+00:00"``.

    Examples:
        >>> datetime.datetime.fromisoformat(utc_now()).utcoffset()
        datetime.timedelta(0)
    """
    return datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
