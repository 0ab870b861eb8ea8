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


def test_the_bounding_test_drops_no_ray_that_hits():
    """Sonar.cast casts only the rays its bounding test keeps; here the whole fan is cast by
    mj_multiRay at 400 poses among a dock, the seabed and hazards of every shape (near, far,
    pitched down to the seabed, inside a bounding sphere), and both must agree ray for ray
    on every hit within the range (what a ping keeps; mj_multiRay reports a plane's farther
    hits too)."""
    import mujoco

    from auvdock.sim.dock import Dock
    from auvdock.sim.world import SENSED_GROUP

    hazards = (
        make_hazard("sphere", (30.0, 5.0, 8.0), {"radius": 1.0}),
        make_hazard("box", (25.0, -15.0, 10.0), {"length": 8.0, "width": 3.0, "height": 3.0}, yaw=0.7),
        make_hazard("capsule", (45.0, 0.0, 12.0), {"length": 10.0, "radius": 0.3}, yaw=0.3, pitch=math.pi / 2),
        make_hazard("sheet", (15.0, 10.0, 9.0), {"length": 12.0, "height": 6.0}, yaw=1.4),
    )
    world = World(dock=Dock((60.0, 0.0, 10.0), 0.0), hazards=hazards, seabed_depth=20.0)
    model = SonarModel()
    sonar = Sonar(world, model, 0)
    m, d, site = world.model, world.data, world.model.site(SITE).id
    mask = np.zeros(6, dtype=np.uint8)
    mask[SENSED_GROUP] = 1
    rng = np.random.default_rng(7)
    geom, dist = np.zeros(len(sonar.rays_body), dtype=np.int32), np.zeros(len(sonar.rays_body))
    hits = 0
    for _ in range(400):
        position = rng.uniform((0.0, -25.0, 2.0), (70.0, 25.0, 18.0))
        world.set_state(position, (rng.normal(0.0, 0.2), rng.uniform(-0.9, 0.6), rng.uniform(-math.pi, math.pi)))
        got_dist, got_geom = (a.copy() for a in sonar.cast())
        rays = sonar.rays_body @ d.xmat[m.site_bodyid[site]].reshape(3, 3).T
        mujoco.mj_multiRay(m, d, d.site_xpos[site].copy(), rays.ravel(), mask, 1, -1, geom, dist, None, len(rays), model.range)
        seen, got = (geom >= 0) & (dist <= model.range), (got_geom >= 0) & (got_dist <= model.range)
        assert np.array_equal(got, seen) and np.array_equal(got_geom[seen], geom[seen]) and np.array_equal(got_dist[seen], dist[seen])
        hits += int(np.sum(seen))
    assert hits > 20000  # the poses see plenty (the seabed, the dock and the hazards)
