"""The folders ship as auvdock.guidance/control/sim/models and never shadow other packages."""

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import auvdock.control
import auvdock.guidance
import auvdock.sim

ROOT = Path(__file__).resolve().parents[1]


def test_editable_install_maps_the_top_level_folders():
    # in a development (editable) install the modules are the repository's own files
    for mod, folder in ((auvdock.guidance, "guidance"), (auvdock.control, "control"), (auvdock.sim, "sim")):
        assert Path(mod.__file__).resolve().parent == ROOT / folder or "site-packages" in mod.__file__


def test_no_top_level_control_guidance_or_sim_is_ours():
    code = (
        "import importlib.util, auvdock.cli\n"
        "for name in ('control', 'guidance', 'sim', 'models'):\n"
        "    spec = importlib.util.find_spec(name)\n"
        f"    assert spec is None or not str(spec.origin or spec.submodule_search_locations).startswith({str(ROOT)!r}), name\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd="/")


def test_a_built_wheel_imports_and_carries_the_data(tmp_path):
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), str(ROOT)],
        check=True,
        capture_output=True,
    )
    wheel = next(tmp_path.glob("auvdock-*.whl"))
    names = zipfile.ZipFile(wheel).namelist()
    assert "auvdock/guidance/idvd.py" in names and "auvdock/models/scenarios/offline.toml" in names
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


def test_dependency_arrows_point_one_way():
    """guidance imports nothing of ours and never MuJoCo; control imports numpy and guidance's types at most."""
    checks = (
        ("auvdock.guidance.idvd, auvdock.guidance.lglps, auvdock.guidance.propagate", ("mujoco", "rerun", "auvdock.sim", "auvdock.control")),
        ("auvdock.control.smc, auvdock.control.traveling_wp", ("mujoco", "rerun", "scipy", "auvdock.sim", "auvdock.guidance")),
    )
    for modules, forbidden in checks:
        code = f"import sys\nimport {modules}\nbad = [m for m in sys.modules if m.startswith({forbidden!r})]\nassert not bad, bad\n"
        subprocess.run([sys.executable, "-c", code], check=True, cwd="/")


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
