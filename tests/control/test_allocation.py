"""Allocation from the vehicle's geometry: REMUS's layout reproduces the hand-derived split,
other layouts (permuted, over-actuated) reproduce the wrench, saturation is redistributed,
and the forces the physics applies are the ones the allocation assumed."""

import math
import re

import numpy as np
import pytest

from auvdock.control.allocation import FinAllocator, ThrustAllocator, wrench_columns
from auvdock.sim.vehicle import load_vehicle, vehicle_table
from auvdock.sim.world import World

REMUS = vehicle_table("remus100")


@pytest.fixture(scope="module")
def remus():
    return World().params


def by_hand(params, Tu, Ty, Tw, M, N):
    """The design before the vehicle was data: surge to the propeller; heave and pitch
    (M = -x Fz) to the vertical pair; sway and yaw (N = x Fy) to the lateral pair."""
    x = dict(zip(params.thruster_names, (p[0] for p in params.geometry.thruster_pos), strict=True))
    xf, xa = x["vert_fore"], x["vert_aft"]
    Ff = (M + xa * Tw) / (xa - xf)
    lf, la = x["lat_fore"], x["lat_aft"]
    Lf = (N - la * Ty) / (lf - la)
    return [Tu, Lf, Ty - Lf, Ff, Tw - Ff]


def thrust_allocator(params):
    g = params.geometry
    return ThrustAllocator(g.thruster_pos, g.thruster_axis, [t.max for t in params.thrusters])


def test_remus_allocation_is_the_hand_derived_split(remus):
    alloc = thrust_allocator(remus)
    rng = np.random.default_rng(1)
    for _ in range(200):
        tau = rng.uniform(-1, 1, 5) * [12.0, 6.0, 6.0, 2.0, 2.0]  # X, Y, Z, M, N within the limits
        expected = by_hand(remus, *tau)
        assert max(abs(e) for e in expected) < 15.0
        assert np.allclose(alloc.allocate(tau), expected, rtol=0, atol=1e-9)


def test_remus_fins_are_the_stern_planes_for_pitch_and_all_four_for_roll(remus):
    g = remus.geometry
    k = 0.5 * remus.coef["Yuudr"]
    fins = FinAllocator(g.fin_pos, g.fin_axis, k, remus.fins.max)
    x_fin = np.mean([p[0] for p in g.fin_pos])
    r_fin = np.mean([math.hypot(p[1], p[2]) for p in g.fin_pos])
    Muuds, Kfin = 2.0 * k * x_fin, 4.0 * r_fin * k  # the hand-derived gains per u^2 rad
    u2, half = 0.16, 0.5 * remus.fins.max
    for K, M in ((0.002, -0.003), (-0.001, 0.0015), (0.05, -0.4)):  # the last saturates both
        d_s = max(-half, min(half, M / (Muuds * u2)))
        d_a = max(-half, min(half, K / (Kfin * u2)))
        delta, (K_rest, M_rest) = fins.allocate((K, M), u2)
        assert np.allclose(delta, [d_a, -d_a, d_s + d_a, d_s - d_a], rtol=0, atol=1e-12)  # top, bottom, port, stbd
        assert M_rest == pytest.approx(M - Muuds * u2 * d_s, abs=1e-12)
        assert K_rest == pytest.approx(K - Kfin * u2 * d_a, abs=1e-12)


def test_saturation_is_redistributed_over_the_other_thrusters(remus):
    alloc = thrust_allocator(remus)
    tau = np.array([5.0, 2.0, 3.0, 1.0, 11.0])  # more yaw than the fore lateral thruster can give
    f = np.array(alloc.allocate(tau))
    limits = np.array([t.max for t in remus.thrusters])
    assert np.all(np.abs(f) <= limits + 1e-12)
    clipped = np.clip(by_hand(remus, *tau), -limits, limits)
    # the held thruster at its limit, the free lateral one moved to the least-squares best
    assert np.linalg.norm(alloc.wrench(f) - tau) < np.linalg.norm(alloc.wrench(clipped) - tau)
    assert np.allclose(alloc.wrench(f)[[0, 2, 3]], tau[[0, 2, 3]])  # surge, heave and pitch unaffected


def test_room_is_what_a_row_may_take_before_a_thruster_saturates(remus):
    """The sway room left by a yaw moment, from the hand-derived lateral split (by_hand)
    Lf = (N - x_a Ty) / (x_f - x_a), La = (x_f Ty - N) / (x_f - x_a): Lf = f at Ty = (N - f
    (x_f - x_a)) / x_a and La = f at Ty = (N + f (x_f - x_a)) / x_f. The room ends where the
    first thruster reaches 15 N; a sway already past what the pair holds only forbids more."""
    alloc = thrust_allocator(remus)
    x = dict(zip(remus.thruster_names, (p[0] for p in remus.geometry.thruster_pos), strict=True))
    lf, la = x["lat_fore"], x["lat_aft"]

    def sway_bounds(N: float) -> tuple[float, float]:
        at = sorted([(N - f * (lf - la)) / la for f in (-15.0, 15.0)]), sorted([(N + f * (lf - la)) / lf for f in (-15.0, 15.0)])
        return max(at[0][0], at[1][0]), min(at[0][1], at[1][1])

    low, high = sway_bounds(8.0)
    assert alloc.room([5.0, 2.0, 3.0, 1.0, 8.0], 1) == pytest.approx((low - 2.0, high - 2.0), abs=1e-9)
    for Ty in (low, high):  # at each end one lateral thruster is exactly at its limit
        assert max(abs(v) for v in by_hand(remus, 5.0, Ty, 3.0, 1.0, 8.0)[1:3]) == pytest.approx(15.0, abs=1e-9)
    low, high = sway_bounds(0.0)  # no yaw: the pair holds |Ty| <= 15 (x_f - x_a) / x_a = 28.1 N (the fore one limits)
    assert high == pytest.approx(15.0 * (lf - la) / -la, abs=1e-9)
    assert alloc.room([5.0, 40.0, 3.0, 1.0, 0.0], 1) == pytest.approx((low - 40.0, 0.0), abs=1e-9)  # 40 N: nothing more


def test_hydrodynamics_applies_the_allocated_wrench(remus):
    """At rest, thrust f gives the wrench of the allocation's columns (plus the propeller's torque in roll)."""
    h = World().hydro.model
    alloc = thrust_allocator(remus)
    tau = [6.0, -1.0, 2.0, 0.5, -0.3]
    f = alloc.allocate(tau)
    X, Y, Z, K, M, N = h.wrench(0, 0, 0, 0, 0, 0, [*f, 0.0, 0.0, 0.0, 0.0])
    assert np.allclose([X, Y, Z, M, N], tau, atol=1e-9)
    prop = remus.thrusters[0]
    assert pytest.approx(prop.kQ / prop.kT * f[0]) == K


def vehicle_variant(tmp_path, actuators: list[str], extra_sites: str = "", groups: str | None = None):
    """REMUS with its MJCF's actuators in another order (and optionally other thrusters)."""
    folder = REMUS.parent
    xml = (folder / "auv.xml").read_text()
    block = "\n".join(f'    <general name="{a}" site="{a}"/>' for a in actuators)
    xml = re.sub(r"<actuator>.*</actuator>", f"<actuator>\n{block}\n  </actuator>", xml, flags=re.S)
    xml = xml.replace('      <site name="cb" pos="0 0 0"/>', '      <site name="cb" pos="0 0 0"/>\n' + extra_sites)
    (tmp_path / "auv.xml").write_text(xml)
    table = REMUS.read_text()
    if groups is not None:
        table = re.sub(r"\[thrusters.tunnel\].*", groups, table, flags=re.S)
    (tmp_path / "variant.toml").write_text(table)
    return load_vehicle(tmp_path / "variant.toml")


def test_a_permuted_layout_allocates_the_same_thrusts(tmp_path, remus):
    order = ["vert_aft", "lat_fore", "prop", "vert_fore", "lat_aft", "fin_stbd", "fin_top", "fin_port", "fin_bottom"]
    world = World(params=vehicle_variant(tmp_path, order))
    assert world.params.actuator_names == tuple(order)
    alloc, ref = thrust_allocator(world.params), thrust_allocator(remus)
    tau = [4.0, 1.5, -2.0, 0.7, -1.1]
    by_name = dict(zip(world.params.thruster_names, alloc.allocate(tau), strict=True))
    assert np.allclose([by_name[n] for n in remus.thruster_names], ref.allocate(tau), atol=1e-9)
    fins = dict(zip(world.params.fins.names, world.params.geometry.fin_pos, strict=True))
    assert fins["fin_top"][2] < 0 < fins["fin_bottom"][2]  # each fin keeps its own site


def test_an_over_actuated_layout_reproduces_the_wrench_at_least_effort(tmp_path):
    """Six tunnel thrusters (three lateral, three vertical, one pair off the centreline) and the
    propeller: the wrench is met exactly, with the smallest sum of (f / f_max)^2."""
    sites = "".join(
        f'      <site name="{n}" pos="{p}" euler="{e}"/>\n' for n, p, e in (("lat_mid", "0.0 0.03 0", "-90 0 0"), ("vert_mid", "0.0 -0.03 0", "0 0 0"))
    )
    names = ["prop", "lat_fore", "lat_mid", "lat_aft", "vert_fore", "vert_mid", "vert_aft", "fin_top", "fin_bottom", "fin_port", "fin_stbd"]
    groups = (
        '[thrusters.tunnel]\nactuators = ["lat_fore", "lat_aft", "vert_fore", "vert_aft"]\nmax = 15.0\ntau = 0.15\nrate = 60.0\nkT = 1.5e-4\n\n'
        '[thrusters.small]\nactuators = ["lat_mid", "vert_mid"]\nmax = 5.0\ntau = 0.1\nrate = 60.0\nkT = 1.0e-4\n'
    )
    params = World(params=vehicle_variant(tmp_path, names, sites, groups)).params
    alloc = thrust_allocator(params)
    tau = np.array([3.0, -2.0, 4.0, 0.8, -0.6])
    f = np.array(alloc.allocate(tau))
    assert np.allclose(alloc.wrench(f), tau, atol=1e-9)
    limits = np.array([t.max for t in params.thrusters])
    _, s, vt = np.linalg.svd(alloc.B)
    null = vt[len(s[s > 1e-9]) :]  # directions that leave the wrench unchanged
    assert len(null) == 2
    assert np.allclose(null @ (f / limits**2), 0.0, atol=1e-9)  # stationary weighted norm: the least effort
    small = [params.thruster_names.index(n) for n in ("lat_mid", "vert_mid")]
    assert np.all(np.abs(f[small]) <= 5.0)


def test_wrench_columns_are_force_and_moment_arm():
    B = wrench_columns([(1.0, 0.0, 0.0)], [(0.0, 1.0, 0.0)])
    assert np.allclose(B[:, 0], [0, 1, 0, 0, 0, 1])  # a sideways push ahead of the origin yaws to starboard


def test_fins_without_roll_authority_leave_the_roll_moment_to_the_rest():
    """Two stern planes on the centreline: pitch, but no roll; the roll moment is handed on whole."""
    fins = FinAllocator([(-0.6, 0.0, 0.0), (-0.6, 0.0, 0.0)], [(0.0, 0.0, -1.0)] * 2, 4.8, 0.35)
    delta, (K_rest, M_rest) = fins.allocate((0.01, -0.002), 0.16)
    assert K_rest == 0.01
    assert delta[0] == pytest.approx(delta[1])
    assert M_rest == pytest.approx(-0.002 + 4.8 * 0.6 * 0.16 * (delta[0] + delta[1]))  # the planes' moment: -0.6 m k u^2 delta each
