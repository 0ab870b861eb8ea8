"""What a campaign is (`Campaign`), its trials (`Trial`) and the draw sets that make them.

Sets of trials (N trials each; `both` is 2 x N):
- `start`: the initial x, y, z, psi drawn uniformly from x0 +- 5 m, y0 +- 5 m, z0 +- 2 m,
  psi0 +- 20 deg about the scenario's start (Eq. 37 in `offline`), the paper's Sec. 5.2;
- `dock`: the final x, y, z, psi drawn the same way about the scenario's dock;
- `both`: N `start` trials (trials 0..N-1), then N `dock` trials (N..2N-1);
- `seeds`: the scenario as it is; only the run's seed varies (estimator noise, USBL fixes).
- `currents`: the current's mean speed and direction drawn uniformly about the scenario's
  within the [montecarlo] half-widths `current_speed` (m/s) and `current_direction_deg`
  (a constant, Gauss-Markov or tidal current), and the run's seed varies as in `seeds`.
The half-widths are the scenario's [montecarlo] table (x, y, z in m, psi_deg).

Decisions where the paper is vague:
- "A 10% variation of the hydrodynamic coefficients": each coefficient group of the 6-DOF
  simulator (sim.vehicle.GROUPS, the groups `auvdock run --uncertainty` scales) gets one
  factor drawn from U(1 - F, 1 + F), F = `hydro`. F defaults to the set's `hydro`
  (0.1 in `start` and `dock`, 0 in `seeds`, so that `seeds` is exactly `auvdock run --seed S`
  for S = seed .. seed + N - 1).
- Trial k of a set runs with seed = campaign seed + k and draws from
  numpy.random.default_rng([campaign seed, set code, k]): the GROUPS factors in order, then
  whatever the set draws (start and dock: the x, y, z, psi offsets). A trial is
  reproducible alone from the campaign seed and its index, and `both` is exactly `start`
  plus `dock`.

Adding a set of trials (the extension point): write its draw, a function
`(rng, tables, campaign) -> tables` that returns the trial's scenario tables (a changed
copy of `tables`, the TOML tables of the campaign's scenario; never change `tables`
itself), and register it:

    register(DrawSet("currents", code=4, summary="...", draw=draw_current, drawn="[current] x, y",
                     columns=("current.x", "current.y")))

Its trials are validated by the scenario loader before any trial runs (a draw the loader
refuses is bad input), each gets its own scenario file (DIR/scenarios/trial_NNNN.toml,
which its row's `auvdock run` command names) and the row carries the `columns` it names
(`current.x` as `current_x`). A set whose `draw` is None flies the scenario as it is.
The code enters every trial's generator: give each set its own, and never reuse one.
"""

from __future__ import annotations

import copy
import hashlib
import json
import shlex
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..current_table import anchored
from ..errors import FieldError, ScenarioError
from ..guidance.planners import check_nodes
from ..scenarios import load_scenario, read_tables
from ..seeds import check_seeds
from ..sim.vehicle import GROUPS
from .sweep import Axis, check_axes, point_tables, point_text, point_values, points

MAX_TRIALS = 10_000
"""Per set. Each trial is drawn, validated by the scenario loader and (when it changes the
scenario) written as a scenario file before any trial runs: 0.3 ms of CPU to draw and
check a trial (benchmarks/bench_campaign_draws.py: 20,000 trials of `both` in 6.1 s, a
100 x 100 sweep's 10,000 in 3.8 s; one progress line every CHECK_STEP) and about 1 kB of
file; a trial then flies about 1 s of CPU. A larger campaign is several: trial k runs
with seed S + k, so campaigns with seeds 0, 10000, 20000, ... never share a trial."""
CHECK_STEP = 2_000  # trials validated between two progress lines
PAPER_HYDRO = 0.1  # Sec. 5.2: "a 10% variation (uncertainty) applied to hydrodynamic coefficients"
BC_KEYS = ("x", "y", "z", "psi_deg")
PLAN_NODES = 50  # every trial's plan nodes, as `auvdock run`'s default


def _check_name(scenario) -> None:
    """A scenario file's name the campaign's records (JSON, parquet) can hold: valid UTF-8
    (a name the file system gave as undecodable bytes is refused before any work; it was
    refused by the parquet writer after the last trial)."""
    if isinstance(scenario, (str, Path)):
        try:
            str(scenario).encode("utf-8")
        except UnicodeEncodeError:
            raise FieldError("campaign", "scenario", f"{str(scenario)!a}: the name is not valid UTF-8 (a campaign's records hold it)") from None


@dataclass(frozen=True)
class DrawSet:
    """A set of trials: how trial k's scenario differs from the campaign's (module docstring)."""

    name: str
    code: int  # enters every trial's generator: unique, never reused
    summary: str  # one line for the command's help and the docs
    draw: Callable[[np.random.Generator, dict, Campaign], dict] | None = None  # None: the scenario as it is
    drawn: str = ""  # what the trial's scenario file says was drawn, e.g. "[start] x, y, z, psi_deg"
    hydro: float = PAPER_HYDRO  # the default half-width of the coefficient factors
    columns: tuple[str, ...] = ()  # dotted keys of the trial's tables copied into its row
    refused: Callable[[dict], str] | None = None  # why a draw of these tables may be refused ("": nothing to add), said with the refusal


SETS: dict[str, DrawSet] = {}
COMBINED = {"both": ("start", "dock")}  # a name that runs several sets, one after the other


def register(spec: DrawSet) -> DrawSet:
    """Add a set of trials (see the module docstring)."""
    if spec.name in SETS or spec.name in COMBINED:
        raise ValueError(f"a set named {spec.name!r} exists")
    if any(s.code == spec.code for s in SETS.values()):
        raise ValueError(f"set code {spec.code} is taken")
    SETS[spec.name] = spec
    return spec


def set_names() -> tuple[str, ...]:
    return (*SETS, *COMBINED)


def _bc_draw(end: str) -> Callable[[np.random.Generator, dict, Campaign], dict]:
    """The paper's draw of one end's pose: x, y, z, psi uniform within the [montecarlo] half-widths."""

    def draw(rng: np.random.Generator, tables: dict, c: Campaign) -> dict:
        u = rng.uniform(-1.0, 1.0, len(BC_KEYS))
        nominal = tables[end]
        moved = {k: float(nominal[k]) + c.ranges[k] * float(v) for k, v in zip(BC_KEYS, u, strict=True)}
        return {**tables, end: {**nominal, **moved}}

    return draw


register(DrawSet("start", 1, "the start's x, y, z, psi drawn about the scenario's (the paper's first set)", _bc_draw("start"), "[start] x, y, z, psi_deg"))
register(DrawSet("dock", 2, "the dock's x, y, z, psi drawn about the scenario's (the paper's second set)", _bc_draw("dock"), "[dock] x, y, z, psi_deg"))
register(DrawSet("seeds", 3, "the scenario as it is; only the run's seed varies", hydro=0.0))
SWEEP = "sweep"  # drawn by auvdock/campaign/sweep.py's grid, not by a draw function
register(DrawSet(SWEEP, 6, "the scenario at every point of a grid of one or two keys (--sweep), the same seeds at each", hydro=0.0))

CURRENT_MEAN_MODELS = ("constant", "gauss_markov", "tidal")  # whose [current] x, y is the mean


def _current_draw(rng: np.random.Generator, tables: dict, c: Campaign) -> dict:
    """The current's mean speed and direction drawn uniformly within the [montecarlo]
    half-widths current_speed and current_direction_deg about the scenario's (its x, y);
    the seed varies too, so a Gauss-Markov current is a new realisation as well."""
    current = dict(tables.get("current", {}))
    model = current.get("model", "constant")
    if model not in CURRENT_MEAN_MODELS:
        raise ScenarioError(c.scenario, "current.model", f"the currents set draws the mean of a {', '.join(CURRENT_MEAN_MODELS)} current, not of a {model} one")
    x, y = float(current.get("x", 0.0)), float(current.get("y", 0.0))
    du, db = rng.uniform(-1.0, 1.0, 2)
    speed = max(0.0, float(np.hypot(x, y)) + c.ranges["current_speed"] * float(du))
    beta = float(np.arctan2(y, x)) + np.radians(c.ranges["current_direction_deg"] * float(db))
    return {**tables, "current": {**current, "x": speed * float(np.cos(beta)), "y": speed * float(np.sin(beta))}}


register(
    DrawSet(
        "currents",
        4,
        "the current's mean speed and direction drawn about the scenario's (and the run's seed)",
        _current_draw,
        "[current] x, y",
        hydro=0.0,
        columns=("current.x", "current.y"),
    )
)


@dataclass(frozen=True)
class Campaign:
    """What a campaign is asked to do (everything that fixes its trials). Build it with
    `Campaign.create`, which validates every field before anything runs."""

    scenario: str  # as given: a built-in name or a path
    name: str  # the scenario's name
    text: str  # the scenario file's text (its sha256 names the campaign)
    tables: dict = field(repr=False)  # the scenario file's TOML tables
    ranges: dict = field(repr=False)  # [montecarlo] half-widths
    set: str = "both"
    trials: int = 200  # per set
    seed: int = 0
    hydro: float = PAPER_HYDRO
    out: Path = Path("montecarlo")
    record: bool = False
    method: str = "idvd"  # the registered planner every trial flies (guidance/planners.py), N = 50
    sweep: tuple[Axis, ...] = ()  # the `sweep` set's grid (auvdock/campaign/sweep.py); `trials` seeds at each point

    @staticmethod
    def create(
        scenario: str | Path,
        set: str | None = None,
        trials: int = 200,
        seed: int = 0,
        hydro: float | None = None,
        out: str | Path | None = None,
        record: bool = False,
        method: str = "idvd",
        sweep: tuple[Axis, ...] = (),
    ) -> Campaign:
        """A validated campaign (FieldError naming the field, ScenarioError for the scenario).
        `set` defaults to `seeds` for a scenario with [usbl], else `both`; `hydro` to the
        set's default; `out` to montecarlo/<scenario>_<set>_n<N>_s<seed>."""
        if not (isinstance(trials, int) and 1 <= trials <= MAX_TRIALS):
            why = f"must lie in [1, {MAX_TRIALS}] per set, got {trials}"
            if isinstance(trials, int) and trials > MAX_TRIALS:
                why += f" (each is checked and written before any runs: run several campaigns, their seeds {MAX_TRIALS} apart)"
            raise FieldError("campaign", "trials", why)
        if set is not None and set not in set_names():
            raise FieldError("campaign", "set", f"must be one of {', '.join(set_names())}, got {set!r}")
        _check_name(scenario)
        # the keys every trial sets anew (the set's drawn columns, the sweep's keys): a key the
        # file gives that only they make read is checked on each trial's scenario (trial_list)
        drawn = COMBINED.get(set, (set,)) if set is not None else ()
        varied = {a.key for a in sweep} | {k for name in drawn if name in SETS for k in SETS[name].columns}
        sc = load_scenario(scenario, varied=varied)
        set_name = set or ("sweep" if sweep else "seeds" if sc.usbl is not None else "both")
        if (set_name == SWEEP) != bool(sweep):
            raise FieldError("campaign", "sweep" if sweep else "set", "a sweep is its own set of trials: give --sweep without --set, or a set without --sweep")
        sets = COMBINED.get(set_name, (set_name,))
        check_seeds(seed, len(sets) * trials, "campaign")
        hydro = SETS[sets[0]].hydro if hydro is None else hydro
        if not 0.0 <= hydro < 1.0:
            raise FieldError("campaign", "hydro", f"must lie in [0, 1), got {hydro}")
        assert sc.path is not None  # a scenario loaded from a name or path names its file
        _, text, tables = read_tables(sc.path)
        tables = anchored(tables, sc.path.parent)  # a trial's tables are read with no file beside them
        if out is not None and str(out) == "":
            raise FieldError("campaign", "out", "needs a folder name, got ''")
        check_axes(str(scenario), tables, sweep)
        if trials * len(points(sweep)) > MAX_TRIALS:
            raise FieldError("campaign", "trials", f"a sweep of {len(points(sweep))} points x {trials} seeds exceeds {MAX_TRIALS} trials")
        check_nodes(method, PLAN_NODES)
        out = Path(out) if out is not None else Path("montecarlo") / f"{sc.name}_{set_name}_n{trials}_s{seed}"
        fields = (set_name, trials, seed, float(hydro), out, record, method, tuple(sweep))
        return Campaign(str(scenario), sc.name, text, tables, sc.montecarlo.as_dict(), *fields)

    def sets(self) -> tuple[str, ...]:
        return COMBINED.get(self.set, (self.set,))

    def identity(self) -> dict:
        """The keys a resumed campaign must share (campaign.json)."""
        return {
            "scenario": self.scenario,
            "scenario_sha256": hashlib.sha256(self.text.encode()).hexdigest(),
            "set": self.set,
            "trials": self.trials,
            "seed": self.seed,
            "hydro": self.hydro,
            "ranges": self.ranges,
            **({"method": self.method} if self.method != "idvd" else {}),  # an IDVD campaign's record as before
            **({"sweep": [a.as_text() for a in self.sweep]} if self.sweep else {}),
        }

    def set_size(self, set_name: str) -> int:
        """Trials of a set: `trials`, at every grid point for the sweep."""
        return self.trials * len(points(self.sweep)) if set_name == SWEEP else self.trials


@dataclass(frozen=True)
class Trial:
    """One trial: its scenario's tables, a seed and the coefficient factors."""

    trial: int
    set: str
    index: int  # within its set
    seed: int
    factors: dict  # coefficient group -> factor (empty: nominal vehicle)
    columns_drawn: dict  # start_x .. dock_psi_deg and the set's own columns
    scenario_name: str
    tables: dict = field(repr=False)  # the trial's scenario (validated by the scenario loader)
    scenario_arg: str = ""  # what the command names: the trial's file or the campaign's scenario
    header: str = ""  # the first line of the trial's scenario file (empty: it has none)
    record: bool = False
    method: str = "idvd"  # the planner it flies

    @property
    def changes_scenario(self) -> bool:
        return bool(self.header)

    @property
    def file(self) -> str:
        return f"trial_{self.trial:04d}"

    @property
    def command(self) -> str:
        """The `auvdock run` command line that re-runs this trial (floats as repr: exact)."""
        cmd = ["auvdock", "run", self.scenario_arg, "--seed", str(self.seed)]
        if self.method != "idvd":
            cmd += ["--method", self.method]
        if self.factors:
            cmd += ["--uncertainty", ",".join(f"{g}={f!r}" for g, f in self.factors.items())]
        return shlex.join(cmd)

    def scenario_text(self) -> str:
        """The trial's scenario file: the header, then its tables as TOML."""
        return f"{self.header}\n{toml_text(self.tables)}"

    def columns(self) -> dict:
        factors = {f"f_{g}": self.factors.get(g, 1.0) for g in GROUPS}
        return {
            "trial": self.trial,
            "set": self.set,
            "index": self.index,
            "seed": self.seed,
            "method": self.method,
            **self.columns_drawn,
            **factors,
            "command": self.command,
        }


def toml_text(raw: dict) -> str:
    """A scenario's tables as TOML, every float as its repr (it reads back bit for bit)."""

    def value(v) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (int, float)):
            return repr(v)
        return json.dumps(v)

    def body(table: dict) -> list[str]:
        return [f"{k} = {value(v)}" for k, v in table.items()]

    lines = body({k: v for k, v in raw.items() if not isinstance(v, (dict, list))})
    for key, v in raw.items():
        if isinstance(v, dict):
            lines += ["", f"[{key}]", *body(v)]
        elif isinstance(v, list):
            for item in v:
                lines += ["", f"[[{key}]]", *body(item)]
    return "\n".join(lines) + "\n"


def _row_columns(tables: dict, keys: tuple[str, ...]) -> dict:
    bcs = {f"{end}_{k}": float(tables[end][k]) for end in ("start", "dock") for k in BC_KEYS}
    own = {}
    for key in keys:
        table, _, name = key.partition(".")
        own[f"{table}_{name}"] = tables.get(table, {}).get(name)
    return {**bcs, **own}


def draw_trial(c: Campaign, set_name: str, index: int, trial: int) -> Trial:
    """Trial `index` of `set_name`: its seed, factors and scenario (see the module docstring)."""
    spec = SETS[set_name]
    point, index_seed = divmod(index, c.trials) if set_name == SWEEP else (0, index)
    rng = np.random.default_rng([c.seed, spec.code, index_seed])
    u_groups = rng.uniform(-1.0, 1.0, len(GROUPS))
    factors = {g: float(1.0 + c.hydro * u) for g, u in zip(GROUPS, u_groups, strict=True)} if c.hydro > 0 else {}
    tables, name, arg, header = c.tables, c.name, c.scenario, ""
    columns = {}
    if set_name == SWEEP:
        tables = point_tables(copy.deepcopy(c.tables), c.sweep, point)
        columns = {"point": point, **{a.column: v for a, v in zip(c.sweep, point_values(c.sweep, point), strict=True)}}
        flags = " ".join("--sweep " + a.as_text() for a in c.sweep)
        header = f"# trial {trial} of `auvdock montecarlo {c.scenario} {flags} --seed {c.seed}`: {point_text(c.sweep, point)}"
    elif spec.draw is not None:
        tables = spec.draw(rng, copy.deepcopy(c.tables), c)
        header = f"# trial {trial} of `auvdock montecarlo {c.scenario} --set {c.set} --seed {c.seed}`: {spec.drawn} drawn"
    if header:
        name = f"trial_{trial:04d}"
        arg = str(c.out / "scenarios" / f"{name}.toml")
    drawn_columns = {**_row_columns(tables, spec.columns), **columns}
    return Trial(trial, set_name, index, c.seed + index_seed, factors, drawn_columns, name, tables, arg, header, c.record, c.method)


def draw_trials(c: Campaign) -> list[Trial]:
    """Every trial of the campaign, drawn (not validated: `trial_list` validates them)."""
    return [draw_trial(c, s, i, k * c.trials + i) for k, s in enumerate(c.sets()) for i in range(c.set_size(s))]


def trial_list(c: Campaign, progress: Callable[[int, int], None] | None = None) -> list[Trial]:
    """Every trial of the campaign, each drawn scenario validated here (from its tables) so
    that a draw outside what a scenario allows is refused before any trial runs.
    `progress(done, total)` is called every CHECK_STEP trials validated."""
    trials = draw_trials(c)
    for t in trials:
        if progress is not None and t.trial % CHECK_STEP == 0 and t.trial:
            progress(t.trial, len(trials))
        if not t.changes_scenario:
            continue
        try:
            load_scenario(t.tables, t.scenario_name)
        except ScenarioError as err:
            if t.set == SWEEP:  # the values are the sweep's, not the file's
                at = point_text(c.sweep, t.index // c.trials)
                raise FieldError("campaign", "sweep", f"at {at} the scenario is not valid ({err.key}: {err.why})") from None
            spec = SETS[t.set]
            hint = spec.refused(c.tables) if spec.refused is not None else ""
            hint = f"; {hint}" if hint else ""
            raise ScenarioError(c.scenario, "montecarlo", f"trial {t.trial}'s draw is not a valid scenario ({err.key}: {err.why}){hint}") from None
    return trials
