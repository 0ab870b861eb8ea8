"""A recursive filter of the docking station's (DS) position from USBL fixes: the DS
estimate the online guidance aims at and judges its plans against (numpy only).

State: the DS position x (3, in the vehicle's navigation frame: world NED as the vehicle
believes it) and its covariance P. The DS is fixed in the world, but the navigation frame
drifts with the vehicle's dead-reckoning error (sim/estimator.py), so between fixes
`predict(q)` adds the navigation variance q gained meanwhile to P's horizontal axes: a
random walk, the estimator's own drift model (zero while the DVL holds bottom lock).

Each fix z (3) comes with its covariance R, given as a function of the DS the filter
believes and of that belief's covariance (`Covariance`; the tracker's closure over the
USBL's error model at the fix's ping, sim/usbl.py's `UsblModel.covariance`, plus the
navigation's fast noise at the ping): the error of a USBL fix grows with the range, and
the range is known only through the estimate. The measurement is the state itself
(H = I), so the update is the Kalman filter's:
    R = R(x, P),  nu = z - x,  S = P + R,  d2 = nu^T S^-1 nu,
    K = P S^-1,  x <- x + K nu,  P <- (I - K) P (I - K)^T + K R K^T  (Joseph form).

Decisions:
- `start(x, P)` starts the filter from a prior (the tracker's: the DS's charted position,
  sim/ds_tracker.py); without one, the first fix starts it (x = z, P = R(z, 0)). A first
  fix alone is a poor start under Eq. (68): sigma(D) = k D^2 evaluated at the fix's own
  range is too small for a fix that came out short (usbl-2x seed 50104: a fix 76 m short
  claimed 8x too small a sigma, and the gate then refused every good fix after it).
- An innovation gate: a fix with d2 > `gate` (the chi-square quantile of 3 degrees of
  freedom; 16.27 is 99.9%, so one good fix in 1000 is refused) is rejected, and the
  estimate does not move at all: an outlier never moves it.
- Re-initialisation, so that the gate can never lock the filter out: a filter started
  from a wrong prior or fix (or past a navigation jump) would refuse every good fix after
  it. So when the latest two rejected fixes (with no fix accepted between them) agree with
  each other, the filter restarts from their fused value ("reset"): two outliers that
  agree with each other are far rarer than one. Their agreement is judged with each
  fix's covariance evaluated at the pair's own mean, not at the estimate they disagree
  with (a wrong estimate's range gives Eq. 68 a wrong sigma: the lock-out of seed 50104).
- A fix the estimate cannot tell from a liar (decision): a fix far sharper than the
  estimate moves it almost all the way to itself (K near I), so a lie that passes the
  gate is then believed at the fix's own sigma, and the gate refuses the good fixes
  after it until two of them agree (the restart above). When an accepted fix lies beyond
  the gate judged by its own covariance alone (nu^T R^-1 nu > gate: the estimate and the
  fix cannot both be as good as they claim), the step says so (`tentative`), and the
  tracker asks for a confirming ping at once (sim/ds_tracker.py): if the fix lied, the
  next two good fixes are refused and agree, and the filter restarts from them within
  a second or two, not at the next scheduled ping. The case it is for: online-harsh
  seed 88, a bearing outlier 1.66 m off at 9 m (its own sigma 0.09 m) accepted at
  d2 = 6.2 against an estimate known to 0.67 m along the Eq. (68) ray, which the gate
  cannot refuse (no honest gate does at 2.5 sigma: the gate's covariance was right, the
  estimate 1.1 m off, 1.6 sigma). Tried and dropped: keeping the state from before a
  tentative fix and going back to it when a later refused fix fits it better; at the
  far fixes, where the chart is poor across the Eq. (68) ray and the fixes sharp across
  it, a range outlier fits the chart as well as a good first fix does, and the estimate
  went back to a lie claimed at 0.03 m.

Consistency (tests/guidance/test_ds_filter.py, 1000 draws of an approach from 131 m to
11 m, a fix every 10 s, from a chart 5 m off): the average normalised estimation error
squared lies inside the chi-square 99% bounds at every fix, with each error model, and
the gate refuses good fixes at its nominal rate (0.1%, checked against the binomial).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

CHI2_3DOF_999 = 16.27  # the chi-square quantile of 3 degrees of freedom at 0.999

R_FLOOR = 1e-6  # m^2 per axis added to every fix's R: no fix is known better than 1 mm (an exact sensor and navigation keep S invertible)
Covariance = Callable[[np.ndarray, np.ndarray], np.ndarray]  # (believed DS, its covariance) -> the fix's R (3 x 3)


@dataclass(frozen=True)
class FilterStep:
    """What one fix did: `outcome` is "init", "accepted", "rejected" or "reset"."""

    outcome: str
    d2: float  # the fix's squared Mahalanobis distance from the estimate (0 at init)
    moved: float  # m the estimate moved
    tentative: bool = False  # accepted, but beyond the gate by the fix's own covariance (the module's docstring)


class DsFilter:
    """The DS estimate from gated USBL fixes; `x` and `P` are readable (None before the first fix)."""

    def __init__(self, gate: float = CHI2_3DOF_999):
        if not gate > 0:
            raise ValueError(f"the gate must be > 0, got {gate}")
        self.gate = gate
        self.x: np.ndarray | None = None
        self.P: np.ndarray | None = None
        self._rejected: list[tuple[np.ndarray, Covariance]] = []  # since the last accepted fix
        self.steps: list[FilterStep] = []

    @property
    def sigma(self) -> float:
        """m: the square root of P's largest eigenvalue (the worst one-sigma), inf before a fix."""
        return float(np.sqrt(np.linalg.eigvalsh(self.P)[-1])) if self.P is not None else float("inf")

    def predict(self, q_horizontal: float) -> None:
        """The navigation frame drifted by a variance q (m^2, per horizontal axis) since the last fix."""
        if self.P is not None and q_horizontal > 0:
            self.P = self.P + np.diag([q_horizontal, q_horizontal, 0.0])

    def start(self, x, P) -> None:
        """Start from a prior: the DS at x (3) with covariance P (3 x 3)."""
        self.x, self.P = np.array(x, dtype=float), np.array(P, dtype=float)
        self._rejected.clear()

    def d2(self, z, R) -> float:
        """The squared Mahalanobis distance of fix z (covariance R) from the estimate."""
        assert self.x is not None and self.P is not None
        nu = np.asarray(z, dtype=float) - self.x
        return float(nu @ np.linalg.solve(self.P + R, nu))

    def update(self, z, cov: Covariance) -> FilterStep:
        """Take one fix z (3) whose covariance, about a DS believed at x with covariance P, is cov(x, P)."""
        z = np.asarray(z, dtype=float)
        if self.x is None:
            self.start(z, _floored(cov(z, np.zeros((3, 3)))))
            return self._step("init", 0.0, 0.0)
        assert self.P is not None
        R = _floored(cov(self.x, self.P))
        d2 = self.d2(z, R)
        if d2 > self.gate:
            return self._reject(z, cov, d2)
        x_old = self.x
        nu = z - x_old
        tentative = float(nu @ np.linalg.solve(R, nu)) > self.gate
        self._fuse(z, R)
        self._rejected.clear()
        return self._step("accepted", d2, float(np.linalg.norm(self.x - x_old)), tentative)

    def _fuse(self, z: np.ndarray, R: np.ndarray) -> None:
        assert self.x is not None and self.P is not None
        S = self.P + R
        K = np.linalg.solve(S.T, self.P.T).T  # P S^-1 (S symmetric)
        I_K = np.eye(3) - K
        self.x = self.x + K @ (z - self.x)
        P = I_K @ self.P @ I_K.T + K @ R @ K.T
        self.P = 0.5 * (P + P.T)

    def _reject(self, z: np.ndarray, cov: Covariance, d2: float) -> FilterStep:
        self._rejected.append((z, cov))
        if len(self._rejected) >= 2:
            (z1, cov1), (z2, cov2) = self._rejected[-2:]
            centre, zero = 0.5 * (z1 + z2), np.zeros((3, 3))
            R1, R2 = _floored(cov1(centre, zero)), _floored(cov2(centre, zero))
            diff = z2 - z1
            if float(diff @ np.linalg.solve(R1 + R2, diff)) <= self.gate:
                x_old = self.x
                self.start(z1, R1)
                self._fuse(z2, _floored(cov2(z1, R1)))
                assert self.x is not None and x_old is not None
                return self._step("reset", d2, float(np.linalg.norm(self.x - x_old)))
        return self._step("rejected", d2, 0.0)

    def _step(self, outcome: str, d2: float, moved: float, tentative: bool = False) -> FilterStep:
        step = FilterStep(outcome, d2, moved, tentative)
        self.steps.append(step)
        return step


def _floored(R) -> np.ndarray:
    return np.asarray(R, dtype=float) + R_FLOOR * np.eye(3)
