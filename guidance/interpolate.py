"""The Interpolator of Fig. 3 (Sec. 5.2): piecewise cubic Hermite (PCHIP) interpolation of a
trajectory's states and controls, from its N uneven nodes to M evenly spaced ones."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import PchipInterpolator

from .trajectory import Trajectory


@dataclass(frozen=True)
class Resampled:
    """States (M, 7) and controls (M, 3) at M evenly spaced times t (M,)."""

    t: np.ndarray
    states: np.ndarray
    controls: np.ndarray


def pchip(traj: Trajectory) -> PchipInterpolator:
    """One shape-preserving interpolant of [states | controls] (10 columns) over time."""
    return PchipInterpolator(traj.t, np.hstack([traj.states, traj.controls]), axis=0, extrapolate=False)


def resample(traj: Trajectory, M: int) -> Resampled:
    """The trajectory at M >= 2 evenly spaced times from its first to its last node."""
    if M < 2:
        raise ValueError(f"M must be >= 2, got {M}")
    t = np.linspace(traj.t[0], traj.t[-1], M)
    values = pchip(traj)(t)
    return Resampled(t=t, states=values[:, :7], controls=values[:, 7:])
