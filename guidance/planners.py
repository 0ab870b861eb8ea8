"""The trajectory generators behind one protocol, in one registry.

A planner is built once for a node count (its one-off set-up: IDVD's basis and the
factorisation of Eq. 55, LGLPS's CasADi functions) and then solves any number of
problems: `planner.solve(problem, warm=None) -> Trajectory`, whose `cpu_time_s` is the
solve alone. Generators register themselves with `register(...)` in their own module;
`PLUGINS` below lists the modules that hold the built-in ones, and installed packages
may add more through the `auvdock.planners` entry-point group (each entry point is a
module that calls `register`). The CLI's choices, `compare`, the SITL loop, campaigns
and the planner contract test all iterate over `names()`.
"""

from __future__ import annotations

import importlib
import time
from collections.abc import Callable
from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import Protocol

from auvdock.errors import OptionError

from .problem import Problem
from .trajectory import Trajectory

PLUGINS = ("idvd", "lglps", "baseline")  # modules of this package that register planners


class Planner(Protocol):
    """What the loop, `compare` and the CLI need of a trajectory generator."""

    name: str
    nodes: int

    def solve(self, problem: Problem, warm: Trajectory | None = None) -> Trajectory: ...


@dataclass(frozen=True)
class PlannerSpec:
    """A registered generator: `build(nodes, problem, cold)` is its one-off set-up."""

    name: str
    build: Callable[[int, Problem | None, bool], Planner]
    min_nodes: int
    summary: str
    guess: str | None = None  # the planner whose solution is the default initial guess ("cold" skips it)


_REGISTRY: dict[str, PlannerSpec] = {}
_loaded = False


def register(spec: PlannerSpec) -> PlannerSpec:
    if spec.name in _REGISTRY and _REGISTRY[spec.name] != spec:
        raise ValueError(f"planner {spec.name!r} registered twice")
    _REGISTRY[spec.name] = spec
    return spec


def _load() -> None:
    global _loaded
    if _loaded:
        return
    _loaded = True
    for module in PLUGINS:
        importlib.import_module(f"{__package__}.{module}")
    for ep in entry_points(group="auvdock.planners"):
        ep.load()


def names() -> tuple[str, ...]:
    """Every registered planner, built-ins first."""
    _load()
    return tuple(_REGISTRY)


def spec(name: str, option: str = "--method") -> PlannerSpec:
    _load()
    if name not in _REGISTRY:
        raise OptionError(option, f"unknown method {name!r} (have: {', '.join(_REGISTRY)})")
    return _REGISTRY[name]


def make_planner(name: str, nodes: int, problem: Problem | None = None, cold: bool = False, option: str = "--method") -> tuple[Planner, float]:
    """Build a registered planner for `nodes` nodes; returns (planner, set-up CPU seconds).

    `problem` tells the set-up what it must size for (LGLPS: the number of no-fly zones)."""
    s = spec(name, option)
    if cold and s.guess is None:
        raise OptionError("--cold", f"method {name!r} takes no initial guess, so --cold has no meaning for it")
    if not s.min_nodes <= nodes <= MAX_NODES:
        raise OptionError("--nodes", f"method {name} needs {s.min_nodes} to {MAX_NODES} nodes, got {nodes}")
    start = time.process_time()
    planner = s.build(nodes, problem, cold)
    return planner, time.process_time() - start


MAX_NODES = 400  # past this the LGLPS NLP's dense set-up and IDVD's grids outgrow any use
