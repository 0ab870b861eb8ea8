"""The dock's contact physics against hand calculation (sim/dock.py, sim/contact.py,
sim/terminal.py): a vehicle driven into the funnel, or coasting into it, in a scene of
the vehicle and the dock alone (no current, no noise)."""

import math

import mujoco
import numpy as np
import pytest

from auvdock.control.smc import ControlModel, Setpoint, SlidingModeController, SMCGains
from auvdock.sim.actuators import ActuatorCommander
from auvdock.sim.contact import DockContacts
from auvdock.sim.dock import Dock
from auvdock.sim.estimator import Estimator, EstimatorNoise
from auvdock.sim.terminal import TerminalConfig, TerminalPhase
from auvdock.sim.world import World

DOCK = Dock((20.0, 0.0, 10.0), 0.0)
F = DOCK.funnel


def mechanical_energy(world) -> float:
    """1/2 nu' (M_RB + M_A) nu plus the potential of weight (at the CG) and buoyancy (at the
    CB), from the vehicle's table: the energy of Fossen's model, independent of MuJoCo's
    split of the added mass into armature and residual."""
    p, d, body = world.params, world.data, world.model.body("auv").id
    _, _, nu = world.body_state()
    M = p.rigid_body_matrix() + p.added_mass_matrix()
    return float(0.5 * nu @ M @ nu - p.W * d.xipos[body][2] + p.B * d.xpos[body][2])


def fly(offset: float, speed: float, pushed: bool, start: float, seconds: float) -> dict:
    """The nose `start` m before the mouth, `offset` m off the DS axis (sideways), level, on
    the DS heading at `speed`. Pushed: the controller holds that speed, the heading and the
    depth, with no sway control (the cone alone moves it sideways); else it coasts (no
    thrust). Stepped one physics step at a time until the terminal judge decides."""
    world = World(dock=DOCK)
    world.set_state([DOCK.position[0] + start - world.nose_x, offset, DOCK.position[2]], (0, 0, 0), (speed, 0, 0, 0, 0, 0))
    dt = world.model.opt.timestep
    contacts, estimator = DockContacts(world, DOCK), Estimator(world, EstimatorNoise.none())
    model = ControlModel.from_vehicle(world.params.nominal())
    controller = SlidingModeController(model, SMCGains(K_y=0.0))
    commander = ActuatorCommander(world, 2 * dt)
    commander.start_from(controller.trim(-(model.Xu + model.Xuu * speed) * speed if pushed else 0.0))
    judge = TerminalPhase(world, DOCK, TerminalConfig(), DOCK.position, 0.0, 0, 2 * dt, 1.0, world.nose_x)
    out = {"energy": [], "touching": [], "ended": None, "world": world, "contacts": contacts}
    t = 0.0
    while t < seconds and out["ended"] is None:
        est = estimator.true_state()
        if pushed:
            sp = Setpoint((est.position[0] + 1.0, est.position[1], DOCK.position[2]), 0.0, speed, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
            commander.apply(*controller.command(est, sp)[:2])
        with world.physics():
            for _ in range(2):
                qvel, count = world.data.qvel.copy(), contacts.count
                world.step(1)
                t += dt
                contacts.after_step(t)
                if count == 0 and contacts.count == 1:  # the first contact: this step's contacts and kinematics
                    out["first_hit"] = _first_hit(world, qvel)
                out["energy"].append(mechanical_energy(world))
                out["touching"].append(contacts._touching)
        out["ended"] = judge.judge(t, contacts.count > 0)
    return out


@pytest.fixture(scope="module")
def slide_in():
    return fly(0.5 * F.mouth_radius, 0.5, pushed=True, start=-3.0, seconds=30.0)


def test_pushed_at_half_the_mouth_radius_off_axis_it_slides_in_and_is_captured(slide_in):
    ended, c = slide_in["ended"], slide_in["contacts"]
    assert ended is not None and ended[1].startswith("captured"), ended
    assert c.count >= 1  # it met the cone (0.3 m off the axis, the tube's free radius is 0.16 m)
    # at 0.5 m/s the 26 deg cone slides it in: friction 0.2 < tan(64 deg) (sim/dock.py)
    assert c.first[1] == pytest.approx(0.5, abs=0.05)


def test_offset_beyond_the_mouth_misses_without_touching():
    out = fly(F.mouth_radius + F.wall + 0.2, 0.5, pushed=True, start=-1.0, seconds=20.0)
    assert out["ended"] is not None and out["ended"][1].startswith("missed"), out["ended"]
    assert out["contacts"].count == 0


def _first_hit(world, qvel) -> tuple[float, float, float]:
    """(m_eff, v_n, distance) of the step's first dock contact: the vehicle's inertia along the
    contact normal at the contact point, 1 / (j' M^-1 j) with j = J_p' n (MuJoCo's mass
    matrix: body and armature), the point's speed along n before the step (qvel), and the
    distance. After mj_step the kinematics, mass matrix and contacts are the step's own."""
    m, d = world.model, world.data
    dock = {i for i in range(m.ngeom) if m.geom(i).name.startswith("dock_")}
    contact = next(d.contact[i] for i in range(d.ncon) if {d.contact[i].geom1, d.contact[i].geom2} & dock)
    n = contact.frame[:3].copy()  # from geom1 to geom2
    if contact.geom1 not in world.vehicle_geoms:
        n = -n  # from the vehicle towards the dock
    jp = np.zeros((3, m.nv))
    mujoco.mj_jac(m, d, jp, None, contact.pos, m.body("auv").id)
    j = jp.T @ n
    minv_j = np.zeros(m.nv)
    mujoco.mj_solveM(m, d, minv_j.reshape(1, -1), j.reshape(1, -1))
    return 1.0 / float(j @ minv_j), float((jp @ qvel) @ n), float(contact.dist)


def test_head_on_at_the_capture_speed_limit_peak_force_as_the_impulse_estimate():
    """Pushed at [capture] speed_max into the cone wall (0.4 m off the axis). MuJoCo's soft
    contact asks for the normal acceleration d (b v_n + k r): b = 2 / tau removes the
    contact point's normal speed v_n within one step (tau is twice the timestep: b v_n =
    v_n / dt), k = 1 / tau^2 pushes out of the margin used up (r = margin - distance).
    Times the inertia along the normal, m_eff, that is the impulse estimate of the force.
    Measured: 1.7x it. MuJoCo solves friction with the normal force in one convex problem,
    and the friction row asks to stop the nose's slip along the wall (0.9 m/s) within the
    step too, which it can only do up to mu f_n: the solver raises f_n past the normal
    row's own target to buy friction (the nose leaves the wall at about half its normal
    approach speed). "Of the order" is a factor 2 here; energy is still lost in every
    contact (the test below)."""
    limit = TerminalConfig().capture.speed_max
    out = fly(0.4, limit, pushed=True, start=-0.05, seconds=3.0)
    c = out["contacts"]
    assert c.first is not None and c.first[1] == pytest.approx(limit, abs=0.02)
    m_eff, v_n, dist = out["first_hit"]
    cp = DOCK.funnel.contact
    estimate = cp.solimp[1] * m_eff * (2.0 / cp.timeconst * v_n + (cp.margin - dist) / cp.timeconst**2)
    assert cp.timeconst == pytest.approx(2 * out["world"].model.opt.timestep)
    assert v_n > 0.3 * limit  # a real hit: the cone's wall is 26 deg from the path
    first_force = float(np.linalg.norm(c.frames[0][2].sum(axis=0)))
    assert 0.5 * estimate < first_force < 2.0 * estimate, (first_force, estimate, m_eff, v_n)
    assert c.peak_force < TerminalConfig().capture.force_max


@pytest.mark.parametrize("offset, speed, pushed", [(0.3, 0.5, True), (0.4, 1.0, True), (0.3, 1.0, False), (0.45, 1.0, False)])
def test_no_penetration_over_1_cm_and_no_energy_gained_in_a_contact(offset, speed, pushed, slide_in):
    out = slide_in if (offset, speed, pushed) == (0.3, 0.5, True) else fly(offset, speed, pushed, start=-0.1, seconds=4.0)
    c = out["contacts"]
    assert c.count >= 1
    assert c.max_penetration < 0.01
    if pushed:
        return  # the thrusters do work; energy is checked on coasting hits
    # each episode, from the step before its first contact to 2 steps after its last (the
    # explicit added-mass residual acts one step late, sim/hydrodynamics.py), loses energy
    E, touching = out["energy"], out["touching"]
    starts = [i for i in range(1, len(E)) if touching[i] and not touching[i - 1]]
    for i in starts:
        j = next((k for k in range(i, len(E)) if not touching[k]), len(E) - 1)
        end = min(j + 2, len(E) - 1)
        assert E[end] <= E[i - 1], (i, E[i - 1], E[end])


def test_the_same_run_twice_gives_the_same_contacts(slide_in):
    again = fly(0.5 * F.mouth_radius, 0.5, pushed=True, start=-3.0, seconds=30.0)
    a, b = slide_in["contacts"].frames, again["contacts"].frames
    assert len(a) == len(b) >= 1
    for (ta, pa, fa), (tb, pb, fb) in zip(a, b, strict=True):
        assert ta == tb and np.array_equal(pa, pb) and np.array_equal(fa, fb)


def test_the_tube_is_the_funnel_radius_and_the_latch_lies_in_it():
    """Ray casts from the DS axis meet the panels at the free radius of sim/dock.py (the
    inscribed polygon touches the circle at each panel's middle)."""
    world = World(dock=DOCK)
    m, d = world.model, world.data
    mujoco.mj_forward(m, d)
    geom = np.array([-1], dtype=np.int32)
    for x in (0.05, 0.45, 0.85, 1.0, 2.0):
        origin = DOCK.to_world([[x, 0.0, 0.0]])[0]
        for k in range(F.rods):
            a = 2 * math.pi * k / F.rods
            hit = mujoco.mj_ray(m, d, origin, np.array([0.0, math.cos(a), math.sin(a)]), None, 1, -1, geom)
            assert hit == pytest.approx(F.radius_at(x), abs=1e-9)
    latch = d.site_xpos[m.site("dock_latch").id]
    assert DOCK.to_ds(latch)[0] == pytest.approx(F.cone_length + F.latch_depth)
    assert world.cross_radius < F.throat_radius
