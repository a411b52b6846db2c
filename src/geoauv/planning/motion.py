"""Kinematic motions and chains of them (seed §4.4).

A kinematic motion is the integral curve of a left-invariant decoupling field V from
a pose g0: g(s) = g0 · exp(s V̂) (docs/conventions.md: right multiplication, V a body
twist).  A :class:`Segment` is such a motion reparametrised by a rest-to-rest time
scaling; a :class:`Trajectory` concatenates segments, each starting where (and when)
the previous one ends, at rest.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..geometry.se3 import compose
from ..geometry.se3 import exp as se3_exp
from .compiled import motion_samples
from .scaling import TimeScaling

__all__ = ["Segment", "Trajectory", "chain_pose", "motion_pose"]

Array = NDArray[np.float64]


def motion_pose(rotation: Array, position: Array, field: Array, s: Any) -> tuple[Array, Array]:
    """g0 · exp(s V): the kinematic motion of a field from (R0, b0), vectorised in s.

    Parameters
    ----------
    rotation : (3, 3) array
        R0.
    position : (3,) array
        b0, m.
    field : (6,) array
        The body twist V.
    s : float or (…,) array
        Displacements along V.

    Returns
    -------
    tuple of ndarray
        (R (…, 3, 3), b (…, 3)).
    """
    s = np.asarray(s, dtype=float)
    r0, b0 = np.asarray(rotation, dtype=float), np.asarray(position, dtype=float)
    v = np.asarray(field, dtype=float)
    if s.ndim <= 1 and r0.shape == (3, 3) and b0.shape == (3,) and v.shape == (6,):
        # one motion from one pose: the compiled loop (same closed forms)
        flat = np.ascontiguousarray(s.reshape(-1))
        out_r, out_b = np.empty((flat.size, 3, 3)), np.empty((flat.size, 3))
        motion_samples(np.ascontiguousarray(r0), np.ascontiguousarray(b0),
                       np.ascontiguousarray(v), flat, out_r, out_b)
        if s.ndim == 0:
            return out_r[0], out_b[0]
        return out_r, out_b
    dr, db = se3_exp(s[..., None] * v)
    return compose(r0, b0, dr, db)


def chain_pose(rotation: Array, position: Array, steps: Sequence[Array]) -> tuple[Array, Array]:
    """g0 · exp(ξ_1) ⋯ exp(ξ_k) for body displacements ξ_i.

    Parameters
    ----------
    rotation : (3, 3) array
        R0.
    position : (3,) array
        b0, m.
    steps : sequence of (6,) arrays
        The displacements ξ_i, in order.

    Returns
    -------
    tuple of ndarray
        (R (3, 3), b (3,)) at the end.
    """
    r, b = np.asarray(rotation, dtype=float), np.asarray(position, dtype=float)
    for xi in steps:
        dr, db = se3_exp(np.asarray(xi, dtype=float))
        r, b = compose(r, b, dr, db)
    return r, b


@dataclass(frozen=True)
class Segment:
    """One scaled kinematic motion.

    field : (6,) unit body twist V (a decoupling field; ‖V‖ = 1).
    displacement : S ≥ 0, the parameter travelled along V (m for a pure translation,
        rad for a pure rotation).
    scaling : the rest-to-rest time scaling s(t) on [0, duration] from 0 to S.
    start_time : s, when the segment starts in the trajectory.
    component : name of the decoupling component V belongs to.
    """

    field: Array
    displacement: float
    scaling: TimeScaling
    start_time: float = 0.0
    component: str = ""

    @property
    def duration(self) -> float:
        """T, s: the scaling's duration."""
        return self.scaling.duration

    @property
    def end_time(self) -> float:
        """s, when the segment ends in the trajectory."""
        return self.start_time + self.scaling.duration

    @property
    def displacement_twist(self) -> Array:
        """S · V (6,)."""
        return self.displacement * self.field

    def mean_speeds(self) -> Array:
        """Mean absolute body speed per axis over the segment, |V_i| S / T.

        Returns
        -------
        (6,) ndarray
            m/s and rad/s.
        """
        return np.abs(self.field) * self.displacement / self.duration

    def to_json(self) -> dict[str, Any]:
        """The segment as JSON-ready values.

        Returns
        -------
        dict
            field, displacement (the parameter s along the field: m for a unit
            translation, rad for a unit rotation), translation_m and rotation_deg (what
            the motion does, in m and degrees), duration (s), start_time (s), scaling
            (its kind), component.
        """
        f = np.asarray(self.field, dtype=float)
        s = float(self.displacement)
        return {
            "field": [float(x) for x in self.field],
            "displacement": s,
            "translation_m": float(np.linalg.norm(f[:3])) * abs(s),
            "rotation_deg": float(np.degrees(np.linalg.norm(f[3:6]) * abs(s))),
            "duration": float(self.duration),
            "start_time": float(self.start_time),
            "scaling": self.scaling.kind,
            "component": self.component,
        }


@dataclass(frozen=True)
class Trajectory:
    """Concatenated segments from a start pose (R0 (3, 3) body → earth, b0 (3,) m)."""

    start_rotation: Array
    start_position: Array
    segments: tuple[Segment, ...]

    @property
    def duration(self) -> float:
        """s, the end time of the last segment (0 without segments)."""
        return self.segments[-1].end_time if self.segments else 0.0

    @property
    def boundaries(self) -> Array:
        """Start times of the segments and the end time, (k + 1,)."""
        if not self.segments:
            return np.zeros(1)
        return np.array([s.start_time for s in self.segments] + [self.duration])

    def segment_start_poses(self) -> list[tuple[Array, Array]]:
        """The pose at each segment boundary.

        Returns
        -------
        list of tuple
            (R, b) at the start of every segment, then at the end (k + 1 poses).
        """
        poses = []
        r, b = self.start_rotation, self.start_position
        for seg in self.segments:
            poses.append((r, b))
            r, b = motion_pose(r, b, seg.field, seg.displacement)
        poses.append((r, b))
        return poses

    def end_pose(self) -> tuple[Array, Array]:
        """Where the trajectory ends.

        Returns
        -------
        tuple of ndarray
            (R (3, 3), b (3,)).
        """
        return self.segment_start_poses()[-1]

    def sample(self, t: Any) -> dict[str, Array]:
        """Pose, twist and body acceleration at times t.

        Parameters
        ----------
        t : float or (n,) array
            Times, s.

        Returns
        -------
        dict
            ``rotations`` (n, 3, 3), ``positions`` (n, 3), ``twists`` (n, 6),
            ``accelerations`` (n, 6), ``segment`` (n,) index of the active segment (−1 before
            the start; the last one after).
        """
        t = np.atleast_1d(np.asarray(t, dtype=float))
        n = t.size
        rot = np.broadcast_to(self.start_rotation, (n, 3, 3)).copy()
        pos = np.broadcast_to(self.start_position, (n, 3)).copy()
        tw = np.zeros((n, 6))
        acc = np.zeros((n, 6))
        idx = np.full(n, -1)
        starts = self.segment_start_poses()
        for k, seg in enumerate(self.segments):
            last = k == len(self.segments) - 1
            mask = (t >= seg.start_time) & ((t < seg.end_time) | (last & (t >= seg.end_time)))
            if not np.any(mask):
                continue
            tau = t[mask] - seg.start_time
            r0, b0 = starts[k]
            s = seg.scaling.s(tau)
            rr, bb = motion_pose(r0, b0, seg.field, s)
            rot[mask], pos[mask] = rr, bb
            tw[mask] = seg.field[None, :] * seg.scaling.ds(tau)[:, None]
            acc[mask] = seg.field[None, :] * seg.scaling.dds(tau)[:, None]
            idx[mask] = k
        return {"t": t, "rotations": rot, "positions": pos, "twists": tw,
                "accelerations": acc, "segment": idx}
