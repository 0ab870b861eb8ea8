"""The command line under hostile use: every case exits 0, 1, 2 or 130 with one line on
stderr and no traceback; bad input writes nothing; a failed recording costs the recording
only. The checks run in-process through `main(argv)` (what the process runs) in the case's
own working folder; a subprocess is started only where the process is the point: one refusal
as a user runs it (exit status through the interpreter, nothing the process leaves behind),
two runs started at once (their default names), Ctrl-C (the signal reaches a process while it
imports or works), a read-only folder (as a non-root user). docs/cli.md lists the cases and
their exits."""

from __future__ import annotations

import contextlib
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from auvdock import cli_options
from auvdock.cli import main
from auvdock.errors import ScenarioError
from auvdock.models import models_dir
from auvdock.scenarios import load_scenario

CORPUS = Path(__file__).resolve().parents[1] / "data" / "bad_scenarios"
EXPECTED = [line.split("\t") for line in (CORPUS / "expected.tsv").read_text().splitlines() if not line.startswith("#")]
OFFLINE = (models_dir() / "scenarios" / "offline.toml").read_text()
OFFLINE_PATH = str(models_dir() / "scenarios" / "offline.toml")
SHORT = (Path(__file__).resolve().parents[1] / "data" / "short.toml").read_text()  # 12 m in 30 s
ROOT = os.geteuid() == 0 if hasattr(os, "geteuid") else False


def auvdock(*args: str, cwd: Path, code: str | None = None) -> subprocess.Popen:
    """`python -m auvdock.cli ARGS` (or a Python snippet) started in `cwd`."""
    cmd = [sys.executable, "-c", code, *args] if code else [sys.executable, "-m", "auvdock.cli", *args]
    return subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


# A test runner started in the background inherits SIGINT ignored (a user's shell does
# not): the Ctrl-C cases give Python its usual handler back before running the CLI.
AS_FROM_A_SHELL = """import runpy, signal, sys
signal.signal(signal.SIGINT, signal.default_int_handler)
sys.argv[0] = "auvdock"
runpy.run_module("auvdock.cli", run_name="__main__")
"""


def finished(proc: subprocess.Popen, timeout: float = 300) -> tuple[int, str, str]:
    out, err = proc.communicate(timeout=timeout)
    return proc.returncode, out, err


def one_line(err: str) -> str:
    assert "Traceback" not in err, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("auvdock: "), lines[0]
    return lines[0]


def files(folder: Path) -> dict:
    return {p.relative_to(folder): (p.lstat().st_size, p.lstat().st_mtime_ns) for p in sorted(folder.rglob("*"))}


def usual_mode() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


# ---------------------------------------------------------------- refused before any work: exit 2
# (id, arguments, what the one line must say); {corpus}, {dir} (a folder), {file} (a file)
# One case as a user runs it, in a Python start-up of its own: a run refused by its default
# recording's folder (the command that imports MuJoCo), its status through the interpreter's
# exit and nothing left in its working folder by the process (no runs/, no MUJOCO_LOG.TXT).
AS_A_USER = ("default runs/ cannot be written", ["run", "offline"], "runs is not a folder")
# The rest of the table and the cases of the older tests in-process: the same checks
# (exit 2, one line, nothing printed, nothing written in the case's working folder), without a
# Python start-up each (main(argv) is what the process runs: auvdock/cli.py).
REFUSED_IN_PROCESS = [
    ("plan --out is the scenario", ["plan", OFFLINE_PATH, "--out", OFFLINE_PATH], "is the scenario file itself"),
    ("montecarlo --seed past int64", ["montecarlo", "offline", "--trials", "1", "--seed", str(2**63)], "--seed: must lie in [0, 2**63)"),
    ("T = 1e6", ["plan", "{corpus}/range_T_1e6.toml"], "would need 150 GB"),
    ("run --json is the scenario", ["run", OFFLINE_PATH, "--no-record", "--json", OFFLINE_PATH], "is the scenario file itself"),
    ("montecarlo --workers huge", ["montecarlo", "offline", "--trials", "1", "--workers", "100000"], "--workers: must lie in"),
    ("montecarlo --out unwritable", ["montecarlo", "offline", "--trials", "1", "--out", "/proc/auvdock-x"], "--out: cannot write"),
    ("reproduce --out unwritable", ["reproduce", "--quick", "--out", "/proc/auvdock-x"], "--out: cannot write"),
    ("binary scenario", ["plan", "{corpus}/binary_png.toml"], "not UTF-8 text"),
    ("folder as scenario", ["run", "{corpus}/a_folder.toml"], "is a folder"),
    ("T = 1e9", ["run", "{corpus}/range_T_1e9.toml"], "T: must lie in [1, 3600] s"),
    ("plan --nodes 3", ["plan", "offline", "--nodes", "3"], "--nodes: method idvd needs 5 to 400 nodes, got 3"),
    ("run --nodes 3", ["run", "offline", "--nodes", "3"], "--nodes: method idvd needs 5"),
    ("compare --nodes 3", ["compare", "offline", "--nodes", "3"], "--nodes: method idvd needs 5"),
    ("run --seed -1", ["run", "offline", "--seed", "-1"], "--seed: must lie in [0, 2**63)"),
    ("start equal to the dock", ["plan", "{corpus}/contra_start_is_dock.toml"], "dock: lies 0 m from the start"),
    ("--uncertainty added_mass=inf", ["run", "offline", "--uncertainty", "added_mass=inf"], "added_mass factor must lie in [0.5, 2]"),
    ("--rrd cannot be replaced (a folder)", ["run", "offline", "--rrd", "{dir}"], "--rrd: cannot write"),
    ("--rrd cannot be replaced (a device)", ["run", "offline", "--rrd", "/dev/null"], "not a regular file"),
    ("compare --methods ,", ["compare", "offline", "--methods", ","], "--methods: needs at least one value"),
    ("--no-record --rrd X", ["run", "offline", "--no-record", "--rrd", "x.rrd"], "--rrd: contradicts --no-record"),
    ("--cold with IDVD", ["plan", "offline", "--cold"], "--cold: method 'idvd' takes no initial guess"),
    ("--uncertainty group repeated", ["run", "offline", "--uncertainty", "added_mass=1.1,added_mass=0.9"], "added_mass given twice"),
    ("unknown built-in", ["plan", "no_such_scenario"], "no such built-in"),
    ("missing scenario file", ["plan", "missing.toml"], "file not found"),
    ("--out is a folder", ["plan", "offline", "--out", "{dir}"], "--out: cannot write"),
    ("--json is a folder", ["run", "offline", "--json", "{dir}"], "--json: cannot write"),
    ("montecarlo --trials 0", ["montecarlo", "offline", "--trials", "0"], "--trials: must lie in [1, 10000]"),
    ("montecarlo: a bad [montecarlo] value", ["montecarlo", "{corpus}/range_montecarlo_huge.toml"], "montecarlo.x: must lie in [0, 100000] m"),
    ("device as scenario", ["plan", "/dev/zero"], "not a regular file"),
    ("compare lglps10 below its minimum", ["compare", "offline", "--methods", "idvd,lglps10", "--nodes", "25,7"], "method lglps10 needs 8"),
    ("run --seed 2**63", ["run", "offline", "--seed", str(2**63)], "--seed"),
    ("montecarlo: a trial's seed past int64", ["montecarlo", "offline", "--trials", "2", "--seed", str(2**63 - 3)], "--seed: must be at most 2**63 - 4 = 9223"),
    ("reproduce --seed past int64", ["reproduce", "--seed", str(2**63)], "--seed: must lie in [0, 2**63)"),
    ("--uncertainty out of range", ["run", "offline", "--uncertainty", "fin_lift=3"], "--uncertainty"),
    ("--uncertainty nan", ["run", "offline", "--uncertainty", "fin_lift=nan"], "--uncertainty"),
    ("--uncertainty unknown group", ["run", "offline", "--uncertainty", "mass=1.1"], "unknown coefficient group"),
    ("--out is a device", ["plan", "offline", "--out", "/dev/null"], "not a regular file"),
    ("--out under a file", ["plan", "offline", "--out", "{file}/t.json"], "is not a folder"),
    ("--out name too long", ["plan", "offline", "--out", "x" * 250 + ".json"], "longer than this file system allows"),
    ("--json is the recording", ["run", "offline", "--rrd", "r.rrd", "--json", "r.rrd"], "--json: is the recording's path"),
    ("compare --methods repeated", ["compare", "offline", "--methods", "idvd,idvd"], "repeats idvd"),
    ("compare --nodes empty item", ["compare", "offline", "--nodes", "15,,25"], "has an empty item"),
    ("compare --repeat 0", ["compare", "offline", "--repeat", "0"], "--repeat: must lie in [1, 100]"),
    ("unknown method", ["plan", "offline", "--method", "rrt"], "unknown method 'rrt'"),
    ("--nodes not an integer", ["plan", "offline", "--nodes", "1e3"], "argument --nodes: invalid int value"),
    ("unknown subcommand", ["fly", "offline"], "invalid choice: 'fly'"),
    ("no scenario", ["plan"], "required: scenario"),
    ("replay a scenario file", ["replay", "{corpus}/syntax_json.toml"], "not a Rerun recording"),
    ("replay a missing file", ["replay", "missing.rrd"], "no such recording"),
    ("montecarlo --hydro 1.5", ["montecarlo", "offline", "--hydro", "1.5"], "--hydro: must lie in [0, 1)"),
    ("montecarlo draws reach the seabed", ["montecarlo", "{corpus}/contra_montecarlo_seabed.toml"], "montecarlo.z: draws reach the seabed"),
]


def _case(tmp: Path, case: tuple) -> tuple[Path, list[str]]:
    """The case's working folder (with a_dir/ and a_file in it) and its arguments."""
    name, args, _ = case
    folder = tmp / name.replace(" ", "_").replace("/", "_")
    folder.mkdir()
    (folder / "a_dir").mkdir()
    (folder / "a_file").write_text("x")
    if name == "default runs/ cannot be written":
        (folder / "runs").write_text("a file where the folder would go\n")
    return folder, [a.format(corpus=CORPUS, dir=folder / "a_dir", file=folder / "a_file") for a in args]


def _refused(code, out, err, before, after, says) -> None:
    assert code == 2, err
    assert says in one_line(err)
    assert out == "" and after == before  # nothing printed, nothing written (no runs/, no MUJOCO_LOG.TXT)
    assert os.path.exists("/dev/null") and not os.path.isfile("/dev/null")


@pytest.mark.slow
def test_bad_input_is_refused_before_any_work(tmp_path):
    folder, args = _case(tmp_path, AS_A_USER)
    before = files(folder)
    code, out, err = finished(auvdock(*args, cwd=folder), timeout=120)
    _refused(code, out, err, before, files(folder), AS_A_USER[2])


@pytest.mark.parametrize("case", REFUSED_IN_PROCESS, ids=[c[0] for c in REFUSED_IN_PROCESS])
def test_more_bad_input_is_refused_before_any_work(tmp_path, monkeypatch, capsys, case):
    folder, args = _case(tmp_path, case)
    monkeypatch.chdir(folder)
    before = files(folder)
    code = main(args)
    out, err = capsys.readouterr()
    _refused(code, out, err, before, files(folder), case[2])


# each command's record as it writes it (Campaign.identity, Benchmark.identity, reproduce's report.json)
RECORDS = {
    "campaign.json": {"scenario": "s.toml", "scenario_sha256": "0" * 64, "set": "dock", "trials": 1, "seed": 0, "hydro": 0.1, "ranges": {}},
    "benchmark.json": {"suite_version": 3, "suite": "quick", "seeds": 1, "planners": ["idvd"], "conditions": ["nominal"]},
    "report.json": {"command": "auvdock reproduce --out r --seed 0 --tiny", "sizes": {"name": "tiny"}, "seed": 0, "figures": []},
}
OUTPUT_FOLDERS = [
    ("campaign.json", "trials.jsonl"),
    ("campaign.json", "rrd/trial_0000.rrd"),
    ("benchmark.json", "campaigns/idvd/nominal/summary.json"),
    ("report.json", "report.md"),
]


@pytest.mark.parametrize("record, victim", OUTPUT_FOLDERS, ids=[f"{r}-{v}" for r, v in OUTPUT_FOLDERS])
def test_a_single_file_output_never_replaces_another_commands_file(tmp_path, monkeypatch, capsys, record, victim):
    """plan --out, run --json, run --rrd inside a campaign's, benchmark's or reproduction's
    folder (or below it) are refused before any work; the file there is left as it was."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "out" / victim).parent.mkdir(parents=True, exist_ok=True)
    (tmp_path / "out" / record).write_text(json.dumps(RECORDS[record]))
    (tmp_path / "out" / victim).write_text("the other command's file\n")
    before = files(tmp_path)
    for option, args in (("--out", ["plan", "offline"]), ("--json", ["run", "offline", "--no-record"]), ("--rrd", ["run", "offline"])):
        code = main([*args, option, f"out/{victim}"])
        out, err = capsys.readouterr()
        assert code == 2 and out == "" and f"{option}: cannot write out/{victim}: " in one_line(err) and f"({record})" in err, err
        assert files(tmp_path) == before


@pytest.mark.parametrize("name", ["report.json", "trials.jsonl", "paths.jsonl", "campaign.json", "benchmark.json"])
def test_a_file_named_like_a_record_is_no_commands_folder(tmp_path, monkeypatch, capsys, name):
    """A folder was 'a command's output folder' by a file's name alone, up to /: after
    `plan --out report.json` nothing more could be written there, and one report.json of the
    user's refused every `run` below it (hostile5 E1). Only a command's record counts."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / name).write_text('{"my": "own tool"}\n')
    deep = tmp_path / "project" / "deep"
    deep.mkdir(parents=True)
    assert main(["plan", "offline", "--nodes", "15", "--out", "project/deep/plan.json"]) == 0
    assert main(["plan", "offline", "--nodes", "15", "--out", "project/deep/plan.json"]) == 0  # its own file, again
    assert main(["plan", "offline", "--nodes", "15", "--out", "report.json" if name != "report.json" else "other.json"]) == 0
    assert main(["plan", "offline", "--nodes", "15", "--out", "plan.json"]) == 0  # beside a plan named report.json too
    assert json.loads((deep / "plan.json").read_text())["nodes"] == 15
    assert (tmp_path / name).read_text() == '{"my": "own tool"}\n'
    capsys.readouterr()


@pytest.mark.parametrize("command", ["run", "montecarlo", "benchmark", "reproduce"])
def test_numba_disable_jit_is_refused_by_the_commands_that_fly(tmp_path, monkeypatch, capsys, command):
    """NUMBA_DISABLE_JIT=1 ended every run in 'internal error: NotImplementedError: <intrinsic
    _floats> is not usable in pure-python' (hostile5 E3): refused before any work. (This
    process's numba has its JIT on: the run would fly without the check.) plan runs."""
    monkeypatch.chdir(tmp_path)
    scenario = tmp_path / "s.toml"
    scenario.write_text(SHORT)
    argv = {
        "run": ["run", str(scenario), "--no-record", "--json", "r.json"],
        "montecarlo": ["montecarlo", str(scenario), "--set", "seeds", "--trials", "1", "--workers", "1", "--out", "mc"],
        "benchmark": ["benchmark", "--planners", "idvd", "--conditions", "nominal", "--seeds", "1", "--workers", "1", "--out", "b"],
        "reproduce": ["reproduce", "--tiny", "--workers", "1", "--figure", "4", "--out", "r"],
    }[command]
    for value in ("1", " 2"):
        monkeypatch.setenv("NUMBA_DISABLE_JIT", value)
        assert main(argv) == 2
        out, err = capsys.readouterr()
        assert out == "" and one_line(err) == err.strip() and err.startswith(f"auvdock: NUMBA_DISABLE_JIT={value}: ") and "unset it" in err, err
        assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]
    if command == "run":
        monkeypatch.setenv("NUMBA_DISABLE_JIT", "0")
        assert main(argv) == 0  # 0 (or anything numba does not read as an integer) is the JIT on
        monkeypatch.setenv("NUMBA_DISABLE_JIT", "1")
        assert main(["plan", str(scenario), "--out", "p.json"]) == 0
    capsys.readouterr()


def test_a_single_file_output_elsewhere_replaces_the_users_older_file(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    Path("plan.json").write_text("an older plan\n")
    assert main(["plan", "offline", "--nodes", "15", "--out", "plan.json"]) == 0
    assert json.loads(Path("plan.json").read_text())["nodes"] == 15
    capsys.readouterr()


@pytest.mark.skipif(ROOT, reason="root writes through permission bits; the 'runs is a file' case covers root")
def test_read_only_folder_is_refused_before_any_work(tmp_path):
    (tmp_path / "old.rrd").write_bytes(b"RRF2 an old recording")
    tmp_path.chmod(0o555)
    try:
        for args in (["run", "offline"], ["run", "offline", "--rrd", "old.rrd"], ["plan", "offline", "--out", "p.json"]):
            code, _, err = finished(auvdock(*args, cwd=tmp_path))
            assert code == 2 and "cannot write" in one_line(err)
    finally:
        tmp_path.chmod(0o755)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.rrd"]


# ---------------------------------------------------------------- runs: results first, never lost
@pytest.fixture
def short(tmp_path) -> Path:
    path = tmp_path / "short.toml"
    path.write_text(SHORT)
    return path


@pytest.mark.slow
def test_a_failed_recording_costs_the_recording_only(tmp_path, short, monkeypatch, capsys):
    """The recording write fails half-way (as a full disk would): the table and the JSON
    are out, the exit status is the docking's, one line says the recording failed, the old
    file at --rrd is kept, no temporary file is left."""
    import auvdock.recording

    def full(*args):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(auvdock.recording, "log_time_series", full)  # fails half-way through the write
    monkeypatch.chdir(tmp_path)
    (tmp_path / "old.rrd").write_bytes(b"RRF2 an earlier recording")
    for rrd in ([], ["--rrd", "old.rrd"]):
        code = main(["run", str(short), "--json", "r.json", *rrd])
        out, err = capsys.readouterr()
        assert code == 0, err  # docked: the recording's failure does not change it
        line = one_line(err)
        assert "not written" in line and "No space left on device" in line and "the result is in r.json" in line
        assert "docked (Eq. 67)     yes" in out
        result = json.loads((tmp_path / "r.json").read_text())
        assert result["docked"] is True and result["rrd"] is None
    assert (tmp_path / "old.rrd").read_bytes() == b"RRF2 an earlier recording"
    assert not list((tmp_path / "runs").iterdir())  # the reserved default name is released
    assert not [p for p in tmp_path.rglob(".*tmp")]


@pytest.mark.slow
def test_runs_write_whole_files_with_the_usual_mode_and_never_collide(tmp_path, short):
    """Two runs of the same scenario and seed started together: two recordings (the default
    names cannot collide), each a whole Rerun file; every file written is 0644 under 022."""
    procs = [auvdock("run", str(short), "--json", f"r{i}.json", cwd=tmp_path) for i in (0, 1)]
    results = [finished(p) for p in procs]
    assert [r[0] for r in results] == [0, 0], results
    assert all(r[2] == "" for r in results)
    rrds = sorted((tmp_path / "runs").iterdir())
    assert len(rrds) == 2 and {json.loads((tmp_path / f"r{i}.json").read_text())["rrd"] for i in (0, 1)} == {f"runs/{p.name}" for p in rrds}
    for path in [*rrds, tmp_path / "r0.json"]:
        assert path.read_bytes()[:3] == b"RRF" or path.suffix == ".json"
        assert path.stat().st_mode & 0o777 == usual_mode(), path
    names = [p.name for p in tmp_path.iterdir()]
    assert "MUJOCO_LOG.TXT" not in names and not [n for n in names if n.endswith(".tmp")]


def test_a_default_name_taken_gets_a_suffix(tmp_path, monkeypatch):
    from auvdock.files import reserve

    taken = tmp_path / "runs" / "offline_20260101-000000_s0.rrd"
    first = reserve(taken)
    assert first == taken and reserve(taken) == taken.with_name("offline_20260101-000000_s0_2.rrd")
    assert first.stat().st_mode & 0o777 == usual_mode()


@pytest.mark.slow
def test_plan_and_compare_files_have_the_usual_mode(tmp_path, capsys):
    assert main(["plan", "offline", "--nodes", "10", "--out", str(tmp_path / "p.json")]) == 0
    assert main(["compare", "offline", "--nodes", "10", "--methods", "idvd,baseline", "--repeat", "1", "--out", str(tmp_path / "c.json")]) == 0
    for name in ("p.json", "c.json"):
        assert (tmp_path / name).stat().st_mode & 0o777 == usual_mode()


@pytest.mark.slow
def test_a_run_that_cannot_be_posed_is_one_line_exit_1_and_leaves_nothing(tmp_path, short, monkeypatch, capsys):
    """A run that cannot start raises RunError (sim/plan_manager.py: a first plan that cannot
    be posed, a first DS estimate in zones no projection clears); here a stand-in for the
    simulation raises it (the example once used, an out-of-water first USBL fix, is now
    rejected by the tracker). One line, exit 1, no result and the reserved recording name
    released."""
    import auvdock.sim.simulation as simulation
    from auvdock.errors import RunError

    def cannot_start(*args, **kwargs):
        raise RunError("the first USBL fix gives a problem that cannot be posed: dock: lies above the surface")

    monkeypatch.setattr(simulation, "run", cannot_start)
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    code = main(["run", str(tmp_path / "short.toml"), "--json", "r.json"])
    out, err = capsys.readouterr()
    assert code == 1 and "short: the first USBL fix gives a problem that cannot be posed" in one_line(err) and out == ""
    assert list(work.iterdir()) == [work / "runs"] and not list((work / "runs").iterdir())


@pytest.mark.slow
def test_a_run_that_no_plan_reaches_flies_the_least_violating_one(tmp_path, monkeypatch, capsys):
    """A plan is always flown: the dock 9 km away is not reached, the run says so (exit 1)."""
    monkeypatch.chdir(tmp_path)
    code = main(["run", str(CORPUS / "huge_far_apart.toml"), "--no-record"])
    out, err = capsys.readouterr()
    assert code == 1 and "not docked" in one_line(err) and "least violation" in out


@pytest.mark.slow
def test_a_run_that_holds_from_its_start_says_so_in_its_line_and_table(tmp_path, monkeypatch, capsys):
    """A zone across the whole route (no plan clears it): the vehicle holds its start to T,
    and the one-line miss and the table name the hold, not only the geometric miss."""
    path = tmp_path / "walled.toml"
    path.write_text(SHORT + "\n[[obstacles]]\nx = 6.0\ny = 1.0\nz = 5.2\nradius = 4.5\n")  # clear of the start and the funnel, not of any route
    monkeypatch.chdir(tmp_path)
    code = main(["run", str(path), "--no-record"])
    out, err = capsys.readouterr()
    line = one_line(err)
    assert code == 1 and "walled: not docked: " in line and line.endswith("held: t = 0.0 s: no plan clear of the no-fly zones: holding the start position")
    rows = {row[:20].strip(): row[20:] for row in out.splitlines()}
    assert rows["held"] == "t = 0.0 s: no plan clear of the no-fly zones: holding the start position"
    assert rows["plans"].startswith("0 flown of ") and rows["docked (Eq. 67)"] == "NO"


@pytest.mark.slow
def test_a_diverging_run_keeps_mujocos_warnings_out_of_the_working_folder(tmp_path, short, monkeypatch, capsys):
    """Past the factor range (allowed here by hand) the physics diverges: the run ends,
    exit 1 with one line, MuJoCo's warnings are in the result JSON, no MUJOCO_LOG.TXT."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(cli_options, "_uncertainty", lambda text: {"added_mass": math.inf})
    assert main(["run", str(short), "--uncertainty", "added_mass=inf", "--no-record", "--json", "r.json"]) == 1
    line = one_line(capsys.readouterr().err)
    assert "not docked: physics diverged" in line
    result = json.loads((tmp_path / "r.json").read_text())
    assert result["ended"] == "diverged" and any("Nan, Inf or huge value" in w for w in result["warnings"])
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


def test_world_routes_mujoco_warnings_into_its_list(tmp_path, monkeypatch):
    import numpy as np

    from auvdock.sim.world import World

    monkeypatch.chdir(tmp_path)
    world = World()
    world.data.qvel[0] = np.nan
    with world.physics():
        world.step(2)
    assert any("Nan, Inf or huge value" in w for w in world.warnings)
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


# ---------------------------------------------------------------- Ctrl-C
def _mapped(pid: int, library: str) -> bool:
    try:
        return library in Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return False


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/maps").exists(), reason="needs /proc to see what the child has loaded")
@pytest.mark.parametrize(
    "args, library, after",
    [
        (["run", "offline", "--no-record"], "_multiarray_umath", 0.0),  # while numpy is being imported
        (["run", "offline", "--no-record"], "libmujoco", 0.0),  # while MuJoCo is being imported
        (["run", "{long}", "--method", "baseline", "--no-record"], "libmujoco", 0.8),  # in the run's first second
        (["compare", "offline", "--nodes", "60", "--methods", "lglps10", "--repeat", "10"], "casadi", 0.5),  # LGLPS: seconds of work
    ],
    ids=["importing numpy", "importing mujoco", "first second of a run", "compare"],
)
def test_ctrl_c_is_exit_130_with_one_line(tmp_path, args, library, after):
    long = tmp_path.parent / f"{tmp_path.name}_long.toml"  # 600 s: a run of several seconds
    long.write_text(OFFLINE.replace("T = 120.0", "T = 600.0"))
    proc = auvdock(*[a.format(long=long) for a in args], cwd=tmp_path, code=AS_FROM_A_SHELL)
    limit = time.monotonic() + 60
    while not _mapped(proc.pid, library) and proc.poll() is None and time.monotonic() < limit:
        time.sleep(0.002)
    time.sleep(after)
    proc.send_signal(signal.SIGINT)
    code, _, err = finished(proc)
    lines = [line for line in err.strip().splitlines() if not line.startswith("compare: [")]  # compare's progress
    assert code == 130 and "Traceback" not in err and lines == ["auvdock: interrupted"], err
    assert not [p for p in tmp_path.rglob("*") if p.is_file()]


@pytest.mark.slow
def test_ctrl_c_inside_ipopt_is_not_swallowed(offline):
    """CasADi catches Ctrl-C inside IPOPT and ends the solve; the planner raises it again. Python's
    own SIGINT handler is set for the test, as in a process a shell starts: a runner started in
    the background inherits SIGINT ignored, and CasADi then never sees the interrupt (the test
    failed so in whole-suite runs started in the background).
    The signal comes from another process (a thread of this one would need the GIL to send it)."""
    from auvdock.guidance.planners import make_planner

    planner, _ = make_planner("lglps10", 60, offline, cold=True)  # a solve of about 0.6 s of CPU
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    killer = subprocess.Popen(["/bin/sh", "-c", f"sleep 0.15 && kill -INT {os.getpid()}"])
    try:
        with pytest.raises(KeyboardInterrupt) as caught:
            planner.solve(offline)
    finally:
        killer.kill()
        killer.wait()
        signal.signal(signal.SIGINT, previous)
    assert "raise KeyboardInterrupt" in str(caught.traceback[-1].statement)


# ---------------------------------------------------------------- exit 1, progress, help, --debug
@pytest.mark.slow
def test_an_infeasible_plan_is_one_line_exit_1(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    code = main(["plan", str(CORPUS / "huge_far_apart.toml")])
    out, err = capsys.readouterr()
    assert code == 1 and "found no feasible plan" in one_line(err) and "status" in out


@pytest.mark.slow
def test_plan_idvd_rate_says_idvd_rate(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    code = main(["plan", "offline", "--method", "idvd-rate", "--nodes", "15", "--out", "t.json"])
    out, err = capsys.readouterr()
    assert code == 0 and err == ""
    assert "method idvd-rate" in out and json.loads((tmp_path / "t.json").read_text())["method"] == "idvd-rate"


@pytest.mark.slow
def test_compare_shows_progress_one_line_per_cell(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    code = main(["compare", "offline", "--nodes", "8,10", "--methods", "idvd,baseline", "--repeat", "1"])
    out, err = capsys.readouterr()
    assert code == 0 and "CPU time, ms" in out
    assert err.splitlines() == [
        f"compare: [{k}/4] {m} at {n} nodes, 1 solve" for k, (n, m) in enumerate([(8, "idvd"), (8, "baseline"), (10, "idvd"), (10, "baseline")], 1)
    ]


def test_help_shows_defaults_and_replay_has_help(capsys):
    assert main(["compare", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "(default: 5)" in text and "(default: 15,25,50,75)" in text and "(default: None)" not in text
    assert main(["replay", "--help"]) == 0
    assert "the .rrd file" in capsys.readouterr().out


@pytest.mark.slow
def test_debug_shows_the_traceback_and_internal_errors_are_one_line(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    code = main(["plan", str(CORPUS / "nonfinite_T_nan.toml"), "--debug"])
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" in err and err.strip().splitlines()[-1].endswith("T: is NaN")

    def broken(*args, **kwargs):
        raise ZeroDivisionError("float division by zero")

    monkeypatch.setattr("auvdock.guidance.propagate.propagate", broken)
    assert main(["plan", "offline", "--nodes", "10"]) == 1
    assert "auvdock: internal error: ZeroDivisionError: float division by zero" in one_line(capsys.readouterr().err)
    assert main(["plan", "offline", "--nodes", "10", "--debug"]) == 1
    assert "Traceback" in capsys.readouterr().err


@pytest.mark.slow
def test_minimum_node_counts_plan_run_and_compare(tmp_path, short, capsys):
    """Each method at its registered minimum: plan and compare converge, a run flies to T."""
    from auvdock.guidance import planners

    for name in planners.names():
        n = planners.spec(name).min_nodes
        assert main(["plan", "offline", "--method", name, "--nodes", str(n)]) == 0, name
        assert main(["plan", "offline", "--method", name, "--nodes", str(n - 1)]) == 2, name
    cells = ",".join(planners.names())
    assert main(["compare", "offline", "--methods", cells, "--nodes", str(max(planners.spec(m).min_nodes for m in planners.names())), "--repeat", "1"]) == 0
    for name in planners.names():
        n = planners.spec(name).min_nodes
        code = main(["run", str(short), "--method", name, "--nodes", str(n), "--no-record", "--noise", "none"])
        out = capsys.readouterr().out  # to T, then the terminal phase into the funnel (sim/terminal.py)
        assert code in (0, 1) and "ended               terminal at t = " in out, name


# ---------------------------------------------------------------- the corpus
@contextlib.contextmanager
def cpu_deadline(seconds: float):
    """A hang guard, not a timing claim: SIGPROF after `seconds` of this process's CPU."""

    def expired(signum, frame):
        raise TimeoutError(f"more than {seconds} s of CPU")

    old = signal.signal(signal.SIGPROF, expired)
    signal.setitimer(signal.ITIMER_PROF, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_PROF, 0)
        signal.signal(signal.SIGPROF, old)


def test_the_corpus_files_are_all_listed_and_counted_in_the_docs():
    listed = {row[0] for row in EXPECTED}
    present = {p.name for p in CORPUS.iterdir()} - {"expected.tsv"}
    assert listed == present and len(listed) >= 40
    docs = (Path(__file__).resolve().parents[2] / "docs" / "cli.md").read_text()
    assert f"the {len(listed)} hostile\nscenario files of tests/data/bad_scenarios/" in docs


@pytest.mark.parametrize("name, code, key, why", EXPECTED, ids=[row[0] for row in EXPECTED])
def test_hostile_scenario_file(tmp_path, capsys, name, code, key, why):
    path = CORPUS / name
    out = tmp_path / "plan.json"
    with cpu_deadline(10):
        status = main(["plan", str(path), "--out", str(out)])
    line = one_line(capsys.readouterr().err)
    assert status == int(code), line
    if status == 2:
        assert str(path) in line and (f": {key}:" in line or not key), line
        assert not out.exists()


SAYS = {  # what a line says, where a key alone would not show it true (hostile review 4, D12, D14)
    "contra_surge_limit_denormal.toml": "limits.Tu_max: 4.94066e-324 N is below the surge drag at dock.u = 0.4 m/s (5.66 N, Eq. 3)",
    "contra_hazard_just_below_seabed.toml": "(z = 30.000001 m, seabed.depth = 30 m)",
    "range_sonar_beams_h_huge.toml": "sonar.beams_h: must lie in [1, 1024], got 1e+22",
    "contra_start_u_negative.toml": "start.u: surge speed u = -0.3 m/s must be > 0",
    "syntax_byte_order_mark.toml": "toml: the file starts with a byte-order mark (BOM): save it as UTF-8 without BOM",
    "current_grid_byte_order_mark.toml": "byte_order_mark.csv: the file starts with a byte-order mark (BOM): save it as CSV (UTF-8) without BOM",
}


@pytest.mark.parametrize("name", sorted(SAYS))
def test_the_refusal_says_what_is_wrong(name):
    with pytest.raises(ScenarioError) as err:
        load_scenario(CORPUS / name)
    assert SAYS[name] in str(err.value)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["binary_random.toml", "syntax_deep_nesting.toml", "huge_many_obstacles.toml"])
def test_hostile_scenario_file_as_a_user_runs_it(tmp_path, monkeypatch, capsys, name):
    """`auvdock run` (not only plan) on three of the worst files: no runs/ folder made. In-process:
    the interpreter's recursion limit is the same here, the stack deeper than a fresh one's."""
    monkeypatch.chdir(tmp_path)
    with cpu_deadline(30):
        code = main(["run", str(CORPUS / name)])
    out, err = capsys.readouterr()
    assert code == 2 and str(CORPUS / name) in one_line(err) and out == ""
    assert not list(tmp_path.iterdir())


def test_docs_list_every_range():
    from auvdock.scenarios import RANGES

    doc = (Path(__file__).resolve().parents[2] / "docs" / "cli.md").read_text()
    assert not [key for key in RANGES if f"`{key}`" not in doc]
