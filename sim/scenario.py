"""What one SITL run is asked to do: the problem, the docking station, the seabed and, in
the online scenario, the USBL model; the uncharted hazards the planner is not told of. Built from a scenario file by auvdock/scenarios.py
(or by hand, through the Python API)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from ..guidance.problem import Problem
from .dock import Dock
from .faults import Fault
from .hazards import Hazard
from .navigation import NavigationDrift
from .noise import EstimatorNoise
from .sonar_model import SonarModel
from .terminal import TerminalConfig
from .usbl import UsblModel
from .vehicle import DEFAULT_VEHICLE

if TYPE_CHECKING:  # sim/current.py compiles with numba: imported when a run asks for the water
    from .current import CurrentSpec


@dataclass(frozen=True)
class ReplanPolicy:
    """How re-plans are made (scenario table `[replan]`, docs/scenarios.md; sim/plan_manager.py
    makes them). Here, beside the scenario's other tables as data, so that loading a scenario
    imports no planner (a refused scenario stays fast, benchmarks/bench_startup.py)."""

    slice_evaluations: int = 25  # planner evaluations per control tick
    max_evaluations: int = 1000  # planner evaluations per re-plan, all ticks
    min_remaining: float = 10.0  # s: no re-plan closer to T than this (the terminal correction does the rest)
    cpu_deadline_s: float | None = None  # optional CPU seconds per re-plan (the outcome then depends on the host)


@dataclass(frozen=True)
class MonteCarloRanges:
    """A scenario's [montecarlo] table: the half-widths of a campaign's uniform draws about
    the nominal start or dock pose (the paper's Sec. 5.2: +-5 m, +-5 m, +-2 m, +-20 deg).
    Decision: the heading's half-width stays in degrees (psi_deg), as the draws are made on
    the scenario file's own tables, in the file's units, so that a drawn trial's file holds
    exactly the numbers drawn."""

    x: float = 5.0  # m
    y: float = 5.0  # m
    z: float = 2.0  # m
    psi_deg: float = 20.0  # deg
    current_speed: float = 0.1  # m/s, the `currents` set's draw of the current's mean speed
    current_direction_deg: float = 20.0  # deg, and of its direction

    def as_dict(self) -> dict[str, float]:
        return {
            "x": self.x,
            "y": self.y,
            "z": self.z,
            "psi_deg": self.psi_deg,
            "current_speed": self.current_speed,
            "current_direction_deg": self.current_direction_deg,
        }


@dataclass(frozen=True)
class Scenario:
    name: str
    path: Path | None
    problem: Problem
    dock: Dock
    seabed_depth: float
    usbl: UsblModel | None = None  # the online scenario: DS position known through USBL fixes
    vehicle: str = DEFAULT_VEHICLE  # a vehicle in models/vehicles/ (sim/vehicle.py)
    hazards: tuple[Hazard, ...] = ()  # uncharted: in the world, not in the problem (sim/hazards.py)
    estimator: EstimatorNoise = field(default_factory=EstimatorNoise)  # the [estimator] table: the noise a run flies with
    sonar: SonarModel | None = None  # the forward-looking sonar that finds them (sim/sonar.py)
    replan: ReplanPolicy = field(default_factory=ReplanPolicy)  # how re-plans are made (sim/plan_manager.py)
    terminal: TerminalConfig = field(default_factory=TerminalConfig)  # the phase after T (sim/terminal.py)
    navigation: NavigationDrift = field(default_factory=NavigationDrift)  # the DVL's bottom lock and dead reckoning (sim/navigation.py)
    current: CurrentSpec | None = None  # the water (sim/current.py); None: constant at problem.current
    montecarlo: MonteCarloRanges = field(default_factory=MonteCarloRanges)  # the [montecarlo] table (auvdock.campaign's draws)
    data: dict = field(default_factory=dict, repr=False)  # the validated tables, as read (typed above where a part of the code uses them)
    faults: tuple[Fault, ...] = ()  # actuator faults (sim/faults.py)

    @property
    def water(self) -> CurrentSpec:
        """The current flown in: the file's [current], or the problem's constant current."""
        from .current import CurrentSpec

        return self.current if self.current is not None else CurrentSpec(mean=(float(self.problem.current[0]), float(self.problem.current[1])))
