"""`auvdock montecarlo`: the command line of a Monte Carlo campaign, a thin layer over
`auvdock.campaign.run_campaign` (the draws, the executor on Dask, the store, the progress
and the report are the package's; its docstrings say what each does).

The command maps the API's fields to its flags (`trials` -> `--trials`, `resume` ->
`--resume`), prints the summary table, and exits 0 when every trial docked, 1 when one
did not (or the campaign stopped early: a lost scheduler), 130 on Ctrl-C; in every case
the finished trials are in DIR/trials.jsonl and the same command with --resume finishes.
"""

from __future__ import annotations

import argparse
import sys

from .errors import OptionError, fields_as_options


def _require_extras() -> None:
    import importlib.util

    missing = [m for m in ("distributed", "matplotlib", "pyarrow") if importlib.util.find_spec(m) is None]
    if missing:
        raise OptionError("montecarlo", f"needs {', '.join(missing)}: pip install 'auvdock[campaign]'")


def cmd_montecarlo(args) -> int:
    from .campaign import Campaign, Existing, run_campaign
    from .campaign.report import summary_table

    _require_extras()
    with fields_as_options():
        campaign = Campaign.create(args.scenario, args.set, args.trials, args.seed, args.hydro, args.out, args.record)
        existing = Existing.RESUME if args.resume else Existing.REFUSE
        result = run_campaign(campaign, workers=args.workers, scheduler=args.scheduler, existing=existing)
    if result.summary is not None:
        print(summary_table(result.summary))
    rows_file = result.out / "trials.jsonl"
    if result.stopped:
        kept = f"{len(result.rows)} of {result.trials} trials kept in {rows_file}"
        print(f"auvdock: {result.stopped}: {kept}; the same command with --resume finishes the campaign", file=sys.stderr)
        return 130 if result.stopped == "interrupted" else 1
    missed = len(result.rows) - result.docked
    if missed:
        print(f"auvdock: {missed} of {len(result.rows)} trials did not dock (Eq. 67); their rows are in {rows_file}", file=sys.stderr)
        return 1
    return 0


SETS_HELP = "start / dock: the paper's two sets; both: 2 x N trials; seeds: only the run's seed varies (default: seeds for a scenario with [usbl], else both)"


def add_parser(sub, seed_type) -> argparse.ArgumentParser:
    """The `montecarlo` subcommand of auvdock/cli.py."""
    from .campaign.draws import set_names

    p = sub.add_parser("montecarlo", help="Monte Carlo campaign of SITL runs on Dask (the paper's Sec. 5.2, Fig. 21)")
    p.add_argument("scenario", help="built-in scenario name (e.g. offline) or path to a TOML file")
    p.add_argument("--set", choices=set_names(), help=SETS_HELP)
    p.add_argument("--trials", type=int, default=200, help="trials per set (default 200)")
    p.add_argument("--hydro", type=float, help="coefficient groups drawn from U(1 - F, 1 + F) (default 0.1; 0 with --set seeds)")
    p.add_argument("--seed", type=seed_type, default=0, help="campaign seed, 0 <= S < 2**63 (default 0); trial k runs with seed S + k")
    p.add_argument("--workers", type=int, help="local worker processes (default: the number of cores)")
    p.add_argument("--scheduler", help="tcp://HOST:PORT of a running `dask scheduler` (or DASK_SCHEDULER_ADDRESS)")
    p.add_argument("--out", help="results directory (default montecarlo/<scenario>_<set>_n<N>_s<seed>)")
    p.add_argument("--resume", action="store_true", help="skip the trials already in DIR/trials.jsonl")
    p.add_argument("--record", action="store_true", help="also write each trial's recording, DIR/rrd/trial_NNNN.rrd")
    p.set_defaults(func=cmd_montecarlo)
    return p
