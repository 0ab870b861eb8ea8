"""Live viewing: a Simulation observer that streams the run to a Rerun viewer over gRPC
while it flies (`auvdock run ... --connect [ADDR] [--pace F]`).

The stream has the same entities as the .rrd the run also writes (auvdock/recording.py
draws both): the static scene when the first tick is done, each plan as it is flown,
then the new control ticks in bulk every `every` ticks, and the result at the end. With a
pace the run waits so that simulated time advances at `pace` times wall-clock time.
"""

from __future__ import annotations

import time
import uuid

import rerun as rr

from .errors import OptionError
from .recording import blueprint, log_outcome, log_plan, log_static_scene, log_time_series

DEFAULT_ADDRESS = "127.0.0.1:9876"


def viewer_url(address: str) -> str:
    """`HOST:PORT` (or a full rerun+http URL) to the viewer's gRPC proxy URL."""
    if address.startswith(("rerun://", "rerun+http://", "rerun+https://")):
        return address
    host, sep, port = address.rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise OptionError("--connect", f"needs HOST:PORT or a rerun+http:// URL, got {address!r}")
    return f"rerun+http://{host}:{port}/proxy"


class LiveStream:
    def __init__(self, url: str, scenario, pace: float | None = None, every: int = 5):
        self.scenario, self.pace, self.every = scenario, pace, every
        self.rec = rr.RecordingStream("auvdock", recording_id=uuid.uuid4())
        self.rec.connect_grpc(url, default_blueprint=blueprint())
        self.sent = 0  # log rows streamed so far
        self.plans_sent = 0
        self.wall0: float | None = None

    def __call__(self, sim) -> None:
        if self.wall0 is None:
            self.wall0 = time.perf_counter()
            log_static_scene(self.rec, self.scenario, sim.log())
        if sim.k % self.every == 0 or sim.done:
            log = sim.log(self.sent)
            for t, path in log.plans[self.plans_sent :]:
                log_plan(self.rec, self.plans_sent, t, path)
                self.plans_sent += 1
            log_time_series(self.rec, log)
            self.sent += len(log.t)
        if self.pace:
            lag = self.wall0 + sim.t / self.pace - time.perf_counter()
            if lag > 0:
                time.sleep(lag)
        if sim.done:
            log_outcome(self.rec, sim.result(), sim.log())
            self.rec.flush()
            self.rec.disconnect()
