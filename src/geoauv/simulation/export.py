"""Trajectory tables for CSV/JSON export (columns documented in docs/conventions.md)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["trajectory_table", "TRAJECTORY_COLUMNS"]

#: the columns of a trajectory table: t (s); x, y, z (m, NED); roll_deg, pitch_deg,
#: yaw_deg (ZYX Euler angles, degrees); qw, qx, qy, qz (unit quaternion, body → earth);
#: nu1..nu3 (body linear velocity, m/s); omega1_deg_s..omega3_deg_s (body angular
#: velocity, degrees per second); f1..f3 (N), m1..m3 (N·m) the applied body wrench.
#: (Files of geoauv 0.1 before this change named the angular velocity omega1..omega3,
#: in rad/s.)
TRAJECTORY_COLUMNS = [
    "t", "x", "y", "z", "roll_deg", "pitch_deg", "yaw_deg",
    "qw", "qx", "qy", "qz",
    "nu1", "nu2", "nu3", "omega1_deg_s", "omega2_deg_s", "omega3_deg_s",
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
        body twist (m/s, deg/s) and applied wrench, then the thruster forces if any.
    """
    from ..geometry.rotations import quaternion_from_rotation

    twists = np.array(result.twists, dtype=float)
    twists[:, 3:] = np.degrees(twists[:, 3:])
    cols = [result.t[:, None], result.positions, result.euler_deg,
            quaternion_from_rotation(result.rotations), twists, result.wrenches]
    header = list(TRAJECTORY_COLUMNS)
    if result.thrusts is not None:
        cols.append(result.thrusts)
        header += [f"thrust{k + 1}" for k in range(result.thrusts.shape[1])]
    return header, np.hstack(cols)
