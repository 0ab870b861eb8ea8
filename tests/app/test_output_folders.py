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


def refused(argv: list[str], folder: Path, capsys, *said: str) -> None:
    before = snapshot(folder)
    assert main(argv) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("auvdock: --out: ") and all(s in lines[0] for s in said), lines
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
    refused(montecarlo(out, "--resume"), tmp_path, capsys)  # not a campaign to resume either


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
    refused(benchmark(out, "--resume"), tmp_path, capsys)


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


@pytest.mark.parametrize("existed", [False, True])
def test_benchmark_with_an_unreachable_scheduler_leaves_nothing_behind(tmp_path, capsys, monkeypatch, existed):
    """Was: exit 2, but benchmark.json and conditions/harsh-usbl.toml were left in the
    folder, and the retry was refused "already holds a benchmark". A stand-in for Dask's
    10 s connection timeout raises what `dask_client` raises then; a folder that existed
    (empty) stays, one this invocation made is removed."""
    import contextlib

    import auvdock.benchmark.runner as runner
    from auvdock.errors import FieldError

    @contextlib.contextmanager
    def unreachable(workers, scheduler):
        raise FieldError("campaign", "scheduler", f"cannot reach {scheduler}: OSError: Timed out")
        yield

    monkeypatch.setattr(runner, "dask_client", unreachable)
    out = tmp_path / "b"
    if existed:
        out.mkdir()
    argv = ["benchmark", "--planners", "idvd", "--conditions", "nominal,harsh-usbl", "--seeds", "1", "--scheduler", "tcp://127.0.0.1:1", "--out", str(out)]
    for _ in range(2):  # the retry gets the same refusal
        assert main(argv) == 2
        lines = capsys.readouterr().err.strip().splitlines()
        assert lines == ["auvdock: --scheduler: cannot reach tcp://127.0.0.1:1: OSError: Timed out"]
        assert snapshot(tmp_path) == ({"b": None} if existed else {})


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
