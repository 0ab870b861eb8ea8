"""Where the paper is wrong or vague for IDVD (Sec. 4), and what we decided, as data:
guidance/idvd.py implements these, and `auvdock reproduce` prints them in its report.

Each entry names the paper's equations it concerns, whether the paper is wrong there
(`erratum`) or leaves a choice open or is replaced by something better founded
(`decision`), and says what we do.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Decision:
    equations: str  # the paper's equations it concerns, e.g. "Eqs. (43), (44), (63)"
    kind: str  # "erratum": the paper is wrong there; "decision": vague, or replaced
    text: str  # what the paper says and what we do

    def __post_init__(self) -> None:
        if self.kind not in ("erratum", "decision"):
            raise ValueError(f"kind must be erratum or decision, got {self.kind!r}")

    def markdown(self) -> str:
        return f"- {self.equations} ({self.kind}): {self.text}"


IDVD_DECISIONS = (
    Decision(
        "Eqs. (43), (44), (57), (62)-(63)",
        "erratum",
        "Eq. (43) defines lambda = dt/dtau but Eqs. (44) and (63) use lambda = dtau/dt; we use the latter. We parameterise its "
        "inverse, sigma(s) = dt/dtau = 1 + sum_k c_k phi_k(s) with phi_k = s^2 (1-s)^2 P_k(2s-1) (shifted Legendre): sigma and "
        "sigma' are 1 and 0 at both ends, so Eq. (57) holds, and the arrival time tau_f * integral(sigma) is linear in c, so c_0 "
        "is solved in closed form and the arrival time is exactly T. This replaces the paper's node-to-node speed law (62)-(63), "
        "the likely cause of its 24% gap.",
    ),
    Decision(
        "Eq. (44)",
        "decision",
        "sigma'' != 0 at the ends, so the virtual jerks are the physical ones plus tau_f sigma'' times the end velocity (chain rule of Eq. 44 to third order).",
    ),
    Decision(
        "Eqs. (11)-(12), (55)",
        "decision",
        "Of each end's physical jerk, the cross-track component is fixed by the yaw-rate control BC (T_r of Eqs. 11-12 sets "
        "r_dot, and r_dot = (v x j)/u^2 - 2 r u_dot/u); the along-track and vertical jerks are free: four jerk parameters in all.",
    ),
    Decision("Eqs. (38), (46)", "erratum", "Eq. (46) inverts the ratio for psi; we use atan2(y_dot - c_y, x_dot - c_x) (Eq. 38)."),
    Decision(
        "Eq. (55)",
        "erratum",
        "Rows 7-8 print -8 pi^2 for b2; the third derivative of sin(2 pi s) is -8 pi^3 cos(2 pi s). We build the matrix from the basis itself.",
    ),
    Decision(
        "Eqs. (15), (66)",
        "decision",
        "The penalties of Eq. (66) are sums over the nodes of squared relative violations (smooth for the gradient-based "
        "optimiser) instead of max over the nodes; no-fly zones (15), inflated by the vehicle radius, are checked on a dense "
        "grid along the path, one residual per grid point whatever the zone count: the root of the sum over the zones of the "
        "squared relative intrusions there (the penalty is the same sum). The heading penalty keeps the turn the short way "
        "round (psi_N = psi_0 + wrap(psi_f - psi_0)).",
    ),
    Decision(
        "Eqs. (16), (66)",
        "decision",
        "J and the penalties are a sum of squares, so the optimiser is a bounded Levenberg-Marquardt with a secant estimate of "
        "the second-order term (guidance/levmar.py) on the exact Jacobian: 10 evaluations offline at N = 50 to J = 0.20723 "
        "(scipy's trust-region least squares with a batched forward-difference Jacobian, used before: 13 residual evaluations "
        "and 8 Jacobians of 7 more each, to J = 0.20724).",
    ),
    Decision(
        "Eq. (66)",
        "decision",
        "The penalty weight is continued: first 0.1 (the bounds soft), then 1e4 unless no penalty term is active (then the "
        "stiff weight has the same minimum there). With the stiff weight from the start, the iterates meet the yaw-rate bound "
        "on their way along the flat valley of J, creep along it and stop early: on 200 boundary conditions of the paper's "
        "Monte Carlo ranges, 41 ended more than 0.5% (up to 4%) above the J of the scipy solver; with the soft start none did "
        "and 11 ended more than 0.5% below it.",
    ),
)
