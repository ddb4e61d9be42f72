"""The example robots: ``example-robot-data``'s URDFs, found by name; empty without it."""

from __future__ import annotations

from importlib import metadata

import pytest

from viability.io import example_robot_urdfs, example_robots


def test_example_robots_are_the_installed_urdfs_by_file_name() -> None:
    robots = example_robots()
    if not robots:
        pytest.skip("example-robot-data is not installed")
    assert "panda.urdf" in robots and "ur5_robot.urdf" in robots
    assert all(path.is_file() and path.name == name for name, path in robots.items())
    urdfs = example_robot_urdfs()
    assert urdfs == sorted(urdfs, key=lambda p: (p.name, str(p)))
    assert {p.name for p in urdfs} == set(robots)  # a name in two folders: the last one


def test_without_example_robot_data_there_are_none(monkeypatch: pytest.MonkeyPatch) -> None:
    def missing(name: str) -> None:
        raise metadata.PackageNotFoundError(name)

    monkeypatch.setattr(metadata, "files", missing)
    assert example_robots() == {}
    with pytest.raises(ModuleNotFoundError, match=r"pip install 'viability\[robots\]'"):
        example_robot_urdfs()
