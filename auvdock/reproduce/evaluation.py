"""The evaluation's data, each piece computed once, when a section first asks for it
(`Context`): the references' solutions (50 nodes, the paper's), `auvdock compare`'s rows, IDVD's node times, the SITL
runs of Table 3, the two campaigns (through the campaign API, `run_campaign`, on one Dask
cluster for both) and one online realisation with every plan it flew."""

from __future__ import annotations

import contextlib
import sys
import time
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from ..campaign import Campaign, CampaignResult, Existing, run_campaign
from ..campaign.executor import check_workers, dask_client, scheduler_address
from ..campaign.store import Store
from ..compare import compare
from ..errors import RunError
from ..guidance.lglps import lgl_nodes
from ..guidance.planners import make_planner
from ..guidance.trajectory import Trajectory
from ..scenarios import load_scenario

NODES = 50  # the paper's Figs. 4-15, 19-20 and Table 3
METHODS = ("idvd", "idvd-rate", "lglps7", "lglps10")  # Table 1's (and the rate-bounded IDVD)
BENCHMARKS = ("idvd", "lglps7", "lglps10")  # Figs. 11-14 and Table 3


@dataclass(frozen=True)
class Sizes:
    name: str
    repeat: int  # solves per Table 1 cell (median time)
    node_counts: tuple[int, ...]
    trials: int  # Monte Carlo trials per set (start, dock)
    online_seeds: int  # online realisations for the success rate
    nodes: int = NODES  # the references' node count (Figs. 4-15, 19-20, Table 3)


SIZES = {
    "full": Sizes("full", 5, (15, 25, 50, 75), 200, 100),
    "quick": Sizes("quick", 1, (15, 25, 50, 75), 10, 6),
    "tiny": Sizes("tiny", 1, (15,), 1, 1, nodes=25),  # the test's; not a reproduction (25-node LGLPS: a sixth of the 50-node solves' CPU; Table 1 at one N)
}


# ---------------------------------------------------------------------- campaigns
def campaigns(sizes: Sizes, seed: int, out: Path) -> dict[str, Campaign]:
    """The report's two campaigns (validated: the seed rule, the scenarios), each in its own
    folder of `out`: Fig. 21's (offline, both sets) and the online seeds'."""
    return {
        "offline": Campaign.create("offline", "both", sizes.trials, seed, out=out / "montecarlo-offline"),
        "online": Campaign.create("online", "seeds", sizes.online_seeds, seed, out=out / "montecarlo-online"),
    }


def check_campaign_folders(campaigns: dict[str, Campaign]) -> None:
    """Refuse, before any work, a campaign folder that holds another campaign (reproduce
    resumes its own campaigns and never replaces anything else)."""
    for c in campaigns.values():
        Store(c, Existing.RESUME_OR_START, lock=False).close()


def campaign(c: Campaign, client) -> CampaignResult:
    """Run (or resume) one of the report's campaigns through the campaign API on the Dask
    `client`; every trial is in the result, or this raises (Ctrl-C: KeyboardInterrupt;
    stopped early: RunError)."""
    result = run_campaign(c, existing=Existing.RESUME_OR_START, progress=sys.stdout, client=client)
    if result.stopped == "interrupted":
        raise KeyboardInterrupt
    if not result.complete or result.summary is None:
        raise RunError(f"the {c.scenario} campaign stopped with {len(result.rows)} of {result.trials} trials done (see {c.out}): {result.stopped}")
    return result


# ---------------------------------------------------------------------- the evaluation's data
@dataclass
class Context:
    """The evaluation's data, each piece computed once, when a section first asks for it."""

    sizes: Sizes
    seed: int
    workers: int | None  # None: the number of cores, or the cluster at DASK_SCHEDULER_ADDRESS
    campaigns: dict[str, Campaign]  # the campaigns write their folders in DIR as their trials finish
    timings: dict = field(default_factory=dict)  # piece -> (wall s, CPU s)
    _sitl: dict = field(default_factory=dict)
    _cluster: contextlib.ExitStack = field(default_factory=contextlib.ExitStack)
    _client: object = None

    def client(self):
        """The Dask client both campaigns run on: a local cluster of `workers` processes (or
        the cluster at DASK_SCHEDULER_ADDRESS), started when the first campaign asks and
        closed with the context (`close`)."""
        if self._client is None:
            address = scheduler_address(None, self.workers)
            n = check_workers(self.workers)
            where = f"connecting to the Dask scheduler at {address}" if address else f"starting a local Dask cluster of {n} worker processes"
            print(f"reproduce: {where} (both campaigns run on it)", flush=True)
            self._client = self._cluster.enter_context(dask_client(n, address))
        return self._client

    def close(self) -> None:
        self._cluster.close()

    def timed(self, name: str, compute):
        wall, cpu = time.perf_counter(), time.process_time()
        value = compute()
        self.timings[name] = (time.perf_counter() - wall, time.process_time() - cpu)
        return value

    @cached_property
    def offline(self):
        return load_scenario("offline")

    @cached_property
    def solutions(self) -> dict[str, Trajectory]:
        """The IDVD solution at the sizes' node count (the paper's 50) and both LGLPS solutions
        started from it (Fig. 7)."""
        n = self.sizes.nodes

        def solve():
            problem = self.offline.problem
            out = {"idvd": make_planner("idvd", n, problem)[0].solve(problem)}
            for m in ("lglps7", "lglps10"):
                out[m] = make_planner(m, n, problem)[0].solve(problem, out["idvd"])
            return out

        return self.timed(f"{n}-node solutions (Figs. 4-15)", solve)

    @cached_property
    def benchmark(self) -> list[dict]:
        """`auvdock compare`'s rows: every method at every node count (Tables 1-2, Figs. 16-17)."""
        problem = self.offline.problem
        return self.timed("Table 1 (compare)", lambda: compare(problem, self.sizes.node_counts, METHODS, self.sizes.repeat))

    @cached_property
    def node_times(self) -> dict[tuple[str, int], np.ndarray]:
        """Fig. 18: IDVD's node times (even in the virtual arc) and the LGL nodes (Eq. 32)."""
        problem = self.offline.problem
        out = {}
        for n in self.sizes.node_counts:
            out[("idvd", n)] = make_planner("idvd", n, problem)[0].solve(problem).t
            out[("lglps7", n)] = 0.5 * problem.T * (lgl_nodes(n) + 1.0)
        return out

    def sitl(self, method: str) -> tuple:
        """(RunResult, RunLog) of the SITL run flying `method`'s reference (Table 3;
        Figs. 19-20 for IDVD): RunConfig's defaults and the seed."""
        from ..sim.simulation import RunConfig, run

        if method not in self._sitl:
            config = RunConfig(method=method, nodes=self.sizes.nodes, seed=self.seed)
            self._sitl[method] = self.timed(f"Table 3 ({method} run)", lambda: run(self.offline, config))
        return self._sitl[method]

    @cached_property
    def montecarlo(self) -> CampaignResult:
        """Fig. 21: both trial sets of the offline scenario, the paper's 10% hydrodynamic variation."""
        return self.timed("Fig. 21 (Monte Carlo)", lambda: campaign(self.campaigns["offline"], self.client()))

    @cached_property
    def online_campaign(self) -> CampaignResult:
        """The online scenario over the seeds seed .. seed + n - 1 (its success rate)."""
        return self.timed("online campaign", lambda: campaign(self.campaigns["online"], self.client()))

    @cached_property
    def online(self) -> tuple:
        """One online realisation (the seed): (result, log, [(t, plan flown)])."""
        return self.timed("Figs. 23-25 (online run)", lambda: online_realisation(load_scenario("online"), self.seed))


def online_realisation(scenario, seed: int) -> tuple:
    """One SITL run with every plan it flew: (RunResult, RunLog, [(t0, Trajectory)]); an
    observer of the simulation keeps each plan when it comes into force."""
    from ..sim.simulation import RunConfig, run

    flown: list[Trajectory] = []

    def keep(sim) -> None:
        traj = sim.plans.current.traj
        if not flown or flown[-1] is not traj:
            flown.append(traj)

    result, log = run(scenario, RunConfig(seed=seed), observers=[keep])
    return result, log, [(t0, traj) for (t0, _), traj in zip(log.plans, flown, strict=True)]


def thruster_wrench(scenario, thrust: np.ndarray) -> np.ndarray:
    """(K, 3): surge force, heave force and yaw moment of the delivered thrusts (K, n), each
    a force along its axis at its site on the scenario's vehicle (control/allocation.py)."""
    from ..control.allocation import wrench_columns
    from ..sim.simulation import RunConfig, build_world

    g = build_world(scenario, RunConfig()).params.geometry
    assert g is not None  # a World reads its vehicle's geometry from the MJCF
    B = wrench_columns(g.thruster_pos, g.thruster_axis)[[0, 2, 5]]  # X, Z, N
    return np.asarray(thrust) @ B.T
