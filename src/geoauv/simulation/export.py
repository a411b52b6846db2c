"""Trajectory tables for CSV/JSON export (columns documented in docs/conventions.md)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["trajectory_table", "TRAJECTORY_COLUMNS"]

TRAJECTORY_COLUMNS = [
    "t", "x", "y", "z", "roll_deg", "pitch_deg", "yaw_deg",
    "qw", "qx", "qy", "qz",
    "nu1", "nu2", "nu3", "omega1", "omega2", "omega3",
    "f1", "f2", "f3", "m1", "m2", "m3",
]


def trajectory_table(result: Any) -> tuple[list[str], NDArray[np.float64]]:
    """The table of a simulated run, as written to trajectory files.

    Parameters
    ----------
    result : SimulationResult
        The run.

    Returns
    -------
    header : list of str
        :data:`TRAJECTORY_COLUMNS`, then ``thrust1`` … when the run has thruster forces.
    rows : (n, columns) ndarray
        Time, pose (Euler angles in degrees for reading, the quaternion for exactness),
        body twist and applied wrench, then the thruster forces if any.
    """
    from ..geometry.rotations import quaternion_from_rotation

    cols = [result.t[:, None], result.positions, result.euler_deg,
            quaternion_from_rotation(result.rotations), result.twists, result.wrenches]
    header = list(TRAJECTORY_COLUMNS)
    if result.thrusts is not None:
        cols.append(result.thrusts)
        header += [f"thrust{k + 1}" for k in range(result.thrusts.shape[1])]
    return header, np.hstack(cols)
