"""Live viewing: a Simulation observer that streams the run to a Rerun viewer over gRPC
while it flies (`auvdock run ... --connect [ADDR] [--pace F]`).

The stream has the same entities as the .rrd the run also writes (auvdock/recording.py
draws both): the static scene when the first tick is done, each plan as it is flown,
then the new control ticks in bulk every `every` ticks, and the result at the end. With a
pace the run waits so that simulated time advances at `pace` times wall-clock time.

The stream never costs the run: the address is checked (`viewer_url`) and a viewer must
answer there (`probe_viewer`) before the run starts (else bad input, exit 2); a viewer
that goes away during the run ends the stream only (`LiveStream.lost` says why; the run
goes on and is recorded as usual).
"""

from __future__ import annotations

import contextlib
import ipaddress
import re
import socket
import time
import urllib.parse
import uuid

import rerun as rr

from .errors import OptionError
from .recording import blueprint, log_outcome, log_plan, log_static_scene, log_time_series

DEFAULT_ADDRESS = "127.0.0.1:9876"
SCHEMES = ("rerun+http", "rerun+https", "rerun")
PROBE_TIMEOUT_S = 3.0  # how long a viewer may take to accept the connection
_LABEL = re.compile(r"(?!-)[A-Za-z0-9-]{1,63}(?<!-)")


def _host_ok(host: str) -> bool:
    try:
        ipaddress.ip_address(host)
        return True
    except ValueError:
        pass
    return 0 < len(host) <= 253 and all(_LABEL.fullmatch(label) for label in host.removesuffix(".").split("."))


def _split(address: str) -> tuple[str, str, int]:
    """(scheme, host, port) of `HOST:PORT` or `rerun+http://HOST:PORT/proxy`; OptionError if malformed."""
    bad = OptionError("--connect", f"needs HOST:PORT or rerun+http://HOST:PORT/proxy, got {address[:80]!r}")
    text = address if "://" in address else f"rerun+http://{address}/proxy"
    try:
        parts = urllib.parse.urlsplit(text)
        host, port = parts.hostname, parts.port
    except ValueError:
        raise bad from None
    if parts.scheme not in SCHEMES or host is None or port is None or not 0 < port < 65536 or not _host_ok(host):
        raise bad
    if parts.path not in ("", "/proxy") or parts.query or parts.fragment or parts.username or parts.password or not address.isprintable():
        raise bad
    return parts.scheme, host, port


def viewer_url(address: str) -> str:
    """`HOST:PORT` (or a full rerun+http URL) to the viewer's gRPC proxy URL, validated."""
    scheme, host, port = _split(address)
    shown = f"[{host}]" if ":" in host else host
    return f"{scheme}://{shown}:{port}/proxy"


def probe_viewer(url: str) -> None:
    """OptionError (exit 2, before the run) unless something accepts a connection at the
    viewer's address within PROBE_TIMEOUT_S."""
    _, host, port = _split(url)
    where = f"[{host}]:{port}" if ":" in host else f"{host}:{port}"
    try:
        with socket.create_connection((host, port), timeout=PROBE_TIMEOUT_S):
            pass
    except OSError as err:
        why = err.strerror or type(err).__name__
        raise OptionError("--connect", f"no Rerun viewer answers at {where} ({why}): start one (`rerun`) or run without --connect") from None


class LiveStream:
    def __init__(self, url: str, scenario, pace: float | None = None, every: int = 5):
        self.scenario, self.pace, self.every = scenario, pace, every
        self.rec = rr.RecordingStream("auvdock", recording_id=uuid.uuid4())
        self.rec.connect_grpc(url, default_blueprint=blueprint())
        self.sent = 0  # log rows streamed so far
        self.plans_sent = 0
        self.wall0: float | None = None
        self.lost: str | None = None  # why the stream ended early (the run goes on)

    def __call__(self, sim) -> None:
        if self.lost is None:
            try:
                self._send(sim)
            except Exception as err:  # a viewer that went away: the stream ends, not the run
                self.lost = f"{type(err).__name__}: {' '.join(str(err).split())[:200]}"
                self._close()
                return
        if self.pace and self.lost is None and self.wall0 is not None:
            lag = self.wall0 + sim.t / self.pace - time.perf_counter()
            if lag > 0:
                time.sleep(lag)

    def _send(self, sim) -> None:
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
        if sim.done:
            log_outcome(self.rec, sim.result(), sim.log())
            self.rec.flush()
            self.rec.disconnect()

    def _close(self) -> None:
        with contextlib.suppress(Exception):  # the stream is already lost: nothing more to tell
            self.rec.disconnect()
