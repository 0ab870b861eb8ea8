"""The vehicle in a current that varies (sim/hydrodynamics.py's derivation), against closed
forms written here and against the reference ODE (sim/reference.py):

- a neutrally buoyant body follows a uniformly accelerating flow exactly, and its motion
  through the water decays as in still water (the added mass acting on nu_r's rate plus
  the Froude-Krylov force m_f Dc/Dt; without the latter it would lag by m a / d);
- a body of mass m != m_f in a tidal flow moves through the water as the first-order
  system (m + A) v_r' + d v_r = (m_f - m) c', with its amplitude and phase;
- a shear rotates the water at U'(z) / 2, and the pitch damping of the rotation relative
  to it gives a pitch moment whose sign follows the profile and the heading;
- the MuJoCo vehicle agrees with the reference ODE under varying currents.
"""

import math
from dataclasses import replace

import numpy as np
import pytest

from auvdock.sim.current import CurrentSpec, series_field
from auvdock.sim.reference import reference_for
from auvdock.sim.vehicle import G, load_vehicle
from auvdock.sim.world import World, quat_to_euler

pytestmark = pytest.mark.slow  # runs against the reference ODE


def neutral():
    return replace(load_vehicle(), B_minus_W=0.0)


def fly(world, T, nu=(0.0, 0, 0, 0, 0, 0), euler=(0.0, 0.0, 0.0), every=None, tether=0.0):
    """Thrusters and fins off from a state (nu through the water), a vertical force `tether`
    (N, down) at the CG; the surge speed through the water (body x) sampled every `every` s."""
    world.set_state((0.0, 0.0, 10.0), euler, nu)
    world.data.xfrc_applied[world.model.body("auv").id, 2] = tether
    world.data.ctrl[:] = 0.0
    dt = world.model.opt.timestep
    n = int(round((every or T) / dt))
    t, u = [], []
    with world.physics():
        for _ in range(int(round(T / dt)) // n):
            world.step(n)
            t.append(world.data.time)
            u.append(world.body_state()[2][0])
    return np.array(t), np.array(u)


def ramp(c0=0.1, a=0.005, T=130.0):
    """A uniform current north, c(t) = c0 + a t (m/s)."""
    t = np.arange(0.0, T + 1.0)
    return series_field(np.column_stack([c0 + a * t, 0.0 * t]), 1.0, "ramp")


def test_a_neutral_body_follows_a_uniformly_accelerating_current_exactly():
    """(m + A)(v' - c') = (m_f - m) c' = 0: no lag. Without Froude-Krylov it would lag by
    m a / d = 30.5 * 0.005 / 13.5 = 0.011 m/s."""
    world = World(current=ramp(), params=neutral())
    _, u = fly(world, 60.0, every=10.0)
    assert np.max(np.abs(u)) < 5e-4
    assert world.data.qvel[0] == pytest.approx(0.1 + 0.005 * 60.0, abs=5e-4)  # moving with the water


def test_motion_through_an_accelerating_current_decays_as_in_still_water():
    """m' u' = -(d1 + d2 |u|) u, m' = m - Xudot: u(t) = d1 u0 / ((d1 + d2 u0) e^(d1 t / m') - d2 u0)."""
    P = neutral()
    m1, d1, d2, u0 = P.m - P.coef["Xudot"], -P.coef["Xu"], -P.coef["Xuu"], 0.3
    t, u = fly(World(current=ramp(), params=P), 8.0, nu=(u0, 0, 0, 0, 0, 0), every=1.0)
    closed = d1 * u0 / ((d1 + d2 * u0) * np.exp(d1 * t / m1) - d2 * u0)
    assert np.allclose(u, closed, rtol=0.02, atol=2e-4)


@pytest.mark.parametrize("mass_ratio", [1.0, 0.5])
def test_a_tidal_current_is_followed_with_the_lag_drag_and_added_mass_predict(mass_ratio):
    """c = V sin(w t) along the body: (m + A) v_r' + d v_r = (m_f - m) V w cos(w t), so in the
    steady state v_r = Re[(m_f - m) V w e^(i w t) / (i w (m + A) + d)]. A body of half the
    displaced mass is held at its depth by a vertical tether at its CG (the net buoyancy)."""
    base = load_vehicle()
    m_f = base.B / G
    P = replace(base, m=mass_ratio * m_f, B_minus_W=base.B - mass_ratio * m_f * G)  # the same displaced volume
    V, period = 0.3, 30.0
    w = 2 * math.pi / period
    world = World(current=CurrentSpec("tidal", (0.0, 0.0), amplitude=V, axis=0.0, period=period).field(0, 0.0), params=P)
    t, u = fly(world, 4 * period, every=0.1, tether=P.B - P.W)
    A, d = -P.coef["Xudot"], -P.coef["Xu"]
    response = (m_f - P.m) * V * w / (1j * w * (P.m + A) + d)
    last = t > 2 * period  # the transient (time constant 1.2 s) long gone
    basis = np.column_stack([np.cos(w * t[last]), np.sin(w * t[last])])
    (a, b), *_ = np.linalg.lstsq(basis, u[last], rcond=None)
    measured = a - 1j * b  # v_r = Re[z e^(i w t)] = Re z cos - Im z sin
    if mass_ratio == 1.0:
        # it follows the tide: within 1% of the 0.13 m/s that a model without Froude-Krylov
        # ((m + A) v_r' + d v_r = -m c') would leave it moving through the water
        assert abs(measured) < 0.01 * abs(P.m * V * w / (1j * w * (P.m + A) + d))
    else:
        assert abs(measured) == pytest.approx(abs(response), rel=0.03)
        assert np.angle(measured) == pytest.approx(np.angle(response), abs=math.radians(2.0))
        assert math.degrees(np.angle(response)) == pytest.approx(-13.9, abs=0.5)  # lags the forcing's rate


@pytest.mark.parametrize("heading_deg, sign", [(0.0, -1.0), (180.0, 1.0)])
def test_a_shear_gives_the_pitch_moment_its_profile_predicts(heading_deg, sign):
    """U(z) from 0.4 m/s at the surface to 0.1 m/s at 30 m north: dU/dz = -0.01 1/s, the water
    rotates at Omega_y = U'/2 = -0.005 rad/s about east (the faster water above tips a
    north-facing body nose down). Held level and moving with the water, the vehicle's pitch
    rate through it is q_r = -Omega_y cos(psi), and the pitch damping gives M = Mq q_r +
    Mqq q_r |q_r|: nose down facing north, nose up facing south."""
    P = neutral()
    shear = CurrentSpec("stratified", profile=((0.0, 0.4, 0.0), (30.0, 0.1, 0.0))).field(0, 0.0)
    world = World(current=shear, params=P)
    psi = math.radians(heading_deg)
    world.set_state((0.0, 0.0, 10.0), (0.0, 0.0, psi), (0.0, 0, 0, 0, 0, 0))
    q_r = 0.005 * math.cos(psi)
    M = P.coef["Mq"] * q_r + P.coef["Mqq"] * q_r * abs(q_r)
    world.data.qfrc_passive[:] = 0.0
    world.hydro.apply(world.data)
    assert world.data.qfrc_passive[4] == pytest.approx(M, rel=1e-6)
    assert math.copysign(1.0, M) == sign
    with world.physics():  # and the vehicle pitches that way
        world.step(int(round(2.0 / world.model.opt.timestep)))
    assert math.copysign(1.0, quat_to_euler(world.data.qpos[3:7])[1]) == sign


FIELDS = {
    "gauss_markov": CurrentSpec("gauss_markov", (0.25, 0.25), sigma=0.1, time_constant=60.0).field(3, 50.0),
    "shear": CurrentSpec("stratified", profile=((0.0, 0.4, 0.0), (30.0, 0.1, 0.0))).field(0, 0.0),
    "tidal": CurrentSpec("tidal", (0.1, 0.1), amplitude=0.2, period=40.0, axis=1.0).field(0, 0.0),
}


@pytest.mark.parametrize("field", sorted(FIELDS))
@pytest.mark.parametrize("ctrl", [[5.66, 0, 0, 0, 0, 0, 0, 0, 0], [5.66, 0, 0, 3, 3, 0, 0, 0, 0]], ids=["surge", "dive"])
def test_agrees_with_the_reference_ode_under_a_varying_current(field, ctrl):
    """As under a constant current: 45 s at docking speed, within 1% of the distance (or 5 cm)
    and 1 deg of heading. The reference is integrated to rtol 1e-6: its own error is then
    1.2 mm at most over the six cases (measured against rtol 1e-8; surge in the Gauss-Markov
    current takes 13.3k evaluations there, 7.2k here), 2.4% of the 5 cm allowed."""
    T = 45.0
    world = World(current=FIELDS[field])
    ctrl = np.array(ctrl)
    world.set_state((0.0, 0.0, 5.0), (0.0, 0.0, 0.0), (0.4, 0, 0, 0, 0, 0))
    world.data.ctrl[:] = ctrl
    with world.physics():
        world.step(int(round(T / world.model.opt.timestep)))
    pos, euler, _ = world.body_state()
    sol = reference_for(world).simulate(np.array([0.0, 0.0, 5.0]), (0, 0, 0), (0.4, 0, 0, 0, 0, 0), lambda t: ctrl, T, rtol=1e-6, atol=1e-7)
    ref_pos, ref_psi = sol.y[:3, -1], quat_to_euler(sol.y[3:7, -1])[2]
    travelled = np.linalg.norm(ref_pos - [0, 0, 5])
    assert np.linalg.norm(pos - ref_pos) <= max(0.01 * travelled, 0.05)
    assert abs(math.degrees(euler[2] - ref_psi)) <= 1.0
