"""`auvdock benchmark`: the command line of the benchmark, a thin layer over
`auvdock.benchmark.run_benchmark` (its options are declared in auvdock/cli.py). It maps the
API's fields to flags, prints one line a campaign and the success table, and exits 0 when
every campaign ran (a planner that did not dock is a score, not a failure), 1 when the
benchmark stopped early (a lost scheduler), 130 on Ctrl-C; the same command with
--resume finishes it.
"""

from __future__ import annotations

import sys

from ..errors import fields_as_options
from ..montecarlo import require_extras


def cmd_benchmark(args) -> int:
    from .report import markdown
    from .runner import Benchmark, run_benchmark

    require_extras("benchmark")
    with fields_as_options():
        bench = Benchmark.create(args.planners, args.suite, args.seeds, args.conditions, args.out)
        result = run_benchmark(bench, workers=args.workers, scheduler=args.scheduler, resume=args.resume, campaign_figures=args.campaign_figures)
    table = markdown(bench, result.scores)
    print(table[: table.find("## Every score")].rstrip())
    print(f"\nreport: {bench.out / 'benchmark.md'} ({result.wall_s:.1f} s wall)")
    if result.stopped:
        print(f"auvdock: {result.stopped}: the same command with --resume finishes the benchmark", file=sys.stderr)
        return 130 if result.stopped == "interrupted" else 1
    return 0
