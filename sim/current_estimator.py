"""What the guidance knows of the current: the truth when the scenario says it is known
(`[current] known = true`, the paper's constant current), else the vehicle's own estimate,
and when that knowledge has moved enough to re-plan.

The estimate (`CurrentEstimator`) comes from the navigation solution alone: the ground
velocity the INS/DVL bottom track gives minus the velocity through the water the DVL
water track gives (rotated to the world frame by the estimated attitude), the lever arm
from the CB to the CG removed,

    c_meas = v_ground(CG) - R(euler_hat) [u, v, w]_hat - R(euler_hat) (omega_hat x r_g),

filtered by a first-order low-pass of time constant `time_constant` (1 s): c_hat_{k+1} =
c_hat_k + alpha (c_meas - c_hat_k), alpha = 1 - exp(-dt / tau); horizontal components only
(the guidance model's current is 2-D, Eqs. 1-2). The first estimate, at t = 0 (the first
plan), is the first measurement. Its own noise: both velocities carry the navigation's
noise (sim/noise.py: 5 mm/s one-sigma, Gauss-Markov with 1 s correlation, each channel
independent), so c_meas has about 7 mm/s per axis, plus the heading error (0.1 deg noise,
0.2 deg bias) times the speed through the water (under 2 mm/s at 0.5 m/s); the filter
passes a share tau_c / (tau_c + tau) of that variance (5 mm/s per axis for tau = 1 s) and
lags a current that changes: a Gauss-Markov current whose two horizontal components each
have one-sigma sigma and time constant T is tracked with a vector error of about sigma
sqrt(2 tau / (T + tau)) (0.018 m/s for sigma = 0.1 m/s, T = 60 s). tau = 1 s (tried: 0.5,
1, 2, 4 s on seeds 1000-1002, 60 s of straight flight: RMS 0.013, 0.017, 0.025, 0.038
m/s) keeps the error well inside 0.03 m/s while the noise the re-plan trigger sees stays
a tenth of its threshold.

A re-plan is due (`CurrentKnowledge.moved`) when the current the guidance sees has moved
by more than `replan_threshold` (0.05 m/s) from the one the plan in force was made with:
a plan's path holds the current it was made for, and 0.05 m/s over the remaining minute
and more is a metre and more of drift for the controller to take up, while the estimate's
own noise (5 mm/s) never reaches it. No such re-plan comes within `min_interval` (5 s) of
the last plan; none comes in the scenario's `[replan] min_remaining_s` before T (the plan
manager's rule for every re-plan).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..control.smc import Estimate
from .jit import compiled


@dataclass(frozen=True)
class CurrentEstimatorSettings:
    """The current estimator's filter and the re-plan trigger (see the module docstring)."""

    time_constant: float = 1.0  # s
    replan_threshold: float = 0.05  # m/s
    min_interval: float = 5.0  # s between a plan and a re-plan the current asks for


class CurrentEstimator:
    """The current from the navigation solution: ground velocity minus velocity through the
    water, low-pass filtered (horizontal, world NED)."""

    def __init__(self, rg, dt: float, settings: CurrentEstimatorSettings = CurrentEstimatorSettings()):
        self.rg = tuple(float(v) for v in rg)
        self.alpha = 1.0 - math.exp(-dt / settings.time_constant)
        self.value: tuple[float, float] | None = None

    def measure(self, est: Estimate) -> tuple[float, float]:
        """One measurement c_meas (north, east) from one navigation solution."""
        return current_measurement(est.euler, est.nu, est.v_ground, self.rg)

    def update(self, est: Estimate) -> tuple[float, float]:
        """The filtered estimate after one more navigation solution."""
        mn, me = self.measure(est)
        if self.value is None:
            self.value = (mn, me)
        else:
            cn, ce = self.value
            a = self.alpha
            self.value = (cn + a * (mn - cn), ce + a * (me - ce))
        return self.value


@compiled
def current_measurement(euler, nu, v_ground, rg) -> tuple[float, float]:
    """c_meas = v_ground(CG) - R(euler) (nu_r + omega x r_g), north and east (compiled: it
    runs every control tick)."""
    phi, theta, psi = euler
    u, v, w, p, q, r = nu
    gx, gy, gz = rg
    # the CG's velocity through the water in the body frame: nu_r + omega x r_g
    bx, by, bz = u + q * gz - r * gy, v + r * gx - p * gz, w + p * gy - q * gx
    cf, sf, ct, st, cp, sp = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)
    # the first two rows of R(phi, theta, psi) (ZYX)
    wn = cp * ct * bx + (cp * st * sf - sp * cf) * by + (cp * st * cf + sp * sf) * bz
    we = sp * ct * bx + (sp * st * sf + cp * cf) * by + (sp * st * cf - cp * sf) * bz
    return v_ground[0] - wn, v_ground[1] - we


class CurrentKnowledge:
    """The current the guidance sees each control tick (the truth if known, else the
    estimate), the one the plan in force was made with, and whether it has moved enough
    for a re-plan."""

    def __init__(self, known: bool, rg, dt: float, settings: CurrentEstimatorSettings = CurrentEstimatorSettings()):
        self.known = known
        self.settings = settings
        self.estimator = CurrentEstimator(rg, dt, settings)
        self.seen: tuple[float, float] = (math.nan, math.nan)
        self.planned: tuple[float, float] | None = None
        self.planned_t = -math.inf

    def update(self, truth: tuple[float, float], est: Estimate) -> tuple[float, float]:
        """This tick's current as the guidance sees it: the truth when it is known (the
        estimator then does not run: nothing would read it), else the estimate."""
        self.seen = (truth[0], truth[1]) if self.known else self.estimator.update(est)
        return self.seen

    def plan_made(self, t: float) -> None:
        """A plan was made with the current seen now."""
        self.planned, self.planned_t = self.seen, t

    def moved(self, t: float) -> bool:
        """The current seen has moved past the threshold since the last plan was asked for."""
        if self.planned is None or t - self.planned_t < self.settings.min_interval:
            return False
        return math.dist(self.seen, self.planned) > self.settings.replan_threshold
