"""Shared fixtures: scenarios and solved IDVD trajectories (solved once per session); and
`--cpu-top N`: where the suite's CPU goes (each test's CPU with its fixtures' set-up,
this process's and its waited children's, as /usr/bin/time counts them; per file too)."""

import os
import resource
import tempfile
from collections import Counter
from pathlib import Path

import pytest
from hypothesis import settings
from hypothesis.configuration import set_hypothesis_home_dir

from auvdock.guidance.idvd import IDVD
from auvdock.scenarios import load_scenario

# Nothing is written into the checkout. Hypothesis (.hypothesis/): no example database (the
# tests' examples are reproducible from their seeds, derandomize where a test asks), and
# its other files (the constants it caches from the source) in the system's temporary folder.
set_hypothesis_home_dir(Path(tempfile.gettempdir()) / "auvdock-hypothesis")
# pytest's own cache (--lf, --ff) there too: pyproject's cache_dir names this variable.
os.environ.setdefault("AUVDOCK_PYTEST_CACHE", str(Path(tempfile.gettempdir()) / "auvdock-pytest-cache"))
settings.register_profile("auvdock", database=None)
settings.load_profile("auvdock")


@pytest.fixture(scope="session")
def offline():
    return load_scenario("offline").problem


@pytest.fixture(scope="session", autouse=True)
def one_fork_server():
    """The session's local Dask clusters fork their workers from one server (auvdock/
    campaign/executor.py `fork_server_kept`): its imports are paid once, not once a cluster
    (about 1.4 s of CPU each). Nothing starts until a test opens a cluster. The server and
    its workers end with the session; --cpu-top lists their CPU on a line of its own."""
    from auvdock.campaign.executor import fork_server_kept

    with fork_server_kept():
        yield
        start = _cpu_s()
    _SESSION["the session's fork server and its local workers"] = _cpu_s() - start


@pytest.fixture(scope="session")
def idvd_offline(offline):
    """IDVD solutions of the offline scenario, keyed by node count."""
    return {n: IDVD(n).solve(offline) for n in (25, 50, 75)}


# ---------------------------------------------------------------- --cpu-top N
def pytest_addoption(parser):
    parser.addoption("--cpu-top", type=int, default=0, metavar="N", help="list the N tests and files that took the most CPU (children included)")


def _cpu_s() -> float:
    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


_CPU: dict[str, float] = {}
_SESSION: dict[str, float] = {}  # CPU of the session fixtures' tear-down (the last test's protocol runs it)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    """A test's CPU with its set-up and tear-down (a module fixture's on its first test; a
    child's when it is waited for, e.g. a cluster's workers when the cluster closes)."""
    if not item.config.getoption("--cpu-top"):
        yield
        return
    start = _cpu_s()
    yield
    _CPU[item.nodeid] = _cpu_s() - start - sum(_SESSION.values())
    _CPU.update(_SESSION)


def pytest_terminal_summary(terminalreporter, config):
    top = config.getoption("--cpu-top")
    if not top or not _CPU:
        return
    files = Counter()
    for nodeid, cpu in _CPU.items():
        files[nodeid.split("::")[0]] += cpu
    write = terminalreporter.write_line
    terminalreporter.section(f"CPU (user + system, children waited for): {sum(_CPU.values()):.1f} s in {len(_CPU)} tests")
    for name, cpu in files.most_common(top):
        write(f"{cpu:8.1f} s  {name}")
    write("")
    for nodeid, cpu in sorted(_CPU.items(), key=lambda kv: -kv[1])[:top]:
        write(f"{cpu:8.1f} s  {nodeid}")
