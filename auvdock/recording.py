"""One Rerun recording (.rrd) per SITL run, for replay.

Static scene logged once (hull, DS funnel, no-fly zones, seabed, current arrows, the
reference path); every control step on the `sim_time` timeline, sent in bulk with
`send_columns`: vehicle pose, traveling WP, plan position, states, commanded and
delivered thrusts, fin angles, tracking errors, the true current at the vehicle and the
one the guidance saw (arrows at the vehicle, time series); the result as a text document; a
default blueprint (3D view beside plots). The recording is drawn in memory and written
to a temporary name, renamed when complete, so a path either holds a whole recording or
nothing (and a full disk raises, naming the file, where Rerun's file sink could hang).

`MAGIC` is how a recording file begins (Rerun's RRF container, version 2 in rerun-sdk
0.41): `auvdock replay` checks it before handing a file to the viewer.
"""

from __future__ import annotations

import json
import math
import uuid
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from .files import write_text_atomic

MAGIC = b"RRF"  # then the container version byte, b"2" today
BYTES_PER_SECOND = 33_000  # of simulated time (measured: 3.95 MB for the 120 s offline run, 37.6 MB for 1200 s)

ENTITIES = (
    "world/seabed",
    "world/dock",
    "world/current",
    "world/reference_path",
    "world/vehicle",
    "world/vehicle/hull",
    "world/waypoint",
    "world/plan_position",
    "world/actual_path",
    "plots/velocity/u",
    "plots/velocity/w",
    "plots/heading/psi_deg",
    "plots/heading/r_deg_s",
    "plots/attitude/roll_deg",
    "plots/attitude/pitch_deg",
    "plots/error/tracking_m",
    "world/vehicle_current/true",
    "world/vehicle_current/seen",
    "plots/current/true_north",
    "plots/current/seen_north",
    "result",
)


def blueprint() -> rrb.Blueprint:
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(origin="world", name="scene"),
            rrb.Vertical(
                rrb.TimeSeriesView(origin="plots/velocity", name="velocities (m/s)"),
                rrb.TimeSeriesView(origin="plots/heading", name="heading (deg), yaw rate (deg/s)"),
                rrb.TimeSeriesView(origin="plots/thrust", name="thrust (N)"),
                rrb.TimeSeriesView(origin="plots/error", name="tracking error (m)"),
                rrb.TimeSeriesView(origin="plots/current", name="current at the vehicle: true and as the guidance saw it (m/s)"),
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )


def write_recording(path: str | Path, scenario, result, log) -> Path:
    """Write the run's recording to `path` (whole or not at all, mode 0644 under the usual
    umask: auvdock/files.py); returns the path."""
    return save_rrd(path, recording_bytes(scenario, result, log))


def recording_bytes(scenario, result, log) -> bytes:
    """The run's recording, as the bytes of an .rrd file."""

    def draw(rec) -> None:
        rec.send_blueprint(blueprint())
        log_static_scene(rec, scenario, log)
        if len(log.plans) > 1:  # the online scenario: every plan flown
            for i, (t, plan_path) in enumerate(log.plans):
                log_plan(rec, i, t, plan_path)
        log_time_series(rec, log)
        if scenario.hazards:
            log_hazards(rec, scenario.hazards)
        if log.lookout is not None:
            log_sonar(rec, log.lookout, result)
        log_contacts(rec, log)
        log_outcome(rec, result, log)

    return rrd_bytes("auvdock", draw)


def rrd_bytes(application: str, draw) -> bytes:
    """A recording drawn by `draw(rec)` in memory, as the bytes of an .rrd file. Rerun's
    own file sink is not used: when its writes fail (a full disk, `ulimit -f`) it can block
    forever inside `save`; Python's writes (save_rrd) raise, naming the file."""
    rec = rr.RecordingStream(application, recording_id=uuid.uuid4())
    memory = rec.memory_recording()
    try:
        draw(rec)
        rec.flush()
        return memory.drain_as_bytes()
    finally:
        rec.disconnect()


def save_rrd(path: str | Path, data: bytes) -> Path:
    """An .rrd file's bytes written whole or not at all (auvdock/files.py); returns the path."""
    write_text_atomic(path, data)
    return Path(path)


def log_static_scene(rec, scenario, log) -> None:
    """The scene that does not change: seabed, funnel, no-fly zones, current, hull, reference path."""
    problem = scenario.problem
    rec.log("world", rr.ViewCoordinates.FRD, static=True)  # NED world: x north, y east, z down
    pts = np.vstack([log.path, np.asarray(problem.x0[:3])[None]])
    lo, hi = pts.min(axis=0) - 10.0, pts.max(axis=0) + 10.0
    depth = scenario.seabed_depth if math.isfinite(scenario.seabed_depth) else hi[2] + 5.0
    rec.log(
        "world/seabed",
        rr.Boxes3D(
            centers=[[(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, depth + 0.05]],
            half_sizes=[[(hi[0] - lo[0]) / 2, (hi[1] - lo[1]) / 2, 0.05]],
            colors=[[140, 125, 100]],
        ),
        static=True,
    )
    rec.log("world/dock", rr.LineStrips3D(scenario.dock.funnel_strips(), colors=[[160, 160, 170]], radii=0.01), static=True)
    if problem.obstacles:
        rec.log(
            "world/no_fly_zones",
            rr.Ellipsoids3D(
                centers=[o.center for o in problem.obstacles],
                half_sizes=[[o.radius] * 3 for o in problem.obstacles],
                colors=[[230, 50, 50]],
            ),
            static=True,
        )
    cx, cy = problem.current
    grid = [[x, y, problem.x0[2]] for x in np.linspace(lo[0], hi[0], 5) for y in np.linspace(lo[1], hi[1], 5)]
    rec.log("world/current", rr.Arrows3D(origins=grid, vectors=[[cx * 8, cy * 8, 0.0]] * len(grid), colors=[[80, 160, 255]]), static=True)
    rec.log("world/reference_path", rr.LineStrips3D([log.path], colors=[[60, 200, 90]], radii=0.03), static=True)
    hull = log.vehicle.geometry
    rec.log(
        "world/vehicle/hull",
        rr.Ellipsoids3D(half_sizes=[[hull.hull_half_length, hull.hull_radius, hull.hull_radius]], colors=[[245, 190, 25]], fill_mode="solid"),
        static=True,
    )


def log_plan(rec, i: int, t: float, path) -> None:
    """Plan number i, flown from time t."""
    rec.log(f"world/plans/{i}_t{t:.0f}s", rr.LineStrips3D([path], colors=[[120, 220, 140]], radii=0.015), static=True)


def log_hazards(rec, hazards) -> None:
    """The uncharted hazards as they are (what the sonar finds): spheres, boxes and sheets,
    capsules as lines of their radius."""
    solid = [h for h in hazards if h.shape != "capsule"]
    if solid:
        rec.log(
            "world/hazards/solids",
            rr.Boxes3D(
                centers=[h.center for h in solid],
                half_sizes=[h.half for h in solid],
                quaternions=[[0.0, 0.0, math.sin(h.yaw / 2), math.cos(h.yaw / 2)] for h in solid],  # x, y, z, w
                colors=[[115, 75, 140]],
                fill_mode="solid",
                labels=[f"hazard {i}: {h.shape}" for i, h in enumerate(hazards) if h.shape != "capsule"],
            ),
            static=True,
        )
    for i, h in enumerate(hazards):
        if h.shape == "capsule":
            a = (h.half[0] - h.radius) * h.axes()[0]
            ends = [np.asarray(h.center) - a, np.asarray(h.center) + a]
            rec.log(f"world/hazards/capsule_{i}", rr.LineStrips3D([ends], radii=h.radius, colors=[[115, 75, 140]]), static=True)


def log_sonar(rec, lookout, result) -> None:
    """The sonar on the sim_time timeline: its fan and returns at every ping, the zones made
    from them as they grow, and each re-plan a hazard asked for."""
    outline = lookout.model.outline()
    for p in lookout.pings:
        rec.set_time("sim_time", duration=p.t)
        rec.log("world/sonar/fan", rr.LineStrips3D([p.origin + outline @ p.rotation.T], colors=[[90, 200, 230]], radii=0.02))
        rec.log("world/sonar/returns", rr.Points3D(p.points, colors=[[255, 230, 60]], radii=0.06))
    zones: dict[int, tuple[list[float], float]] = {}
    for i, (t, k, center, radius) in enumerate(lookout.zone_log):
        zones[k] = (center, radius)
        if i + 1 == len(lookout.zone_log) or lookout.zone_log[i + 1][0] != t:  # the last change of this ping
            rec.set_time("sim_time", duration=t)
            rec.log(
                "world/sonar/zones",
                rr.Ellipsoids3D(centers=[c for c, _ in zones.values()], half_sizes=[[r] * 3 for _, r in zones.values()], colors=[[255, 120, 40, 90]]),
            )
    for plan in result.plans:
        if "hazard" in str(plan.get("cause", "")).split("+"):
            rec.set_time("sim_time", duration=plan["t"])
            rec.log("events/replans", rr.TextLog(f"hazard re-plan: {plan['status']}", level="INFO"))
    rec.reset_time()


def log_outcome(rec, result, log) -> None:
    """What the run ended with: the USBL fixes of the DS, the actuator faults where the
    vehicle was when each was declared, the path flown, the result."""
    if log.fixes:
        rec.log(
            "world/dock_fixes",
            rr.Points3D([p for _, p in log.fixes], radii=0.25, colors=[[255, 80, 200]], labels=[f"fix t={t:.0f} s" for t, _ in log.fixes]),
            static=True,
        )
    if result.faults and len(log.t):
        rows = [min(int(np.searchsorted(log.t, f["declared_t_s"])), len(log.t) - 1) for f in result.faults]
        labels = [f"{f['actuator']} {f['kind']} t={f['declared_t_s']:.1f} s" for f in result.faults]
        rec.log("world/faults", rr.Points3D(log.position[rows], radii=0.4, colors=[[230, 30, 30]], labels=labels), static=True)
    if len(log.position):
        rec.log("world/actual_path", rr.LineStrips3D([log.position], colors=[[250, 140, 20]], radii=0.03), static=True)
    rec.log("result", rr.TextDocument(json.dumps(result.to_json(), indent=1), media_type="text/plain"), static=True)


CONTACT_ARROW_M_PER_N = 5e-4  # a 1 kN contact force is drawn 0.5 m long


def log_contacts(rec, log) -> None:
    """Each physics step touching the dock (sim/contact.py): its contact points and the
    force on the vehicle at each, as arrows (CONTACT_ARROW_M_PER_N), at its time."""
    for t, points, forces in log.contacts:
        rec.set_time("sim_time", duration=t)
        rec.log("world/dock_contacts/points", rr.Points3D(points, radii=0.02, colors=[[255, 40, 40]]))
        rec.log("world/dock_contacts/forces", rr.Arrows3D(origins=points, vectors=forces * CONTACT_ARROW_M_PER_N, colors=[[255, 40, 40]]))
    rec.reset_time()


def log_time_series(rec, log) -> None:
    """Every logged control tick on the sim_time timeline, sent in bulk."""
    if not len(log.t):
        return
    times = [rr.TimeColumn("sim_time", duration=log.t)]
    rec.send_columns("world/vehicle", indexes=times, columns=rr.Transform3D.columns(translation=log.position, quaternion=log.quat[:, [1, 2, 3, 0]]))
    rec.send_columns("world/waypoint", indexes=times, columns=rr.Points3D.columns(positions=log.wp, radii=np.full(len(log.t), 0.08)))
    rec.send_columns("world/plan_position", indexes=times, columns=rr.Points3D.columns(positions=log.reference, radii=np.full(len(log.t), 0.06)))

    def scalars(name, values):
        rec.send_columns(name, indexes=times, columns=rr.Scalars.columns(scalars=np.asarray(values, dtype=float)))

    scalars("plots/velocity/u", log.nu[:, 0])
    scalars("plots/velocity/v", log.nu[:, 1])
    scalars("plots/velocity/w", log.nu[:, 2])
    scalars("plots/heading/psi_deg", np.degrees(np.unwrap(log.euler[:, 2])))
    scalars("plots/heading/r_deg_s", np.degrees(log.nu[:, 5]))
    scalars("plots/attitude/roll_deg", np.degrees(log.euler[:, 0]))
    scalars("plots/attitude/pitch_deg", np.degrees(log.euler[:, 1]))
    for i, name in enumerate(log.vehicle.thruster_names):
        scalars(f"plots/thrust/{name}_cmd", log.command[:, i])
        scalars(f"plots/thrust/{name}", log.thrust[:, i])
    for i, name in enumerate(log.vehicle.fins.names):
        scalars(f"plots/fins/{name}_deg", np.degrees(log.fins[:, i]))
    scalars("plots/error/tracking_m", np.linalg.norm(log.position - log.reference, axis=1))
    scalars("plots/error/waypoint_m", np.linalg.norm(log.wp - log.position, axis=1))
    log_current(rec, times, log, scalars)


CURRENT_ARROW_SCALE = 8.0  # metres of arrow per m/s in the 3D scene


def log_current(rec, times, log, scalars) -> None:
    """The true current at the vehicle and the one the guidance saw (its estimate, or the
    truth when told): arrows at the vehicle in the 3D scene and time series."""
    zero = np.zeros((len(log.t), 1))
    for name, cols, color in (("true", slice(0, 2), [80, 160, 255]), ("seen", slice(2, 4), [255, 120, 60])):
        v = np.hstack([log.water[:, cols], zero]) * CURRENT_ARROW_SCALE
        arrows = rr.Arrows3D.columns(origins=log.position, vectors=v, colors=np.tile(color, (len(log.t), 1)))
        rec.send_columns(f"world/vehicle_current/{name}", indexes=times, columns=arrows)
        scalars(f"plots/current/{name}_north", log.water[:, cols.start])
        scalars(f"plots/current/{name}_east", log.water[:, cols.start + 1])
    scalars("plots/current/error", np.hypot(*(log.water[:, 2:4] - log.water[:, 0:2]).T))
