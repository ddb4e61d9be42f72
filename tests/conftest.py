"""Test configuration.

Hypothesis runs derandomised under CI (reproducible), random locally.

The ``slow`` marker (registered in ``pyproject.toml``) keeps long tests out of the fast loop,
``python -m pytest -m "not slow"``; plain ``python -m pytest`` (CI) runs everything. Most slow
tests carry the marker themselves; a test that uses one of the expensive module-scoped fixtures
of ``SLOW_FIXTURES`` gets it here, so a new user of such a fixture is slow without a decorator
(the fixture then never runs in the fast loop).
"""

import os

import pytest
from hypothesis import settings

settings.register_profile("ci", derandomize=True, print_blob=True)
settings.register_profile("dev", print_blob=True)
settings.load_profile("ci" if os.environ.get("CI") else "dev")

#: ``(test file, fixture)``: module-scoped fixtures that cost many seconds.
SLOW_FIXTURES = {
    ("test_bench.py", "smoke"),  # a whole benchmark run at the smoke sizes
    ("test_reproduce.py", "out"),  # a whole ``viability reproduce --quick``
}


@pytest.hookimpl(tryfirst=True)  # before ``-m`` deselects
def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        names = getattr(item, "fixturenames", ())
        if any((item.path.name, f) in SLOW_FIXTURES for f in names):
            item.add_marker(pytest.mark.slow)
