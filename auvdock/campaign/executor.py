"""Trials on Dask distributed: a LocalCluster of `workers` processes (one thread each), or
the cluster at a scheduler's address. A trial whose worker dies is rescheduled by the Dask
scheduler on another worker (up to its `distributed.scheduler.allowed-failures`, 3 by
default, then recorded as failed); a trial that raises is recorded as failed with its
error (auvdock/campaign/trial.py). Trials carry their scenario's tables, so workers on
other hosts need auvdock installed but no shared files.
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import signal
import sys
import uuid
from collections.abc import Callable, Iterator

from ..errors import FieldError, RunError
from .draws import Trial
from .trial import STARTED, failed_row, import_sim, one_line, run_trial

MAX_WORKERS = 4 * (os.cpu_count() or 1)
# Dask's upkeep on the local cluster, slowed to what a campaign needs (measured by
# benchmarks/bench_montecarlo.py --engine): the worker's statistical profiler samples every
# thread's stack each 10 ms, inside the trial's own process time; the event loop's blocked-tick
# watchdog (20 ms) only warns; the system monitor (500 ms) feeds the dashboard's plots; the
# memory watch (100 ms) still restarts a worker past its limit, within a second. None of it
# decides a trial's result.
LEAN_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.worker.memory.monitor-interval": "1s",
}


# The local workers are forked from one server process that has imported the simulator and
# loaded numba's compiled routines (auvdock/campaign/preload.py) rather than spawned, each
# importing them itself (0.9-1.1 s of CPU) and loading them on its first trial (0.3-0.4 s).
# A worker the nanny restarts later is spawned (Dask's default), as before. Where the
# platform has no fork server, every worker is spawned.
FORK_CONFIG = {"distributed.worker.multiprocessing-method": "forkserver"} if "forkserver" in multiprocessing.get_all_start_methods() else {}
PRELOAD = ("distributed", "auvdock.campaign.preload")
_holders = 0  # local clusters of this process open now, and `fork_server_kept` blocks: they share the one fork server


def _hold_fork_server() -> None:
    """A local cluster is starting: the fork server started (with PRELOAD) unless it runs."""
    global _holders
    _holders += 1
    if FORK_CONFIG:
        _start_fork_server()  # a running server is kept (ensure_running)


@contextlib.contextmanager
def fork_server_kept() -> Iterator[None]:
    """Keep the local clusters' fork server from one cluster to the next for the block: a
    process that opens many local clusters one after another (a test session) then starts
    the server (its imports: about 1.4 s of CPU) once, with its first cluster, instead of
    once a cluster. It stops at the block's end when no cluster is open; until then its
    workers' CPU is not in this process's children (getrusage)."""
    global _holders
    _holders += 1
    try:
        yield
    finally:
        _release_fork_server(closed=True)


def _release_fork_server(closed: bool) -> None:
    """A local cluster has ended; `closed`: its workers were closed and have exited. When no
    local cluster holds the server, it is stopped and waited for: its workers are its
    children, so their CPU and its own then count in this process's children (getrusage)
    as spawned workers' do; left running, it would end unwaited at exit. The wait returns
    once every process it forked has exited (each holds its "alive" pipe), so a cluster
    whose start was interrupted (its workers left to end on their own) does not wait.
    multiprocessing stops its server only through a private call (`ForkServer._stop`,
    which its own tests use); without that call the server lives, idle, until this
    process exits."""
    global _holders
    _holders -= 1
    if FORK_CONFIG and _holders == 0 and closed:
        from multiprocessing import forkserver

        stop = getattr(forkserver._forkserver, "_stop", None)
        if stop is not None:
            stop()


def _start_fork_server() -> None:
    """The server started with PRELOAD, and with SIGINT ignored from its first instruction
    (a disposition the server inherits, and each worker it forks inherits from it): a
    Ctrl-C to the process group while the server imports would kill it, and the cluster's
    start with a traceback. The campaign alone decides what a Ctrl-C stops."""
    import threading
    from multiprocessing import forkserver

    import dask
    from distributed.utils import get_mp_context

    with dask.config.set(FORK_CONFIG):
        get_mp_context().set_forkserver_preload(list(PRELOAD))  # after Dask's own, which it sets once
    with _worker_environ():
        if threading.current_thread() is not threading.main_thread():  # signal handlers are the main thread's
            forkserver.ensure_running()
            return
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
        try:
            forkserver.ensure_running()  # the server's process started (its imports run in it, not here)
        finally:
            signal.signal(signal.SIGINT, previous)


@contextlib.contextmanager
def _worker_environ() -> Iterator[None]:
    """The environment Dask's nanny gives a worker it spawns (`distributed.nanny.pre-spawn-
    environ`: one OpenBLAS/OpenMP/MKL thread, malloc's trim threshold), set while the fork
    server starts, so that the server, which loads numpy and with it OpenBLAS before any
    worker is forked, and so every worker it forks, have it too; a variable already set is
    left as it is. Without it each forked worker's OpenBLAS kept a thread per core, which
    spun on the other core after the planner's linear algebra: 0.05 s of CPU a trial in
    `montecarlo offline --set both` (0.194 -> 0.142 s, the runs' own) with the same rows."""
    import dask

    wanted = {k: str(v) for k, v in dask.config.get("distributed.nanny.pre-spawn-environ", {}).items() if k not in os.environ}
    os.environ.update(wanted)
    try:
        yield
    finally:
        for k in wanted:
            os.environ.pop(k, None)


def _quiet_dask() -> None:
    """Dask's logging off the terminal: workers joining, a worker restarted, a heartbeat
    that meets a scheduler already closed at shutdown. What matters to a campaign, a
    trial that failed and why, is in its row."""
    for name in ("distributed", "tornado", "bokeh"):
        logging.getLogger(name).setLevel(logging.CRITICAL)


def check_workers(workers: int | None) -> int:
    """The local cluster's size: `workers`, default the number of cores."""
    if workers is None:
        return os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= MAX_WORKERS:
        raise FieldError("campaign", "workers", f"must lie in [1, {MAX_WORKERS}] (4 worker processes per core), got {workers}")
    return workers


def scheduler_address(scheduler: str | None, workers: int | None) -> str | None:
    """`scheduler`, else DASK_SCHEDULER_ADDRESS, else None (a local cluster); an address Dask
    can dial, tcp://HOST:PORT or tls://HOST:PORT (checked before a Client is made: a Client
    that fails on a malformed address hangs at exit)."""
    from distributed.comm.addressing import parse_address, parse_host_port

    address = scheduler or os.environ.get("DASK_SCHEDULER_ADDRESS") or None
    if address is None:
        return None
    if workers is not None:
        via = "" if scheduler else " (DASK_SCHEDULER_ADDRESS is set)"
        raise FieldError("campaign", "workers", f"sizes a local cluster; with a scheduler{via} the cluster's own workers run the trials")
    try:
        scheme, location = parse_address(address)
        if scheme not in ("tcp", "tls"):
            raise ValueError(f"the protocol {scheme!r}")
        parse_host_port(location)
    except ValueError as err:
        raise FieldError("campaign", "scheduler", f"needs tcp://HOST:PORT, got {address!r} ({err})") from None
    return address


def _worker_plugin():
    """A worker plugin that makes the local workers ignore SIGINT: Ctrl-C on a terminal
    reaches the whole process group, and the campaign (not each worker) decides what stops."""
    from distributed import WorkerPlugin

    class IgnoreInterrupt(WorkerPlugin):
        def setup(self, worker) -> None:
            signal.signal(signal.SIGINT, signal.SIG_IGN)

    return IgnoreInterrupt()


@contextlib.contextmanager
def _workers_stderr() -> Iterator[None]:
    """/dev/null as the standard error the local workers inherit when they are spawned: a
    Ctrl-C reaches the whole process group, and a worker still importing Python would print
    its traceback (five of them, ninety lines) before the plugin below makes it ignore
    SIGINT. A worker has nothing else to say there: Dask's logs are off, and a trial's
    failure is in its row. The campaign's own stderr is back when the workers are up."""
    with contextlib.suppress(AttributeError, ValueError, OSError):
        sys.stderr.flush()
    saved = os.dup(2)
    null = os.open(os.devnull, os.O_WRONLY)
    os.dup2(null, 2)
    os.close(null)
    try:
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


@contextlib.contextmanager
def dask_client(workers: int, scheduler: str | None) -> Iterator:
    """A Client of the cluster at `scheduler`, or of a new LocalCluster of `workers`
    processes with one thread each (its dashboard, if bokeh is installed, on a free port,
    and Dask's upkeep slowed: LEAN_CONFIG). The workers there import the simulator before
    any trial's clock starts."""
    import dask
    from distributed import Client, LocalCluster

    _quiet_dask()
    if scheduler:
        try:
            client = Client(scheduler, timeout="10s", set_as_default=False)
        except (OSError, TimeoutError, ValueError, TypeError) as err:
            raise FieldError("campaign", "scheduler", f"cannot reach {scheduler}: {one_line(err)}") from None
        with client:
            client.run(import_sim)
            yield client
        return
    try:
        with dask.config.set({**LEAN_CONFIG, **FORK_CONFIG}), _workers_stderr():  # the workers take the configuration they are spawned with
            _hold_fork_server()  # the server, started here, has the workers' standard error
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0", silence_logs=logging.CRITICAL)
    except BaseException:
        _release_fork_server(closed=False)
        raise
    try:
        with cluster, Client(cluster, set_as_default=False) as client:
            client.register_plugin(_worker_plugin(), name="auvdock-ignore-sigint")
            client.run(import_sim)  # nothing left to do on a worker forked from the warm server
            yield client
    finally:
        _release_fork_server(closed=True)


def execute(client, trials: list[Trial], on_done: Callable[[Trial, dict, dict], None], on_retry: Callable[[int, str], None] | None = None) -> None:
    """Submit every trial and hand each finished one to `on_done` as it completes; a trial
    started again (its worker was lost, the scheduler retries it) is handed to `on_retry`
    (trial number, the worker it starts on). A future the engine itself failed
    (KilledWorker after the scheduler's retries, a worker that cannot unpickle the task)
    is the trial's failure; a lost scheduler is a RunError (the finished trials are kept;
    resuming finishes)."""
    from concurrent.futures import CancelledError

    from distributed import as_completed

    if on_retry is not None:
        started: set[int] = set()

        def seen(event) -> None:
            msg = event[1]
            if msg["trial"] in started:
                on_retry(msg["trial"], msg["worker"])
            started.add(msg["trial"])

        client.subscribe_topic(STARTED, seen)
    token = uuid.uuid4().hex[:8]
    futures = client.map(run_trial, trials, key=[f"auvdock-trial-{token}-{t.trial}" for t in trials], pure=False)
    by_key = {f.key: t for f, t in zip(futures, trials, strict=True)}
    try:
        for fut in as_completed(futures, loop=client.loop):
            trial = by_key[fut.key]
            try:
                row, extras = fut.result()
            except CancelledError:
                raise RunError("the Dask scheduler cancelled the campaign's trials (lost connection?); resuming finishes it") from None
            except Exception as err:  # the engine failed this trial (KilledWorker, unpicklable task)
                row, extras = failed_row(trial, err), {}
            on_done(trial, row, extras)
            fut.release()
    finally:
        client.cancel([f for f in futures if not f.done()])
        if on_retry is not None:
            client.unsubscribe_topic(STARTED)
