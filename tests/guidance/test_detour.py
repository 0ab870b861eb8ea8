"""Detours through via points (guidance/detour.py): the via points against geometry done
by hand, and IDVD's legs joined into one plan round a row of zones that the direct plan
cannot pass: continuous at the via points, at the DS at T, clear of every zone."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest

from auvdock.guidance.detour import SLACK, DetourPlanner, blocking, detours
from auvdock.guidance.idvd import IDVD
from auvdock.guidance.problem import Obstacle
from auvdock.guidance.relaxation import RelaxedPlanner
from auvdock.guidance.zones import CLEAR_TOLERANCE, clearances
from auvdock.scenarios import load_scenario

MARGIN = 1.1


def _problem(zones):
    """The offline problem (start (50, 50, 5), DS (150, 75, 10) at T = 120 s) with zones."""
    p = load_scenario("offline").problem
    return dataclasses.replace(p, obstacles=tuple(zones), vehicle_radius=MARGIN)


def _along(f: float, aside: float = 0.0, down: float = 0.0):
    """A point f of the way from the start to the DS, `aside` m to starboard of the route."""
    p0, pf = np.array([50.0, 50.0, 5.0]), np.array([150.0, 75.0, 10.0])
    e = (pf - p0) / np.linalg.norm(pf - p0)
    across = np.cross(e, (0.0, 0.0, 1.0))
    across /= np.linalg.norm(across)
    return tuple(p0 + f * (pf - p0) + aside * across + down * np.cross(across, e))


ROW = [Obstacle(_along(0.3, y), 3.0) for y in (-7.0, -2.0, 3.0)]  # a net's zones across the route, overlapping


def test_nothing_in_the_way_needs_no_detour():
    assert detours(_problem([Obstacle(_along(0.3, 12.0), 3.0)])) == []


def test_a_row_across_the_route_is_one_group_and_the_via_points_clear_it():
    problem = _problem([*ROW, Obstacle(_along(0.7, 20.0), 2.0)])  # and one far aside, not in the way
    assert blocking(problem.x0[:3], problem.xf[:3], problem.obstacles, MARGIN) == [0, 1, 2]  # 2 m apart: one group
    ways = {d.side: d for d in detours(problem)}
    assert set(ways) == {"left", "right", "below", "above"}
    # by hand: the row reaches 3 + 3 = 6 m to starboard, 7 + 3 = 10 m to port, 3 m up and down
    for side, reach in (("right", 6.0), ("left", 10.0), ("below", 3.0), ("above", 3.0)):
        for via in ways[side].vias:
            assert math.dist(via.position, _closest_on_route(via.position)) == pytest.approx(reach + MARGIN + SLACK, abs=1e-9)
            assert min(math.dist(via.position, z.center) - z.radius for z in problem.obstacles) >= MARGIN + 0.5 * SLACK
    order = detours(problem)
    assert [d.length for d in order] == sorted(d.length for d in order) and order[-1].side == "left"  # the most open side first, port (10 m) last
    for d in ways.values():
        assert sum(d.shares) == pytest.approx(1.0) and len(d.shares) == len(d.vias) + 1


def _closest_on_route(p):
    p0, pf = np.array([50.0, 50.0, 5.0]), np.array([150.0, 75.0, 10.0])
    e = (pf - p0) / np.linalg.norm(pf - p0)
    return p0 + ((np.asarray(p) - p0) @ e) * e


def test_a_side_shut_by_another_zone_is_widened_or_dropped():
    """A zone sitting where the starboard via points would be joins the group: the
    starboard way goes round both (farther out) or not at all."""
    problem = _problem([*ROW, Obstacle(_along(0.3, 9.0), 2.5)])
    right = [d for d in detours(problem) if d.side == "right"]
    for d in right:
        for via in d.vias:
            assert min(math.dist(via.position, z.center) - z.radius for z in problem.obstacles) >= MARGIN + 0.5 * SLACK


@pytest.mark.slow
def test_idvd_legs_round_a_row_joined_into_one_clear_plan():
    """IDVD alone finds no clear plan through a row of zones 30 m wide; a detour's legs,
    each an IDVD solve, make one plan that starts and ends as posed, passes its via points
    in steady motion, is continuous there and clears every zone."""
    row = [Obstacle(_along(0.35, y), 4.0) for y in (-12.0, -6.0, 0.0, 6.0, 12.0)]
    row += [Obstacle(_along(0.35, y, down=d), 4.0) for y in (-9.0, -3.0, 3.0, 9.0) for d in (-5.0, 5.0)]
    problem = _problem(row)
    idvd = IDVD(50)
    direct = RelaxedPlanner(idvd).solve(problem, max_evaluations=1000)
    assert not direct.extras["outcome"].admissible
    flown = None
    for way in detours(problem):
        traj = RelaxedPlanner(DetourPlanner(idvd, way)).solve(problem, max_evaluations=1000)
        if traj.extras["outcome"].feasible:
            flown = (way, traj)
            break
    assert flown is not None, "no side gave a feasible detour"
    way, traj = flown
    res = traj.bc_residuals(problem)
    assert res["state0"] < 1e-6 and res["statef"] < 1e-3 and res["arrival_time"] < 1e-6
    assert float(np.min(clearances(traj, problem))) >= -CLEAR_TOLERANCE
    for via in way.vias:
        node = np.argmin(np.linalg.norm(traj.states[:, :3] - via.position, axis=1))
        assert np.allclose(traj.states[node, :3], via.position, atol=1e-3)
        assert traj.states[node, 4] == pytest.approx(via.speed, abs=1e-3) and abs(traj.states[node, 6]) < 1e-3
    assert np.all(np.diff(traj.t) > 0.0)
    legs = traj.extras["legs"]
    for a, b in itertools.pairwise(legs):  # each join: the same steady controls on both sides (Eqs. 11-12)
        assert np.allclose(a.controls[-1], b.controls[0], atol=1e-6) and np.allclose(a.states[-1], b.states[0], atol=1e-3)


def test_a_slice_at_a_time_resumes_the_legs():
    """The detour solved 25 evaluations at a time (the plan manager's slices) ends with the
    same legs as solved whole: each slice resumes the leg it stopped in."""
    problem = _problem(ROW)
    way = detours(problem)[0]
    idvd = IDVD(50)
    whole = RelaxedPlanner(DetourPlanner(idvd, way)).solve(problem, max_evaluations=2000)
    run = RelaxedPlanner(DetourPlanner(idvd, way)).start(problem)
    for _ in range(80):
        if run.finished:
            break
        run.advance(25)
    sliced = run.best()
    assert sliced.extras["outcome"].feasible == whole.extras["outcome"].feasible
    assert np.allclose(sliced.states[-1], whole.states[-1], atol=1e-3)
    assert run.evaluations <= 80 * 25 + 3  # a slice may overrun by a leg's first guess
