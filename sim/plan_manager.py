"""The guidance side of the SITL loop (paper Fig. 3, Sec. 5.3): the plan in force and how
it changes.

`ActivePlan` is one plan flown from control step k0: its reference at one node per
control step (PCHIP, Sec. 5.2), the path extended past the (perceived) DS along the DS
heading, the traveling WP on it, and the setpoint it gives the controller.
`PlanManager` makes the first plan at t = 0 and, in the online scenario, takes a USBL
fix of the DS every `period` s and re-plans from the estimated state and the plan's
controls at that instant over the remaining time (Eq. 69), warm-started from the plan in
force. Every plan asked for leaves a `PlanRecord`.

Decisions:
- A plan is always flown: the planner sits behind the relaxation ladder of
  guidance/relaxation.py. The first plan flies whatever the ladder returns (a
  least-violation plan is flagged); a re-plan replaces the plan in force when it is
  feasible (at any stage of the ladder), or when neither is and it violates less;
  otherwise the previous plan stays (the record says so).
- The re-plan budget: each re-plan has `[usbl] replan_budget_s` CPU seconds for the whole
  ladder; past it the best plan found so far is used under the rule above. The first
  plan has no budget: it is made before the mission clock starts (the vehicle waits).
- A perceived DS inside a no-fly zone is projected out of it (guidance/zones.py), at the
  first plan and at every re-plan alike; a fix that no projection clears (zones that
  trap it) keeps the previous DS estimate, and at t = 0 ends the run (RunError).
- A re-plan from inside a zone's margin shrinks that zone for the re-plan to the
  vehicle's present clearance (guidance/zones.py; the record lists `zones_shrunk`).
- A re-plan from a non-finite estimated state cannot be posed at all: the run ends
  (RunError, one line). Any other fix that cannot be posed (a surge speed through the
  water below the current's, say) keeps the previous plan.
"""

from __future__ import annotations

import bisect
import math
import time
from dataclasses import replace

import numpy as np

from auvdock.errors import RunError

from ..control.smc import Estimate, Setpoint
from ..control.traveling_wp import TravelingWaypoint, extend_path, float_rows
from ..guidance.interpolate import resample
from ..guidance.problem import Problem, ProblemError
from ..guidance.relaxation import RelaxedPlanner
from ..guidance.trajectory import Trajectory
from ..guidance.zones import project_out, shrink_to_start
from .results import PlanRecord
from .usbl import Usbl


class ActivePlan:
    """A plan in force from control step k0. `problem` gives the guidance model and the DS
    heading (a USBL fix moves neither)."""

    def __init__(self, traj, k0: int, K: int, problem: Problem, extension: float, lookahead: float):
        n = K - k0 + 1
        self.traj, self.k0 = traj, k0
        self.ref = resample(traj, n)
        self.du, _, self.dr = problem.model.accelerations(*self.ref.states[:, 4:7].T, *self.ref.controls.T)
        self.path = extend_path(self.ref.states[:, :3], problem.xf[3], extension)
        self.twp = TravelingWaypoint(self.path, lookahead)
        self.last = n - 1
        # per-node lists for the per-step lookups (Python floats are faster than numpy scalars)
        st = self.ref.states
        self._s = self.twp.arclength[:n].tolist()
        self._u, self._psi, self._r = st[:, 4].tolist(), st[:, 3].tolist(), st[:, 6].tolist()
        self._du, self._dr = self.du.tolist(), self.dr.tolist()
        self._position = float_rows(st[:, :3])

    def setpoint(self, k: int, est: Estimate) -> tuple[Setpoint, tuple[float, ...]]:
        """The controller's reference at step k, and the plan's own position then."""
        j = min(k - self.k0, self.last)
        pos = x, y, _ = est.position
        wp = wx, wy, _ = self.twp.update(pos)
        s_v, (hx, hy, _) = self.twp.nearest(pos)
        s = self._s
        kv = min(max(bisect.bisect_right(s, s_v) - 1, 0), self.last - 1)  # plan node at the vehicle's place
        fv = min(max((s_v - s[kv]) / max(s[kv + 1] - s[kv], 1e-12), 0.0), 1.0)
        on_plan = s_v < s[-1]
        psi_n, r_n, dr_n = self._psi, self._r, self._dr
        psi = est.euler[2]
        sp = Setpoint(
            wp=wp,
            chord=math.atan2(wy - hy, wx - hx),
            u_ref=self._u[j],
            du_ref=self._du[j],
            s_error=s[j] - s_v,
            cross=(y - hy) * math.cos(psi) - (x - hx) * math.sin(psi),
            psi_ref=(1 - fv) * psi_n[kv] + fv * psi_n[kv + 1],
            r_ref=(1 - fv) * r_n[kv] + fv * r_n[kv + 1] if on_plan else 0.0,
            dr_ref=(1 - fv) * dr_n[kv] + fv * dr_n[kv + 1] if on_plan else 0.0,
        )
        return sp, self._position[j]

    def controls_at(self, k: int) -> np.ndarray:
        return self.ref.controls[min(k - self.k0, self.last)]


class PlanManager:
    """The first plan and, with a USBL model, the fixes and re-plans of the online scenario."""

    def __init__(self, scenario, planner, steps: int, dt_c: float, seed: int, extension: float, lookahead: float):
        self.problem = scenario.problem
        self.planner = RelaxedPlanner(planner)
        self.K, self.dt_c = steps, dt_c
        self.extension, self.lookahead = extension, lookahead
        model = scenario.usbl
        self.usbl = Usbl(model, self.problem.xf[:3], np.random.default_rng(seed + 7919)) if model is not None else None
        self.every = int(round(model.period / dt_c)) if model is not None else 0
        self.last_fix = steps - int(math.ceil(model.min_remaining / dt_c)) if model is not None else 0
        self.budget = model.replan_budget if model is not None else None
        self.records: list[PlanRecord] = []
        self.fixes: list = []  # (t, perceived DS) of every USBL fix
        self.flown: list = []  # (t, extended path) of every plan flown
        self.ds = np.asarray(self.problem.xf[:3], dtype=float)  # the DS position the plans aim at
        self.current = self._first_plan()

    def _first_plan(self) -> ActivePlan:
        problem, fix = self.problem, None
        if self.usbl is not None:
            fix = self.usbl.fix(problem.x0[:3])
            self.fixes.append((0.0, fix))
            ds = project_out(fix, problem.obstacles, problem.vehicle_radius)
            if ds is None:
                raise RunError(f"the first USBL fix {np.round(fix, 2).tolist()} lies inside no-fly zones that no projection clears")
            self.ds = ds
            try:
                problem = replace(problem, xf=(*ds, *problem.xf[3:]))
            except ProblemError as err:
                raise RunError(f"the first USBL fix gives a problem that cannot be posed: {err}") from None
        return self._fly(self._solve(0.0, problem, None, None, fix), 0)

    def _solve(self, t: float, problem: Problem, warm: Trajectory | None, budget: float | None, fix) -> Trajectory:
        wall = time.perf_counter()
        traj = self.planner.solve(problem, warm, budget)
        wall = time.perf_counter() - wall
        x = traj.extras
        self.records.append(
            PlanRecord(
                t,
                traj.cpu_time_s,
                wall,
                traj.status,
                False,
                [float(v) for v in problem.xf[:3]],
                fix=None if fix is None else [float(v) for v in fix],
                relaxation=x["relaxation"],
                deadline_hit=x["deadline_hit"],
                violation=x["violation"],
                final_speed=x["final_speed"],
            )
        )
        return traj

    def _fly(self, traj, k: int) -> ActivePlan:
        plan = ActivePlan(traj, k, self.K, self.problem, self.extension, self.lookahead)
        self.records[-1].flown = True
        self.flown.append((k * self.dt_c, plan.path))
        return plan

    def due(self, k: int) -> bool:
        return bool(self.every) and k > 0 and k % self.every == 0 and k <= self.last_fix

    def on_tick(self, k: int, truth: Estimate, est: Estimate) -> None:
        """Take a USBL fix and re-plan when one is due at step k."""
        if not self.due(k):
            return
        t = k * self.dt_c
        assert self.usbl is not None  # due() holds only with a USBL model
        fix = self.usbl.fix(truth.position)
        self.fixes.append((t, fix))
        ds = project_out(fix, self.problem.obstacles, self.problem.vehicle_radius)
        self.ds = self.ds if ds is None else ds
        x0 = (*est.position, est.euler[2], est.nu[0], est.v_ground[2], est.nu[5])
        if not all(math.isfinite(v) for v in x0):
            raise RunError(f"t = {t:.1f} s: the estimated state is not finite, no re-plan can be posed")
        zones, shrunk = shrink_to_start(x0[:3], self.problem.obstacles, self.problem.vehicle_radius)
        try:
            problem = replace(
                self.problem, x0=x0, xf=(*self.ds, *self.problem.xf[3:]), T=(self.K - k) * self.dt_c, T0=tuple(self.current.controls_at(k)), obstacles=zones
            )
        except ProblemError as err:
            status = f"t = {t:.1f} s: re-plan not posed ({err}); previous plan kept"
            self.records.append(PlanRecord(t, 0.0, 0.0, status, False, [float(v) for v in self.ds], posed=False, fix=[float(v) for v in fix]))
            return
        traj = self._solve(t, problem, self.current.traj, self.budget, fix)
        record = self.records[-1]
        record.zones_shrunk = shrunk
        if traj.success or (not self.current.traj.success and traj.extras["violation"]["worst"] < self.current.traj.extras["violation"]["worst"]):
            record.status = f"t = {t:.1f} s: {traj.status}"
            self.current = self._fly(traj, k)
        else:
            record.status = f"t = {t:.1f} s: re-plan not feasible ({traj.status}); previous plan kept"
