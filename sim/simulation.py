"""One SITL run of the paper's Fig. 3 (Sec. 2.1, 5.2), stepped one control tick at a time.

    plan (IDVD) at t = 0 -> PCHIP to one node per control step -> path extended past the
    DS -> every control tick: estimate, (USBL fix and re-plan), traveling WP, SMC,
    actuator rate limits and saturation -> physics steps at the vehicle's timestep ->
    monitor -> at exactly T the terminal phase (sim/terminal.py: homing into the funnel
    until captured, missed or a timeout), or the end with `RunConfig(terminal=False)`
    (and on a collision with a no-fly zone or the seabed, or a physics divergence).

`Simulation(scenario, config)` builds the parts (defaults as below), each of which may
be handed in instead: the planner (anything with `solve(problem, warm)`), the world (the
MuJoCo vehicle and scene), the estimator and the controller. `step()` advances one
control tick, `run()` steps to the end and returns `result()`, and `log()` holds every
tick for the recording. Observers (`observers=[f]`) are called after every tick with the
simulation, which is how a live viewer is fed.

The result holds Eq. (67)'s errors at T (`guidance.propagate.arrival_error`: the CG's
distance from the true DS position and the heading error), docked or not, the smallest
no-fly-zone clearance, the largest thrust, saturation, control energy and a record of
every plan. Contact with the funnel is allowed (it is what guides the vehicle in): near
the dock the physics is stepped one step at a time and every contact is accounted
(sim/contact.py). After T: the terminal outcome (captured, overspeed, bounced, missed,
timeout), the capture time after T and the contact figures.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from ..control.smc import ControlModel, Estimate, SlidingModeController, SMCGains
from ..guidance.planners import make_planner
from ..guidance.propagate import arrival_error
from .active_plan import ActivePlan
from .actuators import ActuatorCommander
from .contact import DockContacts
from .current_estimator import CurrentEstimatorSettings, CurrentKnowledge
from .estimator import Estimator, EstimatorNoise
from .faults import GUIDANCE_ROWS, Fault, FaultSchedule, reduced_limits
from .lookout import Lookout
from .monitor import Monitor
from .plan_manager import PlanManager
from .results import LogBuilder, RunLog, RunResult
from .scenario import Scenario
from .terminal import TerminalPhase
from .tick import MISSED, SATURATED, actuate, bind, setpoint_buffer, tick
from .vehicle import load_vehicle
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
    current_estimator: CurrentEstimatorSettings = field(default_factory=CurrentEstimatorSettings)  # its filter and re-plan trigger
    terminal: bool = True  # the terminal phase after T (False: the run ends at T, the paper's test)


def build_world(scenario: Scenario, config: RunConfig, **kw) -> World:
    """The MuJoCo scene of a scenario: its vehicle (the coefficients scaled by the config's
    uncertainty), the funnel, the no-fly zones, the uncharted hazards, the seabed and the current."""
    params = load_vehicle(scenario.vehicle)
    return World(
        dock=scenario.dock,
        obstacles=[(o.center, o.radius) for o in scenario.problem.obstacles],
        hazards=scenario.hazards,
        seabed_depth=scenario.seabed_depth if math.isfinite(scenario.seabed_depth) else None,
        current=scenario.water.field(config.seed, scenario.problem.T),
        params=params.scaled(config.uncertainty) if config.uncertainty else params,
        thrust_mode=config.thrust_mode,
        **kw,
    )


class Simulation:
    """One SITL run, stepped one control tick at a time."""

    def __init__(
        self,
        scenario: Scenario,
        config: RunConfig = RunConfig(),
        *,
        planner=None,
        world: World | None = None,
        estimator: Estimator | None = None,
        controller: SlidingModeController | None = None,
        observers: Sequence[Callable[[Simulation], None]] = (),
    ):
        self._wall0 = time.perf_counter()
        self.scenario, self.config = scenario, config
        problem = scenario.problem
        self.world = world if world is not None else build_world(scenario, config)
        if estimator is not None and estimator.world is not self.world:
            raise ValueError("the estimator handed in must read the simulation's world")
        dt = self.world.model.opt.timestep
        self.n_sub = max(1, int(round(1.0 / (config.control_rate * dt))))
        self.dt, self.dt_c = dt, self.n_sub * dt
        self.n_phys = int(round(problem.T / dt))
        self.K = int(math.ceil(self.n_phys / self.n_sub))
        self.K_terminal = int(math.ceil(scenario.terminal.timeout / self.dt_c)) + 1 if config.terminal else 0
        planner = planner if planner is not None else make_planner(config.method, config.nodes, problem)[0]
        if estimator is None:
            estimator = Estimator(self.world, config.noise, config.seed, self.dt_c, scenario.navigation, scenario.seabed_depth)
        self.estimator = estimator
        self._place()
        self.water = CurrentKnowledge(scenario.water.known, self.world.params.rg, self.dt_c, config.current_estimator)
        self._varying = not (scenario.water.known and scenario.water.model == "constant")  # else the problem's current is the truth
        if not self._varying:
            self.water.seen = (float(problem.current[0]), float(problem.current[1]))
        first = replace(scenario, problem=replace(problem, current=self._see_current_at_start())) if self._varying else scenario
        sigma = math.hypot(self.estimator.noise.position, self.estimator.noise.position_bias)
        plans = (self.K, self.dt_c, config.seed, config.extension, config.gains.lookahead, sigma, self.world, self.estimator.noise.position)
        self.plans = PlanManager(first, planner, *plans)
        self.water.plan_made(0.0)
        self.controller = controller if controller is not None else SlidingModeController(ControlModel.from_vehicle(self.world.params.nominal()), config.gains)
        self.commander = ActuatorCommander(self.world, self.dt_c)
        # the faults to come and the healthy allocation; each fault declared: when, and the plan limits left
        self.faults, self._healthy = FaultSchedule(scenario.faults), self.controller.m.thrusters
        self.fault_records: list[dict] = []
        self.monitor = Monitor(self.world)
        self.lookout = Lookout(self.world, scenario, config.seed, self.dt_c) if scenario.sonar is not None else None
        self.contacts = DockContacts(self.world, scenario.dock)
        self.terminal: TerminalPhase | None = None  # from T on (the handover: _control)
        self._truth_T: Estimate | None = None  # the true state at T: Eq. (67) is judged on it
        self.observers = list(observers)
        self._n_thrusters = len(self.world.params.thrusters)
        self._quat, self._fin_angles = self.world.data.qpos[3:7], self.world.data.act[self._n_thrusters :]  # views, logged every tick
        self._log = LogBuilder(self.K + self.K_terminal + 1, self.world.params)
        self.k, self.steps_done = 0, 0
        self.ended: tuple[str, str] | None = None
        self._wp: Sequence[float] | np.ndarray = tuple(float(v) for v in problem.x0[:3])  # the last tick's traveling WP
        self._start_motion()
        self._compiled_parts()

    def _compiled_parts(self) -> None:
        """What the compiled tick (sim/tick.py) reads besides the objects' own arrays: the
        setpoint's array, the water (true current north, east, the current seen, 1.0 when the
        guidance is given it) and the MjData's views. Only this module's own controller,
        commander and estimator classes fly it (a subclass handed in may change a method)."""
        d = self.world.data
        self._sp = setpoint_buffer()
        self._sp_wp = self._sp[:3]
        self._water = np.zeros(5)
        self._water_moves = self._varying or not self.world.field.uniform
        self._fill_water()
        self._ctrl, self._act, self._qpos, self._xpos = d.ctrl, d.act, d.qpos, d.xpos[self.contacts.body]
        parts = (type(self.controller), type(self.commander), type(self.estimator))
        self._compiled = parts == (SlidingModeController, ActuatorCommander, Estimator)

    def _fill_water(self) -> None:
        c, seen = self.estimator.true_current, self.water.seen
        self._water[:] = (c[0], c[1], seen[0], seen[1], 1.0 if self._varying else 0.0)

    def _place(self) -> None:
        """The start: CG at x0, level, u0 through the water."""
        x0 = self.scenario.problem.x0
        rg = np.asarray(self.world.params.rg)
        self.world.set_state(np.asarray(x0[:3]) - rg, (0.0, 0.0, x0[3]), (x0[4], 0.0, x0[5], 0.0, 0.0, x0[6]))

    def _see_current_at_start(self) -> tuple[float, float]:
        """The current the first plan is posed with: the truth at the start if the scenario
        says it is known, else the current estimator's first measurement (one navigation
        solution, drawn before the mission clock starts)."""
        truth = self.estimator.true_state()
        est = truth if self.water.known else self.estimator.estimate()[1]
        return self.water.update(self.estimator.true_current[:2], est)

    def _start_motion(self) -> None:
        """The plan's steady motion at t = 0 (placed by `_place`): its thrusts delivered."""
        x0 = self.scenario.problem.x0
        self.commander.start_from(self.controller.trim(float(self.plans.current.controls_at(0)[0])), (x0[4], 0.0, x0[5]))

    @property
    def t(self) -> float:
        return self.steps_done * self.dt

    @property
    def done(self) -> bool:
        return self.ended is not None

    def step(self) -> bool:
        """One control tick; False once the run has ended (then `result()` holds it)."""
        if self.ended is not None:
            return False
        k = self.k
        if self.faults.pending:
            self._declare(self.faults.due(k * self.dt_c))
        truth, est = self.estimator.estimate()
        if self.lookout is not None:
            self.lookout.watch(k, est, self.plans)
        if self._varying:
            self._watch_current(k, est)
        near = self._control(k, truth, est)
        n = self.n_sub if self.terminal is not None else min(self.n_sub, self.n_phys - self.steps_done)
        self._physics(n, near)
        self.k = k + 1
        ended = self.monitor.after_step(self.steps_done * self.dt, self.commander, n * self.dt)
        if ended is None and self.terminal is not None:
            ended = self.terminal.judge(self.steps_done * self.dt, self.contacts.count > 0)
            self.ended = ended
        elif ended is None and self.steps_done >= self.n_phys:
            self._arrive()
        else:
            self.ended = ended
        if self.ended is not None:
            self._finish()
        for observer in self.observers:
            observer(self)
        return self.ended is None

    def _watch_current(self, k: int, est) -> None:
        """The current the guidance sees this tick (sim/current_estimator.py): every re-plan
        is posed with it, and a move past the threshold since the last re-plan asks for one."""
        plans, water, t = self.plans, self.water, k * self.dt_c
        water.update(self.estimator.true_current[:2], est)
        if water.moved(t):
            plans.revise("current", stale=True, current=water.seen)
        elif plans.pending or plans.due(k):  # a re-plan for another cause starts this tick
            plans.problem = replace(plans.problem, current=water.seen)
        else:
            return
        water.plan_made(t)

    def _declare(self, faults: list[Fault]) -> None:
        """Faults whose time has come: the actuators held (sim/faults.py), the controller
        told, the plan's limits reduced to what the thrusters left can give."""
        if not faults:
            return
        names, nt = self.world.params.actuator_names, self._n_thrusters
        thrusters, fins = {}, {}
        for fault in faults:
            i = names.index(fault.actuator)
            self.commander.hold(i, fault.value)
            if i < nt:
                thrusters[i] = fault.value
            else:
                fins[i - nt] = fault.value
        self.controller.declare(thrusters, fins)
        limits = reduced_limits(self.scenario.problem.limits, self._healthy, self.controller.m.thrusters)
        t = self.k * self.dt_c
        names_failed = ", ".join(f"{f.actuator} {f.kind}" for f in faults)
        for fault in faults:
            kept = {name: getattr(limits, name) for name in GUIDANCE_ROWS}
            self.fault_records.append({**fault.as_dict(self.world.params.fins.names), "declared_t_s": t, "limits_left": kept})
        if min(getattr(limits, name) for name in GUIDANCE_ROWS) <= 0.0:
            self._verdict = f"t = {t:.1f} s: {names_failed}: no thrust left on a control the plans need; the dock cannot be reached"
        else:
            self.plans.revise("fault", stale=True, limits=limits)  # the plan in force was made under the old limits

    _verdict: str | None = None  # a fault that leaves a control the plans need with no thrust

    def fault_verdict(self) -> str | None:
        """Said before T when, after a fault, no plan within the limits left reaches the dock:
        the fault's re-plan found none as posed (only a relaxed or least-violation one)."""
        if self._verdict is not None:
            return self._verdict
        for r in self.plans.records:
            if "fault" in r.cause.split("+") and not (r.flown and r.relaxation == "none" and r.admissible):
                return f"t = {r.t:.1f} s: after the fault no plan within the limits left reaches the dock by T ({r.status})"
        return None

    def _control(self, k: int, truth, est) -> bool:
        """The handover, in one place: the plan in force (and its re-plans) up to T, the
        terminal homing law (sim/terminal.py) after; then the control law, the actuators and
        the log row. On a plan in force the compiled tick does it (sim/tick.py), else (a hold,
        the terminal phase, the tick's rare paths) the objects' methods. Whether the vehicle
        is within reach of the dock (DockContacts.near)."""
        if self.terminal is None:
            self.plans.on_tick(k, truth, est, self.estimator.position_variance)
            if self.lookout is not None:
                self.lookout.after(k, est, self.plans)
            plan = self.plans.current
            if self._compiled and type(plan) is ActivePlan:
                near = self._tick(plan, k, est)
                if near is not None:
                    return near
            sp, ref_pos = plan.setpoint(k, est, self.water.seen if self._varying else None)
        else:
            sp, ref_pos = self.terminal.setpoint(k, est), self._ref_T
        self._wp = sp.wp
        thrust, fins, _ = self.controller.command(est, sp)
        cmd = self.commander.apply(thrust, fins, est.nu)
        self._record(k * self.dt_c, truth, ref_pos, cmd)
        return self.contacts.near()

    def _tick(self, plan: ActivePlan, k: int, est) -> bool | None:
        """The compiled tick on the plan in force (sim/tick.py); None when the path ahead
        misses the traveling WP's sphere (nothing done: the objects' methods fly the tick)."""
        c, cm, log = self.controller, self.commander, self._log
        if plan is not self._bound[0] or c.numbers is not self._bound[1]:
            self._bind(plan)
        if self._water_moves:
            self._fill_water()
        if cm.speed_mode:
            cm.advance_of(est.nu)
        i, t = log.n, k * self.dt_c
        flag = tick(self._words, i, t, k)
        if flag == MISSED:
            return None
        if flag == SATURATED:
            c.out[: c.n_thrusters] = c.redistributed()
            flag = actuate(self._words, i, t, k)
        log.n = i + 1
        self._wp = self._sp_wp
        return flag == 1

    _bound: tuple = (None, None)  # the plan and the controller's numbers `_words` holds

    def _bind(self, plan: ActivePlan) -> None:
        """The compiled tick's words (sim/tick.py's `bind`) for the plan in force and the
        controller's numbers now; the objects keep the arrays alive, `_bound` the two that change."""
        c, m, cm, twp = self.controller, self.controller.m, self.commander, plan.twp
        self._words = bind(
            rows=self.estimator.rows, nodes=plan.nodes, path=twp.table, twp=twp.state, plan=plan.state, water=self._water,
            numbers=c.numbers, thrust_table=m.thrusters.table, fin_table=m.fins.table, out=c.out, sp=self._sp,
            commander=cm.table, thrusts=cm.thrusts, ctrl=self._ctrl, act=self._act, qpos=self._qpos, log=self._log.rows,
            xpos=self._xpos, bounds=self.contacts.bounds,
        )  # fmt: skip
        self._bound = (plan, c.numbers)

    def _physics(self, n: int, near: bool) -> None:
        """n physics steps in the physics context (the hydrodynamics callback only while this
        world is stepped), entered here unless `run` holds it for the whole flight; `near`:
        the vehicle within reach of the dock."""
        if self._in_physics:
            self._advance(n, near)
            return
        with self.world.physics():
            self._advance(n, near)

    def _advance(self, n: int, near: bool) -> None:
        """n physics steps; within reach of the dock one at a time, each one's contacts accounted."""
        if near:
            for _ in range(n):
                self.world.step(1)
                self.steps_done += 1
                self.contacts.after_step(self.t)
        else:
            self.world.step(n)
            self.steps_done += n

    def _arrive(self) -> None:
        """At T: Eq. (67)'s state, then the terminal phase (or the end without one)."""
        self._truth_T = self.estimator.true_state()
        self._ref_T = tuple(self.plans.current.end)  # where the reference in force at T ends
        if not self.config.terminal:
            self.ended = ("arrival time", "reached the arrival time T")
            return
        c, w = self.config, self.world
        self.terminal = TerminalPhase(w, self.scenario.dock, self.scenario.terminal, self.plans.ds, self.t, c.seed, self.dt_c, c.gains.lookahead, w.nose_x)
        self.ended = self.terminal.judge(self.t, self.contacts.count > 0)

    _in_physics = False  # `run` holds the world's physics context

    def run(self) -> RunResult:
        """Step to the end; the result. The world's physics context (World.physics: the
        hydrodynamics callback installed, MuJoCo's warnings into World.warnings) is entered
        once for the whole flight rather than every tick (1-2 us a tick of five MuJoCo
        calls): the callback is process-wide, so nothing a tick runs (the planner, the
        sensors, the observers) may compile a MuJoCo model meanwhile (sim/hydrodynamics.py),
        which none of them does; `step()` alone enters the context around each tick's physics."""
        with self.world.physics():
            self._in_physics = True
            try:
                while self.step():
                    pass
            finally:
                self._in_physics = False
        return self.result()

    def _record(self, t: float, truth, reference, command) -> None:
        quat, fins = self._quat.tolist(), self._fin_angles.tolist()
        water = (*self.estimator.true_current[:2], *self.water.seen)
        self._log.append(t, truth.position, quat, truth.euler, truth.nu, self._wp, reference, command, self.commander.actual_thrusts(), fins, water)

    def _finish(self) -> None:
        assert self.ended is not None
        if self.ended[0] != "diverged":
            self._truth = self.estimator.true_state()
            self._record(self.t, self._truth, tuple(self.plans.current.end), self.commander.last)
        self._wall = time.perf_counter() - self._wall0

    def _current_figures(self, log: RunLog) -> dict:
        return {**current_figures(log, self.scenario.water.model, self.water.known), "replans_by_cause": _causes(self.plans.records[1:])}

    def log(self, start: int = 0) -> RunLog:
        """Every control tick logged so far (from row `start`), the plans flown and the fixes."""
        return self._log.build(self.plans.current.path, self.plans.flown, self.plans.fixes, start, self.lookout, self.contacts.frames)

    def result(self) -> RunResult:
        """The run's figures (the run must have ended)."""
        if self.ended is None:
            raise RuntimeError("the run has not ended: step() it to the end first")
        ended, message = self.ended
        log, problem, c = self.log(), self.scenario.problem, self.commander
        finite = ended != "diverged"
        drho, dpsi, within = math.inf, math.inf, False
        at_T = self._truth_T if self._truth_T is not None else (self._truth if finite else None)
        if at_T is not None:
            err = arrival_error(at_T.position, float(at_T.euler[2]), problem)
            drho, dpsi, within = err.drho_m, err.dpsi_deg, err.within(self.scenario.dock.tolerance)
        steps = max(1, len(log.t) - 1)
        nt = self._n_thrusters
        return RunResult(
            scenario=self.scenario.name,
            method=self.config.method,
            docked=bool(self._truth_T is not None and within),
            drho_m=drho,
            dpsi_deg=dpsi,
            t_final_s=self.t,
            ended=ended,
            message=message,
            min_clearance_m=self.monitor.min_clearance,
            max_abs_thrust=float(np.max(np.abs(log.thrust))) if len(log.t) else 0.0,
            saturation_fraction=float(np.max(c.saturated[:nt]) / steps),
            fin_saturation_fraction=float(np.max(c.saturated[nt:]) / steps),
            max_roll_deg=float(np.degrees(np.max(np.abs(log.euler[:, 0])))),
            max_pitch_deg=float(np.degrees(np.max(np.abs(log.euler[:, 1])))),
            control_energy=self.monitor.energy,
            dock_contacts=self.contacts.count,
            replans=max(len(self.plans.flown) - 1, 0),  # the first plan is not a re-plan (none flown: a hold from the start)
            plan_cpu_time_s=[r.cpu_time_s for r in self.plans.records if r.posed],
            plan_status=[r.status for r in self.plans.records],
            dock_fixes=[[t, *(float(v) for v in p)] for t, p in self.plans.fixes],
            final_position=[float(v) for v in self._truth.position] if finite else [math.nan] * 3,
            plans=[vars(r).copy() for r in self.plans.records],
            hazard_clearance_m=list(self.monitor.hazard_clearance),
            **(self.lookout.report(self.plans.records) if self.lookout is not None else {}),
            **self._current_figures(log),
            aim_error_m=self.plans.aim_error,
            fallback=self.plans.fallback or (self.lookout.fallback if self.lookout is not None else None),
            host_dependent=self.plans.policy.cpu_deadline_s is not None,
            **self._terminal_figures(),
            wall_s=self._wall,
            realtime_factor=self.t / self._wall if self._wall > 0 else math.inf,
            faults=list(self.fault_records),
            fault_verdict=self.fault_verdict(),
            usbl=self.plans.tracker.summary() if self.plans.tracker is not None else None,
        )

    def _terminal_figures(self) -> dict:
        """The terminal outcome and the contact figures (RunResult's fields of the same names)."""
        c, term = self.contacts, self.terminal
        first = c.first if c.first is not None else (math.nan, math.nan, math.nan)
        return {
            "position_at_T": [float(v) for v in self._truth_T.position] if self._truth_T is not None else [],
            "outcome": term.outcome if term is not None else None,
            "captured": term is not None and term.outcome == "captured",
            "capture_time_s": term.capture_time if term is not None else math.nan,
            "latch_speed_m_s": term.latch_speed if term is not None else math.nan,
            "homing_frames": term.sensor.frames if term is not None else 0,
            "first_contact_t_s": first[0],
            "first_contact_speed_m_s": first[1],
            "first_contact_angle_deg": first[2],
            "peak_contact_force_N": c.peak_force,
            "contact_time_s": c.time_s,
            "max_penetration_m": c.max_penetration,
        }


def current_figures(log: RunLog, model: str, known: bool, window: float = 60.0) -> dict:
    """The run JSON's current figures: the model, whether the guidance was told the truth, and
    the error of the current it saw (the estimate) against the true current at the vehicle,
    RMS over the last `window` s and worst over the run (m/s, horizontal)."""
    err = np.hypot(*(log.water[:, 2:4] - log.water[:, 0:2]).T) if len(log.t) else np.zeros(0)
    last = err[log.t >= log.t[-1] - window] if len(err) else err
    return {
        "current_model": model,
        "current_known": known,
        "current_error_rms_mps": float(np.sqrt(np.mean(last**2))) if len(last) else math.nan,
        "current_error_max_mps": float(np.max(err)) if len(err) else math.nan,
    }


def _causes(records) -> dict:
    """Re-plans asked for, per cause (a record asked for by several causes counts for each)."""
    out: dict = {}
    for r in records:
        for cause in r.cause.split("+"):
            out[cause] = out.get(cause, 0) + 1
    return out


def run(scenario: Scenario, config: RunConfig = RunConfig(), **parts) -> tuple[RunResult, RunLog]:
    """One SITL run to the end: (result, log). `parts` are handed to `Simulation`."""
    sim = Simulation(scenario, config, **parts)
    return sim.run(), sim.log()
