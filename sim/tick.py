"""The control tick compiled: from the estimate to the MuJoCo controls and the log row in one
call from Python (sim/simulation.py's `step`), bit for bit the numbers of the objects' own
methods, because it calls the same kernels they do (control/jit.py):

    the plan's setpoint (ActivePlan: control/traveling_wp.py's `advance_wp`, sim/active_plan.py's
    `setpoint_at`) -> the sliding-mode law and the allocation (control/smc.py's `control_law`)
    -> the slew limits and saturation (sim/actuators.py's `limit_commands`) -> the log row
    (sim/results.py's `write_row`, the delivered thrusts by `delivered_thrusts`) -> whether the
    vehicle is within reach of the dock (sim/contact.py's `within_reach`).

Each object keeps its state in small float64 arrays (the plan's nodes and state, the
waypoint's path table and state, the controller's numbers and the allocators' tables, the
commander's table, the estimator's rows), which the kernels read and write in place; this
module holds no state and no arithmetic of its own. numba's dispatch costs about 70 ns an
argument, so the tick takes the arrays themselves, never tuples of them.

The rare paths stay in Python and the kernel says when (its return): the path
ahead missing the waypoint's sphere (the bounded search; nothing changed yet, the whole tick
is then flown by the objects' methods), and a saturated allocation's redistribution (the
setpoint and the law done: the thrusts redistributed in Python, then `actuate`). A hold
(HoldPlan) and the terminal homing are flown by the objects' methods too.
"""

from __future__ import annotations

import numpy as np

from ..control.jit import compiled
from ..control.smc import SETPOINT_SIZE, control_law
from ..control.traveling_wp import advance_wp
from .active_plan import NODE_POSITION, PLAN_K0, PLAN_LAST, setpoint_at
from .actuators import LAST, delivered_thrusts, limit_commands
from .contact import within_reach
from .results import write_row

MISSED = -1  # the path ahead misses the waypoint's sphere: nothing done, the tick is the objects'
SATURATED = -2  # the allocation saturated: the setpoint and law done, the redistribution is Python's


@compiled
def command(rows, nodes, path, twp, plan, water, numbers, thrust_table, fin_table, out, sp, k) -> int:
    """The setpoint of the plan at step k for the estimate rows[1] and the control law
    (`control_law`'s `out`); 0, or MISSED before anything is changed, or SATURATED."""
    est = rows[1]
    if not advance_wp(path, twp, est[0], est[1], est[2], sp):
        return MISSED
    setpoint_at(nodes, path, twp, plan, est, water[2:], k, sp)
    return 0 if control_law(numbers, thrust_table, fin_table, est, sp, out) else SATURATED


@compiled
def actuate(rows, nodes, plan, water, out, sp, commander, saturated, thrusts, ctrl, act, qpos, log, i, t, k, xpos, bounds) -> int:
    """The commands `out` (thrusts, then fin angles) limited and written to the controls,
    log row i at time t (the delivered thrusts through `thrusts`), and 1 when the vehicle is
    within reach of the dock (else 0)."""
    limit_commands(out[: commander.shape[0]], commander, saturated, ctrl)
    j = k - int(plan[PLAN_K0])
    last = int(plan[PLAN_LAST])
    j = last if last < j else j  # min(k - k0, last)
    delivered_thrusts(commander, act, thrusts)
    reference = nodes[j, NODE_POSITION : NODE_POSITION + 3]
    write_row(log, i, t, rows[0], qpos[3:7], sp, reference, commander[:, LAST], thrusts, act[len(thrusts) :], water)
    return 1 if within_reach(xpos, bounds) else 0


@compiled
def tick(
    rows, nodes, path, twp, plan, water, numbers, thrust_table, fin_table, out, sp, commander, saturated, thrusts, ctrl, act, qpos, log, i, t, k, xpos, bounds
) -> int:
    """`command` then `actuate`: a whole control tick on the plan in force; its return as
    theirs (MISSED, SATURATED, else the dock's reach)."""
    flag = command(rows, nodes, path, twp, plan, water, numbers, thrust_table, fin_table, out, sp, k)
    if flag != 0:
        return flag
    return actuate(rows, nodes, plan, water, out, sp, commander, saturated, thrusts, ctrl, act, qpos, log, i, t, k, xpos, bounds)


def setpoint_buffer() -> np.ndarray:
    """The setpoint's array (control/smc.py's SP_*), filled by `command`."""
    return np.empty(SETPOINT_SIZE)
