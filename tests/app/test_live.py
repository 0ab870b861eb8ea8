"""`auvdock run --connect`: each control tick streamed to a Rerun gRPC server while the run
flies; the test starts the server itself (the rerun binary, saving what arrives)."""

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import rerun.chunk

from auvdock.cli import main

pytestmark = pytest.mark.slow  # whole runs streamed to a viewer
SHORT = Path(__file__).resolve().parents[1] / "data" / "short.toml"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.filterwarnings("ignore:RRD file has no footer")
def test_a_run_streams_to_a_grpc_server(tmp_path):
    """tests/data/short.toml (12 m in 30 s at the 50 Hz control rate): every tick arrives."""
    port, saved = free_port(), tmp_path / "arrived.rrd"
    rerun_bin = Path(sys.executable).parent / "rerun"
    server = subprocess.Popen(
        [str(rerun_bin), "--serve-grpc", "--port", str(port), "--save", str(saved)],
        env=dict(os.environ, CI="true"),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,  # the rerun script starts the viewer binary as a child: stop both
    )
    try:
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline:
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", port)) == 0:
                    break
            time.sleep(0.1)
        out = tmp_path / "r.json"
        code = main(["run", str(SHORT), "--connect", f"127.0.0.1:{port}", "--rrd", str(tmp_path / "run.rrd"), "--json", str(out)])
        assert code == 0
        size, deadline = -1, time.monotonic() + 20
        while time.monotonic() < deadline and (not saved.exists() or saved.stat().st_size != size):
            size = saved.stat().st_size if saved.exists() else -1
            time.sleep(0.5)  # until what the server saves stops growing
    finally:
        os.killpg(server.pid, signal.SIGTERM)
        server.wait(timeout=10)
    arrived = list(rerun.chunk.RrdReader(saved).stream())  # a live save has no footer: scan it
    entities = {c.entity_path for c in arrived}
    assert {"/world/dock", "/world/vehicle", "/plots/velocity/u", "/result"} <= entities
    pose = [c for c in arrived if c.entity_path == "/world/vehicle" and not c.is_static]
    streamed = np.concatenate([np.array(c.to_record_batch().column("Transform3D:translation").to_pylist()).reshape(-1, 3) for c in pose])
    written = [c for c in rerun.chunk.RrdReader(tmp_path / "run.rrd").store().stream() if c.entity_path == "/world/vehicle" and not c.is_static]
    recorded = np.concatenate([np.array(c.to_record_batch().column("Transform3D:translation").to_pylist()).reshape(-1, 3) for c in written])
    assert len(streamed) == len(recorded) > 30 * 50 + 1  # every control tick to T and after (the terminal phase), the final state
    assert np.allclose(streamed, recorded)


def test_bad_connect_address_and_pace_without_connect_are_bad_input(capsys):
    assert main(["run", "offline", "--no-record", "--connect", "nowhere"]) == 2
    assert main(["run", "offline", "--no-record", "--pace", "2"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and "--connect" in err[0] and "--pace" in err[1]
