"""A re-plan is posed from the vehicle as it is, even pushed backwards through the water
(sim/plan_manager.py: `MIN_POSED_SURGE`). No MuJoCo."""

from auvdock.control.smc import Estimate
from auvdock.guidance.idvd import IDVD
from auvdock.scenarios import load_scenario
from auvdock.sim.plan_manager import MIN_POSED_SURGE, PlanManager

DT_C = 0.02


def test_a_replan_from_a_vehicle_going_backwards_is_posed_and_solved():
    """At 10 s on the offline plan, the vehicle 0.1 m/s backwards through the water (as a
    crawl in a current left trial seed 2110 of the hazards campaign): the hazard re-plan is
    posed from the floor speed and solved, not refused (Eq. 69's start needs u > 0)."""
    scenario = load_scenario("offline")
    pm = PlanManager(scenario, IDVD(30), round(scenario.problem.T / DT_C), DT_C, 3, 6.0, 1.0, 0.0)
    k = 500
    x, y, z, psi, _, w, r = pm.current.ref.states[k - pm.current.k0]
    est = Estimate((x, y, z), (0.0, 0.0, psi), (-0.1, 0.0, w, 0.0, 0.0, r), (0.0, 0.0, w))
    pm.request_replan("hazard")
    pm.on_tick(k, est, est)
    record = pm.records[-1]
    assert record.cause == "hazard" and record.posed, record.status
    for i in range(1, 60):
        if pm.job is None:
            break
        assert pm.job.run.problem.x0[4] == MIN_POSED_SURGE
        pm.on_tick(k + i, est, est)
    assert record.evaluations > 0 and "not posed" not in record.status
