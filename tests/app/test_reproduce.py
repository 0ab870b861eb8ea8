"""`auvdock reproduce` at the test's sizes: every figure the report links exists, every table
has the paper's column beside ours, and bad options are refused before anything is written."""

import contextlib
import io
import json
import re
from pathlib import Path

import pytest

from auvdock.cli import main

pytestmark = pytest.mark.slow  # the whole evaluation at the test sizes


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce") / "report"
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        assert main(["reproduce", "--tiny", "--workers", "1", "--out", str(out)]) == 0
    (out.parent / "stdout.txt").write_text(printed.getvalue())
    return out


def test_every_linked_figure_exists_with_its_caption(report):
    text = (report / "report.md").read_text()
    linked = re.findall(r"!\[Fig\. (\d+)\]\((fig\d+\.png)\)", text)
    assert len(linked) >= 12
    for number, name in linked:
        png = report / name
        assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
        assert f"*Fig. {number} (the paper's Fig. {number}).*" in text
        assert f"--figure {number}`" in text  # the command that regenerates it alone
    assert {int(n) for n, _ in linked} >= {4, 11, 13, 16, 19, 21, 23}


def test_every_table_has_the_papers_column(report):
    text = (report / "report.md").read_text()
    lines = text.splitlines()
    headers = [lines[i - 1] for i, line in enumerate(lines) if line.startswith("|---")]
    tables = json.loads((report / "report.json").read_text())["tables"]
    assert {"table1", "table2", "table3", "montecarlo", "online"} <= set(tables)
    assert len(headers) == len(tables)  # every markdown table is one of them
    for key, table in tables.items():
        assert any("paper" in h for h in table["header"]), key
        assert "| " + " | ".join(table["header"]) + " |" in headers
        assert table["note"], key  # the line on what differs and why
    # Table 3's rows are the paper's three methods, each flown to the dock (Eq. 67)
    assert [row[0] for row in tables["table3"]["rows"]] == ["idvd", "lglps7", "lglps10"]
    assert all(row[7] == "yes" for row in tables["table3"]["rows"])


def test_the_campaigns_are_auvdock_montecarlos_and_their_worst_trials_rerun(report):
    tables = json.loads((report / "report.json").read_text())["tables"]
    for folder in ("montecarlo-offline", "montecarlo-online"):
        summary = json.loads((report / folder / "summary.json").read_text())
        assert summary["done"] == summary["trials"] >= 1
    commands = [re.search(r"`(auvdock run [^`]+)`", row[3]) for row in tables["montecarlo"]["rows"] if "re-run alone" in row[1]]
    assert len(commands) == 2
    for match in commands:
        scenario_file = match.group(1).split()[2]
        assert Path(scenario_file).is_file()  # the trial's own scenario, beside the campaign's rows


def test_both_campaigns_run_on_one_cluster(report):
    lines = (report.parent / "stdout.txt").read_text().splitlines()
    assert [line for line in lines if "Dask cluster" in line] == ["reproduce: starting a local Dask cluster of 1 worker processes (both campaigns run on it)"]
    ready = [line for line in lines if "workers ready" in line]
    assert ready == ["montecarlo: 1 workers ready: running 2 trials", "montecarlo: 1 workers ready: running 1 trials"]  # offline's 2 x 1, online's 1


def test_report_records_provenance_and_sizes(report):
    text = (report / "report.md").read_text()
    assert "NOT a reproduction" in text  # the tiny sizes say what they are
    assert re.search(r"machine: .+, \d+ cores", text)
    assert "git commit" in text and "run time:" in text


@pytest.mark.parametrize(
    "argv, option",
    [(["--figure", "22"], "--figure"), (["--workers", "0"], "--workers"), (["--quick", "--tiny"], "--tiny")],
)
def test_bad_options_exit_2_and_write_nothing(tmp_path, capsys, argv, option):
    out = tmp_path / "r"
    assert main(["reproduce", "--out", str(out), *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"auvdock: {option}") and "\n" not in err
    assert not out.exists() and list(tmp_path.iterdir()) == []
