"""`auvdock benchmark`: the suite's conditions are valid scenarios, Wilson's interval
against its closed form, bad input refused before any trial (nothing written), the quick
suite at its smallest size (every condition, 1 seed, IDVD and the baseline) with its
table checked, the same scores on a second run with one worker, and a planner from a
package outside the repository (tests/data/planner_plugin, found through the
`auvdock.planners` entry point) scored beside the built-ins."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from auvdock.benchmark import CONDITIONS, SUITE_VERSION, Benchmark, run_benchmark
from auvdock.benchmark.scores import TIMINGS, score
from auvdock.campaign.executor import dask_client
from auvdock.campaign.report import FIGURES
from auvdock.cli import main
from auvdock.guidance import planners
from auvdock.scenarios import load_scenario, read_tables
from auvdock.stats import wilson

PLUGIN = Path(__file__).resolve().parents[1] / "data" / "planner_plugin"
QUICK = ("idvd", "baseline")
CAMPAIGN_FIGURES = (*FIGURES, "campaign.rrd")


def test_every_condition_is_a_valid_scenario_and_the_suite_holds_the_named_ones():
    names = [c.name for c in CONDITIONS]
    assert len(set(names)) == len(names)
    for needed in ("nominal", "paper-mc", "online", "currents", "gusty", "harsh-usbl", "thruster-dead", "hazards"):
        assert needed in names
    by = {c.name: c for c in CONDITIONS}
    assert by["paper-mc"].set == "both" and by["paper-mc"].hydro == 0.1 and by["paper-mc"].scenario == "offline"
    for c in CONDITIONS:
        _, _, base = read_tables(c.scenario)
        sc = load_scenario(c.scenario_tables(base), c.name)
        assert (sc.usbl is not None) == (c.scenario.startswith("online")), c.name
    assert load_scenario(by["harsh-usbl"].scenario_tables(read_tables("online")[2]), "h").usbl.range_sigma == 0.02


def test_wilson_interval_against_its_closed_form():
    # Wilson (1927) for k = 0 of n: [0, z^2 / (n + z^2)]; and a value tabulated by Newcombe (1998): 15/148 -> [0.0624, 0.1605]
    z = 1.959963984540054
    assert wilson(0, 10) == (0.0, pytest.approx(z * z / (10 + z * z)))
    lo, hi = wilson(15, 148)
    assert lo == pytest.approx(0.0624, abs=5e-5) and hi == pytest.approx(0.1605, abs=5e-5)
    lo, hi = wilson(10, 10)
    assert hi == pytest.approx(1.0) and lo == pytest.approx(10 / (10 + z * z))
    for n in range(1, 60):  # the interval holds k / n, also where rounding would put a bound past it (k = n)
        assert all(0.0 <= wilson(k, n)[0] <= k / n <= wilson(k, n)[1] <= 1.0 for k in range(n + 1)), n


def test_scores_of_rows_written_by_hand():
    rows = [
        {"docked": True, "status": "ok", "drho_m": 0.1 * k, "dpsi_deg": 1.0, "control_energy": 10.0, "saturation_fraction": 0.0,
         "plan_cpu_first_s": 0.01, "replan_cpu_s": [0.002] * k, "min_clearance_m": 5.5 - k, "hazard_clearance_min_m": None}
        for k in range(1, 6)
    ] + [{"docked": False, "status": "failed", "drho_m": None, "dpsi_deg": None, "control_energy": None, "saturation_fraction": None,
          "plan_cpu_first_s": None, "replan_cpu_s": None, "min_clearance_m": None, "hazard_clearance_min_m": 0.3}]  # fmt: skip
    s = score(rows)
    assert (s["runs"], s["docked"], s["failed"]) == (6, 5, 1) and s["success_rate"] == pytest.approx(5 / 6)
    assert s["drho_median_m"] == pytest.approx(0.3) and s["drho_p95_m"] == pytest.approx(0.1 * (4 + 0.8))  # linear between 0.4 and 0.5
    assert s["replans"] == 15 and s["min_clearance_m"] == 0.3 and s["capture_rate"] is None
    even = score(rows[:4])  # an even count: the median halfway between the middle two
    assert even["drho_median_m"] == pytest.approx(0.25) and even["drho_p95_m"] == pytest.approx(0.3 + 0.85 * 0.1)
    assert even["success_rate"] == 1.0 and even["success_low"] == pytest.approx(wilson(4, 4)[0])


@pytest.mark.parametrize(
    ("flags", "says"),
    [
        (["--planners", "idvd,nope"], "--planners: unknown planner 'nope'"),
        (["--planners", "lglps7"], "--planners: planner 'lglps7' cannot fly"),
        (["--conditions", "nominal,storm"], "--conditions: unknown condition 'storm'"),
        (["--seeds", "0"], "--seeds: must lie in [1,"),
        (["--suite", "huge"], "invalid choice"),
        (["--workers", "0"], "--workers: must lie in [1,"),
    ],
)
def test_bad_input_is_refused_before_any_trial(tmp_path, capsys, flags, says):
    out = tmp_path / "b"
    assert main(["benchmark", *flags, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and says in err
    assert not out.exists()


def test_a_folder_that_holds_a_benchmark_is_refused_unless_resumed(tmp_path, capsys):
    out = tmp_path / "b"
    out.mkdir()
    (out / "benchmark.json").write_text(json.dumps({"suite_version": SUITE_VERSION, "suite": "quick", "seeds": 3}))
    assert main(["benchmark", "--conditions", "nominal", "--seeds", "2", "--out", str(out)]) == 2
    assert "already holds a benchmark" in capsys.readouterr().err
    assert main(["benchmark", "--conditions", "nominal", "--seeds", "2", "--out", str(out), "--resume"]) == 2
    assert "holds another benchmark (seeds 3, not 2)" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == ["benchmark.json"]


def comparable(scores: list[dict], folder: Path) -> list[dict]:
    return [{k: (v.replace(str(folder), "DIR") if isinstance(v, str) else v) for k, v in s.items() if k not in TIMINGS} for s in scores]


@pytest.fixture(scope="module")
def quick(tmp_path_factory) -> tuple[Path, int, str]:
    out = tmp_path_factory.mktemp("bench") / "quick"
    code = main(["benchmark", "--suite", "quick", "--seeds", "1", "--planners", ",".join(QUICK), "--workers", "2", "--out", str(out)])
    return out, code, (out / "benchmark.md").read_text()


@pytest.mark.slow
def test_the_quick_suite_at_its_smallest_size(quick):
    out, code, md = quick
    assert code == 0
    assert "| condition | scenario, draws | idvd | baseline |" in md
    record = json.loads((out / "scores.json").read_text())
    table = pq.read_table(out / "scores.parquet").to_pylist()
    assert len(table) == len(record["scores"]) == len(CONDITIONS) * len(QUICK)
    for s in table:
        runs = 2 if s["condition"] == "paper-mc" else 1  # both: 1 seed of each set
        assert s["runs"] == runs and 0 <= s["success_low"] <= (s["success_rate"] or 0) <= s["success_high"] <= 1
        assert s["command"].startswith(f"auvdock benchmark --suite quick --planners {s['planner']} --conditions {s['condition']} --seeds 1")
        trials = pq.read_table(Path(s["campaign"]) / "trials.parquet").to_pylist()
        assert not any((Path(s["campaign"]) / f).exists() for f in CAMPAIGN_FIGURES)  # the benchmark's figures are its own
        assert sum(bool(t["docked"]) for t in trials) == s["docked"] and {t["method"] for t in trials} == {s["planner"]}
        ok = [t["drho_m"] for t in trials if t["drho_m"] is not None]
        assert s["drho_median_m"] == pytest.approx(sorted(ok)[len(ok) // 2] if len(ok) % 2 else sum(sorted(ok)[len(ok) // 2 - 1 : len(ok) // 2 + 1]) / 2)
        if s["planner"] == "baseline":
            assert all("--method baseline" in t["command"] for t in trials)
        line = next(ln for ln in md.splitlines() if ln.startswith(f"| {s['condition']} | {s['planner']} |"))
        assert f"{100 * s['success_rate']:.0f}%" in line and s["command"] in line
    nominal = next(s for s in table if s["condition"] == "nominal" and s["planner"] == "idvd")
    assert nominal["docked"] == 1 and nominal["drho_p95_m"] < 0.6 and nominal["dpsi_p95_deg"] < 9
    online = next(s for s in table if s["condition"] == "online" and s["planner"] == "idvd")
    assert online["replans"] > 0 and math.isfinite(online["min_clearance_m"]) and online["min_clearance_m"] > 0
    for png in ("success.png", "boxplots.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def one_worker():
    """The address of a cluster of one worker, shared by the tests below, whose worker finds
    the plug-in planner (tests/data/planner_plugin on the sys.path it is spawned with)."""
    with pytest.MonkeyPatch.context() as mp:
        mp.syspath_prepend(str(PLUGIN))
        with dask_client(1, None) as client:
            yield client.scheduler.address


@pytest.mark.slow
def test_the_same_scores_on_a_second_run_with_one_worker(quick, one_worker, tmp_path):
    first, _, _ = quick
    names = ["nominal", "online", "hazards"]  # a plan, re-plans on USBL fixes, the sonar's hazards
    bench = Benchmark.create(["idvd"], "quick", 1, names, tmp_path / "again")
    second = run_benchmark(bench, scheduler=one_worker, progress=None, campaign_figures=True)
    old = [s for s in json.loads((first / "scores.json").read_text())["scores"] if s["condition"] in names and s["planner"] == "idvd"]
    assert comparable(second.scores, tmp_path / "again") == comparable(old, first)
    for s in second.scores:  # drawn on request
        assert all((Path(s["campaign"]) / f).exists() for f in CAMPAIGN_FIGURES)


@pytest.mark.slow
def test_a_planner_from_outside_the_repository_is_scored(one_worker, tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(PLUGIN))
    monkeypatch.setattr(planners, "_REGISTRY", dict(planners._REGISTRY))
    monkeypatch.setattr(planners, "_loaded", False)
    assert "tiny" in planners.names() and planners.spec("tiny").flies
    assert set(Benchmark.create(None, "quick", 1, ["nominal"]).planners) == {"idvd", "idvd-rate", "baseline", "tiny"}  # the default: every flying one
    result = run_benchmark(Benchmark.create(["idvd", "tiny"], "quick", 1, ["nominal"], tmp_path / "plugin"), scheduler=one_worker, progress=None)
    tiny = next(s for s in result.scores if s["planner"] == "tiny")
    assert tiny["runs"] == 1 and tiny["failed"] == 0 and tiny["drho_median_m"] is not None
    assert {s["planner"] for s in result.scores} == {"idvd", "tiny"}  # scored beside a built-in
    md = (tmp_path / "plugin" / "benchmark.md").read_text()
    assert "| nominal | tiny |" in md and "| nominal | idvd |" in md
