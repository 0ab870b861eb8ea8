"""The USBL sensor against geometry computed by hand: a fix's delay is the two-way travel
time plus processing, it refers to the geometry at its ping, lines of sight through a
no-fly zone or the dock's own rods are lost (MuJoCo ray casting) and clear ones are not,
loss and outlier rates, the range-bearing error model's spread."""

import math

import numpy as np
import pytest

from auvdock.sim.dock import Dock
from auvdock.sim.usbl import Fix, Usbl, UsblModel, UsblSensor
from auvdock.sim.world import World

DS = np.array([100.0, 0.0, 10.0])
EXACT = dict(error="range_bearing", range_sigma=0.0, bearing_sigma=0.0)


def fly_past(sensor, start, velocity, t_end, dt=0.02):
    """Tick the sensor along a straight line; (arrival tick time, fix) of every fix."""
    got = []
    for k in range(int(round(t_end / dt)) + 1):
        t = k * dt
        for fix in sensor.tick(t, start + velocity * t):
            got.append((t, fix))
    return got


def test_a_fix_arrives_after_the_two_way_travel_time_plus_processing_and_refers_to_its_ping():
    """Pings every 10 s from a vehicle at 1 m/s towards the DS from 150 m: the fix of the ping
    at t = 10 s (140 m out) arrives 2 x 140 / 1500 + 0.5 = 0.6867 s later, at the first
    control tick after (10.70 s), and measures the DS from where the vehicle was at 10 s."""
    model = UsblModel(period=10.0, **EXACT, processing_delay=0.5, sound_speed=1500.0)
    start, v = DS - np.array([150.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0])
    got = fly_past(UsblSensor(model, DS, seed=1), start, v, 35.0)
    assert [round(f.t_ping, 9) for _, f in got] == [10.0, 20.0, 30.0]
    for t_tick, fix in got:
        D = 150.0 - fix.t_ping
        assert fix.t_arrival - fix.t_ping == pytest.approx(2.0 * D / 1500.0 + 0.5, abs=1e-12)
        assert fix.t_arrival <= t_tick < fix.t_arrival + 0.02
        assert fix.relative == pytest.approx([D, 0.0, 0.0], abs=1e-9)  # the geometry at the ping, not at arrival
    no_latency = fly_past(UsblSensor(UsblModel(period=10.0, **EXACT, latency=False), DS, seed=1), start, v, 35.0)
    assert [(round(t, 9), round(f.t_ping, 9)) for t, f in no_latency] == [(10.0, 10.0), (20.0, 20.0), (30.0, 30.0)]


def test_a_lost_ping_is_asked_again_when_its_listen_window_closes():
    """Every ping lost (dropout 1), two retries: the ping at 10 s is asked again when a reply
    from max_range = 1000 m would have come, 2 x 1000 / 1500 + 0.5 = 1.8333 s later (the
    first tick after, 11.84 s), and that one again at 11.84 + 1.8333 (13.68 s); then the
    schedule (20 s). With max_range = 9000 m the window (12.5 s) ends past the next
    scheduled ping: no retry. A fix the guidance refuses is asked again at the next tick."""
    model = UsblModel(period=10.0, **EXACT, dropout=1.0, retries=2)
    start, v = DS - np.array([150.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0])
    sensor = UsblSensor(model, DS, seed=1)
    fly_past(sensor, start, v, 25.0)
    assert [round(f.t_ping, 9) for f in sensor.pings] == [10.0, 11.84, 13.68, 20.0, 21.84, 23.68]
    assert sensor.summary()["retries"] == 4 and sensor.lost["dropout"] == 6
    far = UsblSensor(UsblModel(period=10.0, **EXACT, dropout=1.0, retries=2, max_range=9000.0), DS, seed=1)
    fly_past(far, start, v, 25.0)
    assert [round(f.t_ping, 9) for f in far.pings] == [10.0, 20.0]
    asked = UsblSensor(UsblModel(period=10.0, **EXACT, retries=1), DS, seed=1)
    got = []
    for k in range(int(round(25.0 / 0.02)) + 1):
        t = k * 0.02
        for fix in asked.tick(t, start + v * t):
            got.append(fix)
            asked.request(t)  # refused: ask again now (one retry per scheduled ping)
    assert [round(f.t_ping, 9) for f in asked.pings] == [10.0, 10.72, 20.0, 20.7]  # the tick after each arrival (10.70, 20.68 s)


def test_a_sensor_seeking_a_fix_asks_again_each_listen_window_without_a_cap():
    """Every ping lost, two retries, `seek`: while the guidance is seeking a fix the ping at
    10 s is asked again every 1.8333 s window (ticks 11.84, 13.68, 15.52, 17.36, 19.20; the
    next would be 21.03, past the schedule's 20 s), five retries in place of two. Not
    seeking, or seeking without `seek`, the cap of two holds."""
    start, v = DS - np.array([150.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0])
    seeking = UsblSensor(UsblModel(period=10.0, **EXACT, dropout=1.0, retries=2, seek=True), DS, seed=1)
    seeking.seeking = True
    fly_past(seeking, start, v, 19.99)
    assert [round(f.t_ping, 9) for f in seeking.pings] == [10.0, 11.84, 13.68, 15.52, 17.36, 19.2]
    assert seeking.summary()["retries"] == 5
    for seek, flag in ((True, False), (False, True)):
        capped = UsblSensor(UsblModel(period=10.0, **EXACT, dropout=1.0, retries=2, seek=seek), DS, seed=1)
        capped.seeking = flag
        fly_past(capped, start, v, 19.99)
        assert [round(f.t_ping, 9) for f in capped.pings] == [10.0, 11.84, 13.68]


def test_the_tracker_seeks_a_fix_while_its_estimate_is_too_poor_to_dock_on():
    """The tracker sets the sensor seeking while the DS filter's worst one-sigma exceeds the
    one-sigma the guidance needs (`need_sigma`, the plan manager's Eq. 67 0.6 m): every ping
    lost, the filter stays on the 5 m chart, and the sensor asks every listen window; with
    a chart better than the need (0.4 m) it keeps the cap."""
    from auvdock.sim.ds_tracker import DsTracker

    start, v, dt = DS - np.array([150.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]), 0.02
    counts = {}
    for prior in (5.0, 0.4):
        model = UsblModel(period=10.0, **EXACT, dropout=1.0, retries=2, seek=True, prior_sigma=prior)
        tracker = DsTracker(model, DS, seed=1, steps=1000, dt_c=dt, need_sigma=0.6)
        tracker.first(start, start, 0.0)
        for k in range(1, 1000):
            tracker.tick(k, start + v * k * dt, start + v * k * dt, 0.0)
        counts[prior] = tracker.sensor.summary()["retries"]
        assert tracker.sensor.seeking == (prior > 0.6)
    assert counts == {5.0: 5, 0.4: 2}


def test_a_tentative_fix_asks_for_a_confirming_ping_at_the_next_tick():
    """Dead reckoning has grown the filter's covariance to 0.5 m^2 per horizontal axis by the
    ping at 10 s; the exact sensor then claims 0.03 m. A fix 1.5 m off (d2 = 4.5 against
    P + R: taken) is beyond the gate by its own covariance: the tracker asks again at the
    next tick (10.02 s, a retry) to confirm it. The same ping on the truth is not tentative,
    and the next ping is the schedule's (20 s)."""
    from auvdock.sim.ds_tracker import DsTracker

    start, dt = DS - np.array([60.0, 0.0, 0.0]), 0.02
    rel = DS - start
    times = {}
    for off in (1.5, 0.0):
        scripted = iter([rel, rel + np.array([0.0, off, 0.0])])

        def ping(self, t, transducer, scripted=scripted):
            measured = next(scripted, rel)
            self.pings.append(Fix(t, t, 60.0, measured, rel))
            return self.pings[-1]

        model = UsblModel(period=10.0, **EXACT, latency=False, retries=1)
        tracker = DsTracker(model, DS, seed=1, steps=1100, dt_c=dt, nav_noise_var=0.03**2)
        original = UsblSensor.ping
        UsblSensor.ping = ping
        try:
            tracker.first(start, start, 0.0)
            for k in range(1, 1001):
                tracker.tick(k, start, start, 0.5 if k * dt >= 5.0 else 0.0)  # the navigation's variance grows to 0.5 m^2
        finally:
            UsblSensor.ping = original
        times[off] = [round(f.t_ping, 9) for f in tracker.sensor.pings]
        assert tracker.log[2]["tentative"] == (off > 0)
    assert times == {1.5: [0.0, 10.0, 10.02, 20.0], 0.0: [0.0, 10.0, 20.0]}


def test_jittered_pings_stay_within_their_window_and_keep_the_schedule():
    model = UsblModel(period=10.0, jitter=2.0, **EXACT)
    sensor = UsblSensor(model, DS, seed=4)
    fly_past(sensor, DS - np.array([150.0, 0, 0]), np.array([1.0, 0, 0]), 119.0)
    times = np.array([f.t_ping for f in sensor.pings])
    n = np.arange(1, len(times) + 1)
    assert len(times) == 11 and np.all(np.abs(times - 10.0 * n) <= 2.0 + 0.02)
    assert np.std(times - 10.0 * n) > 0.5  # jittered, not on the grid


def test_the_paper_sensor_gives_eq_68_draws_at_every_ping():
    """No latency, no loss, no outliers: each ping's fix is the Eq. (68) draw of the same
    generator, in order (today's behaviour)."""
    model = UsblModel(period=10.0, latency=False)
    p = DS - np.array([60.0, 10.0, 2.0])
    sensor, reference = UsblSensor(model, DS, seed=9), Usbl(model, DS, np.random.default_rng(9))
    fixes = [f for _, f in fly_past(sensor, p, np.zeros(3), 60.0)]
    assert len(fixes) == 6
    for fix in fixes:
        assert p + fix.relative == pytest.approx(reference.fix(p), abs=1e-12)


def scene(zone_center, zone_radius, dock=None):
    world = World(dock=dock, obstacles=[(zone_center, zone_radius)], seabed_depth=30.0)
    return world


def test_a_line_of_sight_through_a_no_fly_zone_is_lost_and_one_past_it_is_not():
    """A zone of radius 2 m at (50, 0, 10). From (0, y0, 10) the line to the DS at
    (100, 0, 10) passes the zone's centre at distance 50 y0 / sqrt(100^2 + y0^2) (by hand):
    blocked for y0 = 3.9 (1.95 m), clear for 4.2 (2.10 m). The seabed plane at 30 m lies
    below both ends: never in the way."""
    world = scene((50.0, 0.0, 10.0), 2.0)
    model = UsblModel(line_of_sight=True, **EXACT)
    sensor = UsblSensor(model, DS, seed=0, world=world)
    for y0, blocked in ((0.0, True), (3.9, True), (4.2, False), (-4.2, False), (-3.9, True)):
        assert 50 * abs(y0) / math.hypot(100.0, y0) < 2.0 if blocked else 50 * abs(y0) / math.hypot(100.0, y0) > 2.0
        p = np.array([0.0, y0, 10.0])
        world.set_state(p)  # the vehicle's own hull is about the transducer: excluded from the ray
        fix = sensor.ping(0.0, p)
        assert (fix.lost == "zone") == blocked and (fix.relative is None) == blocked
    assert sensor.lost["zone"] == 3 and sensor.lost["seabed"] == 0
    off = UsblSensor(UsblModel(line_of_sight=False, **EXACT), DS, seed=0, world=world)
    assert off.ping(0.0, np.array([0.0, 0.0, 10.0])).lost is None  # the rule off: the oracle
    clear = UsblSensor(UsblModel(line_of_sight=True, zones_opaque=False, **EXACT), DS, seed=0, world=world)
    world.set_state((0.0, 0.0, 10.0))
    assert clear.ping(0.0, np.array([0.0, 0.0, 10.0])).lost is None  # zones of water: only matter blocks


def test_the_docks_own_panels_block_a_line_of_sight_from_behind():
    """From behind the funnel, on the line from the mouth's centre through a panel's throat
    point (DS frame (cone_length, throat_radius, 0), by hand): the panel is in the way.
    Along the axis from in front the mouth is open."""
    dock = Dock(tuple(DS), 0.0)
    f = dock.funnel
    world = World(dock=dock, obstacles=[], seabed_depth=30.0)
    sensor = UsblSensor(UsblModel(line_of_sight=True, **EXACT), DS, seed=0, world=world)
    behind = dock.to_world([[6.0 * f.cone_length, 6.0 * f.throat_radius, 0.0]])[0]
    world.set_state(behind)
    assert sensor.ping(0.0, behind).lost == "dock"
    front = DS - np.array([20.0, 0.0, 0.0])
    world.set_state(front)
    assert sensor.ping(0.0, front).lost is None


def test_range_limit_dropout_and_outlier_rates():
    """Beyond max_range nothing comes back; dropouts and outliers at their probabilities
    (within 4 binomial sigma over 4000 pings); every outlier is off the truth by its
    documented distribution (range errors up to 30 m longer, bearings within 30 deg)."""
    far = UsblSensor(UsblModel(max_range=100.0, **EXACT), DS, seed=0)
    assert far.ping(0.0, DS - np.array([100.5, 0.0, 0.0])).lost == "range"
    assert far.ping(0.0, DS - np.array([99.5, 0.0, 0.0])).lost is None
    sensor = UsblSensor(UsblModel(dropout=0.2, outlier=0.05, **EXACT), DS, seed=2)
    p = DS - np.array([80.0, 0.0, 0.0])
    pings = [sensor.ping(0.0, p) for _ in range(4000)]
    lost = sum(f.lost == "dropout" for f in pings)
    assert abs(lost - 800) < 4 * math.sqrt(4000 * 0.2 * 0.8) and sensor.lost["dropout"] == lost
    kept = [f for f in pings if f.lost is None]
    outliers = [f for f in kept if f.outlier]
    assert abs(len(outliers) - 0.05 * len(kept)) < 4 * math.sqrt(len(kept) * 0.05 * 0.95)
    assert all(f.error == 0.0 for f in kept if not f.outlier)
    for f in outliers:
        r = np.linalg.norm(f.relative)
        angle = math.degrees(math.acos(np.clip(f.relative @ f.true_relative / (r * 80.0), -1, 1)))
        assert (80.0 - 1e-9 <= r <= 110.0 and angle < 1e-6) or (abs(r - 80.0) < 1e-9 and angle <= 30.0)
    assert max(f.error for f in outliers) > 20.0
    assert sensor.summary()["outliers"] == len(outliers)


def test_range_bearing_errors_have_the_stated_spread():
    """0.5% of range along the line of sight, 0.2 deg x range across (one sigma), unbiased."""
    model = UsblModel(error="range_bearing")
    p = DS - np.array([60.0, 80.0, 0.0])  # 100 m out
    usbl = Usbl(model, DS, np.random.default_rng(0))
    rel = np.array([usbl.fix(p) - p for _ in range(6000)])
    u = (DS - p) / 100.0
    along = rel @ u - 100.0
    across = rel - np.outer(rel @ u, u)
    assert np.std(along) == pytest.approx(0.5, rel=0.05) and abs(np.mean(along)) < 0.05
    assert np.sqrt(np.mean(np.sum(across**2, axis=1)) / 2) == pytest.approx(100.0 * math.radians(0.2), rel=0.05)


def test_the_tracker_places_a_late_fix_at_the_navigated_position_of_its_ping():
    """Delay compensation (sim/ds_tracker.py): at 1 m/s the fix of the ping at 10 s arrives
    0.6867 s later; added to the navigated position at the ping it lands on the DS (as the
    navigation believes it, here off by a constant 2 m bias), where the position at arrival
    would put it 0.70 m off (the tick of arrival, 10.70 s)."""
    from auvdock.sim.ds_tracker import DsTracker

    model = UsblModel(period=10.0, **EXACT)
    dt = 0.02
    tracker = DsTracker(model, DS, seed=1, steps=2000, dt_c=dt)
    start, v, bias = DS - np.array([150.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]), np.array([0.0, 2.0, 0.0])
    tracker.first(start, start + bias, 0.0009)
    updates = []
    for k in range(1, 800):
        truth = start + v * k * dt
        for u in tracker.tick(k, truth, truth + bias, 0.0009):
            updates.append((k, u))
    k, first = updates[0]
    assert k == 535 and first.fix == pytest.approx(DS + bias, abs=1e-9)  # 10.70 s: the first tick after 10.6867 s
    arrival_nav = start + v * k * dt + bias
    assert np.linalg.norm(arrival_nav + (DS - (start + 10.0 * v)) - (DS + bias)) == pytest.approx(0.70, abs=1e-9)


def test_a_first_fix_above_the_surface_is_rejected_and_the_first_plan_aims_at_the_next():
    """A multipath outlier that puts the DS 12 m above the surface (a bearing turned by 20
    deg at 130 m: online-harsh with transparent zones, seed 41) must not reach the
    filter: the first plan is posed for the chart fused with the next fix alone, not refused
    as a problem with z < 0 (RunError, before the water-column check in sim/ds_tracker.py)."""
    from auvdock.guidance.ds_filter import DsFilter
    from auvdock.guidance.idvd import IDVD
    from auvdock.scenarios import load_scenario
    from auvdock.sim.plan_manager import PlanManager

    scenario = load_scenario("online")
    true_ds, start = np.asarray(scenario.problem.xf[:3]), np.asarray(scenario.problem.x0[:3])
    rel = true_ds - start
    lying = rel + np.array([0.0, 0.0, -23.0])  # the DS at z = 11 - 23 = -12 m
    good = rel + np.array([0.4, -0.3, 0.05])
    scripted = iter([lying, good])

    def ping(self, t, transducer):
        measured = next(scripted)
        return Fix(t, t, float(np.linalg.norm(rel)), measured, rel, None, measured is lying)

    original = UsblSensor.ping
    UsblSensor.ping = ping
    try:
        pm = PlanManager(scenario, IDVD(30), 6000, 0.02, 0, 6.0, 1.0, nav_sigma=0.1)
    finally:
        UsblSensor.ping = original
    alone = DsFilter()
    alone.start(*pm.tracker.chart)
    alone.update(start + good, lambda ds, P: scenario.usbl.covariance(ds, P, start, pm.tracker.nav_noise_var, fix=start + good))
    assert pm.ds == pytest.approx(alone.x, abs=1e-9)
    assert [r["outcome"] for r in pm.tracker.log] == ["chart", "implausible", "accepted"]
    summary = pm.tracker.summary()
    assert summary["implausible"] == 1 and summary["outliers_rejected"] == 1
    assert pm.records[0].flown and pm.records[0].perceived_ds == pytest.approx(list(alone.x), abs=1e-6)
