"""Shared fixtures: scenarios and solved IDVD trajectories (solved once per session)."""

import os
import tempfile
from pathlib import Path

import pytest
from hypothesis import settings
from hypothesis.configuration import set_hypothesis_home_dir

from auvdock.guidance.idvd import IDVD
from auvdock.scenarios import load_scenario

# Nothing is written into the checkout. Hypothesis (.hypothesis/): no example database (the
# tests' examples are reproducible from their seeds, derandomize where a test asks), and
# its other files (the constants it caches from the source) in the system's temporary folder.
set_hypothesis_home_dir(Path(tempfile.gettempdir()) / "auvdock-hypothesis")
# pytest's own cache (--lf, --ff) there too: pyproject's cache_dir names this variable.
os.environ.setdefault("AUVDOCK_PYTEST_CACHE", str(Path(tempfile.gettempdir()) / "auvdock-pytest-cache"))
settings.register_profile("auvdock", database=None)
settings.load_profile("auvdock")


@pytest.fixture(scope="session")
def offline():
    return load_scenario("offline").problem


@pytest.fixture(scope="session")
def idvd_offline(offline):
    """IDVD solutions of the offline scenario, keyed by node count."""
    return {n: IDVD(n).solve(offline) for n in (25, 50, 75)}
