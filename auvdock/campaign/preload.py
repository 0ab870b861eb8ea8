"""Imported by the local cluster's fork server (auvdock/campaign/executor.py) before it
forks the first worker: the simulator imported and numba's compiled routines loaded once
(`trial.import_sim`), so that each worker forked from it starts with them instead of
importing them itself (0.9-1.1 s of CPU a worker) and loading them on its first trial
(0.3-0.4 s).

multiprocessing's fork server skips a preload module that raises ImportError and dies on
any other exception, and with it the cluster's start: a failure here is left to the
trials, which raise it again and record it in their rows.
"""

from __future__ import annotations

import contextlib

with contextlib.suppress(Exception):
    from .trial import import_sim

    import_sim()
