"""One 120 s offline docking run (plan, SITL loop, result) to T alone (the paper's run,
`RunConfig(terminal=False)`), with the terminal phase into the funnel after T (the
default), and with the Rerun recording, beside the bare physics of the run to T: the vehicle stepped with the run's
own commands (MuJoCo and the hydrodynamics callback, no controller, estimator, planner
or log), so the loop's overhead is a ratio measured in the same process. One core.

Beside them, the same run in a `gauss_markov` and in a `grid` current (sim/current.py)
that flow as the constant one does (a Gauss-Markov process of one-sigma 1e-9 m/s; a grid
of 16 x 8 x 7 samples all equal to it): the same flight to 1e-8 m, so the difference is
what the varying current's machinery costs (the field sampled at the vehicle every
physics step, the truth and the current estimator every control tick, the re-plan
trigger), not a different flight or its re-plans.

    python benchmarks/bench_run.py [--repeat 7] [--sonar | --currents]

Then the forward-looking sonar's cost at its default rate (sim/sonar.py, 5 Hz): the
offline run without and with a `[sonar]` (no hazards: the same flight, so the difference
is the sonar's pings and the zone map's work on the dock's and seabed's returns), and the
built-in `hazards` run with the CPU of the sonar watch itself (`Lookout.ping`: ray casting,
noise, the returns to zones, the ping's log) timed inside the same run. `--sonar` prints
only these. `--currents` prints only the varying currents' CPU beside the constant's (the
three runs alone, each first in turn: many repeats at little cost, the ratio's noise on a
loaded host being the runs' own), and the Gauss-Markov run with its current unknown to the
guidance (the current estimator on: the same plan, a flight 2 cm different at T).

Wall time is wall time (time.perf_counter); CPU time (time.process_time) is printed
beside it because the host is shared. The repeats are interleaved (run, recording,
bare physics) so the three see the same load; the constant, Gauss-Markov and grid runs
take turns at going first, and their ratio is also given as the median of each repeat's.
The once-per-process costs of the compiled routines (sim/jit.py) are printed apart:
numba's import and the first run's extra time.
"""

import argparse
import dataclasses
import tempfile
import time
from pathlib import Path

import _onecore  # noqa: F401  (must precede numpy)
import numpy as np

_cpu0 = time.process_time()
import numba  # noqa: E402, F401  (timed: what the compiled routines cost a process)

_cpu_numba = time.process_time() - _cpu0

from auvdock.recording import write_recording  # noqa: E402
from auvdock.scenarios import load_scenario  # noqa: E402
from auvdock.sim import lookout  # noqa: E402
from auvdock.sim.current import CurrentSpec  # noqa: E402
from auvdock.sim.simulation import RunConfig, Simulation, run  # noqa: E402
from auvdock.sim.sonar_model import SonarModel  # noqa: E402


def varying_currents(scenario) -> dict:
    """The scenario in a Gauss-Markov and in a gridded current equal to its constant one."""
    c = scenario.problem.current
    axes = [np.arange(30.0, 190.0, 10.0), np.arange(30.0, 110.0, 10.0), np.arange(0.0, 31.0, 5.0)]
    samples = np.zeros((*(len(a) for a in axes), 3))
    samples[..., 0], samples[..., 1] = c
    return {
        "in a gauss_markov current": dataclasses.replace(scenario, current=CurrentSpec("gauss_markov", c, known=True, sigma=1e-9, direction_sigma=1e-9)),
        "in a grid current": dataclasses.replace(scenario, current=CurrentSpec("grid", known=True, grid=((30.0, 30.0, 0.0), (10.0, 10.0, 5.0), samples))),
    }


def bare_physics(scenario, config: RunConfig, commands: np.ndarray) -> tuple[float, float, np.ndarray, int]:
    """(wall s, CPU s, final position, physics steps) of the run's vehicle stepped with
    `commands`, one row per control tick, from the same start as the run."""
    sim = Simulation(scenario, config)  # the same world, start state and actuator lags
    world, ctrl, n_sub, left = sim.world, sim.world.data.ctrl, sim.n_sub, sim.n_phys
    with world.physics():
        wall, cpu = time.perf_counter(), time.process_time()
        for row in commands.tolist():
            ctrl[:] = row
            world.step(min(n_sub, left))
            left -= n_sub
        cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    return wall, cpu, world.data.xipos[world.model.body("auv").id].copy(), sim.n_phys


def timed(f, *args):
    wall, cpu = time.perf_counter(), time.process_time()
    out = f(*args)
    return time.perf_counter() - wall, time.process_time() - cpu, out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--sonar", action="store_true", help="only the sonar's share of a run's CPU")
    ap.add_argument("--currents", action="store_true", help="only the varying currents' CPU beside the constant current's")
    args = ap.parse_args()
    if args.sonar:
        return sonar_share(args.repeat)
    if args.currents:
        return currents_only(args.repeat)
    scenario = load_scenario("offline")
    config, to_T = RunConfig(), RunConfig(terminal=False)
    first = timed(run, scenario, config)[1]  # warm caches: numba loads (or compiles) its routines here
    currents = varying_currents(scenario)
    for case in currents.values():
        run(case, to_T)  # and each field's routines
    rows = {"run to T": [], "run with terminal phase": [], "run with recording": [], "bare physics": [], **{f"run {k}": [] for k in currents}}
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeat):
            result, log = fly_currents(i, scenario, currents, to_T, rows)
            wall, cpu, (terminal, tlog) = timed(run, scenario, config)
            rows["run with terminal phase"].append((wall, cpu))
            w2, c2, _ = timed(write_recording, Path(tmp) / f"r{i}.rrd", scenario, terminal, tlog)
            rows["run with recording"].append((wall + w2, cpu + c2))
            bw, bc, final, steps = bare_physics(scenario, to_T, log.command[:-1])
            rows["bare physics"].append((bw, bc))
    T = scenario.problem.T
    med = {name: np.median(np.array(v), axis=0) for name, v in rows.items()}
    print(f"120 s offline run, median of {args.repeat}, one core (wall s, CPU s, real-time factor by wall, ratio to the bare physics by CPU)")
    for name, (wall, cpu) in med.items():
        print(f"  {name:<33} {wall:7.3f} s wall {cpu:7.3f} s CPU {T / wall:6.0f}x real time  {cpu / med['bare physics'][1]:5.2f}x bare")
    current_ratios(rows, currents)
    extra = med["run with terminal phase"][1] / med["run to T"][1] - 1.0
    print(f"the terminal phase ({terminal.outcome}, {terminal.t_final_s - T:.2f} s after T): {100 * extra:+.1f}% CPU over the run to T")
    print(f"  bare physics per physics step: {1e6 * med['bare physics'][1] / steps:.1f} us CPU ({steps} steps)")
    print(
        f"per process: import numba {_cpu_numba:.2f} s CPU; the first run {first:.2f} s CPU "
        f"({first - med['run with terminal phase'][1]:.2f} s more than the others: numba's cache load, or its compile)"
    )
    print(
        f"last run: drho {result.drho_m:.3f} m, dpsi {result.dpsi_deg:.2f} deg, docked {result.docked}; "
        f"bare replay ends {1e3 * float(np.linalg.norm(final - log.position[-1])):.3f} mm from the run's final position"
    )
    sonar_share(args.repeat)


def fly_currents(i: int, scenario, currents: dict, to_T: RunConfig, rows: dict, others: dict | None = None):
    """Repeat i of the run to T in the constant current and in each varying one (and in the
    `others`, whose flight may differ), each first in turn (no case always after the same
    work); the constant run's (result, log)."""
    cases = {**currents, **(others or {})}
    runs = [("run to T", scenario), *((f"run {name}", varied) for name, varied in cases.items())]
    flown = {}
    for name, case in runs[i % len(runs) :] + runs[: i % len(runs)]:
        wall, cpu, flown[name] = timed(run, case, to_T)
        rows[name].append((wall, cpu))
    result, log = flown["run to T"]
    same = [flown[f"run {name}"][0] for name in currents]
    assert all(abs(r.drho_m - result.drho_m) < 1e-6 for r in same), "the varying currents must fly the same run"
    return result, log


def current_ratios(rows: dict, currents: dict) -> None:
    """Each varying current's CPU over the constant current's: of the medians, and the median
    of the paired (same repeat) ratios."""
    constant = np.array(rows["run to T"])[:, 1]
    for name in currents:
        cpu = np.array(rows[f"run {name}"])[:, 1]
        paired = float(np.median(cpu / constant))
        print(f"  run {name}: {np.median(cpu) / np.median(constant):.3f}x the constant current's CPU (median of the paired ratios {paired:.3f}x)")


def currents_only(repeat: int) -> None:
    """Only the varying currents' CPU beside the constant current's (the module docstring),
    and the Gauss-Markov current unknown to the guidance: its estimator on, the same plan,
    a flight that differs by the estimate's noise fed forward."""
    scenario, to_T = load_scenario("offline"), RunConfig(terminal=False)
    currents = varying_currents(scenario)
    gm = currents["in a gauss_markov current"]
    others = {"in a gauss_markov current, estimated": dataclasses.replace(gm, current=dataclasses.replace(gm.current, known=False))}
    for case in (scenario, *currents.values(), *others.values()):
        run(case, to_T)  # warm caches: numba loads each field's routines
    rows = {"run to T": [], **{f"run {k}": [] for k in {**currents, **others}}}
    for i in range(repeat):
        fly_currents(i, scenario, currents, to_T, rows, others)
    print(f"the 120 s offline run to T, {repeat} repeats, one core, CPU s median: constant {np.median(np.array(rows['run to T'])[:, 1]):.3f}")
    current_ratios(rows, {**currents, **others})


def sonar_share(repeat: int) -> None:
    """The sonar's share of a run's CPU (the module docstring)."""
    offline, config = load_scenario("offline"), RunConfig()
    with_sonar = dataclasses.replace(offline, sonar=SonarModel())
    spent = [0.0]
    ping = lookout.Lookout.ping

    def timed_ping(self, *args):
        cpu = time.process_time()
        out = ping(self, *args)
        spent[0] += time.process_time() - cpu
        return out

    lookout.Lookout.ping = timed_ping  # type: ignore[method-assign]
    hazards = load_scenario("hazards")
    rows = {"offline": [], "offline with sonar": [], "hazards": [], "hazards, sonar watch": []}
    for _ in range(repeat):
        rows["offline"].append(timed(run, offline, config)[1])
        rows["offline with sonar"].append(timed(run, with_sonar, config)[1])
        spent[0] = 0.0
        _, cpu, (result, _) = timed(run, hazards, config)
        rows["hazards"].append(cpu)
        rows["hazards, sonar watch"].append(spent[0])
    lookout.Lookout.ping = ping  # type: ignore[method-assign]
    med = {k: float(np.median(v)) for k, v in rows.items()}
    m = SonarModel()
    print(f"the sonar ({m.rate:g} Hz, {m.beams_h} x {m.beams_v} rays, {m.range:g} m), median of {repeat}, CPU s:")
    off, on = med["offline"], med["offline with sonar"]
    print(f"  offline {off:.3f}, with the sonar {on:.3f}: the sonar {1 - off / on:.1%} of the run")
    share = float(np.median(np.array(rows["hazards, sonar watch"]) / np.array(rows["hazards"])))
    watch = med["hazards, sonar watch"]
    print(f"  hazards run {med['hazards']:.3f} ({result.ended}, docked {result.docked}), its sonar watch {watch:.3f}: {share:.1%} of the run")


if __name__ == "__main__":
    main()
