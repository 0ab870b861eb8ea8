"""The MuJoCo vehicle against an independent ODE, its stability, and physics checks."""

import math
from dataclasses import replace

import mujoco
import numpy as np
import pytest
from scipy.optimize import brentq

from auvdock.sim.hydrodynamics import HydroModel
from auvdock.sim.reference import reference_for
from auvdock.sim.vehicle import load_vehicle
from auvdock.sim.world import World

D5, D8 = math.radians(5), math.radians(8)
# prop, lateral fore/aft, vertical fore/aft, fins top/bottom/port/starboard
HISTORIES = {
    "surge": [5.66, 0, 0, 0, 0, 0, 0, 0, 0],
    "turn": [5.66, 3, -3, 0, 0, 0, 0, 0, 0],
    "dive": [5.66, 0, 0, 3, 3, 0, 0, 0, 0],
    "fin step": [5.66, 0, 0, 0, 0, D5, D5, D8, D8],
}


def run_world(world, ctrl, T, position=(0.0, 0.0, 5.0), euler=(0.0, 0.0, 0.0), nu=(0.4, 0, 0, 0, 0, 0)):
    world.set_state(position, euler, nu)
    world.data.ctrl[:] = ctrl
    with world.physics():
        world.step(int(round(T / world.model.opt.timestep)))
    return world.body_state()


@pytest.mark.parametrize("current", [(0.0, 0.0), (0.25, 0.25)])
@pytest.mark.parametrize("name", sorted(HISTORIES))
def test_agrees_with_the_reference_ode(name, current):
    """45 s at docking speed: final position within 1% of the distance (or 5 cm), heading 1 deg."""
    T = 45.0
    world = World(current=current)
    assert world.model.opt.timestep == mujoco.MjModel.from_xml_path(str(world.params.mjcf)).opt.timestep  # the MJCF's
    ctrl = np.array(HISTORIES[name])
    pos, euler, _ = run_world(world, ctrl, T)
    sol = reference_for(world).simulate(np.array([0.0, 0.0, 5.0]), (0, 0, 0), (0.4, 0, 0, 0, 0, 0), lambda t: ctrl, T)
    from auvdock.sim.world import quat_to_euler

    ref_pos, ref_psi = sol.y[:3, -1], quat_to_euler(sol.y[3:7, -1])[2]
    travelled = np.linalg.norm(ref_pos - [0, 0, 5])
    assert np.linalg.norm(pos - ref_pos) <= max(0.01 * travelled, 0.05)
    assert abs(math.degrees(euler[2] - ref_psi)) <= 1.0


@pytest.mark.slow
def test_stable_for_1000_seconds_of_every_input():
    world = World(current=(0.25, 0.25))
    for ctrl in HISTORIES.values():
        pos, euler, nu = run_world(world, ctrl, 1000.0)
        assert np.all(np.isfinite(pos)) and np.all(np.abs(nu) < 3.0)
        assert abs(euler[0]) < math.radians(10) and abs(euler[1]) < math.radians(30)


def test_naive_explicit_added_mass_diverges_at_the_same_step():
    """The added-mass trap (sim/hydrodynamics.py): -M_A a_prev with Zwdot > m has loop gain > 1."""
    world = World(naive_added_mass=True)
    world.set_state((0, 0, 5), nu=(0.4, 0, 0, 0, 0, 0))
    world.data.ctrl[:] = HISTORIES["dive"]
    peak = 0.0
    with world.physics():
        for _ in range(int(round(5.0 / world.model.opt.timestep))):
            world.step()
            peak = max(peak, float(np.max(np.abs(world.data.qacc))))
    # MuJoCo flags the blow-up (and resets the state) as a bad-acceleration warning
    assert world.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0 or peak > 1e3
    assert peak > 100.0
    # the stable scheme, same inputs and step: no warning, accelerations stay small
    stable = World()
    run_world(stable, HISTORIES["dive"], 5.0)
    assert stable.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number == 0
    assert np.max(np.abs(stable.data.qacc)) < 1.0


def neutral_params():
    return replace(load_vehicle(), B_minus_W=0.0)


def test_steady_surge_speed_matches_the_drag_balance():
    P = neutral_params()
    T = 8.0
    Xu, Xuu = P.coef["Xu"], P.coef["Xuu"]
    u_star = brentq(lambda u: T + Xu * u + Xuu * u * abs(u), 0.0, 5.0)
    _, _, nu = run_world(World(params=P), [T, 0, 0, 0, 0, 0, 0, 0, 0], 60.0, nu=(0.3, 0, 0, 0, 0, 0))
    assert nu[0] == pytest.approx(u_star, rel=0.01)


def test_released_at_rest_it_rises_at_the_rate_the_drag_allows():
    P = load_vehicle()
    net = P.B - P.W
    assert 0 < net < 0.05 * P.W  # slightly positive buoyancy
    Zw, Zww = P.coef["Zw"], P.coef["Zww"]
    w_star = brentq(lambda w: -net + Zw * w + Zww * w * abs(w), -2.0, 0.0)  # NED: rising is w < 0
    pos, _, nu = run_world(World(params=P), [0] * 9, 20.0, position=(0, 0, 20.0), nu=(0, 0, 0, 0, 0, 0))
    assert nu[2] == pytest.approx(w_star, rel=0.02)
    assert pos[2] < 20.0


def test_roll_and_pitch_disturbances_decay():
    """Righting moment zg W (CG below CB) and damping return the hull upright."""
    euler0 = (math.radians(20), math.radians(10), 0.0)
    _, euler, _ = run_world(World(params=neutral_params()), [0] * 9, 40.0, euler=euler0, nu=(0, 0, 0, 0, 0, 0))
    assert abs(euler[0]) < math.radians(0.5) and abs(euler[1]) < math.radians(0.5)


def test_munk_moment_is_destabilising():
    """Pure translation with angle of attack: -C_A(nu) nu gives M = (Xudot - Zwdot) u w > 0."""
    P = load_vehicle().scaled({"linear_damping": 0, "quadratic_damping": 0, "body_lift": 0, "fin_lift": 0})
    h = HydroModel(World(params=P).params)
    u, w = 0.5, 0.05
    X, Y, Z, K, M, N = h.wrench(u, 0, w, 0, 0, 0, [0] * 9)
    assert M > 0
    assert pytest.approx((P.coef["Xudot"] - P.coef["Zwdot"]) * u * w) == M
    # and in yaw: N = (Yvdot - Xudot) u v < 0 turns the nose further into the sideslip
    _, _, _, _, _, N = h.wrench(u, 0.05, 0, 0, 0, 0, [0] * 9)
    assert N < 0


def test_combined_coefficients_reproduce_prestero():
    """Munk + body lift + fins give Prestero's combined Zuw, Muw, Zuq, Muq (no double counting)."""
    h = HydroModel(World().params)
    u, eps = 1.0, 1e-4
    base = np.array(h.wrench(u, 0, 0, 0, 0, 0, [0] * 9))

    def d(**kw):
        args = {"v": 0, "w": 0, "p": 0, "q": 0, "r": 0} | kw
        return (np.array(h.wrench(u, args["v"], args["w"], args["p"], args["q"], args["r"], [0] * 9)) - base) / eps

    lin = load_vehicle()
    dw, dq = d(w=eps), d(q=eps)
    Zw_lin, Mq_lin = lin.coef["Zw"], lin.coef["Mq"]
    assert dw[2] - Zw_lin == pytest.approx(-28.6, abs=0.1)  # Zuw
    assert dw[4] == pytest.approx(24.0, abs=0.1)  # Muw
    assert dq[2] == pytest.approx(-5.22, abs=0.05)  # Zuq
    assert dq[4] - Mq_lin == pytest.approx(-2.0, abs=0.05)  # Muq


def test_two_worlds_in_one_process_stay_independent():
    """Callbacks dispatch on the MjData in hand: interleaved stepping equals separate runs."""
    a, b = World(current=(0.25, 0.25)), World(current=(-0.2, 0.1), params=load_vehicle().scaled({"quadratic_damping": 1.1}))
    solo = [run_world(World(current=(0.25, 0.25)), HISTORIES["turn"], 5.0)[0]]
    solo.append(run_world(World(current=(-0.2, 0.1), params=load_vehicle().scaled({"quadratic_damping": 1.1})), HISTORIES["dive"], 5.0)[0])
    for w, name in ((a, "turn"), (b, "dive")):
        w.set_state((0, 0, 5), nu=(0.4, 0, 0, 0, 0, 0))
        w.data.ctrl[:] = HISTORIES[name]
    with a.physics(), b.physics():
        for _ in range(500):
            a.step()
            b.step()
    assert np.allclose(a.body_state()[0], solo[0]) and np.allclose(b.body_state()[0], solo[1])


def test_no_model_compiles_break_after_the_context():
    world = World()
    with world.physics():
        world.step()
    World()  # compiling again works once the callback is removed


def test_propeller_speed_mode_matches_force_mode():
    """Thrust as propeller speed with T = k n|n| (no advance-speed loss) gives the same motion
    as commanding the force."""
    from auvdock.sim.actuators import ActuatorCommander

    static = replace(load_vehicle(), thrusters=tuple(replace(t, kTa=0.0) for t in load_vehicle().thrusters))
    out = []
    for mode in ("force", "speed"):
        world = World(thrust_mode=mode, params=static)
        world.set_state((0, 0, 5), nu=(0.4, 0, 0, 0, 0, 0))
        cmd = ActuatorCommander(world, 0.05)
        for _ in range(10):  # the slew limits reach the command within a few control steps
            cmd.apply([6.0, 2.0, -2.0, 1.0, 1.0], [0.0] * 4)
        with world.physics():
            world.step(3000)
        assert np.allclose(cmd.actual_thrusts(), [6.0, 2.0, -2.0, 1.0, 1.0], rtol=1e-3)
        out.append(world.body_state()[0])
    # the lags act on the speed in one mode and on the force in the other: close, not equal
    assert np.linalg.norm(out[0] - out[1]) < 0.05


def test_bad_vehicle_table_is_one_line(tmp_path):
    from auvdock.sim.vehicle import VehicleError, vehicle_table

    table = vehicle_table("remus100")
    text = table.read_text().replace('mjcf = "auv.xml"', f'mjcf = "{table.parent / "auv.xml"}"')
    path = tmp_path / "bad.toml"
    path.write_text(text.replace("m = 30.48", "m = -30.48"))
    with pytest.raises(VehicleError, match=r"bad.toml: mass.m: must be > 0"):
        load_vehicle(path)
    path.write_text(text.replace('actuators = ["prop"]', 'actuators = ["prop", "bow"]'))
    with pytest.raises(VehicleError, match=r"auv.xml: actuator bow: missing"):
        World(params=load_vehicle(path))


def test_linear_damping_switch():
    assert load_vehicle(linear_damping=False).coef["Xu"] == 0.0
    assert load_vehicle().coef["Xu"] == -13.5


def test_hull_dimensions_come_from_the_geoms():
    """The hull is the group-1 geoms: the cylinder's radius, nose tip to propeller hub; the fins are appendages."""
    m = World().model
    g = World().params.geometry
    assert g.hull_radius == pytest.approx(m.geom("body").size[0])
    nose_tip = m.geom("nose").pos[0] + m.geom("nose").size[0]
    tail_end = m.geom("hub").pos[0] - m.geom("hub").size[1]
    assert g.hull_half_length == pytest.approx(0.5 * (nose_tip - tail_end))
    fin = m.geom("fin_top_geom")
    assert abs(fin.pos[2]) + fin.size[2] > g.hull_radius  # the fins reach past the hull's radius


def test_unpowered_vehicle_drifts_with_the_current():
    """nu_r = nu - nu_c: with no thrust and neutral buoyancy the hull ends moving with the water."""
    current = (0.25, -0.15)
    world = World(current=current, params=neutral_params())
    world.set_state((0, 0, 5), nu=(0.0, 0, 0, 0, 0, 0))
    world.data.qvel[:3] = 0.0  # released at rest over ground, i.e. moving through the water
    world.data.ctrl[:] = 0.0
    with world.physics():
        world.step(int(round(120.0 / world.model.opt.timestep)))
    assert np.allclose(world.data.qvel[:2], current, atol=0.01)
    _, _, nu = world.body_state()
    assert np.max(np.abs(nu[:3])) < 0.01  # at rest relative to the water


@pytest.mark.parametrize("mode", ["force", "speed"])
def test_compiled_force_routines_equal_their_source_interpreted(mode, monkeypatch):
    """numba's body wrench and passive force against the same functions run by Python, on
    random states: fins in and beyond stall, flow from astern, thrusts of both signs."""
    from auvdock.sim import hydrodynamics as H
    from auvdock.sim.current import CurrentSpec

    # a shear with a Gauss-Markov perturbation: the current's rate, gradient and rotation in play
    water = CurrentSpec("stratified", profile=((0.0, 0.4, 0.1), (30.0, 0.1, -0.1)), sigma=0.05).field(1, 10.0)
    world = World(current=water, thrust_mode=mode)
    h, args = world.hydro, world.hydro.arguments(world.data)
    rng = np.random.default_rng(7)
    compiled = []
    for _ in range(200):
        world.data.qpos[:3] = rng.normal(0.0, 5.0, 3) + np.array([0.0, 0.0, 15.0])
        q = rng.normal(size=4)
        world.data.qpos[3:7] = q / np.linalg.norm(q)
        world.data.qvel[:6] = rng.normal(0.0, [0.6, 0.3, 0.3, 0.3, 0.3, 0.3])  # u < 0 now and then
        world.data.qacc[:6] = rng.normal(0.0, 0.5, 6)
        world.data.act[:] = np.concatenate([rng.normal(0.0, 8.0, 5), rng.normal(0.0, 0.5, 4)])  # beyond stall at times
        world.data.qfrc_passive[:] = 0.0
        H.passive_force(*args, 3.0, h.water)
        d = world.data
        state = (d.qpos.copy(), d.qvel.copy(), d.qacc.copy(), d.act.copy())
        compiled.append((d.qfrc_passive[:6].copy(), np.array(h.model.wrench(*d.qvel[:6], d.act)), state))
    monkeypatch.setattr(H, "body_wrench", H.body_wrench.py_func)
    monkeypatch.setattr(H, "quat_to_matrix_jit", H.quat_to_matrix)
    monkeypatch.setattr(H, "current_at", H.current_at.py_func)
    for force, wrench, (qpos, qvel, qacc, act) in compiled:
        world.data.qpos[:], world.data.qvel[:], world.data.qacc[:], world.data.act[:] = qpos, qvel, qacc, act
        world.data.qfrc_passive[:] = 0.0
        H.passive_force.py_func(*args, 3.0, h.water)
        assert np.allclose(world.data.qfrc_passive[:6], force, rtol=1e-12, atol=1e-12)
        assert np.allclose(h.model.wrench(*qvel[:6], act), wrench, rtol=1e-12, atol=1e-12)


def test_the_estimators_truth_is_the_worlds_state():
    """The compiled true state against World.body_state and quat_to_euler (numpy), on random states."""
    from auvdock.sim.estimator import Estimator, EstimatorNoise
    from auvdock.sim.world import quat_to_euler

    world = World(current=(0.25, -0.1))
    est = Estimator(world, EstimatorNoise.none())
    rng = np.random.default_rng(3)
    for _ in range(50):
        world.set_state(rng.normal(0.0, 10.0, 3), rng.uniform(-1.0, 1.0, 3), rng.normal(0.0, 0.5, 6))
        truth = est.true_state()
        d = world.data
        _, _, nu = world.body_state()
        R = d.xmat[est.body].reshape(3, 3)
        v_cg = d.qvel[:3] + R @ np.cross(d.qvel[3:6], world.params.rg)
        assert np.allclose(truth.position, d.xipos[est.body], atol=1e-12)
        assert np.allclose(truth.euler, quat_to_euler(d.qpos[3:7]), atol=1e-12)
        assert np.allclose(truth.nu, nu, atol=1e-12) and np.allclose(truth.v_ground, v_cg, atol=1e-12)


@pytest.mark.parametrize("mode", ["force", "speed"])
def test_commands_are_slew_limited_and_saturated(mode):
    """Each command moves by at most its slew per step, stops at its limit (counted there), and
    the controls are the commands (or the shaft speeds that give them)."""
    from auvdock.sim.actuators import ActuatorCommander

    world = World(thrust_mode=mode)
    dt = 0.02
    cmd = ActuatorCommander(world, dt)
    P = world.params
    want = [1e3, -1e3, 0.5, 0.0, -0.25], [1.0, -1.0, 0.01, 0.0]
    steps = [t.rate * dt for t in P.thrusters] + [P.fins.rate * dt] * 4
    limits = [t.max for t in P.thrusters] + [P.fins.max] * 4
    first = cmd.apply(*want)
    assert first == pytest.approx([max(-s, min(s, w)) for s, w in zip(steps, [*want[0], *want[1]], strict=True)])
    at_limit = np.zeros(9, dtype=int)
    for _ in range(2000):
        last = cmd.apply(*want)
        at_limit += np.abs(last) >= np.array(limits) * (1 - 1e-9)
    assert last == pytest.approx([max(-m, min(m, w)) for m, w in zip(limits, [*want[0], *want[1]], strict=True)])
    assert cmd.saturated.tolist() == at_limit.tolist() and at_limit.astype(bool).tolist() == [1, 1, 0, 0, 0, 1, 1, 0, 0]
    k = [t.kT for t in P.thrusters] if mode == "speed" else [1.0] * 5
    thrust_ctrl = [math.copysign(math.sqrt(abs(c) / kT), c) if mode == "speed" else c for c, kT in zip(last[:5], k, strict=True)]
    assert world.data.ctrl.tolist() == pytest.approx(thrust_ctrl + last[5:])


def test_speed_mode_asks_for_the_shaft_speed_that_gives_the_thrust_at_the_advance_speed():
    """`speed` mode: the commander's shaft speed n for a thrust T solves T = kT n|n| - kTa |n|
    u_a (sim/hydrodynamics.py's propeller), u_a = the thruster's axis . (u, v, w) through the
    water, on the side of T's sign; with no velocity given, the static n = sign(T) sqrt(|T| / kT)."""
    from auvdock.sim.actuators import ActuatorCommander

    world = World(thrust_mode="speed")
    P, cmd = world.params, ActuatorCommander(world, 0.02)
    axes = P.geometry.thruster_axis
    nu = (0.5, 0.04, -0.03)
    assert P.thrusters[0].kTa > 0.0  # the propeller loses thrust with its advance
    for T in (8.0, 0.3, -0.3, -8.0):
        thrust = [T, 0.5 * T, -0.5 * T, 0.25 * T, T]
        cmd.start_from(thrust, nu)
        for i, th in enumerate(P.thrusters):
            n, u_a = float(world.data.ctrl[i]), float(np.dot(axes[i], nu[:3]))
            assert th.kT * n * abs(n) - th.kTa * abs(n) * u_a == pytest.approx(thrust[i], abs=1e-9)
            assert math.copysign(1.0, n) == math.copysign(1.0, thrust[i])
        cmd.start_from(thrust)  # no velocity: the static map
        assert world.data.ctrl[0] == pytest.approx(math.copysign(math.sqrt(abs(T) / P.thrusters[0].kT), T), abs=1e-12)


def test_forceless_transmissions_fly_the_sites_flight_bit_for_bit():
    """The world's actuators act on the free joint with zero gear (sim/world.py): their
    forces are zero as at their sites, and the flight is the one the MJCF's site
    transmissions fly, bit for bit."""
    import copy

    from auvdock.sim.world import _vehicle_spec

    world = World(current=(0.2, 0.1))
    assert set(world.model.actuator_trntype.tolist()) == {int(mujoco.mjtTrn.mjTRN_JOINT)} and not world.model.actuator_gear.any()
    sites = copy.copy(world.model)
    mjcf = _vehicle_spec(world.params, "force", None).compile()
    assert set(mjcf.actuator_trntype.tolist()) == {int(mujoco.mjtTrn.mjTRN_SITE)}
    sites.actuator_trntype[:], sites.actuator_trnid[:], sites.actuator_gear[:] = mjcf.actuator_trntype, mjcf.actuator_trnid, mjcf.actuator_gear
    other = mujoco.MjData(sites)
    world.set_state((0, 0, 5), euler=(0.1, 0.05, 0.3), nu=(0.8, 0.1, 0, 0, 0, 0.02))
    mujoco.mj_copyData(other, sites, world.data)
    world.data.ctrl[:] = other.ctrl[:] = HISTORIES["fin step"]
    with world.physics(), world.hydro.installed(other):
        for _ in range(300):
            world.step()
            mujoco.mj_step(sites, other)
            assert not other.qfrc_actuator.any() and not world.data.qfrc_actuator.any()
    for name in ("qpos", "qvel", "qacc", "act", "qfrc_passive"):
        assert getattr(world.data, name).tobytes() == getattr(other, name).tobytes(), name


def test_an_actuator_with_a_force_keeps_every_site_transmission():
    from auvdock.sim.world import _vehicle_spec, forceless_transmissions

    model = _vehicle_spec(load_vehicle(), "force", None).compile()
    model.actuator_gainprm[2, 0] = 1.0  # lat_aft pushes through MuJoCo
    assert not forceless_transmissions(model)
    assert set(model.actuator_trntype.tolist()) == {int(mujoco.mjtTrn.mjTRN_SITE)} and model.actuator_gear.any(axis=1).all()


class _Counted:
    """A contact gate's `clear` counting the calls it said yes to; `on` False: always no."""

    def __init__(self, clear, on: bool):
        self.clear, self.on, self.off = clear, on, 0

    def __call__(self, n: int) -> bool:
        yes = self.on and self.clear(n)
        self.off += yes
        return yes


def _gated_and_ungated(scene: str, steps: int, n: int):
    """The same flight twice, with World.step's contact gate and with detection always on:
    (states of the first, of the second, steps gated off, steps with a contact)."""
    from auvdock.scenarios import load_scenario

    dock = load_scenario("offline").dock
    kw = {"seabed": {"seabed_depth": 6.0}, "zone": {"obstacles": [((3.0, 0.0, 5.0), 0.8)]}, "dock": {"dock": dock}}[scene]
    h = dock.heading  # the dock's cone met 0.4 m off its axis, 3 m after the start
    mouth = np.array(dock.position) - 3.0 * np.array([math.cos(h), math.sin(h), 0.0]) + 0.4 * np.array([-math.sin(h), math.cos(h), 0.0])
    out = []
    for gated in (True, False):
        world = World(**kw)
        start = {"seabed": ((0.0, 0.0, 4.8), (0.0, -0.4, 0.0)), "zone": ((0.0, 0.0, 5.0), (0.0, 0.0, 0.0))}
        p, euler = start.get(scene, (mouth - world.nose_x * np.array([math.cos(h), math.sin(h), 0.0]), (0.0, 0.0, h)))
        world.set_state(p, euler, (1.0, 0.0, 0.3 if scene == "seabed" else 0.0, 0.0, 0.0, 0.0))
        world.data.ctrl[:] = [20.0, 0, 0, 8.0 if scene == "seabed" else 0.0, 8.0 if scene == "seabed" else 0.0, 0, 0, 0, 0]
        counted = world._gate.clear = _Counted(world._gate.clear, gated)  # type: ignore[method-assign]
        states, touching = [], 0
        with world.physics():
            for _ in range(steps // n):
                world.step(n)
                touching += world.data.ncon > 0
                states.append(b"".join(getattr(world.data, k).tobytes() for k in ("qpos", "qvel", "qacc", "act", "qfrc_constraint")))
        out.append((states, counted.off, touching))
    return out[0][0], out[1][0], out[0][1], out[0][2]


@pytest.mark.parametrize("n", [1, 2])
@pytest.mark.parametrize("scene", ["seabed", "zone", "dock"])
def test_the_contact_gate_leaves_every_step_as_detection_takes_it(scene, n):
    """Flown into the seabed, a no-fly zone's sphere and the dock's cone: the gate turns
    detection off while far (most steps) and on before the first contact, and every state
    equals the one with detection always on, bit for bit."""
    gated, ungated, off, touching = _gated_and_ungated(scene, 600, n)
    assert touching > 0 and 0.1 * 600 / n < off < 600 / n - touching
    assert gated == ungated


def test_the_contact_switch_is_put_back():
    """Off between steps inside the physics context, as before once it ends or after steps
    outside it; a user's own switch is kept."""
    from auvdock.sim.world import NO_CONTACT

    world = World()  # nothing to touch: the gate is always clear
    world.set_state((0, 0, 5), nu=(1.0, 0, 0, 0, 0, 0))
    opt = world.model.opt
    with world.physics():
        world.step(2)
        assert opt.disableflags == NO_CONTACT
    assert opt.disableflags == 0
    world.step(2)
    assert opt.disableflags == 0
    opt.disableflags = int(mujoco.mjtDisableBit.mjDSBL_GRAVITY)
    with world.physics():
        world.step(2)
    assert opt.disableflags == int(mujoco.mjtDisableBit.mjDSBL_GRAVITY)
