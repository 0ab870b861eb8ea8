"""The terminal homing law: onto the DS axis and along it into the tube at a bounded speed.

After T the plan is over; the vehicle is steered onto the straight line through the DS
light (its latest estimate, sim/homing.py) along the DS heading, and driven along it at
`speed` over ground. The law hands the sliding-mode controller (control/smc.py) the same
kind of setpoint a plan does:
- the traveling WP `lookahead` ahead of the CG's foot on the axis (yaw line of sight and
  the vertical line of sight to it: the depth of the axis);
- the heading of the DS axis (the vehicle must enter aligned, never crabbing: a cross
  current is taken by the sway loop), with no yaw rate;
- the cross-track error from the axis along the body y axis, held by the lateral pair;
- the surge speed through the water that gives `speed` over ground along the axis: the
  speed less the current's component along the axis, the current estimated as the ground
  velocity less the water-relative velocity (both from the estimate; yaw only, roll and
  pitch being held within a few degrees). No timing term: there is no arrival time now.
"""

from __future__ import annotations

import math

from .signals import Estimate, Setpoint


def homing_setpoint(est: Estimate, light: tuple[float, float, float], heading: float, speed: float, lookahead: float) -> Setpoint:
    """The controller's setpoint towards the DS axis through `light` (world, NED) along `heading` (rad)."""
    ca, sa = math.cos(heading), math.sin(heading)
    x, y, _ = est.position
    lx, ly, lz = light
    s = (x - lx) * ca + (y - ly) * sa  # the CG along the axis, from the light
    hx, hy = lx + s * ca, ly + s * sa  # its foot on the axis
    psi = est.euler[2]
    u, v = est.nu[0], est.nu[1]
    vgx, vgy, _ = est.v_ground
    current_along = (vgx - (u * math.cos(psi) - v * math.sin(psi))) * ca + (vgy - (u * math.sin(psi) + v * math.cos(psi))) * sa
    return Setpoint(
        wp=(hx + lookahead * ca, hy + lookahead * sa, lz),
        chord=heading,
        u_ref=speed - current_along,
        du_ref=0.0,
        s_error=0.0,
        cross=(y - hy) * math.cos(psi) - (x - hx) * math.sin(psi),
        psi_ref=heading,
        r_ref=0.0,
        dr_ref=0.0,
    )
