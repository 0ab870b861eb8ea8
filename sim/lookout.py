"""The sonar watch of one run: the forward-looking sonar (sim/sonar.py) pinged at its
rate, its returns turned into keep-out zones (sim/hazard_map.py), and what the guidance
must hear of them (sim/plan_manager.py).

Decisions:
- The planner's zones are the charted no-fly zones and every sonar zone, handed to the
  plan manager at each ping that changes them (`zones_for`), so a re-plan of any cause
  plans around all that has been seen. A sonar zone that holds the start, the DS or the
  DS estimate within the margin (a hazard seen next to the DS) is shrunk for the planner
  until that point lies on its inflated surface (guidance/zones.py), as a zone round the
  vehicle is at a re-plan; the map keeps it whole.
- A zone made or grown asks for a re-plan from the current state (cause "hazard") when
  the plan in force, from now on, comes within the margin of it (`blocks`); a zone
  beside the route that the plan already clears asks for nothing, so the re-plans of a
  hazard seen better ping after ping (5 a second) do not supersede one another for
  nothing.
- Never flying through a zone silently: the plan in force that a zone blocks is made
  inadmissible (`PlanManager.invalidate`: the first plan clear of the zones replaces it)
  and is flown only while the zone is more than `HOLD_AHEAD_S` = 20 s ahead on it (10 m at
  the route's 0.5 m/s: the re-plan has time, stopping takes a few seconds, and a hold
  begun there leaves a detour room to step aside: a 5 m zone's reach, the margin and the
  slack are about 8 m aside, which a via point may take only as far ahead,
  guidance/detour.py's steepness rule); its re-plans are asked for again as each ends
  without a clear plan. Measured (tuning seeds of `montecarlo offline --set hazards`,
  2035, 2166 and 192, held to the end at 10 s): with 20 s all three dock, and trials
  2000-2039 and 160-199 (benchmarks/bench_hazards.py) lost none. How each is posed
  (`_route`): the direct way to the DS first (IDVD warm-started from the plan in force:
  a path lifted over or sunk under a zone), then each detour through via points round
  the blocking zones on a side that is open (guidance/detour.py: IDVD's path cannot swing
  sideways round a net on its own), shortest first, in turn; while a detour is in force,
  its own side comes first (its legs warm-start the new ones). Measured on the 8 trials of
  `montecarlo offline --set hazards --seed 0` (of 200) that held to the end with the
  direct way alone: all 8 docked with the detours, none closer than 2.5 m to a hazard.
  Then the vehicle stops
  and holds where it is (`HoldPlan`, sim/active_plan.py), heading into the current (so it
  keeps a surge speed through the water above the current's, which a re-plan from the
  hold needs, Sec. 2.2), and flies a plan as soon as one clears the zones: a hazard
  re-plan is asked for every `HOLD_RETRY_S` = 5 s, or when a zone changes (zones seen
  better may open a way), never superseding one in progress. Every hold is in the result
  (`hazard_holds`: start and end times); a run that ends holding says so (`fallback`).

Everything is kept for the recording and the result: each ping's returns (world frame,
as the vehicle placed them) and fan, each zone's history, and the sonar's first return
from each hazard (the truth-side report of sim/sonar.py: time and range).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..control.smc import Estimate
from ..guidance.detour import DetourPlanner, detours
from ..guidance.problem import Obstacle, ProblemError
from ..guidance.zones import first_inside, shrink_to_start
from .active_plan import ActivePlan, HoldPlan
from .dock import Dock
from .hazard_map import HazardMap, MapUpdate
from .plan_manager import HOLD_RETRY_S  # s between re-plans asked for while holding
from .sonar import Sonar
from .world import World

HOLD_AHEAD_S = 20.0  # s: a blocked plan is flown (its re-plans retried) until its zone is this near


@dataclass(frozen=True)
class PingLog:
    """One ping as recorded: the sonar's estimated pose and its returns (float32, world)."""

    t: float
    origin: np.ndarray
    rotation: np.ndarray
    points: np.ndarray


class Lookout:
    """Pings every `every` control ticks and keeps the zones."""

    def __init__(self, world: World, scenario, seed: int, dt_c: float):
        model = scenario.sonar
        self.model = model
        self.sonar = Sonar(world, model, seed)
        self.map = HazardMap(model, scenario.seabed_depth)
        self.every = max(1, int(round(1.0 / (model.rate * dt_c))))
        self.heading = scenario.dock.heading
        self.pings: list[PingLog] = []
        self.zone_log: list[tuple[float, int, list[float], float]] = []  # (t, zone, centre, radius) at each change
        self.triggers: list[tuple[float, list[int]]] = []  # (t, zones) of every hazard re-plan asked for
        self.dt_c = dt_c
        self.charted = scenario.problem.obstacles
        self.held: HoldPlan | None = None  # the hold this watch declared, when it did
        self._blocked = None  # the plan in force a zone blocks, while its re-plan is asked for
        self._retry_k = 0
        self._conflict_k = 0  # the step at which the blocked plan enters a zone's margin
        self.holds: list[list] = []  # [start, end (None: held to the end)] of every hold, s
        self._dock_at: Dock | None = None
        self._attempt = 0  # hazard re-plans asked for since a clear plan was last adopted

    def due(self, k: int) -> bool:
        return k % self.every == 0

    def ping(self, t: float, est: Estimate, ds) -> MapUpdate:
        """One ping at time t from the estimate `est`; the DS estimate `ds` tells the dock apart."""
        p = self.sonar.ping(t, est)
        update = self.map.update(t, p.points, p.ranges, self._dock(ds)) if len(p.points) else MapUpdate()
        self.pings.append(PingLog(t, p.origin.astype(np.float32), p.rotation.astype(np.float32), p.points.astype(np.float32)))
        for k in update.made + update.grown:
            z = self.map.zones[k]
            self.zone_log.append((t, k, [float(v) for v in z.center], z.radius))
        return update

    def _dock(self, ds) -> Dock:
        """The dock where the DS estimate `ds` puts it (made again only when the estimate moves)."""
        key = (float(ds[0]), float(ds[1]), float(ds[2]))
        if self._dock_at is None or self._dock_at.position != key:
            self._dock_at = Dock(key, self.heading)
        return self._dock_at

    def watch(self, k: int, est: Estimate, plans) -> None:
        """Before the plan manager's tick: ping when one is due, hand it the zones and ask for
        a hazard re-plan when a changed zone blocks the plan in force (or while holding)."""
        if self._blocked is None and self.held is None and not self.due(k):
            return  # nothing to do between pings
        t = k * self.dt_c
        changed: list[int] = []
        if self.due(k):
            update = self.ping(t, est, plans.ds)
            changed = update.made + update.grown
        if changed:
            plans.problem = replace(plans.problem, obstacles=self.zones_for(plans.problem, plans.ds, plans.margin()))
        holding = isinstance(plans.current, HoldPlan)  # this watch's hold or the plan manager's (its tracking guard, sim/plan_manager.py)
        if holding or self._blocked is not None:  # a re-plan on a change or when the last one ended, never superseding one
            ask = plans.job is None and (bool(changed) or k >= self._retry_k)
        else:
            ask = bool(changed) and self.blocks(changed, plans.current, plans.margin(), k)
        if ask:
            side = plans.current.traj.extras.get("detour") if isinstance(plans.current, ActivePlan) else None
            plans.invalidate("hazard", self._route(self._attempt, side))
            self._attempt += 1
            if not holding and self._blocked is None:
                self.triggers.append((t, changed))
                self._blocked = plans.current
            self._retry_k = k + int(round((HOLD_RETRY_S if holding else 0.0) / self.dt_c))
        if self._blocked is not None and self._blocked is plans.current:
            self._conflict_k = self.conflict(plans.current, plans.margin(), k)

    def after(self, k: int, est: Estimate, plans) -> None:
        """After the plan manager's tick: a blocked plan still in force becomes a hold once
        the zone it enters is less than HOLD_AHEAD_S ahead."""
        if self._blocked is None and self.held is None:
            return
        if self.held is not None and plans.current is not self.held and self.holds[-1][1] is None:
            self.holds[-1][1] = k * self.dt_c  # a plan clear of the zones ended the hold
        if self._blocked is None or plans.current is not self._blocked:  # nothing blocked, or a clear plan was adopted
            self._blocked = None
            if self.held is None or plans.current is not self.held:
                self._attempt = 0  # the next blockage starts with the direct way again
            return
        if k < self._conflict_k - int(round(HOLD_AHEAD_S / self.dt_c)):
            return
        self.held, self._blocked = HoldPlan.facing_current(est.position, plans.problem.current, est.euler[2], k, plans.lookahead), None
        plans.current = self.held
        self.holds.append([k * self.dt_c, None])
        self._retry_k = k

    @staticmethod
    def _route(attempt: int, side: str | None):
        """How the `attempt`-th re-plan of a blockage is posed (module docstring): the direct
        way, then each detour round the blocking zones (guidance/detour.py), shortest first,
        in turn; while a detour is in force (`side`), that side first."""

        def route(problem, planner):
            options = detours(problem)
            kept = [d for d in options if d.side == side]
            routes = [*kept, None, *(d for d in options if d.side != side)]
            pick = routes[attempt % len(routes)]
            if pick is None:
                return None
            detour = DetourPlanner(planner, pick)
            try:
                detour.legs(problem)
            except ProblemError:  # a leg that cannot be posed: the direct way
                return None
            return detour

        return route

    def conflict(self, plan, margin: float, k: int) -> int:
        """The first step from k on at which the plan comes within `margin` of a sonar zone."""
        zones = self.map.obstacles()
        j0 = min(max(k - plan.k0, 0), plan.last)
        p = plan.positions[j0:]
        hit = first_inside(p, zones, margin)
        return k + (len(p) if hit is None else hit)

    def zones_for(self, problem, ds, margin: float) -> tuple[Obstacle, ...]:
        """The charted zones and the sonar's, shrunk off the start and the DS (module docstring)."""
        sonar = self.map.obstacles()
        for point in (problem.x0[:3], problem.xf[:3], ds):
            sonar, _ = shrink_to_start(point, sonar, margin)
        return (*self.charted, *sonar)

    def blocks(self, changed: list[int], plan, margin: float, k: int) -> bool:
        """Whether the plan in force, from step k on, comes within `margin` of a changed zone."""
        if not isinstance(plan, ActivePlan):
            return True
        zones = self.map.obstacles()
        return plan.clearance([zones[i] for i in changed], margin, k) < 0.0

    def report(self, records) -> dict:
        """The run JSON's part: hazards detected, zones made, holds, and for every hazard
        re-plan asked for (`triggers`) the time from the ping whose returns made or grew
        the blocking zone to the first plan put in force at or after it (`latency_s`; None
        if none was)."""
        adopted = sorted(r.adopted_t for r in records if r.flown and math.isfinite(r.adopted_t))
        latencies = []
        for t, _ in self.triggers:
            after = [a for a in adopted if a >= t - 1e-9]
            latencies.append(after[0] - t if after else None)
        return {
            "hazard_replan_latency_s": latencies,
            "hazards_detected": [{"hazard": k, "t_s": t, "range_m": r} for k, (t, r) in sorted(self.sonar.detections.items())],
            "zones_made": [
                {"t_made_s": z.t_made, "t_grown_s": z.t_grown, "center": [float(v) for v in z.center], "radius_m": z.radius, "returns": z.returns}
                for z in self.map.zones
            ],
            "pings": len(self.pings),
            "hazard_holds": [list(h) for h in self.holds],
        }

    @property
    def fallback(self) -> str | None:
        """Why the run ended holding, if it did."""
        if not self.holds or self.holds[-1][1] is not None:
            return None
        return f"t = {self.holds[-1][0]:.1f} s: no plan clear of the hazard zones: held position to the end"
