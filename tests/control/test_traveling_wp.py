"""The traveling waypoint: on the 1 m sphere, forward only, never across a loop, past the DS."""

import math

import numpy as np

from auvdock.control.traveling_wp import TravelingWaypoint, extend_path


def straight(n=200, step=0.1):
    return np.column_stack([np.arange(n) * step, np.zeros(n), np.zeros(n)])


def test_waypoint_lies_on_the_sphere_ahead():
    wp = TravelingWaypoint(straight())
    for x in (0.0, 2.0, 5.5, 10.0):
        p = np.array(wp.update([x, 0.3, 0.0]))
        assert abs(np.linalg.norm(p - [x, 0.3, 0.0]) - 1.0) < 1e-9
        assert p[0] > x


def test_never_moves_back():
    wp = TravelingWaypoint(straight())
    ahead = wp.update([8.0, 0.0, 0.0])
    back = wp.update([3.0, 0.0, 0.0])  # the vehicle jumps back: the WP holds
    assert back[0] >= ahead[0] - 1e-12
    assert wp.s >= 9.0 - 1e-9


def test_does_not_skip_a_loop():
    """A path that loops back close to itself: the WP follows the loop, not the shortcut."""
    t = np.linspace(0, 2 * math.pi, 400)
    loop = np.column_stack([3 * np.sin(t), 3 * (1 - np.cos(t)), np.zeros_like(t)])
    path = np.vstack([straight(60)[:-1] - [6, 0, 0], loop, straight(60)[1:]])
    wp = TravelingWaypoint(path)
    s_prev = 0.0
    for p in path[::5]:
        wp.update(p)
        assert wp.s >= s_prev
        assert wp.s - s_prev < 3.0  # never a jump across the loop (its length is 18.8 m)
        s_prev = wp.s


def test_off_path_vehicle_gets_a_point_ahead_of_its_nearest():
    wp = TravelingWaypoint(straight())
    p = np.array(wp.update([4.0, 5.0, 0.0]))  # 5 m off the path: the sphere misses it
    assert p[1] == 0.0 and 4.9 <= p[0] <= 5.1


def test_a_vehicle_just_over_R_off_the_path_does_not_send_the_wp_ahead():
    """1.05 m below the path, advancing 2 cm a tick (1 m/s at 50 Hz): the sphere misses the
    path at every tick, and the WP must stay R ahead of the vehicle's place, not run away."""
    wp = TravelingWaypoint(straight(400))
    for x in np.arange(0.0, 20.0, 0.02):
        position = [x, 0.0, 1.05]
        p = wp.update(position)
        wp.nearest(position)
        assert p[0] - x <= 1.0 + 0.02 + 1e-9


def test_extension_leads_along_the_dock_heading():
    pts = extend_path(straight(11), math.radians(30), 5.0)
    end = pts[-1] - pts[10]
    assert abs(np.linalg.norm(end) - 5.0) < 1e-9
    assert abs(math.atan2(end[1], end[0]) - math.radians(30)) < 1e-12
    wp = TravelingWaypoint(pts)
    p = wp.update(pts[10])  # at the dock: the WP is 1 m along the centreline
    assert abs(math.atan2(p[1] - pts[10][1], p[0] - pts[10][0]) - math.radians(30)) < 1e-9


def test_nearest_arclength_tracks_the_projection():
    wp = TravelingWaypoint(straight())
    for x in np.linspace(0, 15, 300):
        wp.update([x, 0.2, 0.0])
        s, point = wp.nearest([x, 0.2, 0.0])
        assert abs(s - x) < 1e-9 and np.allclose(point, [x, 0.0, 0.0], atol=1e-9)
