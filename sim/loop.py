"""The SITL loop of the paper's Fig. 3 (Sec. 2.1, 5.2): plan, interpolate, traveling WP,
sliding-mode control, actuators, MuJoCo physics with the hydrodynamics callback, estimator.

    plan (IDVD) at t = 0 -> PCHIP to M evenly spaced nodes (one per control step) ->
    path extended past the DS -> every control step: estimate, WP, SMC, rate limits ->
    physics steps at the vehicle's timestep -> stop at exactly T (or on a collision with a
    no-fly zone or the seabed, or a physics divergence).

Online (Sec. 5.3, a scenario with [usbl]): every USBL fix of the DS re-plans from the
estimated state and the plan's controls at that instant over the remaining time
(Eq. 69), warm-started from the plan in force, which stays when the new solve fails.

The result holds Eq. (67)'s errors at T (the CG's distance from the DS position, the
heading error), docked or not, the smallest no-fly-zone clearance, the largest thrust,
saturation, control energy and the plan CPU time. The log holds every control step for
the recording. Contact with the funnel is allowed (it is what guides the vehicle in) and
counted.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import asdict, dataclass, field, replace

import mujoco
import numpy as np

from auvdock.errors import RunError

from ..control.smc import (
    ControlModel,
    Estimate,
    Setpoint,
    SlidingModeController,
    SMCGains,
)
from ..control.traveling_wp import TravelingWaypoint, extend_path
from ..guidance.interpolate import resample
from ..guidance.problem import ProblemError, wrap_angle
from ..guidance.propagate import DOCK_HEADING_DEG, DOCK_RADIUS_M
from .actuators import ActuatorCommander, steady_controls
from .estimator import Estimator, EstimatorNoise
from ..guidance.planners import make_planner
from .scenario import Scenario
from .usbl import Usbl
from .vehicle import HULL_RADIUS, THRUSTERS, load_vehicle
from .world import World



@dataclass(frozen=True)
class RunConfig:
    method: str = "idvd"
    nodes: int = 50
    control_rate: float = 50.0  # Hz
    noise: EstimatorNoise = field(default_factory=EstimatorNoise)
    seed: int = 0
    uncertainty: dict = field(default_factory=dict)  # coefficient group -> scale factor
    thrust_mode: str = "force"
    extension: float = 6.0  # m of DS centreline appended to the path
    gains: SMCGains = field(default_factory=SMCGains)


@dataclass
class RunResult:
    scenario: str
    method: str
    docked: bool
    drho_m: float
    dpsi_deg: float
    t_final_s: float
    ended: str  # "arrival time", "collision", "diverged"
    message: str
    min_clearance_m: float
    max_abs_thrust: float
    saturation_fraction: float  # largest share of control steps any thruster spent at its limit
    fin_saturation_fraction: float  # the same for the fins
    max_roll_deg: float
    max_pitch_deg: float
    control_energy: float  # integral of the squared thrusts, N^2 s
    dock_contacts: int
    replans: int
    plan_cpu_time_s: list
    plan_status: list
    dock_fixes: list  # [t, x, y, z] of each USBL fix (empty offline)
    final_position: list
    rrd: str | None = None

    def to_json(self) -> dict:
        """Plain JSON: infinities (no no-fly zones, a diverged run) become null."""
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in asdict(self).items()}


@dataclass
class RunLog:
    """Per control step arrays (K rows) and the plan, for the recording."""

    t: np.ndarray
    position: np.ndarray  # CG, NED
    quat: np.ndarray  # body orientation (w, x, y, z)
    euler: np.ndarray
    nu: np.ndarray  # relative to the water
    wp: np.ndarray
    reference: np.ndarray  # the plan's position at t
    command: np.ndarray  # (K, 9): thrusts N, fins rad
    thrust: np.ndarray  # (K, 5) delivered
    fins: np.ndarray  # (K, 4) delivered
    path: np.ndarray  # the last plan's extended reference path (P, 3)
    plans: list  # (t, path) of every plan flown
    fixes: list  # (t, perceived DS position) of every USBL fix


def control_model(world) -> ControlModel:
    """What the controller knows of the vehicle: the nominal (unscaled) 6-DOF table."""
    P = load_vehicle()
    c = P.coef
    g = world.params.geometry
    x_of = dict(zip(THRUSTERS, (p[0] for p in g.thruster_pos)))
    k_fin = 0.5 * c["Yuudr"]
    x_fin = float(np.mean([p[0] for p in g.fin_pos]))
    r_fin = float(np.mean([math.hypot(p[1], p[2]) for p in g.fin_pos]))
    return ControlModel(
        m_u=P.m - c["Xudot"],
        m_w=P.m - c["Zwdot"],
        I_r=P.I_cg[2] - c["Nrdot"],
        Xu=c["Xu"],
        Xuu=c["Xuu"],
        Zw=c["Zw"],
        Zww=c["Zww"],
        Nr=c["Nr"],
        Nrr=c["Nrr"],
        B_minus_W=P.B_minus_W,
        Muw=(c["Xudot"] - c["Zwdot"]) + c["Muwl"] + 2.0 * k_fin * x_fin,
        Muuds=-x_fin * (-2.0 * k_fin),
        Kfin=4.0 * r_fin * k_fin,
        x_lat=(x_of["lat_fore"], x_of["lat_aft"]),
        x_vert=(x_of["vert_fore"], x_of["vert_aft"]),
        main_max=P.thrusters["main_max"],
        tunnel_max=P.thrusters["tunnel_max"],
        fin_max=P.fins["max"],
    )


class _Plan:
    """A plan in force from control step k0: its reference at one node per control step,
    the path extended past the (perceived) DS along the DS heading, and the traveling WP
    on it. `problem` gives the guidance model and the heading (a USBL fix moves neither)."""

    def __init__(self, traj, k0: int, K: int, problem, cfg: RunConfig):
        n = K - k0 + 1
        self.traj, self.k0 = traj, k0
        self.ref = resample(traj, n)
        self.du, _, self.dr = problem.model.accelerations(*self.ref.states[:, 4:7].T, *self.ref.controls.T)
        self.path = extend_path(self.ref.states[:, :3], problem.xf[3], cfg.extension)
        self.twp = TravelingWaypoint(self.path, cfg.gains.lookahead)
        self.last = n - 1
        # per-node lists for the per-step lookups (Python floats are faster than numpy scalars)
        st = self.ref.states
        self._s = self.twp.arclength[:n].tolist()
        self._u, self._psi, self._r = st[:, 4].tolist(), st[:, 3].tolist(), st[:, 6].tolist()
        self._du, self._dr = self.du.tolist(), self.dr.tolist()

    def setpoint(self, k: int, est: Estimate) -> tuple[Setpoint, np.ndarray]:
        j = min(k - self.k0, self.last)
        pos = est.position
        wp = self.twp.update(pos)
        s_v = self.twp.nearest_arclength(pos)
        kv = min(max(bisect.bisect_right(self._s, s_v) - 1, 0), self.last - 1)  # plan node at the vehicle's place
        fv = min(max((s_v - self._s[kv]) / max(self._s[kv + 1] - self._s[kv], 1e-12), 0.0), 1.0)
        on_plan = s_v < self._s[-1]
        psi_n, r_n, dr_n = self._psi, self._r, self._dr
        here, _, _ = self.twp.point_at(s_v)
        hx, hy, _ = here.tolist()
        x, y, _ = pos.tolist()
        psi = float(est.euler[2])
        wx, wy, _ = wp.tolist()
        sp = Setpoint(
            wp=wp,
            chord=math.atan2(wy - hy, wx - hx),
            u_ref=self._u[j],
            du_ref=self._du[j],
            s_error=self._s[j] - s_v,
            cross=(y - hy) * math.cos(psi) - (x - hx) * math.sin(psi),
            psi_ref=(1 - fv) * psi_n[kv] + fv * psi_n[kv + 1],
            r_ref=(1 - fv) * r_n[kv] + fv * r_n[kv + 1] if on_plan else 0.0,
            dr_ref=(1 - fv) * dr_n[kv] + fv * dr_n[kv + 1] if on_plan else 0.0,
        )
        return sp, self.ref.states[j, :3]

    def controls_at(self, k: int) -> np.ndarray:
        return self.ref.controls[min(k - self.k0, self.last)]


def run(scenario: Scenario, cfg: RunConfig = RunConfig()) -> tuple[RunResult, RunLog]:
    """One SITL run. With a [usbl] section the DS position is known only through fixes
    every `period` s, each followed by a re-plan from the current state (Eq. 69); a failed
    re-plan leaves the previous plan in force, and the result says so."""
    problem = scenario.problem
    solve = make_planner(cfg.method, cfg.nodes, problem)[0].solve
    rng = np.random.default_rng(cfg.seed + 7919)
    usbl = Usbl(scenario.usbl, problem.xf[:3], rng) if scenario.usbl is not None else None

    params = load_vehicle().scaled(cfg.uncertainty) if cfg.uncertainty else None
    world = World(
        dock=scenario.dock,
        obstacles=[(o.center, o.radius) for o in problem.obstacles],
        seabed_depth=scenario.seabed_depth if math.isfinite(scenario.seabed_depth) else None,
        current=problem.current,
        params=params,
        thrust_mode=cfg.thrust_mode,
    )
    dt = world.model.opt.timestep
    n_sub = max(1, int(round(1.0 / (cfg.control_rate * dt))))
    dt_c = n_sub * dt
    n_phys = int(round(problem.T / dt))
    K = int(math.ceil(n_phys / n_sub))

    # the first plan, from the start (and the first USBL fix in the online scenario)
    fixes = []
    planned = problem
    if usbl is not None:
        fixes.append((0.0, usbl.fix(problem.x0[:3])))
        planned = replace(problem, xf=(*fixes[0][1], *problem.xf[3:]))
    traj = solve(planned)
    plan_times, plan_status = [traj.cpu_time_s], [traj.status]
    if not traj.success:
        raise RunError(f"plan failed and no earlier plan exists: {traj.status}")
    plan = _Plan(traj, 0, K, problem, cfg)
    plans = [(0.0, plan.path)]
    every = int(round(scenario.usbl.period / dt_c)) if usbl is not None else 0
    last_fix = K - int(math.ceil(scenario.usbl.min_remaining / dt_c)) if usbl is not None else 0

    # start in the plan's steady motion: CG at x0, level, u0 through the water
    x0 = problem.x0
    rg = np.asarray(world.params.rg)
    world.set_state(np.asarray(x0[:3]) - rg, (0.0, 0.0, x0[3]), (x0[4], 0.0, x0[5], 0.0, 0.0, x0[6]))
    commander = ActuatorCommander(world, dt_c)
    commander.start_from(steady_controls(world, float(traj.controls[0, 0])))
    smc = SlidingModeController(control_model(world), cfg.gains)
    estimator = Estimator(world, cfg.noise, cfg.seed, dt_c)
    nfz = [(np.asarray(o.center), o.radius) for o in problem.obstacles]
    geom_kind = {}
    for i in range(world.model.ngeom):
        name = world.model.geom(i).name
        geom_kind[i] = "nfz" if name.startswith("nfz_") else ("dock" if name.startswith("dock_") else name)

    log = {k: [] for k in ("t", "position", "quat", "euler", "nu", "wp", "reference", "command", "thrust", "fins")}
    ended, message = "arrival time", "reached the arrival time T"
    min_clear, energy, dock_contacts, replans = math.inf, 0.0, 0, 0
    d = world.data
    body = world.model.body("auv").id
    steps_done = 0
    wp = np.asarray(x0[:3], dtype=float)
    with world.physics():
        for k in range(K):
            truth, est = estimator.estimate()
            if every and k > 0 and k % every == 0 and k <= last_fix:
                t_fix = k * dt_c
                fixes.append((t_fix, usbl.fix(truth.position)))
                new, status = _replan(solve, problem, plan, k, K, dt_c, est, fixes[-1][1])
                plan_status.append(status)
                if new is not None:
                    plan_times.append(new.cpu_time_s)
                    if new.success:
                        plan = _Plan(new, k, K, problem, cfg)
                        plans.append((t_fix, plan.path))
                        replans += 1
            sp, ref_pos = plan.setpoint(k, est)
            wp = sp.wp
            thrust, fins, _ = smc.command(est, sp)
            cmd = commander.apply(thrust, fins)
            _log_step(log, k * dt_c, d, truth, wp, ref_pos, cmd, commander)
            n = min(n_sub, n_phys - steps_done)
            world.step(n)
            steps_done += n
            energy += sum(f * f for f in commander.actual_thrusts()) * n * dt
            if not np.all(np.isfinite(d.qpos)) or d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0:
                ended, message = "diverged", f"physics diverged (non-finite state) at t = {steps_done * dt:.2f} s"
                break
            hit = None
            for c in d.contact[: d.ncon] if d.ncon else ():
                a, b = geom_kind[c.geom1], geom_kind[c.geom2]
                other = b if c.geom1 in world.vehicle_geoms else a
                if other == "dock":
                    dock_contacts += 1
                elif other in ("nfz", "seabed"):
                    hit = other
            pos = d.xipos[body]
            for center, radius in nfz:
                min_clear = min(min_clear, float(np.linalg.norm(pos - center)) - radius - HULL_RADIUS)
            if hit:
                ended = "collision"
                message = f"collision with {'a no-fly zone' if hit == 'nfz' else 'the seabed'} at t = {steps_done * dt:.2f} s"
                break

    t_final = steps_done * dt
    truth = Estimate(*(np.zeros(3),) * 4)
    finite = ended != "diverged"
    if finite:
        truth = estimator.true_state()
        _log_step(log, t_final, d, truth, wp, plan.ref.states[-1, :3], commander.last, commander)
    pos = truth.position
    drho = float(np.linalg.norm(pos - np.asarray(problem.xf[:3]))) if finite else math.inf
    dpsi = math.degrees(abs(float(wrap_angle(truth.euler[2] - problem.xf[3])))) if finite else math.inf
    arr = {k: np.array(v) for k, v in log.items()}
    docked = ended == "arrival time" and drho <= DOCK_RADIUS_M and dpsi <= DOCK_HEADING_DEG
    result = RunResult(
        scenario=scenario.name,
        method=cfg.method,
        docked=bool(docked),
        drho_m=drho,
        dpsi_deg=dpsi,
        t_final_s=t_final,
        ended=ended,
        message=message,
        min_clearance_m=min_clear if nfz else math.inf,
        max_abs_thrust=float(np.max(np.abs(arr["thrust"]))) if len(arr["thrust"]) else 0.0,
        saturation_fraction=float(np.max(commander.saturated[:5]) / max(1, len(arr["t"]) - 1)),
        fin_saturation_fraction=float(np.max(commander.saturated[5:]) / max(1, len(arr["t"]) - 1)),
        max_roll_deg=float(np.degrees(np.max(np.abs(arr["euler"][:, 0])))),
        max_pitch_deg=float(np.degrees(np.max(np.abs(arr["euler"][:, 1])))),
        control_energy=energy,
        dock_contacts=dock_contacts,
        replans=replans,
        plan_cpu_time_s=plan_times,
        plan_status=plan_status,
        dock_fixes=[[t, *(float(v) for v in p)] for t, p in fixes],
        final_position=[float(v) for v in pos],
    )
    runlog = RunLog(path=plan.path, plans=plans, fixes=fixes, **arr)
    return result, runlog


def _replan(solve, problem, plan, k, K, dt_c, est: Estimate, dock_fix):
    """Eq. (69): re-pose the problem from the estimated state and the plan's controls now,
    towards the new DS fix, over the remaining time; warm-started from the plan in force.
    Returns (trajectory or None, status line)."""
    x0 = (*est.position, est.euler[2], est.nu[0], est.v_ground[2], est.nu[5])
    try:
        new_problem = replace(problem, x0=x0, xf=(*dock_fix, *problem.xf[3:]), T=(K - k) * dt_c, T0=tuple(plan.controls_at(k)))
    except ProblemError as err:
        return None, f"t = {k * dt_c:.1f} s: re-plan not posed ({err}); previous plan kept"
    traj = solve(new_problem, plan.traj)
    if not traj.success:
        return traj, f"t = {k * dt_c:.1f} s: re-plan failed ({traj.status}); previous plan kept"
    return traj, f"t = {k * dt_c:.1f} s: {traj.status}"


def _log_step(log, t, d, truth: Estimate, wp, ref_pos, cmd, commander) -> None:
    log["t"].append(t)
    log["position"].append(truth.position)
    log["quat"].append(d.qpos[3:7].copy())
    log["euler"].append(truth.euler)
    log["nu"].append(truth.nu)
    log["wp"].append(wp)
    log["reference"].append(ref_pos)
    log["command"].append(cmd)
    log["thrust"].append(commander.actual_thrusts())
    log["fins"].append(d.act[5:9].copy())
