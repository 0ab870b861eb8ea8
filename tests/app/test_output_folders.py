"""The output folders of `montecarlo` and `benchmark` (auvdock/files.py `check_folder`): a
name the command writes that is a folder, a folder holding files the command did not make
(another command's output, anything else), refused before any work: exit 2, one line
naming the option and the path, nothing written or removed. Refusals fly no trial."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from auvdock.campaign import Campaign
from auvdock.campaign.draws import trial_list
from auvdock.campaign.store import Store
from auvdock.cli import main

SHORT = Path(__file__).resolve().parents[1] / "data" / "short.toml"


def snapshot(folder: Path) -> dict:
    """Every path under `folder` with its bytes (None for a folder)."""
    return {str(p.relative_to(folder)): (None if p.is_dir() else p.read_bytes()) for p in sorted(folder.rglob("*"))}


def montecarlo(out: Path, *more: str) -> list[str]:
    return ["montecarlo", str(SHORT), "--set", "dock", "--trials", "1", "--workers", "1", "--out", str(out), *more]


def benchmark(out: Path, *more: str) -> list[str]:
    return ["benchmark", "--planners", "idvd", "--conditions", "nominal,harsh-usbl", "--seeds", "1", "--workers", "1", "--out", str(out), *more]


def a_campaign(out: Path) -> Path:
    """A begun campaign folder, as `montecarlo` leaves it (no trial finished)."""
    c = Campaign.create(str(SHORT), "dock", trials=1, seed=0, out=out)
    with Store(c) as store:
        store.begin(trial_list(c))
    return out


def a_benchmark(out: Path) -> Path:
    (out / "campaigns").mkdir(parents=True)
    (out / "benchmark.json").write_text(json.dumps({"suite_version": 0}))
    return out


def refused(argv: list[str], folder: Path, capsys, *said: str, option: str = "--out") -> None:
    before = snapshot(folder)
    assert main(argv) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"auvdock: {option}: ") and all(s in lines[0] for s in said), lines
    assert snapshot(folder) == before


@pytest.mark.parametrize("name", ["summary.json", "trials.parquet", "campaign.rrd", "fig21_boxplots.png", "envelope.json"])
def test_montecarlo_refuses_a_folder_where_a_result_goes(tmp_path, capsys, name):
    """Was: every trial flown, then exit 1 "Is a directory" when the report was written."""
    (tmp_path / "mc" / name).mkdir(parents=True)
    refused(montecarlo(tmp_path / "mc"), tmp_path, capsys, f"{tmp_path / 'mc' / name}: it is a folder")


def test_montecarlo_resumed_refuses_a_folder_where_a_trials_file_goes(tmp_path, capsys):
    out = a_campaign(tmp_path / "mc")
    (out / "scenarios" / "trial_0000.toml").unlink()
    (out / "scenarios" / "trial_0000.toml").mkdir()
    refused(montecarlo(out, "--resume"), tmp_path, capsys, "trial_0000.toml is not a regular file")


@pytest.mark.parametrize("make", ["notes", "benchmark", "reproduce"])
def test_montecarlo_refuses_a_folder_holding_files_it_did_not_make(tmp_path, capsys, make):
    out = tmp_path / "out"
    out.mkdir()
    if make == "notes":
        (out / "notes.txt").write_text("mine")
    elif make == "benchmark":
        a_benchmark(out)
    else:
        (out / "report.md").write_text("# a reproduction")
    refused(montecarlo(out), tmp_path, capsys, f"{out} holds files this command did not make")
    # the user asked to resume: what is missing is said first (was: 'holds files this command did not make')
    refused(montecarlo(out, "--resume"), tmp_path, capsys, f"{out} holds no campaign (no campaign.json): nothing to resume", option="--resume")


def test_montecarlo_report_of_no_campaign_names_report(tmp_path, capsys):
    assert main(montecarlo(tmp_path / "none", "--report")) == 2
    assert capsys.readouterr().err.startswith(f"auvdock: --report: {tmp_path / 'none'} holds no campaign")
    assert not (tmp_path / "none").exists()


@pytest.mark.parametrize("make", ["notes", "montecarlo"])
def test_benchmark_refuses_a_folder_holding_files_it_did_not_make(tmp_path, capsys, make):
    out = tmp_path / "out"
    if make == "notes":
        out.mkdir()
        (out / "notes.txt").write_text("mine")
    else:
        a_campaign(out)
    refused(benchmark(out), tmp_path, capsys, f"{out} holds files this command did not make")
    refused(benchmark(out, "--resume"), tmp_path, capsys, f"{out} holds no benchmark to resume (no benchmark.json)", option="--resume")


def test_benchmark_without_its_record_holds_no_benchmark(tmp_path, capsys):
    """A campaigns/ folder and a benchmark.md without benchmark.json: a new benchmark is
    refused as any foreign folder (was: 'already holds a benchmark: resume it', and the resume
    then 'benchmark.json is not a benchmark's record (FileNotFoundError)')."""
    out = tmp_path / "bu"
    (out / "campaigns").mkdir(parents=True)
    (out / "benchmark.md").write_text("m")
    refused(benchmark(out), tmp_path, capsys, f"{out} holds files this command did not make (benchmark.md and 1 more)")
    refused(benchmark(out, "--resume"), tmp_path, capsys, "holds no benchmark to resume (no benchmark.json)", option="--resume")


@pytest.mark.parametrize("command", ["montecarlo", "benchmark"])
def test_a_record_that_is_json_but_no_object_is_named_so(tmp_path, capsys, command):
    """'[1, 2]' as benchmark.json or '"x"' as campaign.json: not a record (was: 'holds another
    benchmark (suite_version None, not 3)')."""
    out = a_campaign(tmp_path / "mc") if command == "montecarlo" else a_benchmark(tmp_path / "b")
    record = out / ("campaign.json" if command == "montecarlo" else "benchmark.json")
    record.write_text("[1, 2]")
    argv = montecarlo(out, "--resume") if command == "montecarlo" else benchmark(out, "--resume")
    refused(argv, tmp_path, capsys, f"{record} is not a {command.replace('montecarlo', 'campaign')}'s record (a JSON list)", option="--resume")


def test_another_method_names_the_default(tmp_path, capsys):
    """A campaign made without --method resumed with --method baseline: 'method None' was said."""
    out = a_campaign(tmp_path / "mc")
    refused(montecarlo(out, "--resume", "--method", "baseline"), tmp_path, capsys, "holds another campaign (method 'idvd' (the default), not 'baseline')")


@pytest.mark.parametrize(
    "name",
    [
        "benchmark.md",
        "scores.json",
        "success.png",
        "conditions/harsh-usbl.toml",
        "campaigns/idvd/nominal/summary.json",
        "campaigns/idvd/harsh-usbl/trials.jsonl",
    ],
)
def test_benchmark_resumed_refuses_a_folder_where_a_result_goes(tmp_path, capsys, name):
    """Checked before the first campaign runs (the campaigns' folders too), not when it is written."""
    out = a_benchmark(tmp_path / "b")
    (out / name).mkdir(parents=True)
    refused(benchmark(out, "--resume"), tmp_path, capsys, f"{out / name}", "folder")


def test_reproduce_refuses_a_folder_holding_files_it_did_not_make(tmp_path, capsys):
    """Its report's names (report.md, report.json, the figures) would replace a namesake."""
    out = tmp_path / "report"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    refused(["reproduce", "--tiny", "--workers", "1", "--out", str(out)], tmp_path, capsys, f"{out} holds files this command did not make (notes.txt)")


def test_reproduce_refuses_a_folder_where_a_figure_goes(tmp_path, capsys):
    """An earlier report's folder is made again; a figure's name that is a folder is refused
    before any work (was: exit 1 'Is a directory' when the report was published)."""
    out = tmp_path / "report"
    (out / "fig07.png").mkdir(parents=True)
    an_earlier_report(out)
    refused(["reproduce", "--tiny", "--workers", "1", "--out", str(out)], tmp_path, capsys, f"{out / 'fig07.png'}: it is a folder")


def an_earlier_report(out: Path) -> None:
    """report.md and the record report.json a reproduction writes beside it."""
    (out / "report.md").write_text("# an earlier report")
    (out / "report.json").write_text(json.dumps({"command": f"auvdock reproduce --out {out} --seed 0 --tiny", "sizes": {"name": "tiny"}, "seed": 0}))


@pytest.mark.parametrize("record", [None, "not json", "{}", '{"command": "auvdock run offline", "sizes": {}, "seed": 0}'])
def test_reproduce_never_replaces_a_report_md_no_reproduction_made(tmp_path, capsys, record):
    """A user's report.md (or a figure's namesake), alone or beside other files, with no
    report.json or one that is not a reproduction's record, is refused (was: replaced, exit 0)."""
    out = tmp_path / "report"
    out.mkdir()
    (out / "report.md").write_text("my own report")
    if record is not None:
        (out / "report.json").write_text(record)
    named = "report.md)" if record is None else "report.json and 1 more)"
    refused(["reproduce", "--tiny", "--workers", "1", "--out", str(out)], tmp_path, capsys, f"{out} holds files this command did not make ({named}")
    assert (out / "report.md").read_text() == "my own report"


def test_reproduce_makes_an_earlier_report_again_beside_the_users_files(tmp_path):
    """A reproduction's own folder (its report.json record) is made again; the user's
    notes beside it are left alone (the check before any work passes)."""
    import argparse

    from auvdock.reproduce.command import _check

    out = tmp_path / "report"
    out.mkdir()
    an_earlier_report(out)
    (out / "notes.txt").write_text("mine")
    _check(argparse.Namespace(tiny=True, quick=False, figure=None, out=str(out), workers=1, seed=0))


@pytest.mark.parametrize("command", ["benchmark", "montecarlo"])
@pytest.mark.parametrize("existed", ["no", "yes", "nor its parents"])
def test_an_unreachable_scheduler_leaves_nothing_behind(tmp_path, capsys, monkeypatch, existed, command):
    """Was: exit 2, but benchmark.json and conditions/harsh-usbl.toml were left in the
    folder, and the retry was refused "already holds a benchmark"; then (hostile5 E4) the
    parents the folder's lock made for `--out n1/n2/b` were left, for both commands. A
    stand-in for Dask's 10 s connection timeout raises what `dask_client` raises then; a
    folder that existed (empty) stays, the ones this invocation made are removed."""
    import contextlib

    import auvdock.benchmark.runner as runner
    import auvdock.campaign.runner as campaign_runner
    from auvdock.errors import FieldError

    @contextlib.contextmanager
    def unreachable(workers, scheduler):
        raise FieldError("campaign", "scheduler", f"cannot reach {scheduler}: OSError: Timed out")
        yield

    monkeypatch.setattr(runner, "dask_client", unreachable)
    monkeypatch.setattr(campaign_runner, "dask_client", unreachable)
    out = tmp_path / "n1" / "n2" / "b" if existed == "nor its parents" else tmp_path / "b"
    if existed == "yes":
        out.mkdir()
    where = ["--scheduler", "tcp://127.0.0.1:1", "--out", str(out)]
    argv = {
        "benchmark": ["benchmark", "--planners", "idvd", "--conditions", "nominal,harsh-usbl", "--seeds", "1", *where],
        "montecarlo": ["montecarlo", str(SHORT), "--set", "dock", "--trials", "1", *where],
    }[command]
    for _ in range(2):  # the retry gets the same refusal
        assert main(argv) == 2
        lines = capsys.readouterr().err.strip().splitlines()
        assert lines[-1] == "auvdock: --scheduler: cannot reach tcp://127.0.0.1:1: OSError: Timed out"
        assert snapshot(tmp_path) == ({"b": None} if existed == "yes" else {})


def test_reproduce_refuses_an_empty_out_as_montecarlo_and_benchmark_do(tmp_path, capsys, monkeypatch):
    """`--out ''` is no folder name (was: the working folder, the report written there)."""
    monkeypatch.chdir(tmp_path)
    assert main(["reproduce", "--tiny", "--workers", "1", "--out", ""]) == 2
    assert capsys.readouterr().err.strip() == "auvdock: --out: needs a folder name, got ''"
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("level", ["planner", "campaign"])
def test_benchmark_refuses_a_link_inside_its_campaigns(tmp_path, capsys, level):
    """campaigns/PLANNER or campaigns/PLANNER/CONDITION as a symbolic link into another
    benchmark: refused before any work (was: followed on --resume, the other benchmark's
    campaign.json, summary.json and trials.parquet rewritten, exit 0)."""
    other = tmp_path / "b1" / "campaigns" / "idvd" / "nominal"
    other.mkdir(parents=True)
    out = a_benchmark(tmp_path / "b2")
    if level == "planner":
        (out / "campaigns" / "idvd").symlink_to(other.parent)
        link = out / "campaigns" / "idvd"
    else:
        (out / "campaigns" / "idvd").mkdir()
        (out / "campaigns" / "idvd" / "nominal").symlink_to(other)
        link = out / "campaigns" / "idvd" / "nominal"
    refused(benchmark(out, "--resume"), tmp_path, capsys, f"{link} is a symbolic link")


def test_benchmark_refuses_a_folder_another_benchmark_holds(tmp_path, capsys, monkeypatch):
    """Two benchmarks started together on one new folder both exited 0, the second resuming
    the first's campaigns and replacing its report (hostile review 4, D7). The folder's lock
    is held here by this process (an flock refuses a second open as another process's); a
    benchmark that got past it would stop at its cluster (a stand-in that refuses), not fly."""
    import contextlib

    import auvdock.benchmark.runner as runner
    from auvdock.campaign.store import LOCK, FolderLock
    from auvdock.errors import FieldError

    @contextlib.contextmanager
    def no_cluster(workers, scheduler):
        raise FieldError("campaign", "workers", "the stand-in cluster: the benchmark got past the lock")
        yield

    monkeypatch.setattr(runner, "dask_client", no_cluster)
    out = tmp_path / "b"
    lock = FolderLock(out, "benchmark")
    try:
        refused(benchmark(out), tmp_path, capsys, f"{out} is in use by another benchmark (it holds {out / LOCK})")
    finally:
        lock.release(begun=False)
    assert not out.exists()  # a lock that began nothing goes with its folder


def test_a_folder_made_by_the_first_benchmark_refuses_the_second(tmp_path, capsys, monkeypatch):
    """The lock is checked again once held: a benchmark that got the lock after another had
    written benchmark.json (both passed the first check) is refused as a new benchmark is."""
    import auvdock.benchmark.runner as runner

    out = tmp_path / "b"
    real = runner.FolderLock

    def late(folder, owner):  # the other benchmark begins between the first check and the lock
        a_benchmark(folder)
        return real(folder, owner)

    monkeypatch.setattr(runner, "FolderLock", late)
    assert main(benchmark(out)) == 2
    assert capsys.readouterr().err.strip() == f"auvdock: --out: {out} already holds a benchmark: resume it, or choose another folder"


@pytest.mark.parametrize("command", ["montecarlo", "benchmark", "reproduce"])
@pytest.mark.parametrize("inside", ["rrd", "rrd/x", "scenarios/x", "link"])
def test_no_output_folder_inside_a_campaigns_own_folders(tmp_path, capsys, command, inside):
    """A new campaign in mc/rrd (or any output under mc/scenarios) made mc unreadable: its
    --report and --resume then refused 'mc/rrd/scenarios is not a regular file' (D8)."""
    mc = a_campaign(tmp_path / "mc")
    (mc / "rrd").mkdir()
    out = mc / inside
    if inside == "link":
        out = tmp_path / "link"
        out.symlink_to(mc / "rrd")
    argv = {
        "montecarlo": montecarlo(out),
        "benchmark": benchmark(out),
        "reproduce": ["reproduce", "--tiny", "--workers", "1", "--out", str(out)],
    }[command]
    where = "" if inside in ("rrd", "link") else f"inside {mc / inside.split('/')[0]}, "
    refused(argv, tmp_path, capsys, f"{out} is {where}where the campaign in {mc} keeps its trials' files")
    assert main(montecarlo(mc, "--report")) == 1  # the outer campaign still reports (its trial not run)


@pytest.mark.parametrize("command", ["montecarlo", "benchmark", "reproduce"])
@pytest.mark.parametrize("inside", ["mc/sub", "b/conditions", "b/x/y", "r/sub"])
def test_no_new_output_folder_inside_another_commands_but_its_own_layout(tmp_path, capsys, command, inside):
    """A whole campaign could be made in mc/sub, a benchmark's conditions/ or below a
    reproduction, where a single file is refused (hostile5 E6; so could `cd mc &&
    montecarlo ...`, its default folder in mc). A benchmark's campaigns/P/C and a
    reproduction's montecarlo-* are those commands' own; a folder already holding a campaign
    is resumed where it is."""
    from auvdock.campaign.store import check_not_in_a_campaign

    a_campaign(tmp_path / "mc")
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "benchmark.json").write_text(json.dumps({"suite_version": 3, "suite": "quick", "seeds": 1}))
    (tmp_path / "r").mkdir()
    (tmp_path / "r" / "report.json").write_text(json.dumps({"command": "auvdock reproduce --out r --seed 0 --tiny", "sizes": {"name": "tiny"}, "seed": 0}))
    out = tmp_path / inside
    argv = {
        "montecarlo": montecarlo(out),
        "benchmark": benchmark(out),
        "reproduce": ["reproduce", "--tiny", "--workers", "1", "--out", str(out)],
    }[command]
    refused(argv, tmp_path, capsys, f"{out} is inside {tmp_path / inside.split('/')[0]}, another command's output folder (")
    for own in ("b/campaigns/idvd/nominal", "r/montecarlo-offline"):
        check_not_in_a_campaign(tmp_path / own)
    (tmp_path / "mc" / "old").mkdir()  # a campaign made there before the rule: its --resume and --report still work
    (tmp_path / "mc" / "old" / "campaign.json").write_bytes((tmp_path / "mc" / "campaign.json").read_bytes())
    check_not_in_a_campaign(tmp_path / "mc" / "old")


def test_the_foreign_file_named_is_a_visible_one(tmp_path):
    """`cd mc && reproduce --out .` said 'holds files this command did not make
    (.auvdock.lock and 12 more)': the campaign's lock, sorted first (hostile5 E8)."""
    from auvdock.errors import OptionError
    from auvdock.files import check_folder

    for name in (".auvdock.lock", ".hidden", "campaign.json", "trials.jsonl"):
        (tmp_path / name).write_text("x")
    with pytest.raises(OptionError, match=r"did not make \(campaign.json and 3 more\)"):
        check_folder("--out", tmp_path, ("report.md",), (), held=False)


def test_a_users_scenarios_folder_beside_a_file_named_like_a_record_is_no_campaigns(tmp_path):
    """proj/scenarios beside a trials.jsonl of the user's was taken for a campaign's own
    folder: `--out proj/scenarios/c1` refused (hostile5 E1). A real campaign's still is."""
    from auvdock.campaign.store import check_not_in_a_campaign
    from auvdock.errors import FieldError

    for name in ("trials.jsonl", "paths.jsonl", "campaign.json"):
        (tmp_path / "proj" / "scenarios").mkdir(parents=True, exist_ok=True)
        (tmp_path / "proj" / name).write_text('{"epoch": 1}\n')
        check_not_in_a_campaign(tmp_path / "proj" / "scenarios" / "c1")
    mc = a_campaign(tmp_path / "mc")
    with pytest.raises(FieldError, match="where the campaign in"):
        check_not_in_a_campaign(mc / "scenarios" / "c1")


def test_a_one_figure_reproduction_runs_again_in_its_own_folder(tmp_path, capsys, monkeypatch):
    """`reproduce --figure N --out DIR` twice: the second was refused 'holds files this
    command did not make (fig04.png)' (D10). Its record now says the folder is a
    reproduction's; a whole reproduction then goes there too, and replaces the record. The
    section is a stand-in that copies a PNG (the figure's drawing is test_reproduce's)."""
    import auvdock.reproduce.command as command
    from auvdock.reproduce.command import _check, _record

    png = tmp_path / "drawn.png"
    png.write_bytes(b"\x89PNG stand-in")
    monkeypatch.setattr(command, "SECTIONS", (("stand-in", lambda ctx, w: w.figure(4, lambda: png), (4,)),))
    out = tmp_path / "rf"
    argv = ["reproduce", "--tiny", "--workers", "1", "--figure", "4", "--out", str(out)]
    for _ in range(2):
        assert main(argv) == 0
        assert sorted(p.name for p in out.iterdir()) == ["fig04.png", "report.json"]
        record = _record(out)
        assert record is not None and record["command"].endswith(" --tiny --figure 4") and record["figures"] == ["fig04.png"]
    capsys.readouterr()
    (out / "notes.txt").write_text("mine")  # the user's file beside a reproduction's is left alone
    _check(argparse_namespace(out, figure=None))  # a whole reproduction into it passes the check
    (out / "report.json").write_text(json.dumps({**record, "tables": {}}))  # a whole report's record
    assert main(argv) == 0 and json.loads((out / "report.json").read_text())["tables"] == {}  # kept, not replaced


def test_one_figure_records_keep_every_figure_and_refuse_another_seed(tmp_path, capsys, monkeypatch):
    """`--figure 4` then `--seed 7 --figure 5` into one folder: both exit 0, and the record
    said seed 7, figures [fig05.png], fig04.png of seed 0 beside it undescribed (hostile5
    E7). Now the same reproduction's figures are all in its record, another seed's refused."""
    import auvdock.reproduce.command as command
    from auvdock.reproduce.command import _record

    png = tmp_path / "drawn.png"
    png.write_bytes(b"\x89PNG stand-in")
    sections = tuple((f"stand-in {n}", lambda ctx, w, n=n: w.figure(n, lambda: png), (n,)) for n in (4, 5))
    monkeypatch.setattr(command, "SECTIONS", sections)
    out = tmp_path / "rf"

    def argv(figure: int, *more: str) -> list[str]:
        return ["reproduce", "--tiny", "--workers", "1", "--figure", str(figure), "--out", str(out), *more]

    assert main(argv(4)) == 0 and main(argv(5)) == 0
    assert _record(out)["figures"] == ["fig04.png", "fig05.png"]
    capsys.readouterr()
    quick = [a if a != "--tiny" else "--quick" for a in argv(5)]
    for other in (argv(5, "--seed", "7"), quick):
        refused(other, tmp_path, capsys, f"{out} holds a reproduction of seed 0, tiny sizes: a figure of seed")
    assert main(argv(4)) == 0 and _record(out)["figures"] == ["fig04.png", "fig05.png"]
    capsys.readouterr()


def argparse_namespace(out: Path, figure: int | None):
    import argparse

    return argparse.Namespace(tiny=True, quick=False, figure=figure, out=str(out), workers=1, seed=0)
