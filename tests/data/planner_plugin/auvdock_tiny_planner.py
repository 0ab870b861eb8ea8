"""A planner from outside the repository, for the benchmark's test: it is found through
the `auvdock.planners` entry point of this folder's distribution (put the folder on
sys.path / PYTHONPATH; nothing is installed). It plans the baseline's cubic Hermite path
(guidance/baseline.py) at a fifth of the nodes asked for."""

from auvdock.guidance.baseline import HermiteBaseline
from auvdock.guidance.planners import PlannerSpec, register

register(
    PlannerSpec("tiny", lambda nodes, problem, cold: HermiteBaseline(max(2, nodes // 5)), 10, "a plug-in for the tests: the Hermite baseline at N / 5 nodes")
)
