"""The DS estimate of a run: the USBL sensor's fixes (sim/usbl.py) through the DS filter
(guidance/ds_filter.py), with the vehicle's own navigation history, and when the change
is worth a re-plan (sim/plan_manager.py asks this module every control tick).

- Delay compensation: a fix is the DS relative to the transducer at its ping; it arrives
  2 D / c + processing later. The tracker keeps the navigated position of every control
  tick and adds the fix to the navigated position at the ping, not to the one at arrival
  (0.4 m/s x 0.7 s = 0.28 m of error otherwise at 130 m).
- Each fix's covariance is the error model's at the range the filter believes (the
  estimate's, from the navigated transducer) plus the navigation's fast noise at the ping
  (the estimator's Gauss-Markov noise, correlated over 1 s, so independent from one ping
  to the next 10 s later). The rest of the navigation error is not the fix's: its bias is
  common to the fixes and the vehicle (the filter's DS lives in the navigation frame, and
  the bias cancels in the arrival), and its dead-reckoning drift moves that frame, so
  between fixes the filter's covariance grows by the navigation variance gained meanwhile
  (sim/navigation.py). (Before, each fix carried the navigation's whole variance, bias
  included: with a 2 m bias every fix claimed 2 m, and the 0.1 m fix at 11 m was averaged
  with the far ones.)
- Re-plan rule (decision): a fix the filter accepts re-plans when the estimate has moved
  more than `UsblModel.replan_shift` (0.1 m, a sixth of Eq. 67's 0.6 m) from the DS the
  plan in force was made for, or when the estimate's worst one-sigma has fallen below
  `replan_sharpen` (half) of what it was then; a restart of the filter always re-plans; a
  rejected fix never does. Every accepted fix still moves the aim (the plan manager's
  terminal correction), whatever the rule says.
- The chart (decision): the filter starts from the DS's charted position, known to
  `prior_sigma` (5 m by default) per horizontal axis and a tenth of it in depth (the
  operator laid the dock from a ship with GNSS), and every fix, the first one too, is
  gated and fused against it. Without it the first fix would start the filter alone, and
  Eq. (68)'s sigma(D) = k D^2 evaluated at a fix that came out short is too small (the
  filter was over-confident at the first far fixes, average NEES up to 4.4 against 3;
  usbl-2x seed 50104's first fix, 76 m short, then locked every good fix out). The
  vehicle waits up to 20 pings for a fix the filter takes before the mission clock
  starts; when none comes (every ping of the wait lost: a zone between the start and the
  DS, say), the first plan aims at the chart (`prior` in the summary).
- A fix that places the DS outside the water column (above the surface, z < 0, or below
  the deepest water the problem allows, z > z_max: a multipath outlier turned by tens of
  degrees at 130 m can put it 12 m above the surface) is physically impossible and is
  rejected before the filter (`implausible`), whatever the filter's state: at the start it
  does not start the filter (the vehicle waits for the next ping), later it never reaches
  the gate. A DS estimate is therefore always one the plan can be posed for.
- Line of sight (decision: the guidance does not plan for it; measured on online-harsh,
  whose zones block sound, at the seeds that got no fix all run, 5, 62, 159 and 178 of
  0-199, and checked on 0-49). Every ping of the wait at the start is blocked (the line
  from the start to the DS crosses the first zone), so every run sets out on the charted
  DS (5 m one-sigma). A guidance that knows its chart can predict which pings of its plan
  the zones will block, and keep its plan out of their acoustic shadows (cones from the
  DS tangent to each zone, covered by spheres added to the plan's keep-out zones). Tried:
  (a) the shadows inside the final 30-50 m, padded by the estimate's sigma, asked for
  when fewer than 3 of the plan's pings there would see the DS: it fired at t = 0 in
  every run and recovered none of the four (seeds 0-49: 48 of 50 docked with and
  without); the DS's 5 m uncertainty turns the shadow of a zone 10-15 m from it by
  +-25 deg, and the shadow computed from the prior lies across the approach while the
  true one lies where the vehicle flies (seeds 5, 178: the zone at (165, 73)). (b) The
  shadows of the whole route (about 60 spheres) and (c) those of the next four pings:
  no plan clear of them at any re-plan (IDVD's least violation, penalties 0.3-40), and
  the stale plan they left put the vehicle on a hold. Seeds 62 and 159 fly a prior
  3-4 sigma off (16-20 m): the one fix that comes, at 25-45 m, cannot be flown in the
  time left (or is gated out against the prior). What would open the acoustic path is a
  transponder above the zones (a mast), a chart better than 5 m or a planner with via
  points; the runs that fly on the prior are counted in the campaign summary
  (auvdock/campaign/failure_counts.py, `trials_without_fix`), so none is silent.
- A tentative fix (guidance/ds_filter.py: accepted, but beyond the gate by its own
  covariance) asks for a confirming ping at once (a retry, sim/usbl.py's `request`): a
  lie is then refused twice and the filter restarts within a second or two.
- Seeking a fix (with `[usbl] seek`, sim/usbl.py): while the estimate's worst one-sigma
  exceeds `need_sigma`, the one-sigma the guidance needs to dock (the plan manager hands
  in Eq. 67's position tolerance, 0.6 m), the vehicle cannot dock on what it knows, and
  the sensor's retries have no cap until a fix comes. This is what the guidance does
  about the acoustic shadows above, rather than planning around them: they are not
  known well enough to plan around, but their gaps are found by asking often enough
  (seeds 5 and 178 of online-harsh 0-199: a chart 10 m off, no fix until 13-15 m out,
  5-7 m misses; with it each gets a fix in a 2-4 s gap at 55-57 s, 75 m out, and docks).
  The filter's covariance already grows between fixes with the navigation's drift, so
  a long dropout of the fixes also makes the vehicle seek.
- The accounting a campaign summarises (`summary`): pings, fixes, losses by cause, the
  filter's outcomes, outliers, and the outliers more than 5 sigma off that the filter
  let through and that made a re-plan (the issue's "re-plans on a fix the filter should
  have rejected").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..guidance.ds_filter import DsFilter
from .usbl import Fix, UsblModel, UsblSensor

FIRST_FIX_TRIES = 20  # pings the vehicle waits for before the mission clock starts
PRIOR_DEPTH_SHARE = 0.1  # the charted depth is known ten times better than the position (a pressure-sensor survey)
BAD_FIX_SIGMAS = 5.0  # an outlier whose error exceeds this (Mahalanobis, under the gate's P + R) should be rejected


@dataclass(frozen=True)
class DsUpdate:
    """A new DS estimate and whether (and why) it asks for a re-plan."""

    position: np.ndarray
    replan: bool
    cause: str
    fix: np.ndarray | None  # the fix as the guidance placed it (navigation frame); None: the charted position


class DsTracker:
    def __init__(
        self,
        model: UsblModel,
        true_ds,
        seed: int,
        steps: int,
        dt_c: float,
        world=None,
        z_max: float = math.inf,
        nav_noise_var: float = 0.0,
        need_sigma: float = math.inf,
    ):
        """`z_max` (m): the deepest a DS can lie (the problem's depth limit); a fix placing it
        deeper, or above the surface, is rejected as implausible. `nav_noise_var` (m^2 per
        axis): the navigation's fast noise at a ping, each fix's own share of the navigation
        error (see the module's docstring). `need_sigma` (m): the estimate's one-sigma the
        guidance needs to dock; above it the sensor seeks a fix (`[usbl] seek`)."""
        self.model = model
        self.need_sigma = need_sigma
        self._changed = True  # the filter changed since the sensor was last told whether to seek
        self.z_max = z_max
        self.nav_noise_var = nav_noise_var
        self.sensor = UsblSensor(model, np.asarray(true_ds, dtype=float), seed, world)
        self.filter = DsFilter(model.gate)
        self.dt_c = dt_c
        self.nav = np.zeros((steps + 1, 3))  # the navigated position at every control tick
        self.nav_var = np.zeros(steps + 1)  # and its variance per horizontal axis
        self.log: list[dict] = []  # one row per fix received
        self._planned_ds: np.ndarray | None = None  # the estimate the plan in force was made for
        self._planned_sigma = math.inf
        self._var_at_update = 0.0
        self.chart: tuple[np.ndarray, np.ndarray] | None = None  # the charted DS and its covariance
        self.set_out_on_chart = False  # no fix taken before the start: the first plan aimed at the chart

    def planned(self, ds) -> None:
        """The plan manager made a plan for this DS estimate (the reference of the re-plan rule)."""
        self._planned_ds, self._planned_sigma = np.asarray(ds, dtype=float), self.filter.sigma

    def first(self, truth_position, nav_position, nav_var: float) -> DsUpdate:
        """The filter starts from the DS's charted position (the true one off by
        N(0, prior_sigma^2) per axis, a tenth of it in depth, drawn once per run); the vehicle
        then waits up to FIRST_FIX_TRIES pings for a fix the filter accepts before the
        mission clock starts. When none comes (the line of sight blocked at the start), the
        first plan aims at the chart."""
        self.nav[0], self.nav_var[0] = nav_position, nav_var
        self._var_at_update = nav_var  # the drift is counted from the start on
        sigma = self.model.prior_sigma * np.array([1.0, 1.0, PRIOR_DEPTH_SHARE])
        chart = self.sensor.ds + np.random.default_rng([self.sensor.seed, 3]).normal(0.0, 1.0, 3) * sigma
        # the chart is in the world, the filter in the navigation frame: the chart there is
        # off by the navigation's error too (its bias included, sim/estimator.py)
        self.chart = (chart, np.diag(sigma**2 + np.array([nav_var, nav_var, 0.0])))
        self.filter.start(*self.chart)
        self.log.append(
            {"t_ping": 0.0, "t": 0.0, "range_m": math.nan, "outcome": "chart", "d2": 0.0, "outlier": False, "bad": False, "error_m": math.nan, "replan": False}
        )
        for _ in range(FIRST_FIX_TRIES):
            fix = self.sensor.ping(0.0, truth_position)
            if fix.relative is not None:
                update = self._take(fix, 0)
                if update is not None:  # the first fix the filter takes
                    return update
        self.set_out_on_chart = True
        return DsUpdate(chart, False, "", None)

    def tick(self, k: int, truth_position, nav_position, nav_var: float) -> list[DsUpdate]:
        """Record the navigation at tick k, ping when due; the updates of the fixes arrived."""
        self.nav[k], self.nav_var[k] = nav_position, nav_var
        if self._changed and self.model.seek:  # the filter's sigma (an eigenvalue problem) only after it changed
            self.sensor.seeking = self.filter.sigma > self.need_sigma
        self._changed = False
        return [u for u in (self._take(f, k) for f in self.sensor.tick(k * self.dt_c, truth_position)) if u is not None]

    def _take(self, fix: Fix, k: int) -> DsUpdate | None:
        assert fix.relative is not None
        kp = min(int(round(fix.t_ping / self.dt_c)), k)
        p, var = self.nav[kp], float(self.nav_var[kp])
        z = p + fix.relative
        if not np.all(np.isfinite(z)):  # a navigation that is not finite places nothing (the re-plan from it says so)
            return None
        row = {"t_ping": fix.t_ping, "t": k * self.dt_c, "range_m": fix.range_m, "outcome": "implausible", "d2": math.inf}
        row.update(outlier=fix.outlier, bad=False, error_m=fix.error, replan=False)
        self.log.append(row)
        if not 0.0 < z[2] <= self.z_max:  # outside the water column: never into the filter
            self.sensor.request(k * self.dt_c)  # a refused fix: ask again (sim/usbl.py's retries)
            return None
        f = self.filter
        self._changed = True
        self._predict(var)
        assert f.x is not None and f.P is not None  # started from the chart

        def cov(ds: np.ndarray, P: np.ndarray) -> np.ndarray:
            return self.model.covariance(ds, P, p, self.nav_noise_var, fix=z)

        R = cov(f.x, f.P)
        e = fix.relative - fix.true_relative  # the fix's own error (the simulation's accounting)
        row["bad"] = fix.outlier and _mahalanobis2(e, f.P + R) > BAD_FIX_SIGMAS**2
        step = f.update(z, cov)
        row.update(outcome=step.outcome, d2=step.d2)
        row["tentative"] = step.tentative
        if step.outcome == "rejected" or step.tentative:  # a refused fix, or one on probation: ask again (a confirming ping)
            self.sensor.request(k * self.dt_c)
        if step.outcome == "rejected":
            return None
        assert f.x is not None
        cause = self._cause(step.outcome, f.x, f.sigma)
        row["replan"] = cause is not None
        return DsUpdate(f.x.copy(), cause is not None, cause or "", z)

    def _predict(self, var: float) -> None:
        """The navigation variance gained since the last fix, into the filter."""
        self.filter.predict(max(var - self._var_at_update, 0.0))
        self._var_at_update = max(var, self._var_at_update)

    def _cause(self, outcome: str, x: np.ndarray, sigma: float) -> str | None:
        """The re-plan cause of an accepted fix (the plan record's `cause`), or None."""
        if self._planned_ds is None:
            return None  # before the first plan: it aims at the estimate
        if outcome == "reset":
            return "fix reset"
        moved = math.inf if self._planned_ds is None else float(np.linalg.norm(x - self._planned_ds))
        self.log[-1]["moved_m"] = moved
        if moved > self.model.replan_shift:
            return "fix moved"
        if sigma < self.model.replan_sharpen * self._planned_sigma:
            return "fix sharpened"
        return None

    def summary(self) -> dict:
        """For the run JSON: the sensor's counts and what the filter and the guidance did with the fixes."""
        out = self.sensor.summary()
        outcomes = [r["outcome"] for r in self.log]
        out.update({k: outcomes.count(k) for k in ("accepted", "rejected", "reset", "implausible")})
        out["tentative"] = sum(bool(r.get("tentative")) for r in self.log)
        out["prior"] = int(self.set_out_on_chart)
        out["outliers_rejected"] = sum(r["outlier"] and r["outcome"] in ("rejected", "implausible") for r in self.log)
        out["bad_fixes_accepted"] = sum(r["bad"] and r["outcome"] != "rejected" for r in self.log)
        out["replans_on_bad_fixes"] = sum(r["bad"] and r["replan"] for r in self.log)
        out["replans_asked"] = sum(r["replan"] for r in self.log)
        return out


def _mahalanobis2(e: np.ndarray, S: np.ndarray) -> float:
    """e^T S^-1 e; infinite when S is singular (a first fix under Eq. 68's rank-one scalar
    error and an exact navigation: an error off the ray is then infinitely unlikely)."""
    try:
        return float(e @ np.linalg.solve(S, e))
    except np.linalg.LinAlgError:
        return math.inf
