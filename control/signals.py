"""What the controller is given each control step: the state estimate and the setpoint
(control/smc.py's law; sim/estimator.py and the plans make them). Plain dataclasses, no
numerics imported, so a scenario's loader (sim/terminal.py) can name them without numba.

The setpoint as an array (the compiled tick's, sim/tick.py): Setpoint's fields in order,
`extra_velocity` as two (SP_*).
"""

from __future__ import annotations

from dataclasses import dataclass

SP_WP, SP_CHORD, SP_U_REF, SP_DU_REF, SP_S_ERROR, SP_CROSS, SP_PSI_REF, SP_R_REF, SP_DR_REF, SP_EN, SP_EE = 0, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12
SETPOINT_SIZE = 13


@dataclass(slots=True)
class Estimate:
    """What the controller sees: CG position (3, NED), Euler angles (3), body velocity
    relative to the water (6: u v w p q r) and ground velocity (3, NED), as Python floats
    (scalar math on them is several times faster than on numpy's)."""

    position: tuple[float, ...]
    euler: tuple[float, ...]
    nu: tuple[float, ...]
    v_ground: tuple[float, ...]


@dataclass(slots=True)
class Setpoint:
    """The reference for one control step (from the plan and the traveling WP)."""

    wp: tuple[float, float, float]  # traveling WP
    chord: float  # course of the path from the vehicle's place on it to the WP (rad)
    u_ref: float  # reference surge speed at time t
    du_ref: float
    s_error: float  # s_ref(t) - s_vehicle along the path (m)
    cross: float  # cross-track error along the body y axis (m)
    psi_ref: float  # the plan's heading, rate and rate derivative at the vehicle's place
    r_ref: float
    dr_ref: float
    extra_velocity: tuple[float, float] = (0.0, 0.0)  # m/s (north, east): ground velocity the plan's speeds do not give
