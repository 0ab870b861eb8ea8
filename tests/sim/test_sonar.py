"""The forward-looking sonar against geometry done by hand: a sphere straight ahead is seen
at the range and bearing computed here; what lies behind the vehicle, outside the fan or
beyond the range is never seen; the vehicle never sees itself."""

import math

import numpy as np
import pytest

from auvdock.sim.estimator import Estimator, EstimatorNoise
from auvdock.sim.hazards import make_hazard
from auvdock.sim.sonar import SITE, Sonar
from auvdock.sim.sonar_model import SonarModel
from auvdock.sim.world import World

PSI = math.radians(30.0)  # the vehicle's heading
POS = np.array([10.0, 20.0, 8.0])  # where its body origin is placed
EXACT = SonarModel(beams_h=129, beams_v=9, range_sigma=0.0, p_detect=1.0)  # a ray dead ahead; no noise


def _world(*hazards):
    world = World(hazards=hazards)
    world.set_state(POS, (0.0, 0.0, PSI))
    return world


def _nose(world) -> np.ndarray:
    """The sonar's position, from the MJCF's site and the pose set (by hand: level, heading PSI)."""
    x = float(world.model.site(SITE).pos[0])  # metres ahead of the body origin
    return POS + x * np.array([math.cos(PSI), math.sin(PSI), 0.0])


def _ping(world, model=EXACT, seed=0):
    truth, _ = Estimator(world, EstimatorNoise.none()).estimate()
    return Sonar(world, model, seed).ping(0.0, truth)


def test_sphere_dead_ahead_at_40_m():
    radius, ahead = 1.0, np.array([math.cos(PSI), math.sin(PSI), 0.0])
    world = _world(make_hazard("sphere", (0, 0, 0), {"radius": radius}))  # placed below, once the nose is known
    nose = _nose(world)
    center = nose + (40.0 + radius) * ahead
    world = _world(make_hazard("sphere", center, {"radius": radius}))
    ping = _ping(world)
    # by hand: a ray at azimuth a (level) meets the sphere at d cos a - sqrt(r^2 - d^2 sin^2 a), d = 41 m;
    # it hits when sin a < r / d (1.40 deg): the rays at 0 and +-120/128 deg, none above or below (2.5 deg)
    d, step = 40.0 + radius, math.radians(120.0) / 128
    expected = sorted(d * math.cos(a) - math.sqrt(radius**2 - (d * math.sin(a)) ** 2) for a in (-step, 0.0, step))
    assert len(ping.ranges) == 3
    assert np.allclose(sorted(ping.ranges), expected, atol=1e-6)
    nearest = ping.points[np.argmin(ping.ranges)]
    assert np.allclose(nearest, nose + 40.0 * ahead, atol=1e-6)  # range 40 m, bearing = the heading, level
    rel = ping.points - nose
    bearings = np.degrees(np.arctan2(rel[:, 1], rel[:, 0])) - 30.0
    assert np.allclose(sorted(bearings), [-120 / 128, 0.0, 120 / 128], atol=1e-6)
    assert np.allclose(np.linalg.norm(ping.points - center, axis=1), radius, atol=1e-6)  # on the sphere's surface


def test_range_noise_and_detection_probability():
    ahead = np.array([math.cos(PSI), math.sin(PSI), 0.0])
    world = _world(make_hazard("sheet", _nose(_world()) + 20.0 * ahead, {"length": 60.0, "height": 20.0}, yaw=PSI + math.pi / 2))
    model = SonarModel(beams_h=129, beams_v=9, range_sigma=0.05, p_detect=0.7)
    sonar = Sonar(world, model, 0)
    true, geom = (a.copy() for a in sonar.cast())
    hits = int(np.sum(geom >= 0))
    assert hits > 0.9 * len(geom)  # a wall 20 m ahead fills the fan
    truth, _ = Estimator(world, EstimatorNoise.none()).estimate()
    pings = [sonar.ping(0.0, truth) for _ in range(5)]
    assert np.mean([len(p.ranges) for p in pings]) / hits == pytest.approx(0.7, abs=0.02)
    errors = np.concatenate([p.ranges - true[p.beams] for p in pings])
    assert np.std(errors) == pytest.approx(0.05, rel=0.05) and abs(np.mean(errors)) < 0.005


@pytest.mark.parametrize(
    "where",
    [
        "behind",  # 40 m astern
        "abeam",  # 40 m at 70 deg, outside +-60
        "above",  # 40 m ahead, 15 deg up: outside +-10
        "beyond",  # 60 m dead ahead: past the 50 m range
    ],
)
def test_never_seen_outside_the_fan(where):
    bearing, elevation, distance = {"behind": (180, 0, 40), "abeam": (70, 0, 40), "above": (0, -15, 40), "beyond": (0, 0, 60)}[where]
    b, e = math.radians(30.0 + bearing), math.radians(elevation)
    nose = _nose(_world())
    center = nose + distance * np.array([math.cos(e) * math.cos(b), math.cos(e) * math.sin(b), math.sin(e)])
    world = _world(make_hazard("sphere", center, {"radius": 2.0}))
    model = SonarModel(range_sigma=0.05, p_detect=1.0)
    assert all(len(_ping(world, model, seed).ranges) == 0 for seed in range(20))


def test_the_vehicle_never_sees_itself():
    world = _world()
    world.set_state(POS, (0.3, -0.4, PSI))  # rolled and pitched: rays graze the hull's sides
    dist, geom = Sonar(world, SonarModel(hfov=math.radians(360.0), vfov=math.radians(180.0), beams_v=33), 0).cast()
    assert not set(geom.tolist()) & world.vehicle_geoms and np.all(dist[geom < 0] == -1)
