"""The guidance side of the SITL loop (paper Fig. 3, Sec. 5.3): the plan in force and how
it changes.

`PlanManager` makes the first plan at t = 0 and then re-plans from the estimated state
and the plan's controls at that instant over the remaining time (Eq. 69) whenever a
re-plan is asked for: in the online scenario on each USBL fix of the DS (every `period`
s), and through `request_replan(cause)` / `revise(cause, **problem_changes)` for any
other cause (a current estimate, a hazard, a fault). Every plan asked for leaves a
`PlanRecord` naming its cause. A revision that voids the plan in force's own score
(`stale`: a plan posed for a current the guidance no longer sees, sim/current_estimator.py)
lets the re-plan replace it as soon as it is admissible.

Decisions:
- One measure for every candidate, the plan in force included (guidance/scoring.py): its
  terminal miss of the DS estimate as it is now (Eq. 67's units) plus its bound excess.
  The plan in force is re-scored at every new DS estimate; a candidate replaces it when
  it is admissible and scores no worse. A plan that enters a zone's margin is never
  flown, at any rung of the ladder (guidance/relaxation.py).
- Anytime re-planning in a host-independent unit. A re-plan is a `LadderRun` advanced
  `ReplanPolicy.slice_evaluations` planner evaluations per control tick, warm-started
  from its own iterate, for at most `max_evaluations` in all; after every slice its best
  plan so far is scored and replaces the plan in force as soon as it is better. A
  re-plan ends when the ladder is finished or its total is spent; a newer request
  supersedes it. Evaluations are a count, so a seeded run decides the same on a fast, a
  slow or a loaded host. Calibration (benchmarks/bench_online.py): one IDVD evaluation
  at N = 50 with six zones costs about 0.4 ms CPU on the 2-core reference host, so the
  default slice of 25 is about 10 ms, half a 20 ms control tick, and the 1000 in all
  about 0.4 s over 40 ticks (0.8 s simulated). `cpu_deadline_s` adds a CPU-time deadline
  per re-plan for hardware-in-the-loop use; the result then says its outcome depends on
  the host (`host_dependent`).
- The terminal correction (sim/active_plan.py): every new DS estimate moves the end of
  the plan in force to it by a blended end segment, at once (the whole way, else half or
  a quarter of it, the first that cuts no deeper into a zone's margin than the plan did); a re-plan, when one follows
  and scores better, replaces it. In the final `min_remaining` seconds no re-plan is
  made, and the correction alone brings the reference to the latest estimate, so no run
  ends with a plan whose aim is far from the last DS estimate (`aim_error_m`).
- The margin about every zone grows with what the vehicle does not know (`margin`):
  the problem's margin (the hull's bounding sphere plus the tracking allowance, sim/hull.py)
  plus `NAV_SIGMAS` = 3 one-sigmas of the navigation's horizontal position error (its
  noise and bias, EstimatorNoise), plus the tracking error measured so far beyond the
  allowance: the peak distance of the estimated position from the path in force,
  forgotten with a time constant of `TRACKING_MEMORY_S` = 30 s, the growth capped at
  `MAX_TRACKING_GROWTH_M` = 0.5 m (so a transient cannot close a corridor: the narrow-gap stress
  variant's 4 m between two zones' surfaces stays open). The true
  clearance is at least the planned one less the navigation error and the tracking error,
  so these terms keep the hull out of the zones whatever the estimator's noise.
- No admissible plan at all (every candidate enters a zone's margin): the plan in force
  stays if there is one. At t = 0 (a first fix far off, the fixed-time problem to it
  infeasible round the zones) the first plan aims short of the estimate, `SHORT_AIMS` =
  90%, 80%, 70% of the way from the start (its score counts the miss; the re-plans on the
  sharper fixes that follow aim at the estimate); only when none of those clears the
  zones does the vehicle hold its start (`HoldPlan`), and the result says so (`fallback`).
- A re-plan is posed from the estimated surge speed, at least `MIN_POSED_SURGE` = 0.05
  m/s (Eq. 69's start needs u > 0): a vehicle pushed backwards through the water (a
  plan that slows to a crawl in a current, the loops lagging behind its turn) had its
  re-plans refused at every tick for 20 s (`montecarlo offline --set hazards` trial seed
  2110: 986 not posed, then held to the end); the loops take up the difference.
- The tracking guard: the plan in force is also judged on where the vehicle will be,
  not only on where its reference goes. Every `GUARD_EVERY` ticks the vehicle is
  predicted to keep its present offset from the path (the vector from its nearest path
  point to its estimated position) along the path's next `GUARD_HORIZON_S` seconds; where
  that predicted CG comes within the hull's bounding sphere plus the navigation's 3 sigma
  of a zone's surface (the planner's margin less its tracking allowance: the measured
  offset replaces it; each zone as the plan was posed, shrunk for a re-plan from inside
  its margin, and one the vehicle is already that near counted from where the vehicle
  is: only a path deeper into it is a conflict, else every plan from there would be made
  stale at once and each re-plan from a little deeper would let the vehicle creep in: a
  hazards trial reached a wreck so, in 144 guard re-plans over 20 s), the plan in force
  is made stale (`invalidate`) and a re-plan from
  the present state is asked for (cause "guard"), once per plan. A conflict less than
  `GUARD_STOP_S` ahead stops the vehicle: it holds where it is (`HoldPlan`, heading into
  the current) until an admissible plan arrives; the result says so (`fallback`). The case
  it exists for: a vehicle that cannot follow its plans (20% more drag and less lift than
  the guidance model, thrust saturated) keeps a metre or more off the path for tens of
  seconds, and a plan that passes a zone with its planned margin takes the hull into it.
  The offset is measured, not modelled, so a transient one makes the guard conservative.
- While the plan in force does not aim at the DS estimate (its end more than
  `AIM_TOLERANCE_M` = 1 m from it): a hold (the guard's stop, or no admissible first
  plan), a short first aim, a terminal correction that could not go the whole way, a
  re-plan from the present state is asked for every `HOLD_RETRY_S` seconds (cause
  "hold" from a hold, else "aim"); without it a short first aim with no fix after it
  (the zones hiding the DS from the USBL) was flown to its end, 37.8 m short. A hold
  heads into the current so the re-plan's start has a surge speed through the water
  (Eq. 69, u > 0).
- A perceived DS inside a no-fly zone is projected out of it (guidance/zones.py), with
  the margin in force; a fix that no projection clears keeps the previous DS estimate,
  and at t = 0 ends the run (RunError).
- A plan in force that a change voided (`invalidate`, `revise(stale=True)`) is replaced
  only by a plan within `FLYABLE_EXCESS` of the bounds (guidance/relaxation.py): the first
  clear plan would otherwise do, however far beyond what the vehicle can follow.
- A re-plan from inside a zone's margin shrinks that zone for the re-plan to the
  vehicle's present clearance (guidance/zones.py; the record lists `zones_shrunk`).
- A re-plan from a non-finite estimated state cannot be posed at all: the run ends
  (RunError, one line). Any other request that cannot be posed (a surge speed through the
  water below the current's, say) keeps the plan in force.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..control.smc import Estimate
from ..guidance.errors import RunError
from ..guidance.problem import Problem, ProblemError
from ..guidance.relaxation import LadderRun, Outcome, RelaxedPlanner, Violation
from ..guidance.scoring import score
from ..guidance.trajectory import Trajectory
from ..guidance.zones import CLEAR_TOLERANCE, project_out, shrink_to_start
from .active_plan import ActivePlan, HoldPlan
from .ds_tracker import DsTracker
from .hull import planner_margin
from .results import PlanRecord
from .scenario import ReplanPolicy  # the [replan] table, data of the scenario

NAV_SIGMAS = 3.0
TRACKING_MEMORY_S = 30.0
MAX_TRACKING_GROWTH_M = 0.5
CORRECTION_FRACTIONS = (1.0, 0.5, 0.25)  # of the way to a new DS estimate the terminal correction tries
SHORT_AIMS = (0.9, 0.8, 0.7)  # of the way to the DS estimate: the first plan's aims when none reaching it clears the zones
GUARD_EVERY = 5  # control ticks between the tracking guard's predictions
GUARD_HORIZON_S = 20.0  # s of plan ahead the guard looks at
GUARD_STOP_S = 8.0  # s: a predicted contact this near stops the vehicle
HOLD_RETRY_S = 5.0  # s between re-plans asked for while the plan in force does not aim at the DS estimate
AIM_TOLERANCE_M = 1.0  # m: a plan in force ending farther than this from the DS estimate is re-planned
MIN_POSED_SURGE = 0.05  # m/s: a re-plan is posed from at least this surge speed (Eq. 69's start needs u > 0)


@dataclass
class _Job:
    """A re-plan in progress."""

    run: LadderRun
    k0: int
    record: PlanRecord
    ticks: int = 0
    adopted: Trajectory | None = None


class PlanManager:
    """The first plan, the DS estimate, the re-plans and the plan in force."""

    def __init__(
        self,
        scenario,
        planner,
        steps: int,
        dt_c: float,
        seed: int,
        extension: float,
        lookahead: float,
        nav_sigma: float = 0.0,
        world=None,
        nav_noise: float = 0.0,
    ):
        """`world` (the run's MuJoCo scene) lets the USBL cast its line of sight (sim/usbl.py);
        `nav_noise` (m): the navigation's fast noise, each USBL fix's own share of it (sim/ds_tracker.py)."""
        self.problem: Problem = scenario.problem
        self.tolerance = scenario.dock.tolerance  # Eq. (67): the scores' units
        self.policy: ReplanPolicy = scenario.replan
        self.ladder = RelaxedPlanner(planner)
        self.K, self.dt_c = steps, dt_c
        self.extension, self.lookahead = extension, lookahead
        model = scenario.usbl
        # the USBL fixes through the DS filter (sim/ds_tracker.py); the true DS is the scenario's
        z_max = self.problem.limits.z_max
        need = self.tolerance.position_m  # the estimate's one-sigma below which the vehicle can dock on it
        self.tracker = DsTracker(model, self.problem.xf[:3], seed + 7919, steps, dt_c, world, z_max, nav_noise**2, need) if model is not None else None
        self.nav_var = nav_sigma**2  # the navigation's variance per horizontal axis (on_tick updates it)
        self.last_replan = steps - int(math.ceil(self.policy.min_remaining / dt_c))
        self.records: list[PlanRecord] = []
        self.fixes: list = []  # (t, perceived DS) of every USBL fix
        self.flown: list = []  # (t, extended path) of every plan adopted
        self.ds = np.asarray(self.problem.xf[:3], dtype=float)  # the DS estimate the plans aim at and are judged against
        self.nav_margin = NAV_SIGMAS * nav_sigma
        self.tracking_peak, self._forget = 0.0, math.exp(-dt_c / TRACKING_MEMORY_S)
        self.allowance = _allowance(scenario)
        self.hull = self.problem.vehicle_radius - self.allowance  # the hull's bounding sphere about the CG
        self._guarded: ActivePlan | None = None  # the plan the guard last made stale
        self._retry_steps = int(round(HOLD_RETRY_S / dt_c))
        self._retry_k = self._retry_steps  # the next re-plan asked for a plan that does not aim at the DS estimate (the first plan was just made)
        self.job: _Job | None = None
        self.pending: list[str] = []
        self._route = None  # the next re-plan's planner, from `invalidate`
        self.fallback: str | None = None
        self.holds: list[float] = []  # s, when each hold (first plan, tracking guard) began
        self.corrections: list[tuple[float, float]] = []  # (t, fraction of the way) of every terminal correction
        self._violation = math.inf  # the plan in force's bound excess (its score's second term)
        self.current: ActivePlan | HoldPlan = self._first_plan()

    # ------------------------------------------------------------------ what others call
    def request_replan(self, cause: str) -> None:
        """Ask for a re-plan from the current state at the next tick (no-op in the final seconds)."""
        if cause not in self.pending:
            self.pending.append(cause)

    def revise(self, cause: str, stale: bool = False, **changes) -> None:
        """Change the mission as the guidance knows it (current, zones, limits: Problem's
        fields) and re-plan for it. `stale`: the change voids the plan in force's own score
        (it was posed for a current no longer seen, say: its bound excess under the change is
        unknown), so the re-plan replaces it as soon as it is admissible."""
        self.problem = replace(self.problem, **changes)
        if stale:
            self._violation = math.inf
        self.request_replan(cause)

    def invalidate(self, cause: str, route=None) -> None:
        """The plan in force may no longer be flown (a zone found across it): it scores as
        nothing finite, so the first admissible candidate replaces it; a re-plan is asked for.
        `route(problem, planner)`, given the problem as posed and the run's planner, may
        return another planner to solve this re-plan with (a detour through via points,
        guidance/detour.py), or None for the run's own."""
        self._violation = math.inf
        self._route = route
        self.request_replan(cause)

    def set_ds_estimate(self, position, k: int, cause: str = "fix", replan: bool = True) -> None:
        """A new DS estimate: the plan in force is corrected to it at once (sim/active_plan.py)
        and, unless `replan` is False, a re-plan is asked for."""
        self.ds = np.asarray(position, dtype=float)
        if isinstance(self.current, ActivePlan):
            self._correct(k)
        if replan:
            self.request_replan(cause)

    def _correct(self, k: int) -> None:
        """The terminal correction of the plan in force towards the DS estimate: the whole
        way, else half or a quarter of it, the first that keeps the reference as clear of
        the zones as it is (or of their margin); none when every one would cut in."""
        plan, zones, margin = self.current, self.problem.obstacles, self.margin()
        assert isinstance(plan, ActivePlan)
        floor = min(plan.clearance(zones, margin, k), -CLEAR_TOLERANCE)
        for fraction in CORRECTION_FRACTIONS:
            positions = plan.corrected(self.ds, k, fraction)
            if plan.clearance(zones, margin, k, positions) >= floor:
                self.current = plan.retarget(positions)
                self.corrections.append((k * self.dt_c, fraction))
                return
        self.corrections.append((k * self.dt_c, 0.0))

    def margin(self) -> float:
        """The zones' margin now (module docstring): the problem's, navigation and tracking."""
        growth = min(max(self.tracking_peak - self.allowance, 0.0), MAX_TRACKING_GROWTH_M)
        return self.problem.vehicle_radius + self.nav_margin + growth

    def current_score(self) -> float:
        if isinstance(self.current, HoldPlan):
            return math.inf
        return self._worth(self.current.aim, self.current.aim_heading, self._violation)

    def _worth(self, aim, heading: float, excess: float) -> float:
        """A plan's score against the DS estimate now (guidance/scoring.py)."""
        return score(aim, heading, self.ds, self.problem.xf[3], excess, self.tolerance)

    @property
    def aim_error(self) -> float:
        """m, from where the reference in force ends to the DS estimate."""
        return float(np.linalg.norm(self.current.end - self.ds))

    # ------------------------------------------------------------------ every tick
    def due(self, k: int) -> bool:
        """A USBL fix may arrive at tick k (and with it a re-plan)."""
        return self.tracker is not None and self.tracker.sensor.may_deliver(k * self.dt_c)

    def on_tick(self, k: int, truth: Estimate, est: Estimate, nav_var: float | None = None) -> None:
        """The tick's guidance work: the USBL fixes that arrived, a re-plan when one is asked
        for, and a slice of the re-plan in progress. `nav_var`: the navigation's variance
        per horizontal axis now (m^2; None keeps the last)."""
        self.tracking_peak = max(self.current.offset, self.tracking_peak * self._forget)
        self.nav_var = self.nav_var if nav_var is None else nav_var
        if self.tracker is not None:
            self._take_fixes(k, truth, est)
        if self.pending and k <= self.last_replan:
            self._start(k, est)
        self.pending.clear()
        if self.job is not None:
            self._work(k)
        if k % GUARD_EVERY == 0:
            self._guard(k, est)

    def _guard(self, k: int, est: Estimate) -> None:
        """The tracking guard and the re-plans from a hold (module docstring)."""
        plan = self.current
        if self.job is None and k >= self._retry_k and self.aim_error > AIM_TOLERANCE_M:
            self.request_replan("hold" if isinstance(plan, HoldPlan) else "aim")
            self._retry_k = k + self._retry_steps
        if isinstance(plan, HoldPlan):
            return
        clearance, posed = self.hull + self.nav_margin, plan.posed
        zones, _ = shrink_to_start(posed.x0[:3], self.problem.obstacles, posed.vehicle_radius)  # as the plan was posed
        zones, _ = shrink_to_start(est.position, zones, clearance)  # deeper than the vehicle is, not where it is
        ahead = plan.predicted_conflict(zones, clearance, int(GUARD_HORIZON_S / self.dt_c)) if zones else None
        if ahead is None:
            return
        t = k * self.dt_c
        if plan is not self._guarded:
            self._guarded = plan
            self.invalidate("guard")
        if ahead * self.dt_c < GUARD_STOP_S:
            self.current = HoldPlan.facing_current(est.position, self.problem.current, est.euler[2], k, self.lookahead)
            self._retry_k = k + self._retry_steps
            self.holds.append(t)
            if self.fallback is None:
                self.fallback = f"t = {t:.1f} s: the vehicle, {plan.offset:.2f} m off its plan, would reach a zone's margin in {ahead * self.dt_c:.1f} s: held"

    def _take_fixes(self, k: int, truth: Estimate, est: Estimate) -> None:
        """The fixes arrived at tick k through the filter; each accepted one moves the aim,
        and re-plans when the tracker's rule says so (sim/ds_tracker.py)."""
        assert self.tracker is not None
        for update in self.tracker.tick(k, truth.position, est.position, self.nav_var):
            self.fixes.append((k * self.dt_c, update.fix))
            ds = project_out(update.position, self.problem.obstacles, self.margin())
            if ds is not None:
                self.set_ds_estimate(ds, k, update.cause, update.replan)

    # ------------------------------------------------------------------ plans
    def _first_plan(self) -> ActivePlan | HoldPlan:
        problem, fix = self.problem, None
        if self.tracker is not None:  # the vehicle waits for a fix before the mission clock starts
            start = problem.x0[:3]  # the first plan is made from the scenario's start, before any estimate
            first = self.tracker.first(start, start, self.nav_var)
            fix = first.fix
            if fix is not None:
                self.fixes.append((0.0, fix))
            ds = project_out(first.position, problem.obstacles, self.margin())
            if ds is None:
                raise RunError(f"the first DS estimate {np.round(first.position, 2).tolist()} lies inside no-fly zones that no projection clears")
            self.ds = ds
            self.tracker.planned(ds)
        x0 = np.asarray(problem.x0[:3], dtype=float)
        for f in (1.0, *SHORT_AIMS):
            aim = x0 + f * (self.ds - x0)
            try:
                posed = replace(problem, xf=(*aim, *problem.xf[3:]), vehicle_radius=self.margin())
            except ProblemError as err:
                if f == 1.0:
                    what = "the first USBL fix gives a problem that" if fix is not None else "the first plan"
                    raise RunError(f"{what} cannot be posed: {err}") from None
                continue  # a short aim inside a zone
            run = self.ladder.start(posed)
            run.advance(None)  # made before the mission clock starts: no budget
            traj = run.best()
            record = self._record(0.0, "start" if f == 1.0 else f"start, aim {f:.0%} of the way", posed, fix, [])
            self._update(record, run, traj, 1)
            if record.admissible:
                return self._fly(traj, posed, 0, record, 0)
            record.status = f"t = 0.0 s: {traj.status}; not clear of the zones"
        self.fallback = "t = 0.0 s: no plan clear of the no-fly zones: holding the start position"
        self.holds.append(0.0)
        return HoldPlan.facing_current(problem.x0[:3], problem.current, problem.x0[3], 0, self.lookahead)

    def _start(self, k: int, est: Estimate) -> None:
        """Pose a re-plan from the estimated state at step k (superseding one in progress)."""
        t = k * self.dt_c
        cause, route, self._route = "+".join(self.pending), self._route, None
        if self.job is not None:
            self._close(self.job, f"superseded at t = {t:.1f} s by a {cause} re-plan")
        x0 = (*est.position, est.euler[2], max(est.nu[0], MIN_POSED_SURGE), est.v_ground[2], est.nu[5])
        if not all(math.isfinite(v) for v in x0):
            raise RunError(f"t = {t:.1f} s: the estimated state is not finite, no re-plan can be posed")
        margin = self.margin()
        zones, shrunk = shrink_to_start(x0[:3], self.problem.obstacles, margin)
        T0 = tuple(self.current.controls_at(k))
        fix = self.fixes[-1][1] if self.fixes and self.fixes[-1][0] == t else None
        try:
            problem = replace(
                self.problem, x0=x0, xf=(*self.ds, *self.problem.xf[3:]), T=(self.K - k) * self.dt_c, T0=T0, obstacles=zones, vehicle_radius=margin
            )
        except ProblemError as err:
            record = self._record(t, cause, self.problem, fix, shrunk)
            record.posed, record.status = False, f"t = {t:.1f} s: re-plan not posed ({err}); previous plan kept"
            return
        warm = self.current.traj if isinstance(self.current, ActivePlan) else None
        if self.tracker is not None:
            self.tracker.planned(self.ds)
        planner = route(problem, self.ladder.planner) if route is not None else None
        run = (self.ladder if planner is None else RelaxedPlanner(planner)).start(problem, warm, self.policy.cpu_deadline_s)
        self.job = _Job(run, k, self._record(t, cause, problem, fix, shrunk))

    def _work(self, k: int) -> None:
        """One slice of the re-plan in progress; its best plan flown as soon as it is better."""
        job, policy = self.job, self.policy
        assert job is not None
        job.run.advance(min(policy.slice_evaluations, policy.max_evaluations - job.run.evaluations))
        job.ticks += 1
        traj = job.run.best()
        self._update(job.record, job.run, traj, job.ticks)
        new, current = job.record.score, self.current_score()
        # a voided plan's successor only within the bounds' headroom (module docstring)
        flyable = job.record.admissible and (math.isfinite(current) or Violation(**job.record.violation).flyable)
        if flyable and job.adopted is not traj and (new < current or (job.adopted is None and new <= current)):
            job.adopted = traj
            self.current = self._fly(traj, job.run.problem, job.k0, job.record, k)
        if job.run.finished or job.run.evaluations >= policy.max_evaluations:
            self._close(job, "")

    def _close(self, job: _Job, why: str) -> None:
        r, t = job.record, job.record.t
        r.kept_score, r.budget_hit = self.current_score(), job.run.evaluations >= self.policy.max_evaluations
        if job.adopted is not None:
            r.status = f"t = {t:.1f} s: {job.adopted.status}" + (f"; {why}" if why else "")
            return self._end(job)
        if why:
            reason = why
        elif not r.admissible or not (math.isfinite(r.kept_score) or Violation(**r.violation).flyable):
            reason = _inadmissible(r.violation)
        else:
            reason = f"scores {r.score:.3g} against the plan in force's {r.kept_score:.3g}"
        r.status = f"t = {t:.1f} s: re-plan not flown ({reason}; {r.status}); previous plan kept"
        self._end(job)

    def _end(self, job: _Job) -> None:
        if self.job is job:
            self.job = None

    def _record(self, t: float, cause: str, problem: Problem, fix, shrunk: list) -> PlanRecord:
        record = PlanRecord(t, 0.0, 0.0, "", False, [float(v) for v in problem.xf[:3]], fix=None if fix is None else [float(v) for v in fix])
        record.cause, record.zones_shrunk, record.margin_m = cause, shrunk, problem.vehicle_radius
        self.records.append(record)
        return record

    def _update(self, record: PlanRecord, run: LadderRun, traj: Trajectory, ticks: int) -> None:
        """The record of a request after a slice of work: its best plan's outcome and score."""
        o: Outcome = traj.extras["outcome"]
        record.score = self._worth(traj.states[-1, :3], float(traj.states[-1, 3]), o.violation.bounds)
        record.cpu_time_s, record.status = run.cpu_s, traj.status
        record.relaxation, record.deadline_hit = o.rung, o.deadline_hit
        record.violation, record.final_speed = o.violation.as_dict(), o.final_speed
        record.evaluations, record.ticks, record.admissible = o.evaluations, ticks, o.admissible

    def _fly(self, traj: Trajectory, posed: Problem, k0: int, record: PlanRecord, k: int) -> ActivePlan:
        """Fly `traj`, the plan of `posed` (whose current the controller measures a change from)."""
        plan = ActivePlan(traj, k0, self.K, posed, self.extension, self.lookahead)
        self._violation = traj.extras["outcome"].violation.bounds
        record.flown, record.adopted_t = True, k * self.dt_c
        self.flown.append((k * self.dt_c, plan.path))
        return plan


def _inadmissible(violation: dict) -> str:
    """Why a re-plan's best plan may not be flown (guidance/relaxation.py's rule)."""
    v = Violation(**violation)
    if v.clearance_m == -math.inf:
        return "nothing finite to fly"
    return "not clear of the zones" if not v.clear else f"{v.bounds:.0%} beyond the bounds, in place of a voided plan"


def _allowance(scenario) -> float:
    """The tracking allowance inside the problem's margin (sim/hull.py)."""
    return scenario.problem.vehicle_radius - planner_margin(scenario.vehicle, 0.0)
