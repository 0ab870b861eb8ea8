"""The one way in to `models/`: the installed data folder and its TOML tables.

Scenario files (sim/scenario.py), the vehicle table (sim/vehicle.py), the docking
station (sim/dock.py), the reduced model's defaults and the MJCF (sim/world.py) are all
located and read through here.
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
