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
from numbers import Integral
from typing import Protocol

from .errors import FieldError
from .problem import Problem
from .trajectory import Trajectory

PLUGINS = ("idvd", "lglps", "baseline")  # modules of this package that register planners

MAX_NODES = 400
"""The most nodes any planner takes (a planner may register fewer, LGLPS does): IDVD
solves 400 nodes in about 0.7 s of CPU; the SITL loop resamples every plan to one node
per control step anyway, so more nodes buy nothing but set-up time."""


class Planner(Protocol):
    """What the loop, `compare` and the CLI need of a trajectory generator."""

    name: str
    nodes: int

    def solve(self, problem: Problem, warm: Trajectory | None = None) -> Trajectory: ...


@dataclass(frozen=True)
class PlannerSpec:
    """A registered generator: `build(nodes, problem, cold)` is its one-off set-up.

    `min_nodes` is the fewest nodes it can really use (plan, run and compare work there
    on the built-in scenarios; each registration says why), `max_nodes` the most."""

    name: str
    build: Callable[[int, Problem | None, bool], Planner]
    min_nodes: int
    summary: str
    guess: str | None = None  # the planner whose solution is the default initial guess ("cold" skips it)
    max_nodes: int = MAX_NODES
    flies: bool = True  # it can plan and re-plan inside the closed loop (the benchmark's default planners)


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


def spec(name: str) -> PlannerSpec:
    """The registered planner `name` (else FieldError naming the field `method`)."""
    _load()
    if name not in _REGISTRY:
        raise FieldError("planner", "method", f"unknown method {name!r} (have: {', '.join(_REGISTRY)})")
    return _REGISTRY[name]


def check_nodes(name: str, nodes: int) -> PlannerSpec:
    """The planner's spec, if `nodes` is a count it takes (else FieldError naming `nodes`)."""
    s = spec(name)
    if isinstance(nodes, bool) or not isinstance(nodes, Integral) or not s.min_nodes <= nodes <= s.max_nodes:
        raise FieldError("planner", "nodes", f"method {name} needs {s.min_nodes} to {s.max_nodes} nodes, got {nodes}")
    return s


def make_planner(name: str, nodes: int, problem: Problem | None = None, cold: bool = False) -> tuple[Planner, float]:
    """Build a registered planner for `nodes` nodes; returns (planner, set-up CPU seconds).

    `problem` tells the set-up what it must size for (LGLPS: the number of no-fly zones)."""
    s = check_nodes(name, nodes)
    if cold and s.guess is None:
        raise FieldError("planner", "cold", f"method {name!r} takes no initial guess, so a cold start has no meaning for it")
    start = time.process_time()
    planner = s.build(nodes, problem, cold)
    return planner, time.process_time() - start
