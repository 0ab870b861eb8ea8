"""The `usbl` and `faults` campaign sets (auvdock/campaign/failure_draw.py): every draw is a
scenario the loader accepts, within the documented ranges, reproducible from its generator."""

import numpy as np
import pytest

from auvdock.campaign import failure_draw
from auvdock.errors import FieldError
from auvdock.scenarios import load_scenario, read_tables


def test_fault_draws_are_valid_scenarios_within_the_stated_ranges():
    _, _, tables = read_tables("offline")
    seen = set()
    for k in range(60):
        drawn = failure_draw.draw_fault(np.random.default_rng([0, 7, k]), tables, None)
        assert "faults" not in tables  # the campaign's tables are never changed
        (fault,) = load_scenario(drawn, name=f"trial {k}").faults
        seen.add(fault.actuator)
        assert fault.actuator != "prop" and 12.0 <= fault.t <= 90.0
        if fault.actuator.startswith("fin"):
            assert fault.kind == "stuck" and abs(np.degrees(fault.value)) <= 10.0
        else:
            assert fault.kind == "dead" and fault.value == 0.0
    assert seen == {"lat_fore", "lat_aft", "vert_fore", "vert_aft", "fin_top", "fin_bottom", "fin_port", "fin_stbd"}
    again = failure_draw.draw_fault(np.random.default_rng([0, 7, 3]), tables, None)
    assert again == failure_draw.draw_fault(np.random.default_rng([0, 7, 3]), tables, None)


def test_usbl_draws_need_a_usbl_table_and_stay_in_range():
    _, _, tables = read_tables("online")
    for k in range(40):
        usbl = load_scenario(failure_draw.draw_usbl(np.random.default_rng([0, 8, k]), tables, None)).usbl
        assert 0.0 <= usbl.dropout <= 0.3 and 0.0 <= usbl.outlier <= 0.1
    with pytest.raises(FieldError, match=r"\[usbl\]"):
        failure_draw.draw_usbl(np.random.default_rng(0), read_tables("offline")[2], None)


def test_the_usbl_set_takes_the_outliers_range_from_the_file(tmp_path):
    """`--set usbl` draws outlier > 0 in every trial, but a file giving outlier_range (the
    drawn outliers' range) was refused 'is read only with outlier > 0 ...: remove it'
    (hostile5 E2): the user could not set it. Every trial's scenario reads it."""
    from auvdock.campaign import Campaign
    from auvdock.campaign.draws import trial_list
    from auvdock.errors import ScenarioError
    from auvdock.models import models_dir

    text = (models_dir() / "scenarios" / "online.toml").read_text().replace("[usbl]\n", "[usbl]\noutlier_range = 30.0\n", 1)
    scenario = tmp_path / "online_or.toml"
    scenario.write_text(text)
    with pytest.raises(ScenarioError, match=r"usbl\.outlier_range: is read only with outlier > 0"):
        load_scenario(scenario)  # alone, nothing reads it
    with pytest.raises(ScenarioError, match=r"usbl\.outlier_range: is read only with outlier > 0"):
        Campaign.create(str(scenario), "seeds", trials=2, out="/nonexistent/c")  # a set that draws no outlier
    trials = trial_list(Campaign.create(str(scenario), "usbl", trials=20, out="/nonexistent/c"))
    for t in trials:
        usbl = load_scenario(t.tables, t.scenario_name).usbl
        assert usbl.outlier > 0 and usbl.outlier_range == 30.0
