"""The sonar watch of one run: the forward-looking sonar (sim/sonar.py) pinged at its
rate, its returns turned into keep-out zones (sim/hazard_map.py), and what the guidance
must hear of them: the zones made or grown that the plan in force no longer clears.

Decision: a zone made or grown asks for a re-plan (cause "hazard") when the remaining
path of the plan in force comes within the zones' margin of it (`blocking`); a zone
beside the route that the plan already clears changes nothing, so the re-plans of a
hazard seen better ping after ping (5 a second) do not supersede one another for
nothing. Every zone goes to the planner with the next re-plan, whatever its cause.

Everything is kept for the recording and the result: each ping's returns (world frame,
as the vehicle placed them) and fan, each zone's history, and the sonar's first return
from each hazard (the truth-side report of sim/sonar.py: time and range).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..control.smc import Estimate
from .dock import Dock
from .hazard_map import HazardMap, MapUpdate
from .sonar import Sonar
from .world import World


@dataclass(frozen=True)
class PingLog:
    """One ping as recorded: the sonar's estimated pose and its returns (float32, world)."""

    t: float
    origin: np.ndarray
    rotation: np.ndarray
    points: np.ndarray


class Lookout:
    """Pings every `every` control ticks and keeps the zones."""

    def __init__(self, world: World, scenario, seed: int, dt_c: float):
        model = scenario.sonar
        self.model = model
        self.sonar = Sonar(world, model, seed)
        self.map = HazardMap(model, scenario.seabed_depth)
        self.every = max(1, int(round(1.0 / (model.rate * dt_c))))
        self.heading = scenario.dock.heading
        self.pings: list[PingLog] = []
        self.zone_log: list[tuple[float, int, list[float], float]] = []  # (t, zone, centre, radius) at each change
        self.triggers: list[tuple[float, list[int]]] = []  # (t, zones) of every hazard re-plan asked for

    def due(self, k: int) -> bool:
        return k % self.every == 0

    def ping(self, t: float, est: Estimate, ds) -> MapUpdate:
        """One ping at time t from the estimate `est`; the DS estimate `ds` tells the dock apart."""
        p = self.sonar.ping(t, est)
        update = self.map.update(t, p.points, p.ranges, Dock((float(ds[0]), float(ds[1]), float(ds[2])), self.heading))
        self.pings.append(PingLog(t, p.origin.astype(np.float32), p.rotation.astype(np.float32), p.points.astype(np.float32)))
        for k in update.made + update.grown:
            z = self.map.zones[k]
            self.zone_log.append((t, k, [float(v) for v in z.center], z.radius))
        return update

    def blocking(self, update: MapUpdate, path: np.ndarray, margin: float) -> list[int]:
        """The zones made or grown by `update` that the path (n, 3) comes within `margin` of."""
        changed = update.made + update.grown
        if not changed or not len(path):
            return []
        out = []
        for k in changed:
            z = self.map.zones[k]
            if float(np.min(np.linalg.norm(path - z.center, axis=1))) < z.radius + margin:
                out.append(k)
        return out

    def report(self) -> dict:
        """The run JSON's part: hazards detected, zones made."""
        return {
            "hazards_detected": [{"hazard": k, "t_s": t, "range_m": r} for k, (t, r) in sorted(self.sonar.detections.items())],
            "zones_made": [
                {"t_made_s": z.t_made, "t_grown_s": z.t_grown, "center": [float(v) for v in z.center], "radius_m": z.radius, "returns": z.returns}
                for z in self.map.zones
            ],
            "pings": len(self.pings),
        }
