"""The one way in to `models/`: the installed data folder and its TOML tables.

The vehicle table and MJCF (sim/vehicle.py, sim/world.py), the docking station
(sim/dock.py, and Eq. 67's tolerances in guidance/propagate.py), the reduced model's
defaults and the scenario files (auvdock/scenarios.py) are all located and read here.
Data only otherwise: it imports nothing of the project.
"""

from __future__ import annotations

import tomllib
from functools import cache
from importlib import resources
from pathlib import Path


def models_dir() -> Path:
    """The installed `models/` data folder."""
    return Path(str(resources.files("auvdock.models")))


@cache
def table(name: str) -> dict:
    """A TOML table shipped in models/ (read once per process)."""
    return tomllib.loads((models_dir() / name).read_text())
