"""A baseline planner, and the example of adding one: a cubic Hermite path at constant
ground speed.

The horizontal path is the cubic Hermite curve from the start to the DS whose end
tangents point along the start and DS headings (tangent length = the chord), depth
varies linearly with arc length, and the vehicle covers it at the constant ground speed
that arrives at T. Heading, speeds and yaw rate follow from the path and the current
(psi = the direction of the water-relative velocity, as IDVD's Eq. 38), controls from
the reduced model's inverse dynamics (Eq. 40). It meets the position and heading BCs
but not the speed or control BCs, and minimises nothing: a reference to judge IDVD
against. This file plus its registration line is the whole of it.
"""

from __future__ import annotations

import time

import numpy as np

from .planners import PlannerSpec, register
from .problem import Problem, performance_index
from .trajectory import Trajectory


class HermiteBaseline:
    def __init__(self, nodes: int):
        self.name, self.nodes = "baseline", nodes

    def solve(self, problem: Problem, warm: Trajectory | None = None) -> Trajectory:
        start = time.process_time()
        (x0, y0, z0, psi0, *_), (xf, yf, zf, psif, *_) = problem.x0, problem.xf
        chord = float(np.hypot(xf - x0, yf - y0))
        s = np.linspace(0.0, 1.0, 2001)
        h = np.stack([2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2])
        px = h.T @ [x0, chord * np.cos(psi0), xf, chord * np.cos(psif)]
        py = h.T @ [y0, chord * np.sin(psi0), yf, chord * np.sin(psif)]
        arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(px), np.diff(py)))])
        pz = z0 + (zf - z0) * arc / arc[-1]
        arc3 = np.concatenate([[0.0], np.cumsum(np.sqrt(np.diff(px) ** 2 + np.diff(py) ** 2 + np.diff(pz) ** 2))])
        t = np.linspace(0.0, problem.T, self.nodes)
        along = t / problem.T * arc3[-1]  # constant ground speed
        x, y, z = (np.interp(along, arc3, p) for p in (px, py, pz))
        vx, vy, vz = (np.gradient(p, t) for p in (x, y, z))
        cx, cy = problem.current
        psi = np.unwrap(np.arctan2(vy - cy, vx - cx))
        u, w, r = np.hypot(vx - cx, vy - cy), vz, np.gradient(psi, t)
        Tu, Tw, Tr = problem.model.controls(u, w, r, *(np.gradient(v, t) for v in (u, w, r)))
        controls = np.column_stack([Tu, Tw, Tr])
        within = bool(np.all(np.abs(controls) <= problem.limits.T_max * 1.01))
        return Trajectory(
            method=self.name,
            t=t,
            states=np.column_stack([x, y, z, psi, u, w, r]),
            controls=controls,
            J=performance_index(t, controls, problem),
            cpu_time_s=time.process_time() - start,
            success=within,
            status="feasible" if within else "controls outside their bounds",
        )


# min_nodes 2: the curve is sampled at N even times, and any N >= 2 plans, flies and
# compares (a run's PCHIP through 2 nodes is the straight chord: it reaches T, but docks
# on the offline scenario only from about 25 nodes).
register(PlannerSpec("baseline", lambda nodes, problem, cold: HermiteBaseline(nodes), 2, "cubic Hermite path at constant ground speed"))
