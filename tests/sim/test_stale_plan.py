"""A plan in force is judged against the DS as now known (guidance/scoring.py), re-plans
are anytime and counted in evaluations (sim/plan_manager.py), the reference's end follows
the latest estimate (sim/active_plan.py), zones are never relaxed, and the zones' margin
grows with what the navigation does not know. The plan-manager tests need no MuJoCo."""

import math
import threading
import time
from dataclasses import replace

import numpy as np
import pytest

from auvdock.control.smc import Estimate
from auvdock.guidance.idvd import IDVD
from auvdock.guidance.problem import Obstacle
from auvdock.guidance.scoring import BOUND_WEIGHT, score
from auvdock.scenarios import load_scenario
from auvdock.sim.active_plan import ActivePlan, HoldPlan
from auvdock.sim.dock import TOLERANCE
from auvdock.sim.plan_manager import AIM_TOLERANCE_M, GUARD_EVERY, HOLD_RETRY_S, MAX_TRACKING_GROWTH_M, NAV_SIGMAS, PlanManager, ReplanPolicy

DT_C = 0.02


def manager(scenario, planner, seed: int = 3, nav_sigma: float = 0.0) -> PlanManager:
    return PlanManager(scenario, planner, round(scenario.problem.T / DT_C), DT_C, seed, 6.0, 1.0, nav_sigma)


def on_plan(plan, k: int) -> Estimate:
    x, y, z, psi, u, w, r = plan.ref.states[k - plan.k0]
    return Estimate((x, y, z), (0.0, 0.0, psi), (u, 0.0, w, 0.0, 0.0, r), (0.0, 0.0, w))


class Counting:
    """IDVD that records the evaluation budget of every call and, optionally, inflates its
    controls by `excess` on re-plans (a plan `excess` over its thrust bound)."""

    def __init__(self, nodes=30, excess=0.0, T=None):
        self.inner, self.name, self.nodes = IDVD(nodes), "idvd", nodes
        self.excess, self.T, self.calls = excess, T, []

    def solve(self, problem, warm=None, max_evaluations=None):
        self.calls.append(max_evaluations)
        traj = self.inner.solve(problem, warm, max_evaluations=max_evaluations)
        if self.excess and problem.T != self.T:
            peak = float(np.max(np.abs(traj.controls[:, 0])))
            traj = replace(traj, controls=traj.controls * np.array([(1 + self.excess) * problem.limits.Tu_max / peak, 1.0, 1.0]))
        return traj


def tick_until_the_replan_ends(pm: PlanManager, k: int, est: Estimate, ticks: int = 60) -> None:
    """Tick from step k with the vehicle at `est` until the re-plan in progress has ended."""
    for i in range(ticks):
        pm.on_tick(k + i, est, est)
        if pm.job is None:
            break


def test_the_score_is_eq_67s_miss_plus_the_weighted_bound_excess():
    ds = np.array([180.0, 70.0, 11.0])
    assert score(ds + np.array([0.6, 0.0, 0.0]), 0.0, ds, 0.0, 0.0, TOLERANCE) == pytest.approx(1.0)  # a miss at Eq. 67's tolerance is one unit
    assert score(ds, math.radians(9.0), ds, 0.0, 0.0, TOLERANCE) == pytest.approx(1.0)
    assert score(ds, 0.0, ds, 0.0, 0.02, TOLERANCE) == pytest.approx(BOUND_WEIGHT * 0.02)
    # the issue's rule: 2% over a bound on target beats metres off; 5 cm off is kept against 2% over
    assert score(ds, 0.0, ds, 0.0, 0.02, TOLERANCE) < score(ds + np.array([2.0, 0.0, 0.0]), 0.0, ds, 0.0, 0.0, TOLERANCE)
    assert score(ds + np.array([0.05, 0.0, 0.0]), 0.0, ds, 0.0, 0.0, TOLERANCE) < score(ds, 0.0, ds, 0.0, 0.02, TOLERANCE)


def test_a_stale_plan_loses_to_a_new_plan_slightly_over_a_bound():
    """The fix at t = 10 s moved the DS estimate 3 m: the plan in force (feasible, for the
    old estimate) now misses by 3 m (score 5); a re-plan reaching the new estimate 2%
    over the T_u bound (score 0.1) replaces it. On the landed main the old rule (feasible
    beats infeasible, on bounds alone) kept the stale plan."""
    scenario = load_scenario("online")
    planner = Counting(excess=0.02, T=scenario.problem.T)
    # seed 0: seed 3's first estimate (the chart fused with its first fix) puts the moved
    # DS where IDVD's budget ends 0.0015 of a penalty inside a zone margin
    pm = manager(scenario, planner, seed=0)
    before = pm.current
    k = round(scenario.usbl.period / pm.dt_c) // 2  # between the start's fix and the next
    moved = pm.ds + np.array([3.0, 0.0, 0.0])
    pm.set_ds_estimate(moved, k)
    est = on_plan(before, k)
    tick_until_the_replan_ends(pm, k, est)
    record = pm.records[-1]
    assert record.flown and pm.current.traj is not before.traj
    assert record.violation["controls"] == pytest.approx(0.02, abs=1e-9)
    assert record.score == pytest.approx(5 * 0.02, abs=1e-6)
    assert np.allclose(pm.current.aim, moved, atol=1e-6)


def test_a_plan_on_target_is_kept_against_a_new_plan_over_its_bound():
    """No new information (the DS estimate unchanged): a re-plan 2% over a bound does not
    replace the plan in force that reaches the estimate."""
    scenario = load_scenario("online")
    pm = manager(scenario, Counting(excess=0.02, T=scenario.problem.T))
    before = pm.current
    k = round(scenario.usbl.period / pm.dt_c) // 2  # between the start's fix and the next
    pm.request_replan("test")
    est = on_plan(before, k)
    tick_until_the_replan_ends(pm, k, est)
    record = pm.records[-1]
    assert record.cause == "test" and not record.flown and pm.current is before
    assert "previous plan kept" in record.status and record.kept_score < record.score


def test_a_replan_works_in_slices_resumed_from_its_own_iterate():
    """A slice of 4 evaluations a tick: the re-plan takes several ticks, no call is given
    more than the slice or the total left, and it ends within its total."""
    scenario = load_scenario("online")
    scenario = replace(scenario, replan=ReplanPolicy(slice_evaluations=4, max_evaluations=60))
    planner = Counting()
    pm = manager(scenario, planner)
    k = round(scenario.usbl.period / pm.dt_c) // 2  # between the start's fix and the next
    planner.calls.clear()
    pm.set_ds_estimate(pm.ds + np.array([4.0, -3.0, 0.5]), k)
    est = on_plan(pm.current, k)
    ticks = 0
    while ticks == 0 or pm.job is not None:
        pm.on_tick(k + ticks, est, est)
        ticks += 1
    record = pm.records[-1]
    assert record.ticks == ticks > 1 and record.evaluations <= 60
    assert all(c is not None and c <= 4 for c in planner.calls)
    assert record.cause == "fix"


def test_the_terminal_correction_moves_the_reference_end_to_the_estimate():
    """In the final seconds (no re-plan) a new estimate moves the end of the reference to
    it by the smoothstep blend: no jump now, the full shift at T, the DS heading kept."""
    scenario = load_scenario("online")
    pm = manager(scenario, IDVD(30))
    plan = pm.current
    k = pm.last_replan + 10
    target = pm.ds + np.array([1.0, -0.5, 0.2])
    pm.set_ds_estimate(target, k)
    pm.tracker = None  # no USBL fix at this tick (the ticks before it were skipped, the sensor would catch up)
    pm.on_tick(k, on_plan(plan, k), on_plan(plan, k))
    new = pm.current
    assert pm.job is None and pm.records[-1] is pm.records[0]  # no re-plan in the final window
    assert np.allclose(new.end, target, atol=1e-9) and pm.aim_error < 1e-9
    j = k - plan.k0
    assert new.positions[: j + 1] == pytest.approx(plan.positions[: j + 1], abs=1e-12)  # no jump at the correction
    step = np.linalg.norm(np.diff(np.array(new._position[j - 1 : j + 2]), axis=0), axis=1)
    assert step == pytest.approx(np.linalg.norm(np.diff(np.array(plan._position[j - 1 : j + 2]), axis=0), axis=1), abs=1e-4)  # velocity continuous: b(0) = 0
    assert new.twp.index == plan.twp.index  # the traveling WP carried over, not restarted
    # a second correction starts from the first's reference: continuous again, ends at the new estimate
    again = pm.ds + np.array([-0.5, 0.5, 0.0])
    pm.set_ds_estimate(again, k + 50)
    assert pm.current.positions[: k + 51 - plan.k0] == pytest.approx(new.positions[: k + 51 - plan.k0], abs=1e-12)
    assert np.allclose(pm.current.end, again, atol=1e-9)
    path_end = new.path[-1] - new.end
    assert math.atan2(path_end[1], path_end[0]) == pytest.approx(scenario.problem.xf[3])


def test_a_correction_that_would_cut_into_a_zone_is_cut_short():
    """A zone placed so that the whole correction would take the reference's end through
    it: the correction is cut to a fraction that stays clear, or not made."""
    scenario = load_scenario("online")
    pm = manager(scenario, IDVD(30))
    k = pm.last_replan + 10
    plan = pm.current
    end = plan.end
    target = end + np.array([0.0, 6.0, 0.0])
    zone = Obstacle(tuple(end + np.array([0.0, 4.0, 0.0])), 1.0)
    pm.problem = replace(pm.problem, obstacles=(*pm.problem.obstacles, zone))
    pm.set_ds_estimate(target, k)
    assert pm.corrections[-1][1] < 1.0
    assert pm.current.clearance(pm.problem.obstacles, pm.margin(), k) >= min(plan.clearance(pm.problem.obstacles, pm.margin(), k), -0.1)


def test_no_plan_that_enters_a_zone_is_ever_flown_at_t0_the_vehicle_holds():
    """A zone across the whole route that no plan can clear: the ladder's least-violation
    rung is not admissible, so the first plan is a hold at the start, and the result says so."""
    offline = load_scenario("offline")
    p = offline.problem
    mid = 0.5 * (np.array(p.x0[:3]) + np.array(p.xf[:3]))
    wall = replace(offline, problem=replace(p, obstacles=(Obstacle(tuple(mid), 40.0),)))
    pm = manager(wall, IDVD(30))
    assert isinstance(pm.current, HoldPlan) and pm.fallback and "holding" in pm.fallback
    assert not pm.records[0].flown and not pm.records[0].admissible
    sp, hold = pm.current.setpoint(0, Estimate(tuple(p.x0[:3]), (0.0, 0.0, p.x0[3]), (0.3, 0, 0, 0, 0, 0), (0, 0, 0)))
    assert sp.u_ref == pytest.approx(math.hypot(*p.current)) and hold == tuple(p.x0[:3]) and sp.s_error == pytest.approx(0.0)  # stemming the current


def test_the_margin_grows_with_navigation_noise_and_tracking():
    scenario = load_scenario("online")
    base = scenario.problem.vehicle_radius
    pm = manager(scenario, IDVD(30), nav_sigma=0.2)
    assert pm.margin() == pytest.approx(base + NAV_SIGMAS * 0.2)
    assert pm.records[0].margin_m == pytest.approx(pm.margin())  # the first plan is posed with it
    pm.tracking_peak = pm.allowance + 0.3
    assert pm.margin() == pytest.approx(base + NAV_SIGMAS * 0.2 + 0.3)
    pm.tracking_peak = pm.allowance + 5.0
    assert pm.margin() == pytest.approx(base + NAV_SIGMAS * 0.2 + MAX_TRACKING_GROWTH_M)  # capped


def _offset_towards_zone(plan, zone, k: int, inside: float) -> Estimate:
    """The vehicle at the plan's step k, offset towards `zone` so that, offset the same where
    the plan passes the zone, it would come `inside` metres within the zone's surface."""
    d = np.linalg.norm(plan.positions - np.asarray(zone.center), axis=1)
    j = int(np.argmin(d))
    towards = (np.asarray(zone.center) - plan.positions[j]) / d[j]
    est = on_plan(plan, k)
    position = tuple(np.asarray(est.position) + towards * (d[j] - zone.radius + inside))
    return replace(est, position=position)


def test_the_tracking_guard_stops_a_vehicle_that_its_offset_takes_into_a_zone():
    """A vehicle a metre or more off its plan (the hydro-20 stress variant): the plan passes a
    zone with its planned margin, the vehicle offset the same way would not. A predicted
    contact less than GUARD_STOP_S ahead makes the plan stale, asks for a re-plan (cause
    "guard") and holds, heading into the current; the same offset away from the zone does
    nothing."""
    scenario = load_scenario("online")
    for inside, holds in ((0.2, True), (-2.0, False)):
        pm = manager(scenario, IDVD(30))
        plan = pm.current
        zone = min(pm.problem.obstacles, key=lambda z: plan.clearance([z], 0.0, 0))  # the one the plan passes closest
        d = np.linalg.norm(plan.positions - np.asarray(zone.center), axis=1)
        k = (int(np.argmin(d)) - int(5.0 / DT_C)) // GUARD_EVERY * GUARD_EVERY  # 5 s before the zone
        for i in range(k):  # the traveling WP brought along the plan
            plan.setpoint(i, on_plan(plan, i))
        est = _offset_towards_zone(plan, zone, k, inside)
        plan.setpoint(k, est)
        assert 0.5 < plan.offset < 2.5  # a metre or so off the path, as hydro-20's vehicle
        pm.on_tick(k, est, est)
        assert isinstance(pm.current, HoldPlan) is holds
        assert ("guard" in pm.pending) is holds
        if holds:
            c = pm.problem.current
            assert pm.current.heading == pytest.approx(math.atan2(-c[1], -c[0]))
            assert pm.fallback and "held" in pm.fallback and pm.holds == [pytest.approx(k * DT_C)]


def test_a_plan_that_does_not_aim_at_the_estimate_is_replanned_every_retry_period():
    """A plan in force ending more than AIM_TOLERANCE_M from the DS estimate (a short first
    aim, and no fix after it to move it: the zones hiding the DS from the USBL) asks for a
    re-plan (cause "aim") every HOLD_RETRY_S; one within it asks for nothing."""
    scenario = load_scenario("online")
    k = round(HOLD_RETRY_S / DT_C)  # the first retry, between the start's fix and the next
    assert k % GUARD_EVERY == 0 and k * DT_C < scenario.usbl.period
    for moved, asks in ((3.0, True), (0.5, False)):
        pm = manager(scenario, IDVD(30))
        pm.ds = pm.current.end + np.array([moved, 0.0, 0.0])  # the estimate moved, the plan not corrected
        est = on_plan(pm.current, k - 1)
        pm.on_tick(k - GUARD_EVERY, est, est)
        assert not pm.pending  # not before the retry period
        pm.on_tick(k, est, est)
        assert pm.aim_error == pytest.approx(moved) and (moved > AIM_TOLERANCE_M) is asks
        assert ("aim" in pm.pending) is asks


def test_hold_plan_setpoint_corrects_both_offsets():
    hold = HoldPlan((10.0, 0.0, 5.0), 0.0, 0, 1.0)
    sp, _ = hold.setpoint(0, Estimate((9.0, 0.5, 5.0), (0.0, 0.0, 0.0), (0, 0, 0, 0, 0, 0), (0, 0, 0)))
    assert sp.s_error == pytest.approx(1.0) and sp.cross == pytest.approx(0.5) and sp.u_ref == 0.0


def test_a_hold_in_a_current_asks_the_surge_that_stems_it():
    """Facing into a 0.3 m/s current the hold's surge reference is the current's speed (the
    vehicle still over the ground); a current seen now replaces the one known at the start;
    a current from astern asks for no surge (the feedback holds the point)."""
    hold = HoldPlan.facing_current((10.0, 0.0, 5.0), (0.0, -0.3), 0.0, 0, 1.0)
    assert hold.heading == pytest.approx(math.pi / 2)
    est = Estimate((10.0, 0.0, 5.0), (0.0, 0.0, math.pi / 2), (0, 0, 0, 0, 0, 0), (0, 0, 0))
    assert hold.setpoint(0, est)[0].u_ref == pytest.approx(0.3)
    assert hold.setpoint(0, est, seen=(0.1, -0.2))[0].u_ref == pytest.approx(0.2)
    assert hold.setpoint(0, est, seen=(0.0, 0.3))[0].u_ref == 0.0


def _stress(name: str, seed: int):
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
    import stress

    return stress.variant(name, seed)


@pytest.mark.slow
@pytest.mark.parametrize(("variant", "seed"), [("usbl-2x", 50012), ("cross-current", 50002)])
def test_the_issues_examples_dock_on_the_latest_estimate(variant, seed):
    """The first two examples of the stale-plan issue: USBL noise doubled, seed 50012 (the
    landed main arrived 14.8 m off, flying a plan made at t = 60 s); the cross current,
    seed 50002 (1.81 m). Both must dock, with the reference in force at T ending at the
    last DS estimate."""
    from auvdock.sim.simulation import run

    scenario, config = _stress(variant, seed)
    result, _ = run(scenario, config)
    assert result.docked, (result.drho_m, result.plan_status)
    assert result.aim_error_m < 1.0 and result.drho_m < TOLERANCE.position_m
    assert result.min_clearance_m > 0.0 and not result.host_dependent


@pytest.mark.slow
@pytest.mark.parametrize(("variant", "seed"), [("hydro-20", 50000), ("hydro-20", 50043), ("narrow-gap", 50064)])
def test_the_stress_suites_failures_dock_clear_of_the_zones(variant, seed):
    """Runs of the stress suite that failed: hydro-20 seed 50000 ended in contact (the
    saturated vehicle 1.3 m above a plan that passed under zone 1 flew into it; the tracking
    guard's re-plans then kept it clear); 50043, where the guard fired once the DS filter
    started from the chart; narrow-gap seed 50064 missed by 20.8 m (a first fix 30 m short,
    and no re-plan through the 4 m gap ever clear of the zones while they were solved in
    slices that each restarted the solver). Each must dock, clear. (The guard's own test:
    test_the_tracking_guard_stops_a_vehicle_that_its_offset_takes_into_a_zone.)"""
    from auvdock.sim.simulation import run

    scenario, config = _stress(variant, seed)
    result, _ = run(scenario, config)
    assert result.docked and result.min_clearance_m > 0.0, (result.drho_m, result.min_clearance_m, result.message)
    assert result.aim_error_m < 1.0


class _Busy(threading.Thread):
    """A thread that burns CPU beside the run (the process's CPU time then runs faster than
    its own work)."""

    def __init__(self):
        super().__init__(daemon=True)
        self.stop = threading.Event()

    def run(self):
        x = 0
        while not self.stop.is_set():
            x += sum(range(2000))
            time.sleep(0)


@pytest.mark.slow
def test_a_seeded_run_decides_the_same_on_a_loaded_host():
    """One online seed twice, once with a busy thread beside it: the same plans, the same
    arrival, bit for bit (re-plan work is counted in evaluations, not CPU time)."""
    from auvdock.sim.simulation import RunConfig, run

    scenario = load_scenario("online")
    quiet, _ = run(scenario, RunConfig(seed=50012))
    busy = _Busy()
    busy.start()
    try:
        loaded, _ = run(scenario, RunConfig(seed=50012))
    finally:
        busy.stop.set()
        busy.join()
    assert loaded.final_position == quiet.final_position and loaded.drho_m == quiet.drho_m
    assert [(p["t"], p["evaluations"], p["ticks"], p["flown"]) for p in loaded.plans] == [
        (p["t"], p["evaluations"], p["ticks"], p["flown"]) for p in quiet.plans
    ]
    assert isinstance(quiet.plans, list) and not quiet.host_dependent


def test_a_cpu_deadline_is_an_option_that_says_so():
    scenario = load_scenario("online")
    timed = replace(scenario, replan=ReplanPolicy(cpu_deadline_s=0.05))
    pm = manager(timed, IDVD(30))
    k = round(scenario.usbl.period / pm.dt_c) // 2  # between the start's fix and the next
    pm.set_ds_estimate(pm.ds + np.array([2.0, 0.0, 0.0]), k)
    est = on_plan(pm.current, k)
    pm.on_tick(k, est, est)
    assert pm.job is None or pm.job.run.deadline_s == 0.05
    assert isinstance(pm.current, ActivePlan)
