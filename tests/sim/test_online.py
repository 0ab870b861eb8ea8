"""Online guidance that holds over USBL realisations (the paper's Sec. 5.3): Eq. (68)'s
fixes, the relaxation ladder, a perceived DS inside a no-fly zone, the hull's size in
clearance, and the re-plan budget in evaluations."""

import itertools
import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from auvdock.control.smc import Estimate
from auvdock.errors import RunError
from auvdock.guidance.idvd import IDVD
from auvdock.guidance.interpolate import resample
from auvdock.guidance.problem import Obstacle
from auvdock.guidance.relaxation import LEAST_VIOLATION, RelaxedPlanner
from auvdock.guidance.zones import CLEAR_TOLERANCE, SAMPLES, project_out
from auvdock.models import models_dir
from auvdock.scenarios import load_scenario
from auvdock.sim.hull import TRACKING_ALLOWANCE, bounding_radius, planner_margin
from auvdock.sim.plan_manager import PlanManager
from auvdock.sim.simulation import RunConfig, run
from auvdock.sim.usbl import Usbl, UsblModel
from auvdock.sim.vehicle import load_vehicle

TRUE_DS = np.array([180.0, 70.0, 11.0])
DT_C = 0.02  # the default 50 Hz control step


def manager(scenario, planner, seed: int = 0) -> PlanManager:
    """The plan manager alone (no MuJoCo): the first plan is made on construction."""
    return PlanManager(scenario, planner, round(scenario.problem.T / DT_C), DT_C, seed, 6.0, 1.0)


def fix_tick(scenario) -> int:
    """The control tick of the first USBL fix after the start (the online scenario's fixes arrive at once)."""
    return round(scenario.usbl.period / DT_C)


def on_plan(plan, k: int) -> Estimate:
    """An estimate exactly on the plan at step k (the vehicle tracking perfectly)."""
    x, y, z, psi, u, w, r = plan.ref.states[k - plan.k0]
    return Estimate(np.array([x, y, z]), np.array([0.0, 0.0, psi]), np.array([u, 0.0, w, 0.0, 0.0, r]), np.array([0.0, 0.0, w]))


def scenario_with(tmp_path, base: str, extra: str):
    path = tmp_path / f"{base}_extra.toml"
    path.write_text((models_dir() / "scenarios" / f"{base}.toml").read_text() + extra)
    return load_scenario(path)


def test_eq_68_one_scalar_delta_scales_all_three_coordinates():
    """Eq. (68): x_f = 180 (1 + delta), y_f = 70 (1 + delta), z_f = 11 (1 + delta), one delta
    ~ N(0, (4.1e-6 D^2)^2); the per-axis option draws one delta per coordinate."""
    at_40m = TRUE_DS - np.array([40.0, 0.0, 0.0])
    scalar = Usbl(UsblModel(), TRUE_DS, np.random.default_rng(1))
    ratios = np.array([scalar.fix(at_40m) / TRUE_DS - 1.0 for _ in range(4000)])
    assert np.allclose(ratios, ratios[:, :1], rtol=1e-9, atol=1e-12)  # the same delta on every axis
    assert np.std(ratios[:, 0]) == pytest.approx(4.1e-6 * 40.0**2, rel=0.05)
    per_axis = Usbl(UsblModel(error="per_axis"), TRUE_DS, np.random.default_rng(1))
    d = np.array([per_axis.fix(at_40m) / TRUE_DS - 1.0 for _ in range(4000)])
    assert np.std(d, axis=0) == pytest.approx([4.1e-6 * 40.0**2] * 3, rel=0.05)
    assert abs(np.corrcoef(d[:, 0], d[:, 1])[0, 1]) < 0.1
    with pytest.raises(ValueError, match="scalar"):
        UsblModel(error="polar")


def test_the_planner_margin_holds_the_whole_vehicle_as_mujoco_sees_it():
    """bounding_radius (from the MJCF's text) against MuJoCo's own distances: a zone just
    past it in any of 26 directions touches none of the vehicle's geoms (hull and fins),
    and the nose tip comes within the millimetre left."""
    import mujoco

    from auvdock.sim.world import World

    params = load_vehicle()
    bound = bounding_radius(params.mjcf)
    signs = [d for d in itertools.product((-1, 0, 1), repeat=3) if any(d)]
    directions = [np.array(d, dtype=float) / np.linalg.norm(d) for d in signs]
    world = World(obstacles=[(tuple(u * (bound + 0.051)), 0.05) for u in directions], params=params)
    world.set_state((0.0, 0.0, 0.0))
    m, d = world.model, world.data
    zones = [i for i in range(m.ngeom) if m.geom(i).name.startswith("nfz_")]
    gaps = [min(mujoco.mj_geomDistance(m, d, g, z, 1.0, None) for g in world.vehicle_geoms) for z in zones]
    assert min(gaps) > 0.0
    assert gaps[signs.index((1, 0, 0))] == pytest.approx(0.001, abs=1e-6)  # the nose tip: the bound is tight
    assert load_scenario("online").problem.vehicle_radius == pytest.approx(bound + np.linalg.norm(params.rg) + TRACKING_ALLOWANCE)


def test_perceived_ds_inside_a_no_fly_zone_at_t0_is_moved_out_and_flown(tmp_path):
    """A zone on Eq. (68)'s ray 3% short of the DS; a seed whose first fix lands in it."""
    center = 0.97 * TRUE_DS
    scenario = scenario_with(tmp_path, "online", f"\n[[obstacles]]\nx = {center[0]}\ny = {center[1]}\nz = {center[2]}\nradius = 1.0\n")
    margin = scenario.problem.vehicle_radius
    x0 = np.array(scenario.problem.x0[:3])

    def first_fix(seed):
        return Usbl(scenario.usbl, TRUE_DS, np.random.default_rng(seed + 7919)).fix(x0)

    seed = next(s for s in range(200) if np.linalg.norm(first_fix(s) - center) < 1.0 + margin)
    result, _ = run(scenario, RunConfig(seed=seed))
    first = result.plans[0]
    assert np.linalg.norm(np.array(first["fix"]) - center) < 1.0 + margin
    assert np.linalg.norm(np.array(first["perceived_ds"]) - center) >= 1.0 + margin
    assert first["flown"] and result.ended == "terminal"
    assert result.min_clearance_m > 0.0 and result.docked, result


def test_projection_out_of_overlapping_zones():
    zones = (Obstacle((0.0, 0.0, 10.0), 2.0), Obstacle((3.0, 0.0, 10.0), 2.0))
    p = project_out((1.5, 0.2, 10.0), zones, 0.5)
    assert all(np.linalg.norm(p - ob.center) >= ob.radius + 0.5 for ob in zones)
    assert project_out((0.0, 0.0, 0.0), zones, 0.5) == pytest.approx((0.0, 0.0, 0.0))  # outside: unchanged


def test_an_infeasible_first_problem_flies_the_relaxed_plan():
    """Tu_max = 8 N: no plan within the bounds; 10% wider bounds and u_f free give one."""
    offline = load_scenario("offline")
    tight = replace(offline, problem=replace(offline.problem, limits=replace(offline.problem.limits, Tu_max=8.0)))
    pm = manager(tight, IDVD(30))
    first = pm.records[0]
    assert first.flown and first.relaxation == "wider bounds" and first.final_speed == pytest.approx(0.5)
    assert 0.01 < first.violation["controls"] <= 1.1 * 1.01 - 1.0  # over the posed bound, within the relaxed one (1%)
    # nothing feasible at all (T = 50 s for 100 m): the least violating plan is flown, flagged
    hopeless = replace(offline, problem=replace(offline.problem, T=50.0))
    pm = manager(hopeless, IDVD(30))
    assert pm.records[0].flown and pm.records[0].relaxation == LEAST_VIOLATION and not pm.current.traj.success


def test_single_obstacle_on_the_straight_path_is_passed_with_the_hull_clear(tmp_path):
    """A 6 m zone on the offline scenario's straight path: the plan keeps the hull's margin
    and the vehicle (a capsule 1.33 m long) passes it without contact."""
    mid = 0.5 * (np.array([50.0, 50.0, 5.0]) + np.array([150.0, 75.0, 10.0]))
    scenario = scenario_with(tmp_path, "offline", f"\n[[obstacles]]\nx = {mid[0]}\ny = {mid[1]}\nz = {mid[2]}\nradius = 6.0\n")
    result, log = run(scenario, RunConfig(seed=1))
    plan = result.plans[0]
    assert plan["relaxation"] == "none" and plan["violation"]["clearance_m"] >= -CLEAR_TOLERANCE
    assert result.ended == "terminal" and result.min_clearance_m > 0.0 and result.docked, result
    assert np.min(np.linalg.norm(log.position - mid, axis=1)) - 6.0 > bounding_radius(load_vehicle().mjcf)


class Uncounted:
    """IDVD without its evaluation budget: the ladder solves it whole and checks between stages."""

    def __init__(self, nodes: int):
        self.inner, self.name, self.nodes = IDVD(nodes), "idvd", nodes

    def solve(self, problem, warm=None):
        return self.inner.solve(problem, warm)


def test_the_budget_holds_for_a_planner_that_does_not_count():
    """A planner that takes no `max_evaluations`: its solve counts whole (its reported
    evaluations) and the budget is checked between stages."""
    hopeless = replace(load_scenario("offline").problem, T=50.0)
    traj = RelaxedPlanner(Uncounted(30)).solve(hopeless, max_evaluations=1)
    outcome = traj.extras["outcome"]
    assert outcome.budget_hit and len(outcome.stages) == 1 and not traj.success
    assert outcome.evaluations == outcome.stages[0][2] > 1


def test_a_replan_from_inside_a_zones_margin_is_posed_with_that_zone_shrunk():
    """The vehicle has strayed into zone 0's margin: the re-plan keeps it no closer."""
    scenario = load_scenario("online")
    pm = manager(scenario, IDVD(30), seed=3)
    k = fix_tick(scenario)
    est = on_plan(pm.current, k)
    zone = scenario.problem.obstacles[0]
    away = est.position - np.array(zone.center)
    est.position[:] = np.array(zone.center) + away / np.linalg.norm(away) * (zone.radius + 0.5 * scenario.problem.vehicle_radius)
    pm.on_tick(k, est, est)
    record = pm.records[-1]
    assert record.posed and record.zones_shrunk == [0]
    for j in range(1, 1000):  # the re-plan works in slices, one a tick: let it end
        if pm.job is None:
            break
        pm.on_tick(k + j, est, est)
    assert pm.job is None and record.status
    # whatever is in force when it ends (the re-plan flown, or the plan kept) keeps the
    # vehicle no closer to the zone than it strayed (a flown plan inside it would fail here)
    path = resample(pm.current.traj, SAMPLES).states[:, :3]
    assert np.min(np.linalg.norm(path - zone.center, axis=1)) >= zone.radius + 0.5 * scenario.problem.vehicle_radius - CLEAR_TOLERANCE
    assert record.flown or "previous plan kept" in record.status


def test_the_budget_is_handed_to_a_planner_that_counts():
    """IDVD takes `max_evaluations`: a budget far too small for a hopeless problem stops its
    first solve after exactly that many evaluations, and the ladder there."""
    hopeless = replace(load_scenario("offline").problem, T=50.0)
    traj = RelaxedPlanner(IDVD(30)).solve(hopeless, max_evaluations=7)
    outcome = traj.extras["outcome"]
    assert outcome.budget_hit and not traj.success and outcome.evaluations == 7
    assert len(outcome.stages) == 1 and "evaluation budget" in outcome.stages[0][1]


def test_a_non_finite_estimated_state_ends_the_run_with_one_line():
    scenario = load_scenario("online")
    pm = manager(scenario, IDVD(30), seed=3)
    est = on_plan(pm.current, fix_tick(scenario))
    est.position[0] = math.nan
    pm.request_replan("fix")  # a fix cannot be placed from it (sim/ds_tracker.py): any other cause
    with pytest.raises(RunError, match="not finite") as err:
        pm.on_tick(fix_tick(scenario), est, est)
    assert "\n" not in str(err.value)


_OFFLINE = load_scenario("offline").problem
_START, _END = np.array(_OFFLINE.x0[:3]), np.array(_OFFLINE.xf[:3])


@st.composite
def layouts(draw):
    """1-6 zones spread evenly along the straight path (centres at least 12 m apart, so
    none overlaps another), each on a random side and reaching from its edge of the path
    to 2 m past its middle: between and round them a corridor is left; slaloms through
    several of them are hard for the planner, which is the point."""
    along = _END - _START
    normal = np.array([-along[1], along[0], 0.0]) / np.hypot(along[0], along[1])
    n = draw(st.integers(1, 6))
    zones = []
    for f in np.linspace(0.15, 0.85, n) + draw(st.floats(-0.05, 0.05)):
        side, radius = draw(st.sampled_from([-1.0, 1.0])), draw(st.floats(2.0, 6.0))
        offset = draw(st.floats(-2.0, radius))
        zones.append(Obstacle(tuple(_START + f * along + side * offset * normal), radius))
    return tuple(zones)


@settings(max_examples=12, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(layouts())
def test_every_plan_is_clear_by_the_hull_margin_or_reported(zones):
    """Never silently penetrating: a plan the ladder calls feasible keeps the hull margin
    from every zone along its PCHIP path (measured here, apart from the ladder's own
    check); one that does not is flagged as a least-violation plan."""
    problem = replace(_OFFLINE, obstacles=zones, vehicle_radius=planner_margin("remus100"))
    traj = RelaxedPlanner(IDVD(30)).solve(problem, max_evaluations=1000)
    outcome = traj.extras["outcome"]
    path = resample(traj, SAMPLES).states[:, :3]
    clear = min(np.min(np.linalg.norm(path - ob.center, axis=1)) - ob.radius - problem.vehicle_radius for ob in zones)
    assert outcome.violation.clearance_m == pytest.approx(clear)  # what is reported is what it is
    assert outcome.admissible == (clear >= -CLEAR_TOLERANCE)  # zones are never relaxed: inside, never admissible
    if traj.success:
        assert clear >= -CLEAR_TOLERANCE and outcome.rung != LEAST_VIOLATION
    else:
        assert outcome.rung == LEAST_VIOLATION
