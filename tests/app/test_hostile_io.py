"""Hostile output and signals (docs/cli.md, "Signals and output faults"): no file written
through a symbolic link, a result written before anything is printed and never lost to a
closed or full stdout, a viewer that is not there said before the run, SIGTERM and SIGHUP
handled as Ctrl-C, an output fault naming its file; and the scenario loader's cheap scan,
bounds and built-in rule. The cases run as a user runs `auvdock` (subprocesses on
tests/data/short.toml, a run of a few seconds) where the process is the point (a file size
limit and the interpreter's SIGXFSZ, a closed, full or missing stdout, signals and their
inherited dispositions) and in-process through `main(argv)` where that is the same check."""

from __future__ import annotations

import errno
import json
import os
import resource
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from test_cli_hostile import CORPUS, SHORT, cpu_deadline, files, finished, one_line

from auvdock import files as output
from auvdock.cli import main
from auvdock.errors import ScenarioError
from auvdock.scenarios import MAX_ITEMS, MAX_KEY_PARTS, load_scenario

pytestmark = pytest.mark.slow  # whole runs in subprocesses, signals and pipes


def cli(*args, cwd: Path, code: str | None = None, env: dict | None = None, **popen) -> subprocess.Popen:
    cmd = [sys.executable, "-c", code, *args] if code else [sys.executable, "-m", "auvdock.cli", *args]
    popen.setdefault("stdout", subprocess.PIPE)
    return subprocess.Popen(cmd, cwd=cwd, stderr=subprocess.PIPE, text=True, env={**os.environ, **(env or {})}, **popen)


@pytest.fixture
def short(tmp_path) -> Path:
    path = tmp_path / "short.toml"
    path.write_text(SHORT)
    return path


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


# ---------------------------------------------------------------- symbolic links
@pytest.mark.parametrize(
    "args",
    [
        ["run", "{short}", "--no-record", "--json", "link"],
        ["run", "{short}", "--rrd", "link"],
        ["plan", "{short}", "--out", "link"],
        ["compare", "{short}", "--nodes", "8", "--methods", "idvd", "--repeat", "1", "--out", "link"],
    ],
    ids=["run --json", "run --rrd", "plan --out", "compare --out"],
)
@pytest.mark.parametrize("dangling", [True, False], ids=["dangling link", "link to a file"])
def test_an_output_that_is_a_link_is_refused_and_its_target_untouched(tmp_path, short, monkeypatch, args, dangling):
    target = tmp_path / "elsewhere" / "victim.log"
    target.parent.mkdir()
    if not dangling:
        target.write_text("someone else's file\n")
    work = tmp_path / "work"
    work.mkdir()
    (work / "link").symlink_to(target)
    monkeypatch.chdir(work)
    before = files(work)
    code = main([a.format(short=short) for a in args])
    assert code == 2
    assert files(work) == before and os.path.islink(work / "link")
    assert (target.read_text() == "someone else's file\n") if not dangling else not target.exists()


def test_a_link_placed_after_the_check_is_not_written_through(tmp_path):
    """The writers themselves refuse a link (a race with the up-front check): atomic
    writes, appends, and sub-folders; nothing lands outside the folder."""
    outside = tmp_path / "outside"
    outside.mkdir()
    inside = tmp_path / "inside"
    inside.mkdir()
    (inside / "r.json").symlink_to(outside / "x.json")
    (inside / "rows.jsonl").symlink_to(outside / "rows.log")
    (inside / "rrd").symlink_to(outside)
    with pytest.raises(OSError) as caught:
        output.write_json_atomic(inside / "r.json", {"a": 1})
    assert caught.value.errno == errno.ELOOP and caught.value.filename == str(inside / "r.json")
    with pytest.raises(OSError) as caught:
        output.append_line(inside / "rows.jsonl", "{}")
    assert caught.value.errno == errno.ELOOP
    with pytest.raises(OSError):
        output.subfolder(inside, "rrd")
    assert list(outside.iterdir()) == []
    assert not [p for p in inside.iterdir() if p.name.endswith(".tmp")]
    output.append_line(inside / "new.jsonl", '{"trial": 0}')
    output.append_line(inside / "new.jsonl", '{"trial": 1}')
    assert (inside / "new.jsonl").read_text() == '{"trial": 0}\n{"trial": 1}\n'
    assert output.subfolder(inside, "scenarios").is_dir()


def test_a_write_fault_names_the_file_not_its_temporary(tmp_path):
    def fail(tmp):
        raise OSError(errno.ENOSPC, "No space left on device")

    with pytest.raises(OSError) as caught, output.atomic_path(tmp_path / "r.json") as tmp:
        fail(tmp)
    assert caught.value.filename == str(tmp_path / "r.json") and caught.value.errno == errno.ENOSPC
    assert list(tmp_path.iterdir()) == []


def test_ulimit_f_names_the_file(tmp_path, short):
    """`ulimit -f`: the plan's JSON cannot be written; one line names it; no temporary left."""

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (2048, 2048))

    code, out, err = finished(cli("plan", str(short), "--out", "p.json", cwd=tmp_path, preexec_fn=limit))
    assert code == 1 and one_line(err) == "auvdock: p.json: File too large; the result is printed above"
    assert [p.name for p in tmp_path.iterdir()] == ["short.toml"]


@pytest.mark.parametrize("limit, code, says", [(1024, 1, "r.json: File too large; the result is printed above"), (100_000, 0, "recording r.rrd not written")])
def test_a_file_size_limit_costs_no_table_and_no_hang(tmp_path, short, limit, code, says):
    """`ulimit -f`: the JSON (1 kB) or only the recording (100 kB) cannot be written. The
    table is printed either way, one line names the file, nothing hangs (Rerun's own file
    sink blocked forever here: recordings are drawn in memory and written by Python)."""

    def cap():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    status, out, err = finished(cli("run", str(short), "--json", "r.json", "--rrd", "r.rrd", cwd=tmp_path, preexec_fn=cap), timeout=120)
    assert status == code and says in one_line(err) and "docked (Eq. 67)     yes" in out
    assert not (tmp_path / "r.rrd").exists() and not list(tmp_path.glob(".*.tmp"))


def test_a_name_ending_in_a_slash_is_refused(tmp_path, short, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["run", str(short), "--no-record", "--json", "r.json/"]) == 2
    assert "the name ends in a slash" in one_line(capsys.readouterr().err)
    assert [p.name for p in tmp_path.iterdir()] == ["short.toml"]


# ---------------------------------------------------------------- stdout closed or full
@pytest.mark.parametrize("unbuffered", ["1", ""], ids=["PYTHONUNBUFFERED=1", "buffered"])
def test_a_closed_pipe_never_costs_the_result(tmp_path, short, unbuffered):
    """`auvdock run S --json r.json --rrd r.rrd | true`: both files written, exit 141, one line."""
    proc = cli("run", str(short), "--json", "r.json", "--rrd", "r.rrd", cwd=tmp_path, env={"PYTHONUNBUFFERED": unbuffered})
    proc.stdout.close()
    code, _, err = finished(proc)
    assert code == 141 and "output closed early (broken pipe)" in one_line(err)
    assert json.loads((tmp_path / "r.json").read_text())["rrd"] == "r.rrd"
    assert (tmp_path / "r.rrd").read_bytes()[:3] == b"RRF"


def test_a_full_stdout_never_costs_the_result(tmp_path, short):
    with open("/dev/full", "w") as full:
        code, _, err = finished(cli("plan", str(short), "--out", "p.json", cwd=tmp_path, stdout=full))
    assert code == 1 and "cannot write to stdout (No space left on device)" in one_line(err)
    assert json.loads((tmp_path / "p.json").read_text())["success"] is True


def test_closed_standard_streams_take_no_file(tmp_path, short):
    """`auvdock run ... >&- 2>&-`: the run writes its files (none takes descriptor 1)."""
    code = subprocess.call(f"exec {sys.executable} -m auvdock.cli run {short} --json r.json --rrd r.rrd >&- 2>&-", shell=True, cwd=tmp_path)
    assert code == 0
    assert json.loads((tmp_path / "r.json").read_text())["docked"] is True
    assert (tmp_path / "r.rrd").read_bytes()[:3] == b"RRF"


def test_a_closed_pipe_is_one_line(tmp_path):
    proc = cli("compare", "offline", "--nodes", "8", "--methods", "idvd,baseline", "--repeat", "1", cwd=tmp_path)
    proc.stdout.close()  # `auvdock compare ... | head -0`
    code, _, err = finished(proc)
    assert code == 141 and "broken pipe" in one_line("\n".join(line for line in err.splitlines() if not line.startswith("compare: [")))


# ---------------------------------------------------------------- the live stream
def test_a_dead_viewer_is_said_before_the_run(tmp_path, short, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    code = main(["run", str(short), "--json", "r.json", "--connect", f"127.0.0.1:{free_port()}"])
    out, err = capsys.readouterr()
    assert code == 2 and "no Rerun viewer answers at 127.0.0.1:" in one_line(err) and out == ""
    assert [p.name for p in tmp_path.iterdir()] == ["short.toml"]  # no runs/, no r.json


def test_a_viewer_lost_during_the_run_costs_the_stream_only(tmp_path, short, monkeypatch, capsys):
    from auvdock import live

    calls = []

    def send(self, sim):
        calls.append(sim.k)
        if len(calls) == 20:
            raise RuntimeError("gRPC has been unable to connect for 6s")

    monkeypatch.setattr(live, "probe_viewer", lambda url: None)
    monkeypatch.setattr(live.LiveStream, "_send", send)
    monkeypatch.chdir(tmp_path)
    assert main(["run", str(short), "--json", "r.json", "--rrd", "r.rrd", "--connect"]) == 0
    out, err = capsys.readouterr()
    assert "live stream to 127.0.0.1:9876 lost (RuntimeError: gRPC has been unable" in one_line(err)
    assert len(calls) == 20 and "docked (Eq. 67)     yes" in out
    assert json.loads((tmp_path / "r.json").read_text())["rrd"] == "r.rrd"


@pytest.mark.parametrize(
    "args, says",
    [
        (["--connect", "nowhere"], "--connect: needs HOST:PORT"),
        (["--connect", "[::1]:x"], "--connect: needs HOST:PORT"),
        (["--connect", "a b:80"], "--connect: needs HOST:PORT"),
        (["--connect", "localhost:99999"], "--connect: needs HOST:PORT"),
        (["--connect", "rerun+http://"], "--connect: needs HOST:PORT"),
        (["--connect", "ftp://host:21"], "--connect: needs HOST:PORT"),
        (["--connect", "rerun+http://h:1/x?y"], "--connect: needs HOST:PORT"),
        (["--connect", "h\n:1"], "--connect: needs HOST:PORT"),
        (["--connect", "127.0.0.1:1", "--pace", "1e-300"], "--pace: must lie in [0.1, 100]"),
        (["--connect", "127.0.0.1:1", "--pace", "0.001"], "--pace: must lie in [0.1, 100]"),
        (["--connect", "127.0.0.1:1", "--pace", "nan"], "--pace: must lie in [0.1, 100]"),
        (["--connect", "127.0.0.1:1", "--pace", "1e300"], "--pace: must lie in [0.1, 100]"),
        (["--rrd", ""], "--rrd: needs a file name, got ''"),
        (["--json", ""], "--json: needs a file name, got ''"),
    ],
)
def test_bad_stream_options_are_bad_input(tmp_path, short, monkeypatch, capsys, args, says):
    monkeypatch.chdir(tmp_path)
    assert main(["run", str(short), *args]) == 2
    assert says in one_line(capsys.readouterr().err)
    assert [p.name for p in tmp_path.iterdir()] == ["short.toml"]


def test_an_rrd_name_that_is_not_utf8_is_refused_up_front(tmp_path, short, monkeypatch, capsys):
    """The byte 0xff in argv reaches main as the interpreter decodes it (os.fsdecode's
    surrogate escape)."""
    monkeypatch.chdir(tmp_path)
    code = main(["run", str(short), "--rrd", os.fsdecode(b"r\xff.rrd")])
    out, err = capsys.readouterr()
    assert code == 2 and "--rrd: cannot write 'r\\xff.rrd': the name is not valid UTF-8" in one_line(err) and out == ""


def test_replay_hands_the_viewer_a_path_named_like_an_option(tmp_path, monkeypatch, capsys):
    """`auvdock replay -- --help`: the viewer gets `-- --help` (a file), and a viewer that
    fails is one line, exit 1 (not its usage text and status)."""
    viewer = tmp_path / "rerun"
    viewer.write_text(f'#!/bin/sh\nprintf "%s\\n" "$@" > {tmp_path}/argv\nexit 3\n')
    viewer.chmod(0o755)
    (tmp_path / "--help").write_bytes(b"RRF2 a recording")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("PATH", f"{tmp_path}:{os.environ['PATH']}")
    monkeypatch.setenv("DISPLAY", ":0")
    assert main(["replay", "--", "--help"]) == 1
    assert (tmp_path / "argv").read_text().splitlines() == ["--", "--help"]
    assert "the Rerun viewer exited with status 3" in one_line(capsys.readouterr().err)


# ---------------------------------------------------------------- SIGTERM and SIGHUP
SLOW_RECORDING = """import signal, sys, time
for sig in (signal.SIGTERM, signal.SIGHUP):
    signal.signal(sig, signal.SIG_DFL)  # as a shell starts it (a test runner may ignore SIGHUP)
import auvdock.recording
def slow(*args):
    open("drawing", "w").close()  # the recording is being drawn: stopped here
    time.sleep(60)
auvdock.recording.log_time_series = slow
from auvdock.cli import main
sys.argv[0] = "auvdock"
sys.exit(main())
"""


@pytest.mark.parametrize("sig, code, says", [(signal.SIGTERM, 143, "terminated (SIGTERM)"), (signal.SIGHUP, 129, "hung up (SIGHUP)")])
def test_a_signal_during_the_recording_keeps_the_result_and_removes_the_temporary(tmp_path, short, sig, code, says):
    proc = cli("run", str(short), "--json", "r.json", cwd=tmp_path, code=SLOW_RECORDING)
    deadline = time.monotonic() + 120
    while not (tmp_path / "drawing").exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    proc.send_signal(sig)
    status, out, err = finished(proc)
    assert status == code and one_line(err) == f"auvdock: {says}; the result is in r.json"
    assert "docked (Eq. 67)     yes" in out and json.loads((tmp_path / "r.json").read_text())["rrd"] is None
    assert list((tmp_path / "runs").iterdir()) == []  # no temporary, no empty reserved name
    assert not list(tmp_path.glob("**/.*.tmp"))


NOHUP = """import os, signal, sys, threading
signal.signal(signal.SIGHUP, signal.SIG_IGN)  # as nohup starts it
sys.argv[0] = "auvdock"
from auvdock.cli import main
threading.Timer(1.0, os.kill, (os.getpid(), signal.SIGHUP)).start()
sys.exit(main())
"""


def test_a_signal_the_parent_ignores_stays_ignored(tmp_path, short):
    """Under nohup (SIGHUP ignored) a hang-up does not stop the run."""
    status, out, err = finished(cli("run", str(short), "--no-record", cwd=tmp_path, code=NOHUP))
    assert status == 0 and err == "" and "docked (Eq. 67)     yes" in out


# ---------------------------------------------------------------- scenario files
def _offline_body() -> str:
    return (CORPUS / "range_model_m_milli.toml").read_text().split("\n[model]")[0]


@pytest.mark.parametrize(
    "tail, says",
    [
        ("a" + ".a" * 60_000 + " = 1\n", f"more than {MAX_KEY_PARTS} dotted parts"),  # the 53 s of CPU
        ('"a"' + '."a"' * 60_000 + " = 1\n", "dotted parts"),
        ("1" + ".1" * 60_000 + " = 1\n", "dotted parts"),  # bare keys of digits are not floats
        ("[" + ".".join(["a"] * 60_000) + "]\n", "dotted parts"),
        ("[[" + ".".join(["a"] * 60_000) + "]]\n", "dotted parts"),
        ("x = [" + "1," * 400_000 + "]\n", f"(at most {MAX_ITEMS})"),
        ("".join(f"[t{i}]\n" for i in range(60_000)), f"(at most {MAX_ITEMS})"),
        ("x = " + "{a = " * 200_000 + "\n", f"(at most {MAX_ITEMS})"),
        ("x = " + "[" * 900_000 + "\n", "nested too deeply"),
        ('x = "' + '\\"' * 400_000 + "\n", "toml: "),  # a string that never closes
    ],
    ids=[
        *("dotted key", "quoted dotted key", "digit key", "deep header", "deep array header"),
        *("long array", "many tables", "nested inline", "nested arrays", "escapes"),
    ],
)
def test_every_scenario_file_is_refused_quickly(tmp_path, tail, says):
    """Worst cases of about 1 MiB: refused (a hang guard of 5 s of CPU, not a timing claim:
    benchmarks/bench_scenario_scan.py measures them)."""
    path = tmp_path / "hostile.toml"
    path.write_text(_offline_body() + "\n" + tail)
    with cpu_deadline(5), pytest.raises(ScenarioError) as caught:
        load_scenario(path)
    assert says in str(caught.value) and str(path) in str(caught.value)


def test_the_scan_passes_what_is_in_strings_comments_and_numbers(tmp_path):
    """Dots and `=` inside strings and comments, floats, exponents and times are no keys."""
    text = (CORPUS.parent / "short.toml").read_text() + '\n[vehicle]\nmodel = "remus100"  # a.b.c.d.e.f.g.h.i.j.k.l.m.n.o.p.q.r = 1\n'
    text = text.replace("T = 30.0", "T = 3.0e1  # " + "." * 40).replace("x = 12.0", "x = 1.2e+1")
    path = tmp_path / "ok.toml"
    path.write_text(text)
    assert load_scenario(path).problem.T == 30.0


def test_a_folder_named_like_a_builtin_does_not_shadow_it(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "offline").mkdir()
    assert load_scenario("offline").path.parent.name == "scenarios"
    assert main(["plan", "./offline"]) == 2 and "is a folder" in one_line(capsys.readouterr().err)


def test_a_plan_with_a_nonfinite_figure_is_infeasible(tmp_path, monkeypatch, capsys):
    """A feasible solve whose open loop is NaN (as `m = 0.001` once gave) says infeasible."""
    from auvdock import plan_commands
    from auvdock.guidance.propagate import ArrivalError

    out = tmp_path / "p.json"
    assert main(["plan", str(CORPUS / "nonfinite_plan_stiff_drag.toml"), "--out", str(out)]) == 1
    assert "not finite: open loop (diverged)" in one_line(capsys.readouterr().err)
    assert json.loads(out.read_text())["success"] is False
    nan = float("nan")
    monkeypatch.setattr(plan_commands, "open_loop", lambda traj, problem: ArrivalError(drho_m=nan, dpsi_deg=0.1))
    assert main(["plan", "offline", "--nodes", "10", "--out", str(out)]) == 1
    assert "not finite: drho_m (feasible" in one_line(capsys.readouterr().err)
    assert json.loads(out.read_text())["success"] is False
