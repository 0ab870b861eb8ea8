"""The current models of sim/current.py against closed forms written here: a linear field
reproduced exactly by the trilinear grid, the profile's and the laws' formulas, the
tide's value and rate, the Gauss-Markov process's variance and correlation, and the
scenario files that ask for each."""

import math
from pathlib import Path

import numpy as np
import pytest

from auvdock.scenarios import load_scenario
from auvdock.sim.current import GM_STEP_S, CurrentSpec, gauss_markov_series, grid_covers

DATA = Path(__file__).resolve().parents[1] / "data"
A = np.array([[0.001, 0.002, 0.003], [0.0, 0.0, -0.001], [0.0001, 0.0, 0.0]])  # dc/dp, 1/s
B = np.array([0.1, 0.2, 0.0])


def linear_grid():
    axes = (np.linspace(0.0, 200.0, 5), np.linspace(0.0, 100.0, 3), np.linspace(0.0, 30.0, 4))
    samples = np.empty((5, 3, 4, 3))
    for i, x in enumerate(axes[0]):
        for j, y in enumerate(axes[1]):
            for k, z in enumerate(axes[2]):
                samples[i, j, k] = A @ (x, y, z) + B
    return (0.0, 0.0, 0.0), (50.0, 50.0, 10.0), samples


@pytest.mark.parametrize("p", [(73.0, 41.0, 12.5), (1.0, 99.0, 29.0), (150.0, 50.0, 10.0)])
def test_trilinear_grid_reproduces_a_linear_field_and_its_gradient(p):
    out = CurrentSpec("grid", known=False, grid=linear_grid()).field(0, 10.0).sample(3.0, p)
    assert np.allclose(out[:3], A @ p + B, atol=1e-12)
    assert np.allclose(out[3:6], 0.0)
    assert np.allclose(out[6:].reshape(3, 3), A, atol=1e-12)


def test_grid_is_held_at_its_faces_beyond_it():
    out = CurrentSpec("grid", known=False, grid=linear_grid()).field(0, 10.0).sample(0.0, (250.0, 50.0, 10.0))
    assert np.allclose(out[:3], A @ (200.0, 50.0, 10.0) + B)
    J = out[6:].reshape(3, 3)
    assert np.allclose(J[:, 0], 0.0) and np.allclose(J[:, 1:], A[:, 1:])
    assert grid_covers(linear_grid(), (0, 0, 0), (200, 100, 30)) and not grid_covers(linear_grid(), (0, 0, 0), (201, 100, 30))


def test_profile_table_is_linear_in_depth_with_its_shear():
    f = CurrentSpec("stratified", known=False, profile=((0.0, 0.4, 0.0), (30.0, 0.1, 0.2))).field(0, 10.0)
    out = f.sample(0.0, (0.0, 0.0, 12.0))
    assert np.allclose(out[:2], (0.4 - 0.3 * 12 / 30, 0.2 * 12 / 30))
    J = out[6:].reshape(3, 3)
    assert np.allclose(J[:2, 2], (-0.3 / 30, 0.2 / 30)) and np.count_nonzero(J) == 2
    assert np.allclose(f.velocity(0.0, (0.0, 0.0, 40.0))[:2], (0.1, 0.2))  # held below the last row


@pytest.mark.parametrize("law", ["power", "log"])
def test_laws_follow_their_formula(law):
    D, z0, n = 30.0, 0.01, 1.0 / 7.0
    f = CurrentSpec("stratified", (0.4, 0.0), known=False, law=law, seabed=D).field(0, 10.0)
    for z in (0.0, 5.0, 17.0, 29.0):
        h = D - z
        expect = 0.4 * ((h / D) ** n if law == "power" else math.log(h / z0) / math.log(D / z0))
        # the law is tabulated every 0.25 m: linear between rows, so within its curvature
        assert f.velocity(0.0, (0.0, 0.0, z))[0] == pytest.approx(expect, abs=2e-3)


def test_tide_value_and_rate():
    P, Aamp, phase, axis = 600.0, 0.15, 0.3, math.radians(90.0)
    f = CurrentSpec("tidal", (0.2, 0.0), known=False, amplitude=Aamp, period=P, phase=phase, axis=axis).field(0, 10.0)
    for t in (0.0, 77.0, 400.0):
        w = 2 * math.pi / P
        out = f.sample(t, (0.0, 0.0, 5.0))
        assert np.allclose(out[:2], (0.2, Aamp * math.sin(w * t + phase)))
        assert np.allclose(out[3:5], (0.0, Aamp * w * math.cos(w * t + phase)))
    speeds = {round(float(np.hypot(*f.velocity(t, (0, 0, 0))[:2])), 6) for t in (0.0, 60.0, 100.0)}
    assert len(speeds) == 3  # speed and direction both vary across the mean


def test_gauss_markov_variance_and_correlation():
    sigma, tau, h = 0.1, 60.0, GM_STEP_S
    x = gauss_markov_series(np.random.default_rng(1), 0.3, sigma, tau, 400_000, h)
    assert x.mean() == pytest.approx(0.3, abs=0.01)
    assert x.std() == pytest.approx(sigma, rel=0.03)
    d = x - x.mean()
    for lag in (1, 30, 60):  # E[x_k x_{k+lag}] / sigma^2 = exp(-lag h / tau)
        assert np.mean(d[:-lag] * d[lag:]) / d.var() == pytest.approx(math.exp(-lag * h / tau), abs=0.02)
    clipped = gauss_markov_series(np.random.default_rng(1), 0.3, sigma, tau, 10_000, h, 0.25, 0.4)
    assert clipped.min() >= 0.25 and clipped.max() <= 0.4


def test_gauss_markov_field_is_seeded_and_its_rate_is_the_slope():
    spec = CurrentSpec("gauss_markov", (0.25, 0.25), known=False, sigma=0.1)
    a, b, c = spec.field(5, 120.0), spec.field(5, 120.0), spec.field(6, 120.0)
    assert np.array_equal(a.series, b.series) and not np.array_equal(a.series, c.series)
    t = 10.4
    out = a.sample(t, (0.0, 0.0, 0.0))
    k = int(t / GM_STEP_S)
    slope = (a.series[k + 1] - a.series[k]) / GM_STEP_S
    assert np.allclose(out[:2], a.series[k] + (t - k * GM_STEP_S) * slope)
    assert np.allclose(out[3:5], slope)
    speed = np.hypot(a.series[:, 0], a.series[:, 1])
    assert speed.max() <= math.hypot(0.25, 0.25) + 3 * 0.1 + 1e-12  # the default bound


def test_scenario_files_ask_for_each_model(tmp_path):
    base = (Path(__file__).resolve().parents[2] / "models" / "scenarios" / "offline.toml").read_text()
    head, rest = base.split("[current]")
    tail = rest[rest.index("[limits]") :]
    grid = (DATA / "current_grids" / "covers_route.csv").resolve()
    tables = {
        "gauss_markov": 'model = "gauss_markov"\nx = 0.25\ny = 0.25\nsigma = 0.1\ntime_constant_s = 60.0\n',
        "stratified": 'model = "stratified"\nprofile = [[0.0, 0.4, 0.0], [30.0, 0.1, 0.0]]\nsigma = 0.02\n',
        "tidal": 'model = "tidal"\nx = 0.1\ny = 0.1\namplitude = 0.1\nperiod_s = 600.0\n',
        "grid": f'model = "grid"\nfile = "{grid}"\n',
    }
    for model, table in tables.items():
        path = tmp_path / f"{model}.toml"
        path.write_text(head + "[current]\n" + table + "\n" + tail)
        s = load_scenario(path)
        assert s.water.model == model and not s.water.known
        assert np.allclose(s.problem.current, s.water.nominal(s.problem.x0[:3]))
    assert load_scenario("offline").water.known


def test_montecarlo_currents_set_draws_the_mean_speed_and_direction(tmp_path):
    """`--set currents`: each trial's [current] x, y has the scenario's mean speed +- 0.1 m/s
    and direction +- 20 deg (the [montecarlo] defaults), and the trials differ."""
    from auvdock.campaign import Campaign
    from auvdock.campaign.draws import trial_list

    c = Campaign.create("gusty", set="currents", trials=20, out=tmp_path / "mc")
    speed0, beta0 = math.hypot(0.25, 0.25), math.atan2(0.25, 0.25)
    drawn = []
    for t in trial_list(c):
        x, y = t.tables["current"]["x"], t.tables["current"]["y"]
        assert abs(math.hypot(x, y) - speed0) <= 0.1 + 1e-12
        assert abs(math.atan2(y, x) - beta0) <= math.radians(20.0) + 1e-12
        assert t.tables["current"]["model"] == "gauss_markov" and t.seed == c.seed + t.index
        drawn.append((x, y))
    assert len(set(drawn)) == 20


def test_a_campaigns_trials_read_the_grid_beside_the_scenario_file(tmp_path, monkeypatch):
    """A grid file named relative to its scenario file is read from there by every trial (whose
    tables are loaded with no file), whatever the working folder; the grid's values reach the
    trial's current (a field of 0.1 m/s north everywhere, against covers_route.csv's)."""
    from auvdock.campaign import Campaign
    from auvdock.campaign.draws import trial_list

    base = (Path(__file__).resolve().parents[2] / "models" / "scenarios" / "offline.toml").read_text()
    head, rest = base.split("[current]")
    folder = tmp_path / "site"
    folder.mkdir()
    rows = ["x,y,z,vn,ve,vd"] + [f"{x},{y},{z},0.1,0.0,0.0" for x in (0.0, 300.0) for y in (0.0, 300.0) for z in (0.0, 40.0)]
    (folder / "uniform.csv").write_text("\n".join(rows) + "\n")
    (folder / "site.toml").write_text(head + '[current]\nmodel = "grid"\nfile = "uniform.csv"\n\n' + rest[rest.index("[limits]") :])
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)  # no uniform.csv here
    c = Campaign.create(str(folder / "site.toml"), set="start", trials=2, out=tmp_path / "mc")
    for t in trial_list(c):
        assert Path(t.tables["current"]["file"]) == (folder / "uniform.csv").resolve()
        s = load_scenario(t.tables, t.scenario_name)
        assert np.allclose(s.water.nominal(s.problem.x0[:3]), (0.1, 0.0))


def test_a_grid_file_over_the_size_cap_is_refused_before_it_is_read(monkeypatch):
    """A grid file is read whole: one larger than MAX_GRID_BYTES (or a device, or a folder:
    the bad-scenario corpus) is refused by its size, not read into memory."""
    from auvdock.sim import current

    grid = Path(__file__).resolve().parents[1] / "data" / "current_grids" / "covers_route.csv"
    current.read_grid(grid)  # within the cap
    monkeypatch.setattr(current, "MAX_GRID_BYTES", grid.stat().st_size - 1)
    with pytest.raises(ValueError, match="larger than"):
        current.read_grid(grid)
