"""`auvdock montecarlo`: the command line of a Monte Carlo campaign, a thin layer over
`auvdock.campaign.run_campaign` (the draws, the executor on Dask, the store, the progress
and the report are the package's; its docstrings say what each does). Its options are
declared in auvdock/cli_options.py, which names this module; it is imported only when the command runs.

The command maps the API's fields to its flags (`trials` -> `--trials`, `resume` ->
`--resume`), prints the summary table, and exits 0 when every trial docked, 1 when one
did not (or the campaign stopped early: a lost scheduler), 130 on Ctrl-C (143 SIGTERM, 129
SIGHUP: one line, which names the folder to resume only when the campaign had begun); in
every case the finished trials are in DIR/trials.jsonl and the same command with --resume
finishes.
"""

from __future__ import annotations

import sys
import time

from .errors import OptionError, fields_as_options


def require_extras(command: str = "montecarlo") -> None:
    import importlib.util

    missing = [m for m in ("distributed", "matplotlib", "pyarrow") if importlib.util.find_spec(m) is None]
    if missing:
        raise OptionError(command, f"needs {', '.join(missing)}: pip install 'auvdock[campaign]'")


def cmd_montecarlo(args) -> int:
    started = time.perf_counter()  # the wall time counts from here (the options parsed)
    from .campaign import Campaign, Existing, run_campaign
    from .campaign.report import summary_table
    from .campaign.sweep import parse_axis

    require_extras()
    if args.report and args.resume:
        raise OptionError("--report", "writes the report of the trials there and runs none: give --report or --resume, not both")
    with fields_as_options({"scenario": "scenario", **({"resume": "--report"} if args.report else {})}):  # --report reads the campaign --resume would
        sweep = tuple(parse_axis(text) for text in args.sweep)
        campaign = Campaign.create(args.scenario, args.set, args.trials, args.seed, args.hydro, args.out, args.record, args.method, sweep)
        existing = Existing.RESUME if args.resume or args.report else Existing.REFUSE
        run = {"workers": args.workers, "scheduler": args.scheduler, "existing": existing, "progress": sys.stdout, "started": started}
        result = run_campaign(campaign, **run, run_trials=not args.report)
    if result.summary is not None:
        print(summary_table(result.summary))
        print("written   " + ", ".join(str(f) for f in result.files))
    rows_file = result.out / "trials.jsonl"
    if result.stopped:
        kept = f"{len(result.rows)} of {result.trials} trials kept in {rows_file}"
        later = "; the figures were skipped: the same command with --report draws them" if result.figures_skipped else ""
        kept = f"{kept}{later}; the same command with --resume finishes the campaign"
        if not result.begun:
            kept = f"the campaign had not begun: nothing was written in {result.out}"
        if result.stopped == "interrupted":  # Ctrl-C, SIGTERM, SIGHUP: the command line's one line and status
            stop = KeyboardInterrupt()
            stop.add_note(kept)
            raise stop
        print(f"auvdock: {result.stopped}: {kept}", file=sys.stderr)
        return 1
    missed = len(result.rows) - result.docked
    if len(result.rows) < result.trials:  # --report of a campaign not finished
        print(f"auvdock: {len(result.rows)} of {result.trials} trials done; the same command with --resume finishes the campaign", file=sys.stderr)
        return 1
    if missed:
        print(f"auvdock: {missed} of {len(result.rows)} trials did not dock (Eq. 67); their rows are in {rows_file}", file=sys.stderr)
        return 1
    return 0
