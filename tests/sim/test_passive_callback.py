"""MuJoCo's passive callback compiled (sim/hydrodynamics.py): MuJoCo calls the numba cfunc,
which finds the MjData's arrays in the registry, with the same forces bit for bit as the
Python callback; an MjData not installed gets none; the registry is left empty."""

import ctypes
import math
import warnings

import mujoco
import numpy as np
import pytest

from auvdock.sim import hydrodynamics as H
from auvdock.sim.current import CurrentSpec
from auvdock.sim.world import World

# prop, lateral fore/aft, vertical fore/aft, fins top/bottom/port/starboard: every term acts
CTRL = [5.0, 2.0, -1.5, 1.0, 0.5, math.radians(4), math.radians(-3), math.radians(6), math.radians(2)]
SPEEDS = [60.0, 30.0, -25.0, 20.0, 15.0]  # rad/s, thrust_mode "speed"
GRID = ((0.0, -20.0, 0.0), (20.0, 20.0, 5.0), np.fromfunction(lambda i, j, k, c: 0.05 * (c == 0) * (i + 0.3 * j) + 0.02 * (c == 1) * k, (4, 4, 4, 3)))
FIELDS = {  # each of the field's arrays and the time in use
    "tidal": CurrentSpec("tidal", (0.1, 0.1), amplitude=0.3, period=30.0, axis=1.0).field(0, 0.0),
    "stratified-gusty": CurrentSpec("stratified", profile=((0.0, 0.4, 0.0), (30.0, 0.1, 0.2)), sigma=0.1, time_constant=5.0).field(3, 60.0),
    "grid": CurrentSpec("grid", grid=GRID).field(0, 0.0),
}


def flight(field, thrust_mode: str, steps: int = 1500) -> bytes:
    """The state, the passive force and the water after `steps` physics steps of a fresh world."""
    world = World(current=field, thrust_mode=thrust_mode)
    world.set_state((5.0, 0.0, 5.0), euler=(0.1, -0.05, 0.3), nu=(0.8, 0.1, -0.05, 0.02, 0.01, 0.03))
    world.data.ctrl[:] = CTRL if thrust_mode == "force" else SPEEDS + CTRL[5:]
    with world.physics():
        world.step(steps)
    d = world.data
    return d.qpos.tobytes() + d.qvel.tobytes() + d.qacc.tobytes() + d.qfrc_passive.tobytes() + world.hydro.water.tobytes() + d.act.tobytes()


def registry_is_empty() -> bool:
    return not H._SLOT_OF and not H._HANDLERS and len(H._FREE) == H.SLOTS and not H._REGISTRY.words.any() and mujoco.get_mjcb_passive() is None


@pytest.mark.parametrize("thrust_mode", ["force", "speed"])
@pytest.mark.parametrize("name", sorted(FIELDS))
def test_the_compiled_callback_flies_the_python_callbacks_flight_bit_for_bit(name, thrust_mode, monkeypatch):
    compiled = flight(FIELDS[name], thrust_mode)
    assert H.passive_callback() == "compiled"
    monkeypatch.setattr(H, "_COMPILED", [None])  # this process as where the cfunc cannot be built
    assert H.passive_callback() == "python"
    python = flight(FIELDS[name], thrust_mode)
    assert compiled == python
    assert registry_is_empty()


def test_mujoco_holds_a_c_function_only_inside_the_context():
    world = World(current=(0.2, 0.1))
    with world.physics():
        held = mujoco.get_mjcb_passive()
        assert isinstance(held, ctypes._CFuncPtr) and H.passive_callback() == "compiled"
        slot = H._SLOT_OF[world.data._address]
        assert H._REGISTRY.words[slot, 0] == world.data._address
    assert registry_is_empty()


def test_the_time_is_found_where_mujoco_keeps_it():
    """The probe's word is d.time as MuJoCo advances it, and the probe leaves d.time as it was."""
    world = World()
    d = world.data
    d.time = 12.5
    offset = H._time_offset(d)
    assert offset is not None and d.time == 12.5
    with world.physics():
        for k in range(1, 4):
            world.step(7)
            assert ctypes.c_double.from_address(d._address + offset).value == d.time
            assert d.time == pytest.approx(12.5 + 7 * k * world.model.opt.timestep)


def test_an_mjdata_not_installed_gets_no_force():
    """A second MjData of the same model steps inside the context as with no callback at
    all, and leaves the installed one's arrays alone."""
    world = World(current=(0.3, -0.2))
    other, alone = mujoco.MjData(world.model), mujoco.MjData(world.model)
    for d in (other, alone):
        d.qpos[:3], d.qvel[0], d.ctrl[:] = (0.0, 0.0, 5.0), 0.6, CTRL
    with world.physics():
        world.step(10)
        force, water = world.data.qfrc_passive.tobytes(), world.hydro.water.tobytes()
        mujoco.mj_step(world.model, other, nstep=200)
        assert world.data.qfrc_passive.tobytes() == force and world.hydro.water.tobytes() == water
        assert world.data.qfrc_passive[:6].any()  # the installed one has its force
    mujoco.mj_step(world.model, alone, nstep=200)
    assert other.qpos.tobytes() == alone.qpos.tobytes() and other.qvel.tobytes() == alone.qvel.tobytes()


def test_installing_twice_is_refused_and_leaving_empties_the_registry():
    world = World()
    with world.physics():
        with pytest.raises(RuntimeError, match="already has hydrodynamics installed"):
            world.hydro.installed(world.data).__enter__()
        world.step(2)
    assert registry_is_empty()
    World()  # a model compiles again: no callback left


def test_the_registry_runs_out_loudly_and_frees_its_slots():
    world = World()
    contexts = [world.hydro.installed(mujoco.MjData(world.model)) for _ in range(H.SLOTS + 1)]
    for c in contexts[:-1]:
        c.__enter__()
    try:
        with pytest.raises(RuntimeError, match=f"at most {H.SLOTS} MjData"):
            contexts[-1].__enter__()
    finally:
        for c in contexts[:-1]:
            c.__exit__(None, None, None)
    assert registry_is_empty()


def adds_nothing(m, d):  # a callback flying another force than passive_force's, as a stale cache would
    pass


def refuse(signature):
    raise RuntimeError("no LLVM here")


@pytest.mark.parametrize(
    ("failure", "why"),
    [("probe", "mjData.time not found"), ("compile", "no LLVM here"), ("stale", "is not passive_force's")],
)
def test_where_the_compiled_callback_cannot_be_built_python_flies_and_says_so(failure, why, monkeypatch):
    want = flight(FIELDS["tidal"], "force", 300)
    monkeypatch.setattr(H, "_COMPILED", [])
    if failure == "probe":
        monkeypatch.setattr(H, "_time_offset", lambda d: None)
    elif failure == "compile":
        monkeypatch.setattr(H, "callback", refuse)
    else:
        monkeypatch.setattr(H, "_passive", adds_nothing)
    with pytest.warns(RuntimeWarning, match=f"through Python.*{why}"):
        got = flight(FIELDS["tidal"], "force", 300)
    assert H.passive_callback() == "python" and got == want
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # once a process: no second warning
        assert flight(FIELDS["tidal"], "force", 300) == want
    assert registry_is_empty()


def test_an_mjdata_whose_time_is_elsewhere_is_refused(monkeypatch):
    world = World()
    world.step()  # the process has decided (compiled)
    with world.physics():
        pass
    cfunc, pointer, offset = H._COMPILED[0]
    monkeypatch.setattr(H, "_COMPILED", [(cfunc, pointer, offset + 8)])
    with pytest.raises(RuntimeError, match="time is not at byte"):
        World().physics().__enter__()
    assert registry_is_empty()


def test_the_check_flies_a_state_of_its_own(monkeypatch):
    """A process whose first MjData has diverged (NaN) still gets the compiled callback: the
    check does not read the MjData's state."""
    monkeypatch.setattr(H, "_COMPILED", [])
    world = World(current=FIELDS["grid"])
    world.data.qvel[:] = math.nan
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with world.physics():
            pass
    assert H.passive_callback() == "compiled"


def test_the_callbacks_cache_goes_stale_with_any_kernel_module():
    """Its numba cache's stamp holds the kernels' digest, as every kernel's does."""
    from auvdock.control.jit import KERNELS

    with World().physics():
        pass
    cache_file = H._COMPILED[0][0]._cache._cache_file
    assert cache_file._source_stamp[1] == KERNELS
