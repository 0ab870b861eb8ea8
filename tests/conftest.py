"""Shared fixtures: scenarios and solved IDVD trajectories (solved once per session)."""

import pytest

from auvdock.guidance.idvd import IDVD
from auvdock.scenarios import load_scenario


@pytest.fixture(scope="session")
def offline():
    return load_scenario("offline").problem


@pytest.fixture(scope="session")
def idvd_offline(offline):
    """IDVD solutions of the offline scenario, keyed by node count."""
    return {n: IDVD(n).solve(offline) for n in (25, 50, 75)}
