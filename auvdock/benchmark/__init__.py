"""The docking benchmark: a fixed, versioned suite of hard conditions (suite), flown by any
registered planner through the campaign engine (runner), scored (scores) and reported
side by side (report):

    from auvdock.benchmark import Benchmark, run_benchmark
    result = run_benchmark(Benchmark.create(["idvd", "baseline"], "quick", seeds=10), workers=2)
    result.scores[0]["success_rate"], result.scores[0]["success_low"]

A planner from outside the repository is scored like the built-ins: its package registers
it through the `auvdock.planners` entry point (guidance/planners.py). `auvdock benchmark`
(auvdock/benchmark/command.py) is a thin layer over `run_benchmark`.
"""

from __future__ import annotations

from .runner import Benchmark, BenchmarkResult, flying_planners, run_benchmark
from .suite import CONDITIONS, SUITE_VERSION, Condition

__all__ = ["CONDITIONS", "SUITE_VERSION", "Benchmark", "BenchmarkResult", "Condition", "flying_planners", "run_benchmark"]
