"""The folders ship as auvdock.guidance/control/sim/models and never shadow other packages."""

import importlib.metadata
import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

import auvdock.control
import auvdock.guidance
import auvdock.sim

ROOT = Path(__file__).resolve().parents[1]


def _editable() -> bool:
    """Whether auvdock is installed in development mode (pip install -e), from its metadata."""
    for dist in importlib.metadata.distributions(name="auvdock"):  # a checkout's auvdock.egg-info has no direct_url.json
        direct = dist.read_text("direct_url.json")
        if direct:
            return bool(json.loads(direct).get("dir_info", {}).get("editable"))
    return False


def test_the_install_maps_the_top_level_folders():
    """An editable install imports the repository's own guidance/, control/, sim/; a regular
    one the installed auvdock/guidance/, ... beside auvdock/cli.py, none from the checkout."""
    package = Path(auvdock.__file__).resolve().parent
    for mod, folder in ((auvdock.guidance, "guidance"), (auvdock.control, "control"), (auvdock.sim, "sim")):
        here = Path(mod.__file__).resolve().parent
        if _editable():
            assert here == ROOT / folder, (mod.__name__, here)
        else:
            assert here == package / folder and not here.is_relative_to(ROOT), (mod.__name__, here)


def test_no_top_level_control_guidance_or_sim_is_ours():
    code = (
        "import importlib.util, auvdock.cli\n"
        "for name in ('control', 'guidance', 'sim', 'models'):\n"
        "    spec = importlib.util.find_spec(name)\n"
        f"    assert spec is None or not str(spec.origin or spec.submodule_search_locations).startswith({str(ROOT)!r}), name\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd="/")


@pytest.mark.slow
def test_a_built_wheel_imports_and_carries_the_data(tmp_path):
    # built from a copy of the sources: setuptools leaves build/ and *.egg-info beside them
    src = tmp_path / "src"
    skip = shutil.ignore_patterns(".git", ".venv*", "build", "dist", "*.egg-info", "__pycache__", ".*_cache", "runs", "report", "montecarlo")
    shutil.copytree(ROOT, src, ignore=skip)
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), str(src)],
        check=True,
        capture_output=True,
    )
    wheel = next(tmp_path.glob("auvdock-*.whl"))
    names = zipfile.ZipFile(wheel).namelist()
    assert "auvdock/guidance/idvd.py" in names and "auvdock/models/scenarios/offline.toml" in names
    subpackages = [f"auvdock/{init.parent.name}/__init__.py" for init in sorted((ROOT / "auvdock").glob("*/__init__.py"))]
    assert len(subpackages) >= 3 and not [p for p in subpackages if p not in names]  # campaign/, benchmark/, reproduce/, ...
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    code = (
        "import sys; sys.path = [p for p in sys.path if 'auvdock' not in p and '__editable__' not in p]\n"
        f"sys.path.insert(0, {str(site)!r})\n"
        "import auvdock.guidance.idvd, auvdock.scenarios as s\n"
        f"assert auvdock.guidance.idvd.__file__.startswith({str(site)!r})\n"
        "assert s.load_scenario('offline').problem.T == 120.0\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=str(tmp_path))


@pytest.mark.slow
def test_dependency_arrows_point_one_way():
    """guidance imports nothing of ours and never MuJoCo; control imports numpy and numba at
    most (numba itself loads a few of scipy's modules, its C-callback support: those alone are
    allowed, read from a process that imports numba and nothing else)."""
    numba_own = "import sys, numba\nprint(' '.join(m for m in sys.modules if m.startswith('scipy')))"
    allowed = subprocess.run([sys.executable, "-c", numba_own], check=True, cwd="/", capture_output=True, text=True).stdout.split()
    checks = (
        ("auvdock.guidance.idvd, auvdock.guidance.lglps, auvdock.guidance.propagate", ("mujoco", "rerun", "auvdock.sim", "auvdock.control")),
        ("auvdock.control.smc, auvdock.control.traveling_wp", ("mujoco", "rerun", "scipy", "auvdock.sim", "auvdock.guidance")),
    )
    for modules, forbidden in checks:
        code = f"import sys\nimport {modules}\nbad = [m for m in sys.modules if m.startswith({forbidden!r}) and m not in {allowed!r}]\nassert not bad, bad\n"
        subprocess.run([sys.executable, "-c", code], check=True, cwd="/")


@pytest.mark.slow
def test_plan_and_compare_never_import_mujoco_or_rerun(tmp_path):
    code = (
        "import sys\n"
        "from auvdock.cli import main\n"
        f"assert main(['plan', 'offline', '--nodes', '25', '--out', {str(tmp_path / 'p.json')!r}]) == 0\n"
        "assert main(['compare', 'offline', '--nodes', '15', '--methods', 'idvd,baseline', '--repeat', '1']) == 0\n"
        "bad = [m for m in sys.modules if m.startswith(('mujoco', 'rerun'))]\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=str(tmp_path), capture_output=True)


@pytest.mark.slow
def test_the_physics_compiles_where_no_numba_cache_is_writable(tmp_path):
    """Read-only site-packages and no writable cache directory: numba compiles in the process."""
    code = (
        "import tempfile\n"
        "def refuse(*a, **k):\n"
        "    raise PermissionError('read-only')\n"
        "tempfile.TemporaryFile = refuse  # how numba probes a cache directory\n"
        "from auvdock.sim.world import World\n"
        "w = World()\n"
        "w.set_state((0, 0, 5), nu=(0.4, 0, 0, 0, 0, 0))\n"
        "with w.physics():\n"
        "    w.step(10)\n"
        "assert w.data.qpos[0] > 0.0\n"
    )
    env = {**os.environ, "NUMBA_CACHE_DIR": ""}
    subprocess.run([sys.executable, "-c", code], check=True, cwd=str(tmp_path), env=env, capture_output=True)


def test_the_parser_and_refused_flags_import_no_numerics():
    """`auvdock --help` and a flag refused by the parser import nothing but the standard
    library and the command line (benchmarks/bench_startup.py measures the CPU time)."""
    code = (
        "import sys, contextlib, io\n"
        "from auvdock.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):\n"
        "    assert main(['--help']) == 0\n"
        "    assert main(['run', 'offline', '--seed', '-1']) == 2\n"
        "    assert main(['reproduce', '--help']) == 0 and main(['montecarlo', 'offline', '--seed', 'x']) == 2\n"
        "heavy = sorted({m.split('.')[0] for m in sys.modules} & {'numpy', 'scipy', 'matplotlib', 'distributed', 'mujoco', 'rerun', 'casadi', 'numba'})\n"
        "ours = sorted(m for m in sys.modules if m.startswith('auvdock.'))\n"
        "assert not heavy, heavy\n"
        "commands = ('auvdock.sim', 'auvdock.campaign', 'auvdock.scenarios', 'auvdock.guidance.planners', 'auvdock.reproduce', 'auvdock.montecarlo',\n"
        "            'auvdock.plan_commands', 'auvdock.run_command', 'auvdock.replay_command')\n"
        "assert not [m for m in ours if m.startswith(commands)], ours\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd="/")


def test_a_refused_scenario_and_campaign_import_no_planner_numerics():
    """Loading a scenario (to refuse it, or a campaign's flags) needs numpy only: no scipy,
    numba, MuJoCo, Dask or matplotlib (the refusal stays a fraction of a second,
    benchmarks/bench_startup.py; a planner's class imported by the loader once cost 0.35 s)."""
    code = (
        "import sys, contextlib, io\n"
        "from auvdock.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):\n"
        "    assert main(['plan', 'no_such_scenario']) == 2 and main(['plan', 'missing.toml']) == 2\n"
        "    assert main(['montecarlo', 'offline', '--trials', '0']) == 2\n"
        "heavy = sorted({m.split('.')[0] for m in sys.modules} & {'scipy', 'matplotlib', 'distributed', 'mujoco', 'rerun', 'casadi', 'numba'})\n"
        "assert not heavy, heavy\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd="/", capture_output=True)
