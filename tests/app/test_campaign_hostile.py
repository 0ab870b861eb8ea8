"""A campaign's folder under hostile use (auvdock/campaign/store.py): no file written through
a symbolic link, the folder locked while a campaign writes it, every line read back on
resume checked (exit 2 naming the file and the line), the scenario known by its content,
a quiet Ctrl-C while the cluster starts, a bound on the trials with a clear message.
Refusals fly no trial; the cases that start a cluster run as a user runs `auvdock`."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from auvdock.campaign import Campaign, Existing, run_campaign
from auvdock.campaign.draws import MAX_TRIALS, trial_list
from auvdock.campaign.store import LOCK, Store
from auvdock.campaign.trial import RESULT_COLUMNS
from auvdock.cli import main
from auvdock.errors import FieldError, InputError

from test_cli_hostile import AS_FROM_A_SHELL  # isort: skip

SHORT = Path(__file__).resolve().parents[1] / "data" / "short.toml"


def one_line(err: str) -> str:
    assert "Traceback" not in err, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


@pytest.fixture
def scenario(tmp_path) -> Path:
    path = tmp_path / "s.toml"
    path.write_text(SHORT.read_text())
    return path


def begun(scenario: Path, out: Path, trials: int = 2, rows: int = 0) -> Campaign:
    """A campaign folder as a run leaves it: begun, with `rows` finished trials."""
    c = Campaign.create(str(scenario), "dock", trials=trials, seed=0, out=out)
    with Store(c) as store:
        ts = trial_list(c)
        store.begin(ts)
        for t in ts[:rows]:
            done = {**dict.fromkeys(RESULT_COLUMNS), "status": "ok", "docked": True, "drho_m": 0.1, "dpsi_deg": 1.0}
            store.append(t, {**t.columns(), **done}, {"path": [[0.0, 0.0, 5.0], [1.0, 0.0, 5.0]]})
    return c


def montecarlo(scenario: Path, out: Path, *more: str) -> list[str]:
    return ["montecarlo", str(scenario), "--set", "dock", "--trials", "2", "--workers", "1", "--out", str(out), *more]


# ---------------------------------------------------------------- links
@pytest.mark.parametrize("name", ["trials.jsonl", "paths.jsonl", "campaign.json", "summary.json", "rrd", "scenarios"])
def test_a_link_among_the_campaigns_names_is_refused_before_any_work(tmp_path, scenario, capsys, name):
    out, elsewhere = tmp_path / "mc", tmp_path / "elsewhere"
    out.mkdir()
    elsewhere.mkdir()
    (out / name).symlink_to(elsewhere / "target")  # dangling: a plain open would create it
    assert main(montecarlo(scenario, out, "--record")) == 2
    assert f"{out / name}" in (line := one_line(capsys.readouterr().err)) and "is a symbolic link" in line
    assert list(elsewhere.iterdir()) == [] and sorted(p.name for p in out.iterdir()) == [name]


def test_a_link_placed_during_the_campaign_is_not_written_through(tmp_path, scenario):
    """The store's writers refuse a link made after the up-front check."""
    out, elsewhere = tmp_path / "mc", tmp_path / "elsewhere"
    elsewhere.mkdir()
    c = begun(scenario, out)
    (out / "rrd").symlink_to(elsewhere)
    (out / "paths.jsonl").symlink_to(elsewhere / "paths.log")
    t = trial_list(c)[0]
    with _unlocked(c) as store:
        with pytest.raises(OSError):
            store.append(t, {**t.columns(), "status": "ok"}, {"rrd": b"RRF2"})
        with pytest.raises(OSError):
            store.append(t, {**t.columns(), "status": "ok"}, {"path": [[0.0, 0.0, 0.0]]})
    assert list(elsewhere.iterdir()) == []


def _unlocked(c: Campaign) -> Store:
    """A store of a begun folder whose links were placed after its check (as a race would)."""
    links = {p: os.readlink(p) for p in c.out.iterdir() if p.is_symlink()}
    for p in links:
        p.unlink()
    store = Store(c, Existing.RESUME)
    for p, target in links.items():
        p.symlink_to(target)
    return store


def test_a_folder_with_only_paths_jsonl_is_not_a_new_campaigns(tmp_path, scenario, capsys):
    out = tmp_path / "mc"
    out.mkdir()
    (out / "paths.jsonl").write_text('{"trial": 0, "xyz": []}\n')
    assert main(montecarlo(scenario, out)) == 2
    assert "already holds a campaign" in one_line(capsys.readouterr().err)
    assert sorted(p.name for p in out.iterdir()) == ["paths.jsonl"]


# ---------------------------------------------------------------- the lock
def test_a_folder_in_use_is_refused(tmp_path, scenario, capsys):
    """While a campaign holds its folder (here: a store in this process), another
    `auvdock montecarlo` on it is refused before any work; the lock goes with the store.
    In-process: an flock is held by an open file, so a second open of the lock file here is
    refused as another process's is (two processes: the test of two campaigns at once)."""
    out = tmp_path / "mc"
    c = begun(scenario, out, rows=1)
    with Store(c, Existing.RESUME):
        assert main(montecarlo(scenario, out, "--resume")) == 2
        assert f"--out: {out} is in use by another campaign" in one_line(capsys.readouterr().err)
    with Store(c, Existing.RESUME) as store:  # released: the folder is free again
        assert store.resumed and len(store.rows) == 1
    assert (out / LOCK).exists()


def test_a_refused_campaign_leaves_no_lock_and_no_folder(tmp_path, scenario):
    out = tmp_path / "new" / "mc"
    c = Campaign.create(str(scenario), "dock", trials=2, seed=0, out=out)
    with pytest.raises(FieldError, match="holds no campaign"):
        Store(c, Existing.RESUME)
    assert not out.exists()


@pytest.mark.slow
def test_two_campaigns_started_at_once_never_share_a_folder(tmp_path, scenario):
    """The issue's case: both exited 0 with trials [0, 0, 1, 1]. Now one runs, the other is
    refused (exit 2) before any work; every trial is in trials.jsonl once."""
    out = tmp_path / "mc"
    cmd = [sys.executable, "-m", "auvdock.cli", *montecarlo(scenario, out)]
    procs = [subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    results = [(p.wait(timeout=600), p.stderr.read()) for p in procs]
    assert sorted(code for code, _ in results) == [0, 2], results
    assert any("in use by another campaign" in err or "already holds a campaign" in err for _, err in results)
    rows = [json.loads(line) for line in (out / "trials.jsonl").read_text().splitlines()]
    assert sorted(r["trial"] for r in rows) == [0, 1]


# ---------------------------------------------------------------- rows read back
def _row(c: Campaign, k: int, **change) -> str:
    t = trial_list(c)[k]
    return json.dumps({**t.columns(), **dict.fromkeys(RESULT_COLUMNS), "status": "ok", "docked": True, **change})


@pytest.mark.parametrize(
    "line, says",
    [
        ("garbage", "line 2: not JSON"),
        ("42", "line 2: not a trial's row (a JSON object), got int"),
        ("{}", "line 2: trial None is not one of this campaign's 0 to 1"),
        ("ROW0", "line 2: trial 0 is there twice"),
        ('{"trial": 7}', "line 2: trial 7 is not one of this campaign's 0 to 1"),
        ('{"trial": true}', "is not one of this campaign's"),
        ("ROW1 seed=99", "is not this campaign's trial 1"),
        ("ROW1 set=start", "is not this campaign's trial 1"),
        ("ROW1 docked=yes", "docked 'yes': not a trial's row"),
        ("ROW1 drho_m=oops", "drho_m = 'oops': not a trial's value"),
        ("ROW1 without=status", "no status"),
        ("[" * 100_000, "line 2: not JSON"),
    ],
)
def test_every_row_read_back_is_checked(tmp_path, scenario, capsys, line, says):
    out = tmp_path / "mc"
    c = begun(scenario, out, rows=1)
    if line.startswith("ROW"):
        k = int(line[3])
        change = dict(p.split("=") for p in line.split()[1:])
        row = json.loads(_row(c, k))
        for key, value in change.items():
            if key == "without":
                del row[value]
            else:
                row[key] = int(value) if value.isdigit() else value
        line = json.dumps(row)
    with open(out / "trials.jsonl", "a") as f:
        f.write(line + "\n")
    before = (out / "trials.jsonl").read_bytes()
    assert main(montecarlo(scenario, out, "--resume")) == 2
    message = one_line(capsys.readouterr().err)
    assert message.startswith(f"auvdock: {out / 'trials.jsonl'}: line") and says in message
    assert (out / "trials.jsonl").read_bytes() == before


@pytest.mark.parametrize("line", ["garbage", "42", "{}", '{"trial": 9, "xyz": []}', '{"trial": 0, "xyz": [[1, 2]]}', '{"trial": 0, "xyz": "no"}'])
def test_every_path_read_back_is_checked(tmp_path, scenario, capsys, line):
    out = tmp_path / "mc"
    begun(scenario, out, rows=1)
    with open(out / "paths.jsonl", "a") as f:
        f.write(line + "\n")
    assert main(montecarlo(scenario, out, "--resume")) == 2
    assert f"{out / 'paths.jsonl'}: line 2: " in one_line(capsys.readouterr().err)


def test_a_line_cut_short_by_a_crash_is_skipped_and_cut(tmp_path, scenario):
    out = tmp_path / "mc"
    c = begun(scenario, out, rows=1)
    with open(out / "trials.jsonl", "a") as f:
        f.write(_row(c, 1)[:30])  # no newline: the crash came mid-line
    with Store(c, Existing.RESUME) as store:
        assert [r["trial"] for r in store.rows] == [0]
        store.begin(trial_list(c))
    assert (out / "trials.jsonl").read_text().count("\n") == 1 and (out / "trials.jsonl").read_text().endswith("}\n")


def test_a_whole_last_line_without_its_newline_is_a_row_and_a_report_edits_no_record(tmp_path, scenario):
    """An editor's file: the last row whole, its newline missing. It counts (was: cut as a
    crash's half line, and --report deleted a finished trial); a report leaves the file as
    it is; a resume ends the line with its newline."""
    out = tmp_path / "mc"
    c = begun(scenario, out, rows=1)
    with open(out / "trials.jsonl", "a") as f:
        f.write(_row(c, 1))  # no newline
    before = (out / "trials.jsonl").read_bytes()
    result = run_campaign(c, existing=Existing.RESUME, run_trials=False, figures=False)
    assert sorted(r["trial"] for r in result.rows) == [0, 1] and result.summary["done"] == 2
    assert (out / "trials.jsonl").read_bytes() == before
    with Store(c, Existing.RESUME) as store:
        assert [r["trial"] for r in store.rows] == [0, 1]
        store.begin(trial_list(c))
    assert (out / "trials.jsonl").read_bytes() == before + b"\n"


def test_the_campaign_is_its_scenarios_content_not_its_spelling(tmp_path, scenario, monkeypatch):
    monkeypatch.chdir(tmp_path)
    begun(Path("s.toml"), tmp_path / "mc", rows=1)
    again = Campaign.create("./s.toml", "dock", trials=2, seed=0, out=tmp_path / "mc")
    with Store(again, Existing.RESUME) as store:
        assert store.resumed and len(store.rows) == 1
    scenario.write_text(SHORT.read_text().replace("T = 30.0", "T = 31.0"))
    changed = Campaign.create("s.toml", "dock", trials=2, seed=0, out=tmp_path / "mc")
    with pytest.raises(FieldError, match="holds another campaign \\(scenario_sha256"):
        Store(changed, Existing.RESUME)


def test_rows_of_a_campaign_are_checked_against_its_own_trials(tmp_path, scenario):
    out = tmp_path / "mc"
    c = begun(scenario, out, rows=2)
    with Store(c, Existing.RESUME) as store:
        assert sorted(r["trial"] for r in store.rows) == [0, 1]
    (out / "trials.jsonl").write_text(_row(c, 0) + "\n" + _row(c, 0, index=1) + "\n")
    with pytest.raises(InputError, match="line 2"):
        Store(c, Existing.RESUME)


# ---------------------------------------------------------------- start-up, size
def _children(pid: int) -> list[int]:
    """The processes `pid` started, from any of its threads (Dask spawns from its own)."""
    kids = []
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            kids += [int(p) for p in (task / "children").read_text().split()]
        except OSError:
            continue
    return kids


@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs /proc to see the spawned workers")
def test_ctrl_c_while_the_cluster_starts_is_one_line(tmp_path, scenario):
    """Ctrl-C (to the whole process group, as a terminal sends it) while the workers are
    being spawned: one line, no worker traceback, and no folder named for a resume."""
    out = tmp_path / "mc"
    argv = [sys.executable, "-c", AS_FROM_A_SHELL, *montecarlo(scenario, out)]
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        while not _children(proc.pid) and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.01)
        time.sleep(0.3)  # a worker is being spawned, importing Python
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, err
    line = one_line(err)
    assert line.startswith("auvdock: interrupted")
    if not (out / "campaign.json").exists():
        assert "nothing was written" in line and not out.exists()
    else:  # the cluster was up already: the folder holds a campaign to resume
        assert "--resume finishes the campaign" in line


def test_too_many_trials_is_a_clear_refusal(tmp_path, capsys):
    assert main(["montecarlo", "offline", "--trials", "100000", "--out", str(tmp_path / "mc")]) == 2
    line = one_line(capsys.readouterr().err)
    assert f"--trials: must lie in [1, {MAX_TRIALS}] per set, got 100000" in line and "seeds 10000 apart" in line
    assert not (tmp_path / "mc").exists()


def test_checking_many_draws_says_how_far_it_is(scenario, monkeypatch):
    """A line every CHECK_STEP trials validated (2000; 20 here, so that 100 draws show it)."""
    from auvdock.campaign import draws

    monkeypatch.setattr(draws, "CHECK_STEP", 20)
    c = Campaign.create(str(scenario), "both", trials=50, seed=0, out="/nonexistent/mc")
    seen = []
    trials = trial_list(c, lambda done, total: seen.append((done, total)))
    assert len(trials) == 100 and seen == [(20, 100), (40, 100), (60, 100), (80, 100)]


@pytest.mark.parametrize("command", [["montecarlo", "offline", "--trials", "1"], ["benchmark", "--seeds", "1", "--conditions", "nominal"]])
def test_an_empty_out_is_refused(command, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the benchmark took "" for its default folder here
    assert main([*command, "--out", ""]) == 2
    assert "--out: needs a folder name, got ''" in one_line(capsys.readouterr().err)
    assert not any(tmp_path.iterdir())


@pytest.mark.slow
def test_sigterm_during_a_campaign_keeps_its_trials_and_says_how_to_resume(tmp_path, scenario):
    out = tmp_path / "mc"
    proc = subprocess.Popen(
        [sys.executable, "-m", "auvdock.cli", "montecarlo", str(scenario), "--set", "dock", "--trials", "4", "--workers", "1", "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 300
    while not ((out / "trials.jsonl").exists() and (out / "trials.jsonl").read_text().count("\n") >= 1) and time.monotonic() < deadline:
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143
    assert one_line(err).startswith("auvdock: terminated (SIGTERM); ") and "--resume finishes the campaign" in err
    resumed = Campaign.create(str(scenario), "dock", trials=4, seed=0, out=out)
    result = run_campaign(resumed, workers=1, existing=Existing.RESUME, progress=None, figures=False)  # the rows are the claim here
    assert sorted(r["trial"] for r in result.rows) == [0, 1, 2, 3] and result.complete


def test_a_scenario_name_that_is_not_utf8_is_refused_before_any_trial(tmp_path, capsys, monkeypatch):
    """The records (trials.parquet) cannot hold an undecodable name: refused up front, exit 2,
    nothing written (was: every trial flown, then exit 1 'internal error' from the parquet
    writer, and --report failing the same way ever after)."""
    monkeypatch.chdir(tmp_path)
    name = os.fsdecode(b"bad\xff.toml")
    Path(name).write_text(SHORT.read_text())
    assert main(["montecarlo", name, "--set", "seeds", "--trials", "1", "--workers", "1", "--out", "mc"]) == 2
    line = one_line(capsys.readouterr().err)
    assert line == "auvdock: scenario: 'bad\\udcff.toml': the name is not valid UTF-8 (a campaign's records hold it)"
    assert sorted(p.name for p in tmp_path.iterdir()) == [name]
