"""The `auvdock` command line's options: the parser of every subcommand, the checks of
each option's value (a bad value is one line and exit 2, auvdock/cli.py's rule) and the
placeholders of help texts filled in only when that help is shown.

Building the parser imports nothing but argparse: each subcommand's function is named by
its module (`_command`) and imported when the subcommand runs, so `auvdock --help` and a
refused flag stay fast (benchmarks/bench_startup.py).
"""

from __future__ import annotations

import argparse
import importlib
import math

from .errors import OptionError
from .seeds import SEED_LIMIT, SEED_RANGE
from .terminal import shortened as _short

OUTPUTS = (("--out", "out"), ("--json", "json"), ("--rrd", "rrd"))  # the output options a command may have

FACTOR_RANGE = (0.5, 2.0)
"""--uncertainty factors. A decision: a factor of two either way is model uncertainty;
past it a scaled coefficient set describes another vehicle, for which the sliding-mode
gains were not tuned. Measured on the offline scenario: every group flies to T at 0.5
and at 2 (all dock but linear_damping at both ends); nor do added mass at 10 or the dampings at 5 diverge."""
MAX_REPEAT = 100  # compare: solves per cell
MAX_NODE_COUNTS = 20  # compare: node counts in one table


def outputs(args) -> list[tuple[str, str | None]]:
    """(option, value) of each output option the parsed command has (for `not_the_scenario`)."""
    return [(option, getattr(args, key, None)) for option, key in OUTPUTS]


def _planner_names() -> str:
    from .guidance import planners

    return ", ".join(planners.names())


def _set_names() -> str:
    from .campaign.draws import set_names

    return ", ".join(set_names())


LATER = {"{methods}": _planner_names, "{sets}": _set_names}
"""Placeholders of a help text filled in when that help is shown: the parser itself
imports no planner and no campaign (`auvdock --help` and a refused flag stay fast)."""


class _Help(argparse.ArgumentDefaultsHelpFormatter):
    """Shows an option's default unless it is empty (None, False, "") or the help says it;
    fills in the LATER placeholders."""

    def _get_help_string(self, action):
        text = action.help or ""
        for key, fill in LATER.items():
            if key in text:
                text = text.replace(key, fill())
        if action.default in (None, False, "") or "default" in text:
            return text
        return super()._get_help_string(argparse.Action(action.option_strings, action.dest, default=action.default, help=text))


class _Parser(argparse.ArgumentParser):
    """argparse with the rule: a usage error is one line and exit 2 (not usage + error),
    and every subcommand's --help shows the defaults."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", _Help)
        super().__init__(*args, **kwargs)

    def error(self, message: str):
        raise OptionError(self.prog.removeprefix("auvdock").strip(), message)


# ---------------------------------------------------------------- option values
def _integer_in(lo: int, end: int, shown: str):
    """An argparse type: an integer in [lo, end), `shown` being that range as printed."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"needs an integer in {shown}, got {_short(text)!r}") from None
        if not lo <= value < end:
            raise argparse.ArgumentTypeError(f"must lie in {shown}, got {_short(text)}")
        return value

    return parse


_seed = _integer_in(0, SEED_LIMIT, SEED_RANGE)  # auvdock/seeds.py: the one rule
_repeat = _integer_in(1, MAX_REPEAT + 1, f"[1, {MAX_REPEAT}]")


PACE_RANGE = (0.1, 100.0)
"""--pace: simulated seconds per wall second. A decision: from a tenth of real time (the
120 s offline approach in 20 minutes of slow motion) to a hundred times faster (a run
seldom goes faster than that on one core); beyond, a run would take hours or not be paced."""


def _pace(text: str) -> float:
    lo, hi = PACE_RANGE
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"needs a number in [{lo:g}, {hi:g}], got {_short(text)!r}") from None
    if not lo <= value <= hi:  # NaN fails too
        raise argparse.ArgumentTypeError(f"must lie in [{lo:g}, {hi:g}] (simulated seconds per wall second), got {_short(text)}")
    return value


def _items(text: str) -> list[str]:
    """Comma-separated items: none empty, none repeated, at least one."""
    items = [v.strip() for v in text.split(",")]
    if not any(items):
        raise argparse.ArgumentTypeError(f"needs at least one value, got {_short(text)!r}")
    if "" in items:
        raise argparse.ArgumentTypeError(f"has an empty item: {_short(text)!r}")
    repeated = sorted({v for v in items if items.count(v) > 1})
    if repeated:
        raise argparse.ArgumentTypeError(f"repeats {_short(', '.join(repeated))}")
    return items


def _node_counts(text: str) -> list[int]:
    try:
        values = [int(v) for v in _items(text)]
    except ValueError:
        raise argparse.ArgumentTypeError(f"needs comma-separated integers, got {_short(text)!r}") from None
    if len(values) > MAX_NODE_COUNTS or len(set(values)) < len(values):
        raise argparse.ArgumentTypeError(f"needs at most {MAX_NODE_COUNTS} different node counts, got {_short(text)!r}")
    return values


def _methods(text: str) -> list[str]:
    from .guidance import planners

    names = _items(text)
    unknown = [m for m in names if m not in planners.names()]
    if unknown:
        raise argparse.ArgumentTypeError(f"unknown method {_short(unknown[0])!r} (have: {', '.join(planners.names())})")
    return names


def _uncertainty(text: str) -> dict[str, float]:
    """`group=factor,...`: known groups, each once, factors finite in FACTOR_RANGE."""
    from .sim.vehicle import GROUPS

    lo, hi = FACTOR_RANGE
    out: dict[str, float] = {}
    for item in filter(None, (v.strip() for v in text.split(","))):
        group, _, value = item.partition("=")
        if group not in GROUPS:
            raise argparse.ArgumentTypeError(f"unknown coefficient group {_short(group)!r} (have: {', '.join(GROUPS)})")
        if group in out:
            raise argparse.ArgumentTypeError(f"{group} given twice")
        try:
            factor = float(value)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{group} needs a number, got {_short(value)!r}") from None
        if not (math.isfinite(factor) and lo <= factor <= hi):
            raise argparse.ArgumentTypeError(f"{group} factor must lie in [{lo:g}, {hi:g}], got {_short(value)}")
        out[group] = factor
    return out


# ---------------------------------------------------------------- the parser
def _add_run(sub) -> None:
    p = sub.add_parser(
        "run",
        help="closed-loop docking run on the 6-DOF vehicle, recorded to Rerun",
        description="Fly one closed-loop docking run; the result table (and JSON) comes before the recording.",
    )
    p.add_argument("scenario", help="built-in scenario name (e.g. offline) or path to a TOML file")
    p.add_argument("--method", default="idvd", help="trajectory generator ({methods})")
    p.add_argument("--nodes", type=int, default=50, help="number of plan nodes N")
    p.add_argument("--seed", type=_seed, default=0, help="seed of the estimator noise (and the USBL fixes), 0 <= S < 2**63 (default: 0)")
    p.add_argument(
        "--noise", choices=("default", "none"), default="default", help="estimator noise: the scenario's [estimator] table (or the defaults), or none"
    )
    lo, hi = FACTOR_RANGE
    p.add_argument(
        "--uncertainty", type=_uncertainty, default="", help=f"coefficient group scale factors in [{lo:g}, {hi:g}], e.g. quadratic_damping=1.1,added_mass=0.9"
    )
    p.add_argument("--thrust-mode", choices=("force", "speed"), default="force", help="thrusters commanded by force or propeller speed")
    p.add_argument(
        "--fault",
        action="append",
        default=[],
        help="an actuator fault, ACTUATOR:dead@T or ACTUATOR:stuck=VALUE@T (N, or deg for a fin), e.g. lat_fore:dead@30; repeatable",
    )
    p.add_argument("--rrd", help="recording path (default: a new runs/<scenario>_<time>_s<seed>.rrd)")
    p.add_argument("--no-record", action="store_true", help="no Rerun recording")
    p.add_argument("--json", help="write the result JSON here")
    p.add_argument(
        "--connect",
        nargs="?",
        const="127.0.0.1:9876",
        metavar="ADDR",
        help="stream each control tick to a running Rerun viewer at HOST:PORT (default 127.0.0.1:9876) while it flies",
    )
    p.add_argument("--pace", type=_pace, help="with --connect: simulated seconds per wall second (default: as fast as it runs)")
    p.set_defaults(func=_command(".run_command", "cmd_run"))


def _command(module: str, name: str):
    """A subcommand's function, imported when the subcommand runs (not when the parser is built)."""

    def run(args) -> int:
        return getattr(importlib.import_module(module, __package__), name)(args)

    return run


def _add_plan_and_compare(sub) -> None:
    p = sub.add_parser("plan", help="plan a reference trajectory for a scenario", description="Plan one reference trajectory and print its figures.")
    p.add_argument("scenario", help="built-in scenario name (e.g. offline) or path to a TOML file")
    p.add_argument("--method", default="idvd", help="trajectory generator ({methods})")
    p.add_argument("--nodes", type=int, default=50, help="number of nodes N (each method's range: docs/cli.md)")
    p.add_argument("--cold", action="store_true", help="LGLPS: straight-line initial guess instead of IDVD's solution")
    p.add_argument("--out", help="write the trajectory JSON here")
    p.set_defaults(func=_command(".plan_commands", "cmd_plan"))
    p = sub.add_parser(
        "compare",
        help="every method at every node count: the paper's Table 1",
        description="Solve every method at every node count (progress on stderr, one line per cell) and print the paper's Table 1.",
    )
    p.add_argument("scenario", help="built-in scenario name (e.g. offline) or path to a TOML file")
    p.add_argument("--nodes", type=_node_counts, default="15,25,50,75", help=f"comma-separated node counts (at most {MAX_NODE_COUNTS})")
    p.add_argument("--methods", type=_methods, help="comma-separated methods (default: every registered one: {methods})")
    p.add_argument("--repeat", type=_repeat, default=5, help=f"solves per cell, 1 to {MAX_REPEAT} (the median CPU time is reported)")
    p.add_argument("--out", help="write the comparison JSON here")
    p.set_defaults(func=_command(".plan_commands", "cmd_compare"))


def _add_montecarlo(sub) -> None:
    p = sub.add_parser("montecarlo", help="Monte Carlo campaign of SITL runs on Dask (the paper's Sec. 5.2, Fig. 21)")
    p.add_argument("scenario", help="built-in scenario name (e.g. offline) or path to a TOML file")
    sets = (
        "start / dock: the paper's two sets; both: 2 x N trials; seeds: only the run's seed varies; currents: the current's "
        "mean speed and direction drawn ([montecarlo] current_speed, current_direction_deg) and the seed; "
        "every set: {sets} (default: seeds for a scenario with [usbl], else both)"
    )
    p.add_argument("--set", help=sets)
    p.add_argument("--trials", type=int, default=200, help="trials per set (default 200)")
    p.add_argument("--hydro", type=float, help="coefficient groups drawn from U(1 - F, 1 + F) (default 0.1; 0 with --set seeds)")
    p.add_argument("--seed", type=_seed, default=0, help="campaign seed, 0 <= S < 2**63 (default 0); trial k runs with seed S + k")
    p.add_argument("--workers", type=int, help="local worker processes (default: the number of cores)")
    p.add_argument("--scheduler", help="tcp://HOST:PORT of a running `dask scheduler` (or DASK_SCHEDULER_ADDRESS)")
    p.add_argument("--out", help="results directory (default montecarlo/<scenario>_<set>_n<N>_s<seed>)")
    p.add_argument("--resume", action="store_true", help="skip the trials already in DIR/trials.jsonl")
    p.add_argument("--report", action="store_true", help="write the report (figures included) of the trials already in DIR; run none")
    p.add_argument("--record", action="store_true", help="also write each trial's recording, DIR/rrd/trial_NNNN.rrd")
    p.add_argument("--method", default="idvd", help="the planner every trial flies ({methods})")
    p.add_argument(
        "--sweep",
        action="append",
        default=[],
        metavar="KEY=START:STOP:COUNT",
        help="an operating envelope: --trials seeds at each of COUNT (2-100) values of a numeric scenario key, e.g. current.x=0:0.3:8; "
        "once or twice (a heatmap)",
    )
    p.set_defaults(func=_command(".montecarlo", "cmd_montecarlo"))


def _add_benchmark(sub) -> None:
    p = sub.add_parser(
        "benchmark",
        help="the docking benchmark: every planner on a fixed, versioned suite of hard conditions, scored side by side",
        description="Fly every planner named on every condition of the suite (one campaign each) and write DIR/benchmark.md, "
        "DIR/scores.parquet, DIR/scores.json and the plots.",
    )
    p.add_argument("--planners", type=_items, help="comma-separated planners (default: every registered one that can fly)")
    p.add_argument("--suite", choices=("quick", "full"), default="quick", help="quick: 10 seeds per condition; full: 200")
    p.add_argument("--seeds", type=int, help="seeds per condition (default: the suite's)")
    p.add_argument("--conditions", type=_items, help="comma-separated conditions of the suite (default: every one)")
    p.add_argument("--workers", type=int, help="local worker processes (default: the number of cores)")
    p.add_argument("--scheduler", help="tcp://HOST:PORT of a running `dask scheduler` (or DASK_SCHEDULER_ADDRESS)")
    p.add_argument("--out", help="results directory (default benchmark/<suite>_v<version>_n<seeds>)")
    p.add_argument("--resume", action="store_true", help="keep the trials already in DIR's campaigns")
    p.add_argument("--campaign-figures", action="store_true", help="also each campaign's figures and campaign.rrd (with --resume: of a finished benchmark)")
    p.set_defaults(func=_command(".benchmark.command", "cmd_benchmark"))


def _add_reproduce(sub) -> None:
    description = (
        "Run the paper's evaluation end to end and write DIR/report.md: every table beside the paper's (its figure, ours, "
        "their ratio or difference, what differs and why) and the figures as PNG, each with the command that regenerates it alone."
    )
    p = sub.add_parser("reproduce", help="the paper's tables and figures, ours beside them: DIR/report.md", description=description)
    p.add_argument("--out", default="report", help="folder for report.md, report.json, the figures and the campaigns' folders (default report/)")
    p.add_argument("--quick", action="store_true", help="one solve per Table 1 cell and a few trials per campaign (about two minutes)")
    p.add_argument("--tiny", action="store_true", help=argparse.SUPPRESS)  # the test's sizes: not a reproduction
    workers = "campaign worker processes (default: the number of cores, or the cluster at DASK_SCHEDULER_ADDRESS when it is set)"
    p.add_argument("--workers", type=int, help=workers)
    seed = "seed of the estimator noise, the USBL fixes and the campaigns' draws, 0 <= S < 2**63 (default 0)"
    p.add_argument("--seed", type=_seed, default=0, help=seed)
    p.add_argument("--figure", type=int, help="regenerate this one figure (the paper's number) into --out, nothing else")
    p.set_defaults(func=_command(".reproduce", "cmd_reproduce"))


def build_parser() -> argparse.ArgumentParser:
    """Every subcommand's options; nothing but argparse is imported to build it."""
    parser = _Parser(
        prog="auvdock", description="AUV docking SITL simulator. Exit status: 0 success, 1 not (an infeasible plan, not docked), 2 bad input, 130 interrupted."
    )
    parser.add_argument("--debug", action="store_true", help="show tracebacks (accepted anywhere on the command line)")
    sub = parser.add_subparsers(dest="command", required=True, metavar="{plan,compare,run,montecarlo,benchmark,reproduce,replay}")
    _add_plan_and_compare(sub)
    _add_run(sub)
    _add_montecarlo(sub)
    _add_benchmark(sub)
    _add_reproduce(sub)
    p = sub.add_parser(
        "replay", help="open a recording in the Rerun viewer", description="Open a recording (.rrd, written by `auvdock run`) in the Rerun viewer."
    )
    p.add_argument("path", help="the .rrd file")
    p.set_defaults(func=_command(".replay_command", "cmd_replay"))
    return parser
