"""Uncharted hazards in flight (slow: whole runs): the built-in `hazards` scenario (a net
across the straight route, a wreck beside the final approach) is flown clear of both and
docks; each hazard re-plan says so; the recording and the run JSON carry the sonar's
fan, returns, zones and re-plans."""

import json

import numpy as np
import pytest
import rerun

from auvdock.recording import write_recording
from auvdock.scenarios import load_scenario
from auvdock.sim.simulation import RunConfig, Simulation

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def hazards_run():
    scenario = load_scenario("hazards")
    sim = Simulation(scenario, RunConfig(seed=3))
    result = sim.run()
    return scenario, sim, result


def test_the_net_and_the_wreck_are_avoided_and_it_docks(hazards_run):
    scenario, sim, result = hazards_run
    assert result.ended == "terminal" and result.docked, result.message  # it reached T (then the terminal phase)
    assert len(result.hazard_clearance_m) == 2 and min(result.hazard_clearance_m) > 0.3  # MuJoCo's hull-to-geom distance
    assert [d["hazard"] for d in result.hazards_detected] == [0, 1]
    assert all(d["range_m"] <= 50.0 for d in result.hazards_detected)
    assert result.replans_by_cause.get("hazard", 0) >= 1
    hazard_plans = [p for p in result.plans if "hazard" in p["cause"].split("+")]
    assert any(p["flown"] for p in hazard_plans)
    # the straight route goes through the net: the plan flown before the first hazard re-plan does
    net = scenario.hazards[0]
    first_path = sim.log().plans[0][1]
    assert np.min(net.distance(first_path)) < 0.0


def test_every_zone_holds_its_returns_and_none_is_the_dock(hazards_run):
    scenario, sim, result = hazards_run
    assert result.zones_made
    dock = np.asarray(scenario.dock.position)
    for z in result.zones_made:
        assert np.linalg.norm(np.asarray(z["center"]) - dock) > z["radius_m"]  # no zone holds the DS
    # each zone lies on a hazard: its centre within its radius of a hazard's surface
    for z in result.zones_made:
        assert min(float(h.distance(z["center"])[0]) for h in scenario.hazards) < z["radius_m"]


def test_the_recording_has_the_fan_returns_zones_and_replans(hazards_run, tmp_path):
    scenario, sim, result = hazards_run
    path = write_recording(tmp_path / "h.rrd", scenario, result, sim.log())
    chunks = list(rerun.chunk.RrdReader(path).store().stream())
    entities = {c.entity_path for c in chunks}
    assert {"/world/sonar/fan", "/world/sonar/returns", "/world/sonar/zones", "/world/hazards/solids", "/events/replans"} <= entities
    returns = [c for c in chunks if c.entity_path == "/world/sonar/returns"]
    times = np.concatenate([np.asarray(c.to_record_batch().column("sim_time").to_pylist(), dtype="timedelta64[ns]") for c in returns])
    assert len(np.unique(times)) == len(sim.lookout.pings)
    j = json.loads(json.dumps(result.to_json()))
    assert {"hazards_detected", "zones_made", "replans_by_cause", "hazard_clearance_m"} <= set(j)


def _hazard_trial(index: int):
    """Trial `index` of `auvdock montecarlo offline --set hazards --seed 0`, flown."""
    from auvdock.campaign import hazard_draw  # noqa: F401  (registers the set)
    from auvdock.campaign.draws import PLAN_NODES, Campaign, draw_trial

    trial = draw_trial(Campaign.create("offline", set="hazards", trials=200, seed=0), "hazards", index, index)
    scenario = load_scenario(trial.tables, trial.scenario_name)
    sim = Simulation(scenario, RunConfig(nodes=PLAN_NODES, seed=trial.seed, noise=scenario.estimator, uncertainty=dict(trial.factors)))
    return sim.run()


def test_a_net_close_ahead_is_passed_by_a_detour():
    """Trial 121 held clear to the end with the direct way alone (a net 15 m across the
    route from the start, 9.5 m tall from 2.3 m deep: IDVD's path cannot swing round it).
    A detour through via points is flown and the vehicle docks without touching any hazard."""
    result = _hazard_trial(121)
    assert result.docked and result.ended == "terminal", result.message
    assert min(result.hazard_clearance_m) > 0.5  # MuJoCo's hull-to-geom distance
    detours = [p for p in result.plans if p["flown"] and "detour" in p["status"]]
    assert detours and all("hazard" in p["cause"].split("+") for p in detours)  # a hazard re-plan (with a hold's retry, "hold+hazard")


@pytest.mark.parametrize("index", [11, 46, 64])
def test_hazard_trials_that_went_wrong_dock_clear(index):
    """Trials that failed on the way to today's guidance: 11 (a wreck beside the final
    approach, held clear to the end with the direct way alone), 46 (a re-plan from 0.17 m/s
    that doubled back in a cusp between two nodes, flown as feasible: a 34 m miss), 64 (the
    tracking guard making every plan from inside a zone's margin stale at once: the
    vehicle crept into a wreck over 144 guard re-plans). Each docks, 0.5 m clear of every
    hazard, without a guard re-plan storm."""
    result = _hazard_trial(index)
    assert result.docked and result.ended == "terminal", result.message
    assert min(result.hazard_clearance_m) > 0.5
    assert result.replans_by_cause.get("guard", 0) <= 5, result.replans_by_cause
