"""The state estimate the controller sees: the true state plus configurable noise and a
constant bias per channel (a navigation-grade DVL/INS/depth-sensor class by default),
drawn from a seeded generator. `EstimatorNoise.none()` gives the truth.

Decision: the noise is first-order Gauss-Markov (exponentially correlated, correlation
time 1 s by default, 0 for white) with the stated one-sigma: a navigation filter's output
errors are correlated, and white noise at the 50 Hz control rate would be an unrealistic
high-frequency excitation that the sliding-mode gains turn into thruster chatter.

Without bottom lock (sim/navigation.py) the horizontal position also dead-reckons: a
random walk in the distance travelled, added to the estimate and kept after lock returns.
`position_variance` is what the vehicle knows of its own horizontal error (per axis)."""

from __future__ import annotations

import math
from operator import add

import numpy as np

from ..control.smc import Estimate
from .current import current_at
from .hydrodynamics import quat_to_matrix_jit
from .jit import ARRAY_WORDS, compiled, matrix, vector, words_of
from .navigation import DeadReckoning, NavigationDrift
from .noise import EstimatorNoise


class Estimator:
    """Reads the true state from a World and corrupts it."""

    def __init__(
        self,
        world,
        noise: EstimatorNoise = EstimatorNoise(),
        seed: int = 0,
        dt: float = 0.02,
        drift: NavigationDrift | None = None,
        seabed_depth: float = math.inf,
    ):
        """`drift`: the dead reckoning without bottom lock (sim/navigation.py), over a seabed at `seabed_depth`."""
        self.world = world
        self.noise = noise
        self.dt = dt
        self.k = 0  # estimates made (one per control tick)
        self.dead_reckoning = DeadReckoning(drift, seabed_depth, np.random.default_rng([seed, 2])) if drift is not None and drift.active else None
        self.rng = np.random.default_rng(seed)
        n = noise
        self.bias_p = self.rng.normal(0.0, 1.0, 3) * np.array([n.position_bias, n.position_bias, 0.0])
        self.bias_psi = float(self.rng.normal(0.0, 1.0)) * n.heading_bias
        self.rg = tuple(world.params.rg)
        self.body = world.model.body("auv").id
        d = world.data  # views into the MjData, read every tick
        self._data, self._qpos, self._qvel, self._xipos = d, d.qpos, d.qvel, d.xipos[self.body]
        # the true water at the CB, for the true velocity through it (re-sampled every tick
        # when the current varies)
        self._field = None if world.field.uniform else world.field.arrays()
        self._water = world.field.sample(0.0, d.qpos[:3])
        self._frame = np.array([*self.rg, *self._water[:3]])
        w = self._water
        self.true_current = (float(w[0]), float(w[1]), float(w[2]))  # the water at the CB as of the last state read (world, m/s)
        self.exact = noise == EstimatorNoise.none()
        # one-sigma per channel: position (3), euler (3), nu (6), ground velocity (3)
        self.sigma = np.array([n.position, n.position, n.depth, n.attitude, n.attitude, n.heading] + [n.velocity] * 3 + [n.rate] * 3 + [n.velocity] * 3)
        self.offset = np.concatenate([self.bias_p, [0.0, 0.0, self.bias_psi], np.zeros(9)])
        self._block = np.zeros((0, 15))  # noise drawn a block of steps at a time
        self._next = 0  # the block's next row
        self.rows = np.zeros((2, 15))  # the last (truth, estimate), as sim/tick.py's compiled tick reads them
        self._bind()
        self._a = math.exp(-dt / n.correlation_time) if n.correlation_time > 0 else 0.0
        self._b = math.sqrt(1.0 - self._a**2)  # the white draw's weight (Python's a**2: libm's pow, as before)
        self._state = self.rng.normal(0.0, 1.0, 15)  # stationary start
        self._aided = n.position**2 + n.position_bias**2  # m^2, the aided INS's share of `position_variance`

    @property
    def position_variance(self) -> float:
        """m^2 per horizontal axis: the noise and bias of the aided INS plus the dead reckoning's so far."""
        return self._aided + (self.dead_reckoning.variance if self.dead_reckoning is not None else 0.0)

    def _truth(self) -> tuple[float, ...]:
        if self._field is not None:
            row = true_state_in_field(self._qpos, self._qvel, self._xipos, self._frame, *self._field, self._data.time, self._water)
            self.true_current = row[15], row[16], row[17]
            return row
        return true_state_row(self._qpos, self._qvel, self._xipos, self._frame)

    def true_state(self) -> Estimate:
        return _estimate(self._truth())

    def estimate(self) -> tuple[Estimate, Estimate]:
        """(truth, estimate) for this instant (also into `rows`)."""
        self.k += 1
        if not self.exact:
            if self._next == len(self._block):
                self._draw()
            self._next += 1
        if self._field is None and self.dead_reckoning is None:
            truth, est = sense(self._words, self._next - 1 if not self.exact else -1)
            if self.exact:
                seen = Estimate(*truth)
                return seen, seen
            return Estimate(*truth), Estimate(*est)
        truth, est = self._composed()
        if self.exact and self.dead_reckoning is None:
            seen = _estimate(truth)
            return seen, seen
        return _estimate(truth), _estimate(est)

    def _composed(self) -> tuple[tuple, tuple]:
        """`sense`'s rows where the current varies or the position dead-reckons, in its order:
        the truth, the dead reckoning's error, the noise."""
        row = truth = self._truth()
        if self.dead_reckoning is not None:
            ex, ey = self.dead_reckoning.step((self.k - 1) * self.dt, row)
            row = (row[0] + ex, row[1] + ey, *row[2:])
        est = row if self.exact else tuple(map(add, row, self._block[self._next - 1].tolist()))
        self.rows[0], self.rows[1] = truth[:15], est[:15]
        return truth, est

    def _draw(self) -> None:
        """The next block of 1000 steps' noise (Gauss-Markov, scaled, the biases added)."""
        w = self.rng.normal(0.0, 1.0, (1000, 15))
        if self._a:
            self._state = gauss_markov(w, self._a, self._b, self._state)
        self._block = w * self.sigma + self.offset
        self._next = 0
        self._bind()

    def _bind(self) -> None:
        """`sense`'s words (sim/jit.py): qpos, qvel, the CB's xipos, the frame, the noise block
        and the rows; made anew with each noise block (the arrays stay alive in self)."""
        self._words = words_of((self._qpos, 1), (self._qvel, 1), (self._xipos, 1), (self._frame, 1), (self._block, 2), (self.rows, 2))


@compiled
def gauss_markov(w: np.ndarray, a: float, b: float, state: np.ndarray) -> np.ndarray:
    """Unit white draws w (K, n) made first-order Gauss-Markov in place, e_k = a e_(k-1) +
    b w_k, b = sqrt(1 - a^2) (unit variance, correlated), from the state e_(-1); returns
    e_(K-1). The loop is compiled: each element is the same two products and one sum, in
    the same order, as numpy's row operations gave (IEEE arithmetic, no fused
    multiply-add), so the numbers are the same bit for bit at a thousandth of the CPU
    (the interpreted row loop cost 3 us a control tick). scipy.signal.lfilter gives them
    too, at 0.4 s of import in every process that flies a run."""
    e = state.copy()
    for k in range(w.shape[0]):
        for j in range(w.shape[1]):
            e[j] = b * w[k, j] + a * e[j]
            w[k, j] = e[j]
    return e


def _estimate(row: tuple[float, ...]) -> Estimate:
    return Estimate(row[:3], row[3:6], row[6:12], row[12:15])


@compiled
def true_state_in_field(qpos, qvel, xipos, frame, spec, series, profile, grid, t, water) -> tuple:
    """`true_state_row` in a current that varies, followed by the water's velocity at the CB
    (18 floats): the field sampled at the CB at time t into `water` (sim/current.py's 15)
    and `frame`'s current first, in the same compiled call."""
    current_at(spec, series, profile, grid, qpos[0], qpos[1], qpos[2], t, water)
    frame[3], frame[4], frame[5] = water[0], water[1], water[2]
    return (*true_state_row(qpos, qvel, xipos, frame), water[0], water[1], water[2])


@compiled
def true_state_row(qpos, qvel, xipos, frame) -> tuple:
    """The true state as 15 floats: CG position, Euler angles, nu, ground velocity, from the
    MjData's qpos, qvel and the vehicle's xipos; `frame`: the CG offset r_g (3) and the current at the CB (3)."""
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = quat_to_matrix_jit(qpos[3], qpos[4], qpos[5], qpos[6])
    vx, vy, vz, p, q, r = qvel[0], qvel[1], qvel[2], qvel[3], qvel[4], qvel[5]
    gx, gy, gz, cx, cy, cz = frame
    # ground velocity of the CG: v + R (omega x r_g); body velocity through the water at the CB
    ox, oy, oz = q * gz - r * gy, r * gx - p * gz, p * gy - q * gx
    wx, wy, wz = vx - cx, vy - cy, vz - cz
    # ZYX Euler angles from R (the same numbers as world.quat_to_euler)
    phi, theta, psi = math.atan2(r21, r22), math.asin(max(-1.0, min(1.0, -r20))), math.atan2(r10, r00)
    u, v, w = r00 * wx + r10 * wy + r20 * wz, r01 * wx + r11 * wy + r21 * wz, r02 * wx + r12 * wy + r22 * wz
    gvx, gvy, gvz = vx + r00 * ox + r01 * oy + r02 * oz, vy + r10 * ox + r11 * oy + r12 * oz, vz + r20 * ox + r21 * oy + r22 * oz
    return xipos[0], xipos[1], xipos[2], phi, theta, psi, u, v, w, p, q, r, gvx, gvy, gvz


@compiled
def sense(words, row) -> tuple:
    """(truth, estimate), each as Estimate's four tuples (`true_state_row`; the estimate the
    truth plus noise[row], or the truth itself when row < 0), both also into `rows`; the
    arrays read from `words` (Estimator._bind: one argument for six, numba's dispatch
    costs about 110 ns an array)."""
    w = ARRAY_WORDS
    t = true_state_row(vector(words, 0), vector(words, w), vector(words, 2 * w), vector(words, 3 * w))
    noise, rows = matrix(words, 4 * w), matrix(words, 5 * w)
    if row < 0:
        e = t
    else:
        n = noise[row]
        head = (t[0] + n[0], t[1] + n[1], t[2] + n[2], t[3] + n[3], t[4] + n[4], t[5] + n[5], t[6] + n[6], t[7] + n[7])
        tail = (t[8] + n[8], t[9] + n[9], t[10] + n[10], t[11] + n[11], t[12] + n[12], t[13] + n[13], t[14] + n[14])
        e = head + tail
    for i in range(15):
        rows[0, i], rows[1, i] = t[i], e[i]
    return _parts(t), _parts(e)


@compiled
def _parts(r) -> tuple:
    """A 15-float row as Estimate's fields: position, Euler angles, nu, ground velocity."""
    return (r[0], r[1], r[2]), (r[3], r[4], r[5]), (r[6], r[7], r[8], r[9], r[10], r[11]), (r[12], r[13], r[14])
