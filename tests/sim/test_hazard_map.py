"""From sonar returns to zones: the seabed and the dock never become zones, zones never
shrink and always hold every hazard return seen (with its inflation), a far hazard's
zone holds the hazard."""

import math

import numpy as np

from auvdock.sim.dock import Dock
from auvdock.sim.estimator import Estimator, EstimatorNoise
from auvdock.sim.hazard_map import HazardMap
from auvdock.sim.hazards import make_hazard
from auvdock.sim.sonar import Sonar
from auvdock.sim.sonar_model import SonarModel
from auvdock.sim.world import World

SONAR = SonarModel()


def _pings_over(world, positions, pitch=0.0, psi=0.0, seed=0):
    """Pings of the real sonar from each position (level or pitched, heading psi)."""
    sonar = Sonar(world, SONAR, seed)
    out = []
    for p in positions:
        world.set_state(p, (0.0, pitch, psi))
        truth, _ = Estimator(world, EstimatorNoise.none()).estimate()
        out.append(sonar.ping(0.0, truth))
    return out


def test_the_seabed_is_never_a_zone():
    # 12 m of water, the vehicle at 8 m pitched 10 deg down: the lower half of the fan sweeps the seabed
    mine = make_hazard("sphere", (40.0, 6.0, 11.0), {"radius": 1.0})  # a mine lying on it
    world = World(seabed_depth=12.0, hazards=(mine,))
    pings = _pings_over(world, [(x, 0.0, 8.0) for x in np.arange(0.0, 30.0, 1.0)], pitch=math.radians(-10.0))
    hmap = HazardMap(SONAR, 12.0)
    seabed = 0
    for i, p in enumerate(pings):
        seabed += hmap.update(0.2 * i, p.points, p.ranges, None).seabed
    assert seabed > 1000  # the seabed was seen, and often
    assert hmap.zones, "the mine must become a zone"
    assert all(mine.distance(z.center)[0] < z.radius for z in hmap.zones)  # every zone is the mine's, none the seabed's


def test_the_dock_is_never_a_zone():
    dock = Dock((30.0, 0.0, 8.0), math.radians(10.0))
    rng = np.random.default_rng(1)
    rods = np.vstack([dock.to_world(np.linspace(r[i], r[i + 1], 20)) for r in dock.funnel.rods_ds() for i in range(2)])
    hmap = HazardMap(SONAR, 30.0)
    for i in range(20):
        points = rods + rng.normal(0.0, 0.15, rods.shape)  # the returns' noise and more
        out = hmap.update(0.2 * i, points, np.linalg.norm(points, axis=1), dock)
        assert out.dock == len(points)
    assert not hmap.zones


def test_zones_never_shrink_and_hold_every_return():
    """A wreck and a net seen from an approach: after every ping each zone holds its former
    self, and every hazard return so far lies inside a zone with its inflation."""
    net = make_hazard("sheet", (45.0, 0.0, 8.0), {"length": 16.0, "height": 8.0}, yaw=math.pi / 2)
    wreck = make_hazard("box", (35.0, 12.0, 9.0), {"length": 8.0, "width": 3.0, "height": 3.0}, yaw=0.5)
    world = World(hazards=(net, wreck))
    positions = [(x, 0.3 * x, 8.0) for x in np.arange(0.0, 40.0, 0.5)]
    pings = _pings_over(world, positions, psi=0.2, seed=5)
    hmap = HazardMap(SONAR, 30.0)
    seen_points, seen_infl = [], []
    for i, p in enumerate(pings):
        before = [(z.center.copy(), z.radius) for z in hmap.zones]
        hmap.update(0.2 * i, p.points, p.ranges, None)
        for z, (c, r) in zip(hmap.zones, before, strict=False):
            assert np.linalg.norm(z.center - c) + r <= z.radius + 1e-9
        seen_points.append(p.points)
        seen_infl.append(hmap.inflation(p.ranges))
        pts, infl = np.vstack(seen_points), np.concatenate(seen_infl)
        covered = np.zeros(len(pts), dtype=bool)
        for z in hmap.zones:
            covered |= z.covers(pts, infl - 1e-9)
        assert covered.all(), f"ping {i}: {np.sum(~covered)} returns outside every zone"
    # a few zones per hazard, not one per return: the net's 16 x 8 m face needs 4 spheres of
    # MAX_RADIUS at least, the wreck 1-2; at most about twice that. Zones full up at the net's
    # edge that made a new zone of every ping's few returns there (the next-nearest zone not
    # tried) gave 23 here (11-12 with the other ping seeds 0-7)
    assert 5 <= len(hmap.zones) <= 14
    assert all(z.radius <= 5.0 + 1e-9 for z in hmap.zones)


def test_a_far_sphere_is_inside_its_zone():
    """At 35 m a mine of 1 m radius gives a few rays (the fan's rows are 2.9 deg apart:
    1.7 m there); the inflation (half a beam gap and 3 sigma) makes its zone hold the whole
    mine, its far side included."""
    mine = make_hazard("sphere", (36.0, 0.0, 8.0), {"radius": 1.0})
    world = World(hazards=(mine,))
    hmap = HazardMap(SONAR, 30.0)
    for i, p in enumerate(_pings_over(world, [(0.0, 0.0, 8.0)] * 5, seed=2)):
        hmap.update(0.2 * i, p.points, p.ranges, None)
    assert len(hmap.zones) == 1
    z = hmap.zones[0]
    assert np.linalg.norm(z.center - mine.center) + mine.radius <= z.radius
