"""A Dask scheduler or worker as a process of its own, for tests/app/test_montecarlo.py's
remote cluster: the function a multiprocessing child runs. Started from the session's fork
server (auvdock/campaign/executor.py, which has imported distributed and the simulator), a
child starts warm instead of paying a `dask` command's interpreter and imports (about 1 s
of CPU each, and the simulator's import on each worker's first trial)."""

from __future__ import annotations

import asyncio


def serve(role: str, address: str, config: dict) -> None:
    """Run a scheduler listening at `address` (tcp://HOST:PORT) or a worker of one thread
    connected to it, without a nanny or a dashboard, until the process is signalled."""
    import dask
    from distributed import Scheduler, Worker

    dask.config.set(config)
    host, port = address.removeprefix("tcp://").rsplit(":", 1)

    async def run() -> None:
        if role == "scheduler":
            async with Scheduler(host=host, port=int(port), dashboard=False) as server:
                await server.finished()
        else:
            async with Worker(address, nthreads=1, host=host, dashboard=False) as worker:
                await worker.finished()

    asyncio.run(run())
