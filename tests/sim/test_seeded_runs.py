"""Seeded runs give the same result bit for bit as the stored ones (tests/data/seeded_runs.json):
a change meant to make the loop faster (sim/simulation.py and the per-tick modules) must not
move a single bit of a run.

A run's fingerprint: its JSON with every timing figure left out (keys naming cpu, wall or
realtime), and the SHA-256 of every logged array (each control tick's time, state,
traveling WP, reference, commands, thrusts, fins and water; the last path, the plans
flown, the USBL fixes, the dock contacts). The fast test flies three short runs (30 s of
mission, tests/data/short.toml) through estimator noise, model error, propeller-speed
thrust, a dead thruster and a stuck fin, and the terminal phase; the slow one every
built-in condition a campaign flies (offline, model error, propeller speed, faults, online
with its USBL and re-plans, online-harsh, hazards with the sonar, gusts, shear, a
cross-current).

The stored file is written by `python tests/sim/test_seeded_runs.py --write` and compared by
`--compare FILE` (exit 1 on a difference, naming the run and the key): run under another
checkout (PYTHONPATH set to it) it says whether two versions of the simulator fly the same
runs. Write it anew (from the code before a change, not after it) only when a change is
meant to move results, and say so in its commit; a change of another engineer that moves
them (the USBL's, the hazards') writes it anew in the same commit. The numbers are the IEEE
arithmetic of this host's build (CPython 3.11.7, its libm, numpy, numba and MuJoCo 4.1.0
as installed): another libm or MuJoCo may move the last bits of every seeded figure, this
file's and the README's alike.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from auvdock.scenarios import load_scenario
from auvdock.sim.faults import Fault
from auvdock.sim.simulation import RunConfig, Simulation

STORED = Path(__file__).resolve().parents[1] / "data" / "seeded_runs.json"
SHORT = str(Path(__file__).resolve().parents[1] / "data" / "short.toml")
FAULTS = (Fault("lat_fore", "dead", 10.0), Fault("fin_top", "stuck", 5.0, math.radians(5.0)))

# name -> (scenario, seed, RunConfig overrides, faults)
FAST = {
    "short": (SHORT, 0, {}, ()),
    "short-hydro-speed": (SHORT, 5, {"thrust_mode": "speed", "uncertainty": {"added_mass": 1.1, "quadratic_damping": 0.9}}, ()),
    "short-faults": (SHORT, 2, {}, FAULTS),
}
SLOW = {
    "offline": ("offline", 0, {}, ()),
    "offline-hydro": ("offline", 7, {"uncertainty": {"added_mass": 1.1, "quadratic_damping": 0.9}}, ()),
    "offline-speed": ("offline", 3, {"thrust_mode": "speed"}, ()),
    "offline-faults": ("offline", 1, {}, (Fault("lat_fore", "dead", 30.0), Fault("fin_top", "stuck", 20.0, math.radians(5.0)))),
    "online": ("online", 0, {}, ()),
    "online-harsh": ("online-harsh", 2, {}, ()),
    "hazards": ("hazards", 0, {}, ()),
    "gusty": ("gusty", 4, {}, ()),
    "shear": ("shear", 0, {}, ()),
    "crosscurrent": ("crosscurrent", 5, {}, ()),
}
RUNS = {**FAST, **SLOW}
TIMING_WORDS = ("cpu", "wall", "realtime")
LOGGED = ("t", "position", "quat", "euler", "nu", "wp", "reference", "command", "thrust", "fins", "water", "path")


def simulation(name: str) -> Simulation:
    scenario_name, seed, overrides, faults = RUNS[name]
    scenario = load_scenario(scenario_name)
    if faults:
        scenario = replace(scenario, faults=faults)
    return Simulation(scenario, RunConfig(seed=seed, noise=scenario.estimator, **overrides))


def _untimed(value):
    if isinstance(value, dict):
        return {k: _untimed(v) for k, v in value.items() if not any(w in k for w in TIMING_WORDS)}
    if isinstance(value, list):
        return [_untimed(v) for v in value]
    return value


def _digest(value) -> str:
    h = hashlib.sha256()

    def feed(v) -> None:
        if isinstance(v, np.ndarray):
            h.update(repr(v.shape).encode())
            h.update(np.ascontiguousarray(v, dtype=float).tobytes())
        elif isinstance(v, (list, tuple)):
            h.update(b"[")
            for x in v:
                feed(x)
            h.update(b"]")
        else:
            h.update(repr(v).encode())

    feed(value)
    return h.hexdigest()


def fingerprint(name: str) -> dict:
    """The run's JSON without its timings (floats as JSON writes them: every bit) and a digest per logged array."""
    sim = simulation(name)
    result = sim.run()
    log = sim.log()
    arrays = {k: _digest(getattr(log, k)) for k in LOGGED}
    arrays["plans"] = _digest([[t, p] for t, p in log.plans])
    arrays["fixes"] = _digest([[t, np.asarray(p, dtype=float)] for t, p in log.fixes])
    arrays["contacts"] = _digest([[t, points, forces] for t, points, forces in log.contacts])
    return {"result": _untimed(json.loads(json.dumps(result.to_json()))), "log": arrays}


def differences(mine: dict, stored: dict) -> list[str]:
    out = []
    for name in sorted(set(mine) | set(stored)):
        a, b = mine.get(name), stored.get(name)
        if a is None or b is None:
            out.append(f"{name}: flown {'here' if b is None else 'in the stored file'} only")
            continue
        for part in ("result", "log"):
            for key in sorted(set(a[part]) | set(b[part])):
                if a[part].get(key) != b[part].get(key):
                    out.append(f"{name}: {part}.{key}: {str(a[part].get(key))[:100]} (stored {str(b[part].get(key))[:100]})")
    return out


def _check(names) -> None:
    stored = json.loads(STORED.read_text())
    diff = differences({n: fingerprint(n) for n in names}, {n: stored[n] for n in names})
    assert not diff, "seeded runs moved:\n" + "\n".join(diff)


def test_short_runs_are_bit_for_bit_the_stored_ones():
    _check(FAST)


@pytest.mark.slow
def test_every_condition_flies_bit_for_bit_the_stored_run():
    _check(SLOW)


def test_a_moved_bit_is_found():
    """The comparison sees one ulp in one figure and one logged value."""
    a = {"r": {"result": {"drho_m": 0.1}, "log": {"t": "x"}}}
    b = {"r": {"result": {"drho_m": math.nextafter(0.1, 1.0)}, "log": {"t": "y"}}}
    assert differences(a, b) == [f"r: result.drho_m: 0.1 (stored {math.nextafter(0.1, 1.0)})", "r: log.t: x (stored y)"]
    assert _digest(np.array([0.1])) != _digest(np.array([math.nextafter(0.1, 1.0)]))


def main() -> int:
    ap = argparse.ArgumentParser(description="write or compare the seeded runs' fingerprints")
    what = ap.add_mutually_exclusive_group(required=True)
    what.add_argument("--write", action="store_true", help=f"write every run's fingerprint to {STORED}")
    what.add_argument("--compare", metavar="FILE", help="fly every run and compare with FILE's fingerprints (exit 1 on a difference)")
    args = ap.parse_args()
    prints = {name: fingerprint(name) for name in RUNS}
    if args.write:
        lines = [f"{json.dumps(name)}: {json.dumps(prints[name], sort_keys=True)}" for name in sorted(prints)]
        STORED.write_text("{\n" + ",\n".join(lines) + "\n}\n")  # a run a line
        print(f"{len(prints)} runs' fingerprints written to {STORED}")
        return 0
    diff = differences(prints, json.loads(Path(args.compare).read_text()))
    print("\n".join(diff) if diff else f"all {len(prints)} runs bit for bit identical to {args.compare}")
    return 1 if diff else 0


if __name__ == "__main__":
    sys.exit(main())
