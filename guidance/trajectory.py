"""A planned reference trajectory: N nodes (unevenly spaced in time) of states and controls.

Every generator (IDVD, LGLPS) returns one; its JSON form (`to_json`) is what `auvdock plan --out` writes.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .problem import CONTROL_NAMES, STATE_NAMES, Problem, wrap_angle


@dataclass(frozen=True)
class Trajectory:
    """States (N, 7) and controls (N, 3) at times t (N,), with the solve's figures."""

    method: str
    t: np.ndarray
    states: np.ndarray
    controls: np.ndarray
    J: float
    cpu_time_s: float
    success: bool = True
    status: str = ""
    params: np.ndarray | None = None  # the generator's own parameters, for a warm start
    extras: dict = field(default_factory=dict)

    @property
    def nodes(self) -> int:
        return int(self.t.size)

    def bc_residuals(self, problem: Problem) -> dict[str, float]:
        """Largest absolute BC errors of Eqs. (5)-(6) and (11)-(12) and of the arrival time."""
        s0, sf = self.states[0], self.states[-1]
        x0, xf = np.asarray(problem.x0), np.asarray(problem.xf)
        d0, df = s0 - x0, sf - xf
        d0[3], df[3] = wrap_angle(d0[3]), wrap_angle(df[3])
        return {
            "state0": float(np.max(np.abs(d0))),
            "statef": float(np.max(np.abs(df))),
            "controls0": float(np.max(np.abs(self.controls[0] - problem.controls0))),
            "controlsf": float(np.max(np.abs(self.controls[-1] - problem.controlsf))),
            "arrival_time": float(abs(self.t[-1] - self.t[0] - problem.T)),
        }

    def to_json(self, scenario: str) -> dict:
        """The plan output (`auvdock plan --out`): method, nodes, J, cpu_time_s, scenario and the arrays."""
        out = {
            "method": self.method,
            "nodes": self.nodes,
            "J": self.J,
            "cpu_time_s": self.cpu_time_s,
            "scenario": scenario,
            "success": self.success,
            "status": self.status,
            "t": self.t.tolist(),
        }
        for i, name in enumerate(STATE_NAMES):
            out[name] = self.states[:, i].tolist()
        for i, name in enumerate(CONTROL_NAMES):
            out[name] = self.controls[:, i].tolist()
        for key, value in self.extras.items():
            out[key] = value
        return out
