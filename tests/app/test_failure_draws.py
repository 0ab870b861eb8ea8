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
