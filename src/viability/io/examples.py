"""Robot descriptions to try the library on: the URDFs of ``example-robot-data``.

:func:`~viability.io.example_path` gives the robot shipped inside this package (the paper's
UR10); :func:`example_robots` finds the URDFs of the installed ``example-robot-data`` package
(the ``robots`` extra: the Franka Panda, the UR arms, Talos, Tiago, Solo and about forty more).

Examples:
    >>> from viability.io import example_robots
    >>> robots = example_robots()  # empty without example-robot-data
    >>> all(name.endswith(".urdf") and path.is_file() for name, path in robots.items())
    True
"""

from __future__ import annotations

from importlib import metadata
from pathlib import Path

__all__ = ["ROBOTS_EXTRA", "example_robot_urdfs", "example_robots"]

#: The install line printed when ``example-robot-data`` is missing.
ROBOTS_EXTRA = "pip install 'viability[robots]'"


def example_robot_urdfs() -> list[Path]:
    """Every ``.urdf`` file of the installed ``example-robot-data`` package, sorted by name.

    Raises:
        ModuleNotFoundError: ``example-robot-data`` is not installed (``viability[robots]``).
    """
    try:
        files = metadata.files("example-robot-data") or []
    except metadata.PackageNotFoundError as e:
        raise ModuleNotFoundError(f"example-robot-data is not installed: {ROBOTS_EXTRA}") from e
    paths = [Path(str(f.locate())) for f in files if str(f).endswith(".urdf")]
    return sorted(paths, key=lambda p: (p.name, str(p)))


def example_robots() -> dict[str, Path]:
    """File name -> path of every ``example-robot-data`` URDF; empty if it is not installed.

    Returns:
        E.g. ``{"panda.urdf": Path(...), "ur5_robot.urdf": Path(...), ...}``.
    """
    try:
        return {p.name: p for p in example_robot_urdfs()}
    except ModuleNotFoundError:
        return {}
