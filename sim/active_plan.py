"""The plan the controller flies: a planned trajectory as a reference at one node per control
step, or a safe hold when no plan may be flown.

`ActivePlan` is one plan flown from control step k0: its reference at one node per
control step (PCHIP, Sec. 5.2), the path extended past the DS along the DS heading, the
traveling WP on it, and the setpoint it gives the controller.

The terminal correction (`ActivePlan.corrected`, `retarget`): when a DS estimate arrives
that no new plan follows (the final seconds, where no re-plan is made, or a re-plan that
has not yet produced a better plan), the reference's end is moved to the estimate by a
blended end segment: from the step k of the estimate on, every node's position is moved
by delta * b(s), delta = estimate - the reference's end, b the smoothstep 3 s^2 - 2 s^3
of s = (t - t_k) / (T - t_k), and the extension past the DS by delta. A correction that
would take the reference into a zone's margin is cut short (sim/plan_manager.py). b and b' vanish at t_k
(the reference does not jump) and b reaches 1 at T with b' = 0 (the plan arrives at the
estimate along the DS heading). The speed profile and heading are the plan's; the extra
ground velocity delta * b' goes to the controller as a feed-forward (`extra_velocity`,
control/smc.py: without it the timing loop lags it by |delta b'| / k_s), and the extra
acceleration is delta * b'' <= 6 |delta| / (T - t_k)^2 (a 1 m correction over the final
10 s needs 0.06 m/s^2, 4 N on the heave inertia). So at T the reference ends at the
latest estimate, and the arrival error is that estimate's error plus tracking, not the
age of the plan.

`HoldPlan` is the fallback when no admissible plan exists (every candidate enters a
zone's margin, sim/plan_manager.py): hold the position and heading where it was
declared, at zero speed through the water (the surge loop corrects the along-line
offset, the sway loop the cross-line offset, the heave loop the depth), until a plan
that may be flown arrives. A torpedo AUV with tunnel thrusters can do this in a current
that its thrust can stem; it is a stop, documented in the result, not a way to dock.
"""

from __future__ import annotations

import math

import numpy as np

from ..control.jit import compiled, square
from ..control.signals import (
    SETPOINT_SIZE,
    SP_CHORD,
    SP_CROSS,
    SP_DR_REF,
    SP_DU_REF,
    SP_EE,
    SP_EN,
    SP_PSI_REF,
    SP_R_REF,
    SP_S_ERROR,
    SP_U_REF,
    Estimate,
    Setpoint,
)
from ..control.traveling_wp import TravelingWaypoint, extend_path, float_rows, nearest_point
from ..guidance.interpolate import resample
from ..guidance.problem import Problem
from ..guidance.trajectory import Trajectory
from ..guidance.zones import first_inside


def smoothstep(s: np.ndarray) -> np.ndarray:
    s = np.clip(s, 0.0, 1.0)
    return s * s * (3.0 - 2.0 * s)


class ActivePlan:
    """A plan in force from control step k0. `problem` gives the guidance model and the DS
    heading (a USBL fix moves neither). `positions` (one row per node from k0) replaces the
    reference's own positions (the terminal correction, `retarget`)."""

    def __init__(self, traj: Trajectory, k0: int, K: int, problem: Problem, extension: float, lookahead: float, positions=None, ref=None):
        n = K - k0 + 1
        self.traj, self.k0, self.K = traj, k0, K
        self._args = (problem, extension, lookahead)
        self.ref = ref if ref is not None else resample(traj, n)
        self.du, _, self.dr = problem.model.accelerations(*self.ref.states[:, 4:7].T, *self.ref.controls.T)
        self.positions = np.array(self.ref.states[:, :3] if positions is None else positions, dtype=float)
        self.end = self.positions[-1].copy()  # where the reference ends (the plan's aim, corrected)
        self.path = extend_path(self.positions, problem.xf[3], extension)
        self.twp = TravelingWaypoint(self.path, lookahead)
        self.last = n - 1
        st = self.ref.states
        # the ground velocity the correction adds to the plan's (north, east; zero uncorrected)
        moved = self.positions[:, :2] - st[:, :2]
        shift = np.gradient(moved, self.ref.t, axis=0) if positions is not None else np.zeros((n, 2))
        # per node (NODE_*): arclength, u, psi, r, du, dr, position (3), the correction's ground velocity (2)
        self.nodes = np.ascontiguousarray(np.column_stack([self.twp.arclength[:n], st[:, 4], st[:, 3], st[:, 6], self.du, self.dr, self.positions, shift]))
        self._position = float_rows(self.positions)
        # the plan's state (PLAN_*): k0, last node, the posed current, the estimated position's
        # offset from the path at the last setpoint (distance, vector) and the node at the vehicle's place
        c = problem.current
        self.state = np.array([k0, self.last, float(c[0]), float(c[1]), 0.0, 0.0, 0.0, 0.0, 0.0, 2.0])
        self._seen = np.zeros(3)  # the current the guidance sees (north, east, and 1.0: seen), for `setpoint_at`
        self._sp = np.empty(SETPOINT_SIZE)

    @property
    def offset(self) -> float:
        """m, the estimated position's distance from the path at the last setpoint."""
        return float(self.state[PLAN_OFFSET])

    @property
    def _off(self) -> tuple[float, float, float]:
        return tuple(self.state[PLAN_OFF : PLAN_OFF + 3].tolist())

    @property
    def _kv(self) -> int:
        return int(self.state[PLAN_KV])

    @property
    def aim(self) -> np.ndarray:
        """Where the plan, as planned, ends (its score is judged on this)."""
        return self.traj.states[-1, :3]

    @property
    def aim_heading(self) -> float:
        return float(self.traj.states[-1, 3])

    def corrected(self, ds, k: int, fraction: float = 1.0) -> np.ndarray:
        """The reference's positions with its end moved `fraction` of the way to `ds` from
        step k on: the blend of the module docstring added to the positions in force, so the
        reference is continuous at k whatever earlier corrections did."""
        j = min(max(k - self.k0, 0), self.last)
        b = smoothstep((np.arange(self.last + 1) - j) / max(self.last - j, 1))
        return self.positions + np.outer(b, fraction * (np.asarray(ds, dtype=float) - self.end))

    def retarget(self, positions) -> ActivePlan:
        """The same plan flown along `positions` (from `corrected`), its traveling WP where it was."""
        plan = ActivePlan(self.traj, self.k0, self.K, *self._args, positions=positions, ref=self.ref)
        plan.twp.continue_from(self.twp)
        plan.state[PLAN_OFFSET : PLAN_KV + 1] = self.state[PLAN_OFFSET : PLAN_KV + 1]
        return plan

    def clearance(self, zones, margin: float, k: int, positions=None) -> float:
        """The smallest distance from step k on of the reference (or of `positions`) to a
        zone's surface less `margin` (m; inf without zones)."""
        if not zones:
            return math.inf
        j = min(max(k - self.k0, 0), self.last)
        p = (self.positions if positions is None else positions)[j:]
        return min(float(np.min(np.linalg.norm(p - np.asarray(z.center), axis=1))) - z.radius - margin for z in zones)

    @property
    def posed(self) -> Problem:
        """The problem the plan solves (its start, zones and margin as posed)."""
        return self._args[0]

    def predicted_conflict(self, zones, clearance: float, nodes: int, every: int = 10) -> int | None:
        """How many nodes ahead of the vehicle's place the vehicle, offset from the path as it
        is now (at the last setpoint), first comes within `clearance` of a zone's surface,
        looking `nodes` ahead at every `every`-th node; None when it does not
        (sim/plan_manager.py, the tracking guard)."""
        j = self._kv
        hit = first_inside(self.positions[j : j + nodes + 1 : every] + np.asarray(self._off), zones, clearance)
        return None if hit is None else hit * every

    def setpoint(self, k: int, est: Estimate, seen=None) -> tuple[Setpoint, tuple[float, ...]]:
        """The controller's reference at step k, and the plan's own position then. `seen`:
        the current the guidance sees now (north, east). The setpoint's `extra_velocity` is the
        ground velocity the reference asks for beyond what the plan's speeds give: the
        terminal correction's delta b'(t), less the change of the current since the plan was
        posed (control/smc.py turns it into speeds through the water). The WP is the traveling
        WP's (`TravelingWaypoint.update`), the rest `setpoint_at`."""
        sp = self._sp
        sp[0], sp[1], sp[2] = self.twp.update(est.position)
        self._seen[:] = (0.0, 0.0, 0.0) if seen is None else (seen[0], seen[1], 1.0)
        setpoint_at(self.nodes, self.twp.table, self.twp.state, self.state, np.array((*est.position, *est.euler)), self._seen, k, sp)
        v = sp.tolist()
        reference = (v[SP_CHORD], v[SP_U_REF], v[SP_DU_REF], v[SP_S_ERROR], v[SP_CROSS], v[SP_PSI_REF], v[SP_R_REF], v[SP_DR_REF])
        point = Setpoint((v[0], v[1], v[2]), *reference, (v[SP_EN], v[SP_EE]))
        return point, self._position[min(k - self.k0, self.last)]

    def controls_at(self, k: int) -> np.ndarray:
        return self.ref.controls[min(k - self.k0, self.last)]


class HoldPlan:
    """Hold `position` and `heading` from step k0 (the module docstring)."""

    @classmethod
    def facing_current(cls, position, current, heading: float, k0: int, lookahead: float) -> HoldPlan:
        """A hold heading into the current (`heading` in still water): so the vehicle keeps a
        surge speed through the water, the current's, that a re-plan from the hold needs
        (Eq. 69's start has u > 0, Sec. 2.2)."""
        if math.hypot(*current) > 0:
            heading = math.atan2(-current[1], -current[0])
        return cls(position, heading, k0, lookahead, current)

    def __init__(self, position, heading: float, k0: int, lookahead: float, current=(0.0, 0.0)):
        self.k0, self.heading, self.lookahead = k0, float(heading), lookahead
        self.current = (float(current[0]), float(current[1]))  # (north, east) m/s, as the guidance knew it
        self.hold = tuple(float(v) for v in position)
        axis = np.array([math.cos(heading), math.sin(heading), 0.0])
        self.path = np.vstack([self.hold, np.asarray(self.hold) + lookahead * axis])
        self.end = np.asarray(self.hold, dtype=float)
        self.offset = 0.0
        self.traj = None

    @property
    def aim(self) -> np.ndarray:
        return self.end

    @property
    def aim_heading(self) -> float:
        return self.heading

    def setpoint(self, k: int, est: Estimate, seen=None) -> tuple[Setpoint, tuple[float, ...]]:
        """The hold's reference: the surge through the water that keeps the point over the
        ground, the current's component against the heading (`seen`, the current the guidance
        sees now, else the one it knew when the hold began), and the loops' feedback on the
        offsets. With a surge reference of 0 the vehicle drifted downstream at about
        0.1 m/s in a 0.35 m/s current (the timing loop adds at most 0.25 m/s)."""
        x, y, z = est.position
        hx, hy, hz = self.hold
        c, s = math.cos(self.heading), math.sin(self.heading)
        cx, cy = seen if seen is not None else self.current
        u_ref = max(0.0, -(cx * c + cy * s))
        along = (hx - x) * c + (hy - y) * s  # > 0: the vehicle is short of the hold point
        self.offset = math.sqrt((x - hx) ** 2 + (y - hy) ** 2 + (z - hz) ** 2)
        wp = (x + self.lookahead * c, y + self.lookahead * s, hz)
        psi = est.euler[2]
        cross = (y - hy) * math.cos(psi) - (x - hx) * math.sin(psi)
        sp = Setpoint(wp=wp, chord=self.heading, u_ref=u_ref, du_ref=0.0, s_error=along, cross=cross, psi_ref=self.heading, r_ref=0.0, dr_ref=0.0)
        return sp, self.hold

    def controls_at(self, k: int) -> np.ndarray:
        return np.zeros(3)


# ActivePlan.nodes' columns
NODE_S, NODE_U, NODE_PSI, NODE_R, NODE_DU, NODE_DR, NODE_POSITION, NODE_SHIFT = 0, 1, 2, 3, 4, 5, 6, 9
# ActivePlan.state: k0, the last node, the posed current (north, east), the offset from the
# path (distance, vector), the node at the vehicle's place, and 2.0 (the squares' exponent)
PLAN_K0, PLAN_LAST, PLAN_CURRENT, PLAN_OFFSET, PLAN_OFF, PLAN_KV, PLAN_TWO = 0, 1, 2, 4, 5, 8, 9


@compiled
def _bisect_right(nodes, s: float) -> int:
    """bisect.bisect_right over the nodes' arclengths."""
    lo, hi = 0, nodes.shape[0]
    while lo < hi:
        mid = (lo + hi) // 2
        if s < nodes[mid, NODE_S]:
            hi = mid
        else:
            lo = mid + 1
    return lo


@compiled
def setpoint_at(nodes, path, twp, state, est, seen, k, sp) -> None:
    """ActivePlan.setpoint's reference at step k for the estimate `est` (position, Euler
    angles), the traveling WP already in sp[:3]: the vehicle's place on the path
    (`nearest_point`), the plan's heading, rate and rate derivative interpolated there, the
    speed, along-track and cross-track errors, and the extra ground velocity (`seen`: the
    current the guidance sees now, north and east, and 1.0 when it is given) into `sp` (control/smc.py's SP_*);
    the offset and the node at the vehicle's place into `state`. The clamps are the
    comparisons builtins.min/max make."""
    j = k - int(state[PLAN_K0])
    last = int(state[PLAN_LAST])
    j = last if last < j else j  # min(k - k0, last)
    x, y, z, psi = est[0], est[1], est[2], est[5]
    hp = np.empty(3)
    s_v = nearest_point(path, twp, x, y, z, hp)
    hx, hy, hz = hp[0], hp[1], hp[2]
    ox, oy, oz = x - hx, y - hy, z - hz
    two = state[PLAN_TWO]
    kv = _bisect_right(nodes, s_v) - 1  # plan node at the vehicle's place: min(max(., 0), last - 1)
    kv = 0 if kv < 0 else kv
    kv = last - 1 if last - 1 < kv else kv
    state[PLAN_OFFSET] = math.sqrt(square(ox, two) + square(oy, two) + square(oz, two))
    state[PLAN_OFF], state[PLAN_OFF + 1], state[PLAN_OFF + 2], state[PLAN_KV] = ox, oy, oz, kv
    s0 = nodes[kv, NODE_S]
    gap = nodes[kv + 1, NODE_S] - s0
    fv = (s_v - s0) / (1e-12 if gap < 1e-12 else gap)  # min(max(., 0), 1)
    fv = 0.0 if fv < 0.0 else fv
    fv = 1.0 if fv > 1.0 else fv
    gv = 1.0 - fv
    if s_v < nodes[last, NODE_S]:  # on the plan: its rate and rate derivative there
        sp[SP_R_REF] = gv * nodes[kv, NODE_R] + fv * nodes[kv + 1, NODE_R]
        sp[SP_DR_REF] = gv * nodes[kv, NODE_DR] + fv * nodes[kv + 1, NODE_DR]
    else:
        sp[SP_R_REF] = sp[SP_DR_REF] = 0.0
    sp[SP_PSI_REF] = gv * nodes[kv, NODE_PSI] + fv * nodes[kv + 1, NODE_PSI]
    sp[SP_CROSS] = oy * math.cos(psi) - ox * math.sin(psi)
    en, ee = nodes[j, NODE_SHIFT], nodes[j, NODE_SHIFT + 1]
    if seen[2] != 0.0:
        en, ee = en - (seen[0] - state[PLAN_CURRENT]), ee - (seen[1] - state[PLAN_CURRENT + 1])
    sp[SP_EN], sp[SP_EE] = en, ee
    sp[SP_CHORD] = math.atan2(sp[1] - hy, sp[0] - hx)
    sp[SP_U_REF], sp[SP_DU_REF], sp[SP_S_ERROR] = nodes[j, NODE_U], nodes[j, NODE_DU], nodes[j, NODE_S] - s_v
