"""Uncharted hazards: the closed-form distances of sim/hazards.py against MuJoCo's own
geom distance in the built scene (an independent computation of the same geometry), and
the scenario keys that place them."""

import math

import mujoco
import numpy as np
import pytest

from auvdock.sim.hazards import SHAPES, make_hazard
from auvdock.sim.world import SENSED_GROUP, World

SIZES = {
    "sphere": {"radius": 0.8},
    "box": {"length": 6.0, "width": 2.0, "height": 1.5},
    "capsule": {"length": 4.0, "radius": 0.3},
    "sheet": {"length": 10.0, "height": 4.0, "thickness": 0.05},
}


def _probe_world(hazard, probes):
    """A world holding the hazard and one tiny sphere geom per probe point."""
    spec = mujoco.MjSpec()
    kw = hazard.geom()
    kind = getattr(mujoco.mjtGeom, f"mjGEOM_{kw.pop('type').upper()}")
    spec.worldbody.add_geom(name="h", type=kind, **kw)
    for i, p in enumerate(probes):
        spec.worldbody.add_geom(name=f"p{i}", type=mujoco.mjtGeom.mjGEOM_SPHERE, pos=list(p), size=[1e-3, 0, 0])
    model = spec.compile()
    return model, mujoco.MjData(model)


@pytest.mark.parametrize("shape", SHAPES)
def test_distance_agrees_with_mujoco(shape):
    hazard = make_hazard(shape, (10.0, -4.0, 8.0), SIZES[shape], yaw=math.radians(35.0), pitch=math.radians(60.0) if shape == "capsule" else 0.0)
    rng = np.random.default_rng(3)
    probes = np.asarray(hazard.center) + rng.uniform(-1.0, 1.0, (40, 3)) * (np.asarray(hazard.half) + 2.0)
    model, data = _probe_world(hazard, probes)
    mujoco.mj_forward(model, data)
    ours = hazard.distance(probes)
    outside = ours > 0.01  # MuJoCo's geom distance is a separation (0 or less when touching)
    assert outside.sum() >= 20
    theirs = np.array([mujoco.mj_geomDistance(model, data, 0, i + 1, 50.0, None) + 1e-3 for i in range(len(probes))])
    assert np.allclose(ours[outside], theirs[outside], atol=2e-3), np.c_[ours, theirs][outside]
    assert hazard.bounding_radius == pytest.approx(float(model.geom_rbound[0]), rel=1e-9)


def test_hazards_are_solid_and_sensed_and_zones_are_not():
    hazard = make_hazard("sheet", (40.0, 0.0, 5.0), SIZES["sheet"], yaw=math.pi / 2)
    world = World(obstacles=[((0.0, 30.0, 5.0), 2.0)], hazards=(hazard,))
    m = world.model
    g = m.geom("hazard_0").id
    assert m.geom_group[g] == SENSED_GROUP and m.geom_conaffinity[g] == 1
    assert m.geom_group[m.geom("nfz_0").id] != SENSED_GROUP
    assert all(m.geom_group[i] != SENSED_GROUP for i in world.vehicle_geoms)
