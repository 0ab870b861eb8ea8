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
module holds no state and no arithmetic of its own. numba's dispatch costs about 110 ns an
array argument (2.7 us for the tick's 20 arrays), so the tick is handed one int64 array of
their addresses and sizes (`bind`, in sim/jit.py's `array_words` layout; the kernels see
them as views, `vector` and `matrix`) with the row, the time and the step: four arguments.
The caller keeps every array alive while the words may be read and binds anew when one is
replaced (a new plan in force, a fault's new controller numbers).

The rare paths stay in Python and the kernel says when (its return): the path
ahead missing the waypoint's sphere (the bounded search; nothing changed yet, the whole tick
is then flown by the objects' methods), and a saturated allocation's redistribution (the
setpoint and the law done: the thrusts redistributed in Python, then `actuate`). A hold
(HoldPlan) and the terminal homing are flown by the objects' methods too.
"""

from __future__ import annotations

import numpy as np

from ..control.jit import compiled
from ..control.signals import SETPOINT_SIZE
from ..control.smc import control_law
from ..control.traveling_wp import advance_wp
from .active_plan import NODE_POSITION, PLAN_K0, PLAN_LAST, setpoint_at
from .actuators import LAST, delivered_thrusts, limit_commands
from .contact import within_reach
from .jit import ARRAY_WORDS, matrix, vector, words_of
from .results import write_row

MISSED = -1  # the path ahead misses the waypoint's sphere: nothing done, the tick is the objects'
SATURATED = -2  # the allocation saturated: the setpoint and law done, the redistribution is Python's

# the arrays of `bind`, in order (1: a vector, 2: a matrix)
SLOTS = {
    "rows": 2, "nodes": 2, "path": 2, "twp": 1, "plan": 1, "water": 1, "numbers": 1, "thrust_table": 1, "fin_table": 1, "out": 1,
    "sp": 1, "commander": 2, "thrusts": 1, "ctrl": 1, "act": 1, "qpos": 1, "log": 2, "xpos": 1, "bounds": 1,
}  # fmt: skip
ROWS, NODES, PATH, TWP, PLAN, WATER, NUMBERS, THRUST_TABLE, FIN_TABLE, OUT, SP, COMMANDER, THRUSTS, CTRL, ACT, QPOS, LOG, XPOS, BOUNDS = (
    ARRAY_WORDS * i for i in range(len(SLOTS))
)


def bind(**arrays: np.ndarray) -> np.ndarray:
    """The words of the arrays SLOTS names (each a C-contiguous float64 array), for `tick`."""
    if set(arrays) != set(SLOTS):
        raise ValueError(f"bind takes exactly {sorted(SLOTS)}")
    return words_of(*((arrays[name], ndim) for name, ndim in SLOTS.items()))


def setpoint_buffer() -> np.ndarray:
    """The setpoint's array (control/signals.py's SP_*), filled by `command`."""
    return np.empty(SETPOINT_SIZE)


@compiled
def command(words, k) -> int:
    """The setpoint of the plan at step k for the estimate rows[1] and the control law
    (`control_law`'s `out`); 0, or MISSED before anything is changed, or SATURATED."""
    est, path, twp, sp = matrix(words, ROWS)[1], matrix(words, PATH), vector(words, TWP), vector(words, SP)
    if not advance_wp(path, twp, est[0], est[1], est[2], sp):
        return MISSED
    setpoint_at(matrix(words, NODES), path, twp, vector(words, PLAN), est, vector(words, WATER)[2:], k, sp)
    law = control_law(vector(words, NUMBERS), vector(words, THRUST_TABLE), vector(words, FIN_TABLE), est, sp, vector(words, OUT))
    return 0 if law else SATURATED


@compiled
def actuate(words, i, t, k) -> int:
    """The commands in `out` (thrusts, then fin angles) limited and written to the controls,
    log row i at time t (the delivered thrusts through `thrusts`), and 1 when the vehicle is
    within reach of the dock (else 0)."""
    commander, thrusts, act, plan = matrix(words, COMMANDER), vector(words, THRUSTS), vector(words, ACT), vector(words, PLAN)
    limit_commands(vector(words, OUT)[: commander.shape[0]], commander, vector(words, CTRL))
    j = k - int(plan[PLAN_K0])
    last = int(plan[PLAN_LAST])
    j = last if last < j else j  # min(k - k0, last)
    delivered_thrusts(commander, act, thrusts)
    reference = matrix(words, NODES)[j, NODE_POSITION : NODE_POSITION + 3]
    quat, wp, fins = vector(words, QPOS)[3:7], vector(words, SP), act[len(thrusts) :]
    write_row(matrix(words, LOG), i, t, matrix(words, ROWS)[0], quat, wp, reference, commander[:, LAST], thrusts, fins, vector(words, WATER))
    return 1 if within_reach(vector(words, XPOS), vector(words, BOUNDS)) else 0


@compiled
def tick(words, i, t, k) -> int:
    """`command` then `actuate`: a whole control tick on the plan in force (log row i, time
    t, step k); its return as theirs (MISSED, SATURATED, else the dock's reach)."""
    flag = command(words, k)
    if flag != 0:
        return flag
    return actuate(words, i, t, k)
