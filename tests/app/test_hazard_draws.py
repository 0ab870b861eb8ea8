"""The `hazards` campaign set (auvdock/campaign/hazard_draw.py): every hazard centre is
drawn in the water column the scenario loader accepts (1 m below the surface, 1 m above
the seabed), and the clip changes nothing but the depth of a hazard drawn deeper."""

from pathlib import Path

import numpy as np
import pytest

from auvdock.campaign import Campaign, hazard_draw
from auvdock.campaign.draws import trial_list
from auvdock.errors import ScenarioError
from auvdock.scenarios import read_tables

ROOT = Path(__file__).resolve().parents[2]
SHORT = ROOT / "tests" / "data" / "short.toml"


def test_a_ds_standing_near_the_seabed_gets_valid_hazard_draws(tmp_path):
    """The offline scenario over a seabed 0.5 m below the DS: every trial is a scenario the
    loader accepts (was: trial 0 refused, 'hazards[1].z: its centre is below the seabed
    (z = 10.66 m, seabed.depth = 10.5 m)'), with hazards resting near the seabed."""
    path = tmp_path / "ds_on_seabed.toml"
    src = (ROOT / "models" / "scenarios" / "offline.toml").read_text()
    assert "\ndepth = 30.0\n" in src
    path.write_text(src.replace("\ndepth = 30.0\n", "\ndepth = 10.5\n"))
    trials = trial_list(Campaign.create(str(path), "hazards", trials=200, seed=0, out=tmp_path / "never"))
    depths = [h["z"] for t in trials for h in t.tables["hazards"]]
    assert len(trials) == 200 and all(1.0 <= z <= 9.5 for z in depths)
    assert sum(z == 9.5 for z in depths) > 0  # drawn deeper, kept 1 m above the seabed


def test_a_shallow_seabed_moves_only_the_depth_of_the_deep_hazards():
    """short.toml over a 7 m seabed (1.5 m below its DS) against the same draws over its
    30 m seabed: the same hazards (count, shapes, places across, sizes), each at the same
    depth unless that lay deeper than 6 m, then at 6 m."""
    _, _, deep = read_tables(str(SHORT))
    shallow = {**deep, "seabed": {"depth": 7.0}}
    clipped = 0
    for k in range(200):
        a = hazard_draw.draw_hazards(np.random.default_rng([0, 5, k]), deep, None)["hazards"]
        b = hazard_draw.draw_hazards(np.random.default_rng([0, 5, k]), shallow, None)["hazards"]
        assert len(a) == len(b)
        for ha, hb in zip(a, b, strict=True):
            assert {**ha, "z": None} == {**hb, "z": None}
            assert hb["z"] == (ha["z"] if ha["z"] <= 6.0 else 6.0)
            clipped += ha["z"] > 6.0
    assert clipped > 0


def test_a_column_too_shallow_for_the_clearance_puts_hazards_mid_water():
    clip = hazard_draw._in_water
    assert clip(0.2, 1.5) == 0.75 and clip(5.0, 1.5) == 0.75
    assert clip(0.2, 30.0) == 1.0 and clip(31.0, 30.0) == 29.0 and clip(7.25, 30.0) == 7.25


def test_a_short_route_is_refused_naming_its_length(tmp_path):
    """The draw is made for a route of about 100 m: on short.toml's 12 m some hazards land
    on the funnel or the start, and the refusal says the route is short (was: the loader's
    'overlaps the docking station' alone, as if the file were wrong). From 30 m the 200
    draws of seed 0 are all valid and nothing is added (ROUTE_M, the module's measurement)."""
    with pytest.raises(ScenarioError) as err:
        trial_list(Campaign.create(str(SHORT), "hazards", trials=20, seed=0, out=tmp_path / "never"))
    assert "trial 0's draw is not a valid scenario (hazards[1]: overlaps the docking station" in str(err.value)
    assert str(err.value).endswith("this one is 12.2 m, under the 30 m from which no measured draw was refused")
    path = tmp_path / "thirty.toml"
    path.write_text(SHORT.read_text().replace("x = 12.0", "x = 30.0").replace("T = 30.0", "T = 120.0"))
    assert len(trial_list(Campaign.create(str(path), "hazards", trials=200, seed=0, out=tmp_path / "never"))) == 200
    assert hazard_draw._refused(read_tables(str(path))[2]) == ""
