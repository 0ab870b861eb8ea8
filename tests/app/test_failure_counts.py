"""The campaign's USBL and fault account (auvdock/campaign/failure_counts.py): each trial's
counts as row columns, summed over the campaign, the trials with a re-plan on a bad fix
and the fault trials missed without a verdict listed; the row of a real run carries the
run JSON's counts."""

from pathlib import Path
from types import SimpleNamespace

import pytest

from auvdock.campaign.failure_counts import fault_columns, fault_summary, summary_lines, usbl_columns, usbl_summary
from auvdock.sim.usbl import LOSS_CAUSES

SHORT = (Path(__file__).resolve().parents[1] / "data" / "short.toml").read_text()


def account(pings, zone, dropout, outliers, rejected, bad_replans, prior=0, retries=0):
    lost = dict.fromkeys(LOSS_CAUSES, 0) | {"zone": zone, "dropout": dropout}
    fixes = pings - zone - dropout
    return {
        "pings": pings, "retries": retries, "fixes": fixes, "outliers": outliers, "lost": lost, "prior": prior, "init": 1 - prior,
        "accepted": max(fixes - (1 - prior) - rejected, 0), "rejected": rejected, "reset": 0, "implausible": 0,
        "outliers_rejected": outliers - bad_replans, "bad_fixes_accepted": bad_replans,
        "replans_on_bad_fixes": bad_replans, "replans_asked": 4,
    }  # fmt: skip


def row(trial, usbl, docked=True, faults=(), verdict=None):
    result = SimpleNamespace(usbl=usbl, faults=list(faults), fault_verdict=verdict)
    return {"trial": trial, "docked": docked, **usbl_columns(result), **fault_columns(result)}


def test_the_campaign_sums_every_trials_losses_outliers_and_bad_replans():
    rows = [row(0, account(13, 2, 3, 1, 1, 0)), row(1, account(13, 12, 1, 0, 0, 0, prior=1), docked=False), row(2, account(13, 0, 2, 2, 1, 1, retries=3))]
    assert rows[0]["usbl_lost_zone"] == 2 and rows[0]["usbl_lost_dropout"] == 3 and rows[0]["usbl_fixes"] == 8
    s = usbl_summary(rows)
    assert s is not None
    assert (s["trials"], s["pings"], s["fixes"], s["lost_zone"], s["lost_dropout"], s["lost_range"]) == (3, 39, 19, 14, 6, 0)
    assert (s["outliers"], s["outliers_rejected"], s["replans_on_bad_fixes"], s["replans"]) == (3, 2, 1, 12)
    assert s["trials_replanned_on_bad_fixes"] == [2] and s["prior"] == 1 and s["trials_without_fix"] == [1]
    text = "\n".join(summary_lines({"usbl": s, "faults": None}))
    assert s["retries"] == 3 and "39 pings (3 retries), 19 fixes; lost: zone 14, dropout 6" in text
    assert "re-plans on them 1 (trials 2)" in text and "charted prior: 1 trials, no fix accepted all run: 1 (trials 1)" in text
    sighted = row(3, account(13, 2, 0, 0, 0, 0, prior=1))  # on the prior at the start, fixes later
    assert sighted["usbl_accepted"] == 11 and usbl_summary([*rows, sighted])["trials_without_fix"] == [1]


def test_fault_trials_missed_without_a_verdict_are_named():
    fault = {"actuator": "lat_aft", "kind": "dead", "t_s": 30.0}
    rows = [row(0, None, faults=[fault]), row(1, None, False, [fault], "t = 31.0 s: cannot"), row(2, None, False, [fault]), row(3, None)]
    assert usbl_summary(rows) is None and "faults" not in rows[3]
    f = fault_summary(rows)
    assert f == {"trials": 3, "docked": 1, "verdicts": 1, "missed_without_verdict": [2]}
    line = "faults    3 trials with a fault: docked 1, a verdict before T 1, missed without a verdict 1 (trials 2)"
    assert summary_lines({"usbl": None, "faults": f}) == [line]


@pytest.mark.slow
def test_a_trials_row_carries_its_runs_usbl_account(tmp_path):
    """One short online run with dropouts and outliers: the row's columns are the run JSON's."""
    from auvdock.campaign import Campaign
    from auvdock.campaign.draws import trial_list
    from auvdock.campaign.trial import run_trial
    from auvdock.scenarios import load_scenario
    from auvdock.sim.simulation import RunConfig, run

    path = tmp_path / "short_usbl.toml"
    path.write_text(SHORT + "\n[usbl]\nperiod_s = 2.0\ndropout = 0.3\noutlier = 0.3\n")
    trial = trial_list(Campaign.create(str(path), set="seeds", trials=1, out=tmp_path / "c"))[0]
    got, _ = run_trial(trial)
    scenario = load_scenario(path)
    result, _ = run(scenario, RunConfig(nodes=50, seed=trial.seed, noise=scenario.estimator))
    u = result.usbl
    assert got["usbl_pings"] == u["pings"] > 10 and got["usbl_outliers"] == u["outliers"]
    assert got["usbl_lost_dropout"] == u["lost"]["dropout"] > 0 and got["usbl_rejected"] == u["rejected"]
