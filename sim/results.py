"""What one SITL run leaves behind: the `RunResult` (Eq. 67's errors and the figures of a
run), the `PlanRecord` of each plan made, and the `RunLog` of every control step for the
recording, built by `LogBuilder` into preallocated arrays."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from ..control.jit import compiled
from .vehicle import VehicleParams


@dataclass
class PlanRecord:
    """One plan asked for (the first, or a re-plan) and what became of it."""

    t: float  # s, when it was asked for
    cpu_time_s: float  # the solve alone (process time)
    wall_s: float
    status: str  # the planner's status, or why the previous plan was kept
    flown: bool  # it became the plan in force
    perceived_ds: list  # [x, y, z] the plan aimed at (the fix, moved out of any no-fly zone)
    posed: bool = True  # False: the fix gave a problem that could not be posed (nothing solved)
    fix: list | None = None  # [x, y, z] of the USBL fix (None offline)
    relaxation: str = "none"  # the stage of guidance/relaxation.py's ladder that gave the plan
    deadline_hit: bool = False  # the optional CPU-time deadline ran out (the outcome depends on the host)
    violation: dict = field(default_factory=dict)  # against the problem as posed (relaxation.violation)
    final_speed: float = math.nan  # m/s, the arrival surge speed planned
    zones_shrunk: list = field(default_factory=list)  # zones shrunk to the vehicle's clearance for this re-plan
    cause: str = "start"  # why it was asked for: start, fix, or another cause ("a+b" when several)
    evaluations: int = 0  # planner evaluations used (all ticks)
    ticks: int = 0  # control ticks it took (slices of work)
    budget_hit: bool = False  # its evaluation total ran out
    admissible: bool = True  # its best plan is clear of every zone's margin (else never flown)
    score: float = math.nan  # its best plan's score against the DS estimate (guidance/scoring.py)
    kept_score: float = math.nan  # the plan in force's score when the re-plan ended
    margin_m: float = math.nan  # the zones' margin it was posed with (sim/plan_manager.py)
    adopted_t: float = math.nan  # s, when (last) it became the plan in force


@dataclass
class RunResult:
    scenario: str
    method: str
    docked: bool
    drho_m: float
    dpsi_deg: float
    t_final_s: float
    ended: str  # "arrival time" (no terminal phase), "terminal" (see outcome), "collision", "diverged"
    message: str
    min_clearance_m: float
    max_abs_thrust: float
    saturation_fraction: float  # largest share of control steps any thruster spent at its limit
    fin_saturation_fraction: float  # the same for the fins
    max_roll_deg: float
    max_pitch_deg: float
    control_energy: float  # integral of the squared thrusts, N^2 s
    dock_contacts: int  # contact episodes with the dock (sim/contact.py)
    replans: int
    plan_cpu_time_s: list
    plan_status: list
    dock_fixes: list  # [t, x, y, z] of each USBL fix (empty offline)
    final_position: list  # the CG at the end of the run
    plans: list = field(default_factory=list)  # a PlanRecord (as a dict) per plan made
    hazard_clearance_m: list = field(default_factory=list)  # per uncharted hazard: the smallest hull distance (MuJoCo)
    hazards_detected: list = field(default_factory=list)  # per hazard the sonar saw: the time and range of its first return
    zones_made: list = field(default_factory=list)  # keep-out zones made from sonar returns (sim/hazard_map.py)
    pings: int = 0  # sonar pings
    hazard_replan_latency_s: list = field(default_factory=list)  # per hazard re-plan asked for: from its ping to a plan in force (None: none came)
    hazard_holds: list = field(default_factory=list)  # [start, end] s of each stop-and-hold a hazard forced (end None: to T)
    current_model: str = "constant"  # [current] model (sim/current.py)
    current_known: bool = True  # the guidance was given the true current (else its estimate)
    current_error_rms_mps: float = math.nan  # the current the guidance saw against the truth at the vehicle, last 60 s
    current_error_max_mps: float = math.nan  # the same, worst over the run
    replans_by_cause: dict = field(default_factory=dict)  # re-plans asked for, by cause ("fix", "current", ...)
    aim_error_m: float = math.nan  # from where the reference in force at T ends to the DS estimate then
    fallback: str | None = None  # why the vehicle held instead of flying a plan, if it ever did
    host_dependent: bool = False  # a CPU-time deadline took part in the decisions ([replan] cpu_deadline_s)
    # the terminal phase after T (sim/terminal.py) and the contacts with the dock (sim/contact.py)
    position_at_T: list = field(default_factory=list)  # the CG at T, where Eq. (67) is judged
    outcome: str | None = None  # captured, overspeed, bounced, missed, timeout; None: no terminal phase
    captured: bool = False
    capture_time_s: float = math.nan  # s after T
    latch_speed_m_s: float = math.nan  # along the DS axis as the nose crossed the latch plane
    homing_frames: int = 0  # homing-camera measurements taken
    first_contact_t_s: float = math.nan
    first_contact_speed_m_s: float = math.nan  # over ground
    first_contact_angle_deg: float = math.nan  # between the vehicle's x axis and the DS axis
    peak_contact_force_N: float = 0.0  # the largest net contact force on the vehicle
    contact_time_s: float = 0.0
    max_penetration_m: float = 0.0  # the deepest overlap of the real geometry
    wall_s: float = math.nan  # the run's wall time, set-up included
    realtime_factor: float = math.nan  # simulated seconds per wall second
    rrd: str | None = None
    faults: list = field(default_factory=list)  # each actuator fault declared (sim/faults.py): actuator, kind, t_s, declared_t_s, limits_left
    fault_verdict: str | None = None  # said before T when no plan within the reduced limits reaches the dock
    usbl: dict | None = None  # the USBL's pings, fixes, losses by cause, outliers and the DS filter's outcomes (sim/ds_tracker.py)

    def to_json(self) -> dict:
        """Plain JSON: infinities (no no-fly zones, a diverged run) become null."""
        return _finite_or_null(asdict(self))


def _finite_or_null(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite_or_null(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_finite_or_null(v) for v in value]
    return value


@dataclass
class RunLog:
    """Per control step arrays (K rows) and the plans, for the recording."""

    t: np.ndarray
    position: np.ndarray  # CG, NED
    quat: np.ndarray  # body orientation (w, x, y, z)
    euler: np.ndarray
    nu: np.ndarray  # relative to the water
    wp: np.ndarray
    reference: np.ndarray  # the plan's position at t
    command: np.ndarray  # (K, n_actuators): thrusts N, then fins rad
    thrust: np.ndarray  # (K, n_thrusters) delivered
    fins: np.ndarray  # (K, n_fins) delivered
    water: np.ndarray  # (K, 4): the true current at the CB (north, east), and the current the guidance saw
    path: np.ndarray  # the last plan's extended reference path (P, 3)
    plans: list  # (t, path) of every plan flown
    fixes: list  # (t, perceived DS position) of every USBL fix
    vehicle: VehicleParams  # what flew: actuator names (the columns above), hull dimensions
    lookout: Any = None  # the sonar watch (sim/lookout.py): pings and zones, when the vehicle has a sonar
    contacts: list = field(default_factory=list)  # (t, points (n, 3), forces on the vehicle (n, 3)) per physics step touching the dock


_WIDTHS = {"t": 1, "position": 3, "quat": 4, "euler": 3, "nu": 6, "wp": 3, "reference": 3}


class LogBuilder:
    """Rows appended into one array sized for the whole run (no per-step list growth), each
    written by the compiled `write_row` (sim/tick.py's compiled tick calls it with the
    arrays it holds); `build` hands out each field's columns."""

    def __init__(self, rows: int, vehicle: VehicleParams):
        self.vehicle = vehicle
        n_thrusters, n_fins = len(vehicle.thrusters), len(vehicle.fins.names)
        widths = {**_WIDTHS, "command": n_thrusters + n_fins, "thrust": n_thrusters, "fins": n_fins, "water": 4}
        edges = np.cumsum([0, *widths.values()]).tolist()
        self._columns = {k: slice(a, b) for k, a, b in zip(widths, edges[:-1], edges[1:], strict=True)}
        self.rows = np.zeros((rows, edges[-1]))
        self.n = 0

    def append(self, t: float, position, quat, euler, nu, wp, reference, command, thrust, fins, water) -> None:
        """One row; every argument but t a sequence of floats."""
        if self.n >= len(self.rows):
            raise IndexError(f"the log holds {len(self.rows)} rows")
        truth, rest = np.array((*position, *euler, *nu), dtype=float), [np.asarray(v, dtype=float) for v in (quat, wp, reference, command, thrust, fins, water)]
        write_row(self.rows, self.n, t, truth, *rest)
        self.n += 1

    def build(self, path: np.ndarray, plans: list, fixes: list, start: int = 0, lookout: Any = None, contacts: list | None = None) -> RunLog:
        """The rows from `start` to the last appended (views, not copies)."""
        rows = self.rows[start : self.n]
        fields = {k: rows[:, c] for k, c in self._columns.items()}
        fields["t"] = fields["t"][:, 0]
        return RunLog(path=path, plans=plans, fixes=fixes, vehicle=self.vehicle, lookout=lookout, contacts=contacts or [], **fields)


@compiled
def _put(row, c, part, lo, hi) -> int:
    """part[lo:hi] into row from column c; the next column."""
    for j in range(lo, hi):
        row[c] = part[j]
        c += 1
    return c


@compiled
def write_row(rows, i, t, truth, quat, wp, reference, command, thrust, fins, water) -> None:
    """Row i of the log (RunLog's fields in order): t, the true position, quat, Euler angles
    and nu (from `truth`: position, Euler angles, nu, ...), the traveling WP, the plan's
    position, the commands, the delivered thrusts, the fin angles and the water (4)."""
    if i >= rows.shape[0]:
        raise IndexError("the log is full")
    row = rows[i]
    row[0] = t
    c = _put(row, _put(row, _put(row, 1, truth, 0, 3), quat, 0, 4), truth, 3, 12)
    c = _put(row, _put(row, c, wp, 0, 3), reference, 0, 3)
    c = _put(row, _put(row, c, command, 0, len(command)), thrust, 0, len(thrust))
    _put(row, _put(row, c, fins, 0, len(fins)), water, 0, 4)
