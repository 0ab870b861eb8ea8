"""Shared fixtures: scenarios and solved IDVD trajectories (solved once per session)."""

import pytest
from hypothesis import settings

from auvdock.guidance.idvd import IDVD
from auvdock.scenarios import load_scenario

# Hypothesis's example database off: nothing is written into the checkout (.hypothesis/);
# the tests' examples are reproducible from their seeds (derandomize where a test asks).
settings.register_profile("auvdock", database=None)
settings.load_profile("auvdock")


@pytest.fixture(scope="session")
def offline():
    return load_scenario("offline").problem


@pytest.fixture(scope="session")
def idvd_offline(offline):
    """IDVD solutions of the offline scenario, keyed by node count."""
    return {n: IDVD(n).solve(offline) for n in (25, 50, 75)}
