"""One pose g = (R, b): parsing, formatting and the errors between two poses.

The conventions of ``docs/conventions.md``: ``rotation`` R (3, 3) takes body to earth
coordinates, ``position`` b (3,) is O_B in the earth frame (m).  In files and on the
command line a pose is six numbers x, y, z (m), roll, pitch, yaw (degrees, ZYX Euler
angles, seed Eq. 2.7); :meth:`Pose.from_values` reads them and :meth:`Pose.to_values`
writes them.  The errors of a reached pose against a reference (:meth:`Pose.position_error`,
:meth:`Pose.attitude_error_deg`, :meth:`Pose.log_error`, :meth:`Pose.axis_errors`) are the
ones every verdict, report and study quotes.

The rest of the library carries poses as ``(R, b)`` tuples (the form :mod:`~geoauv.geometry.
se3` computes with); a :class:`Pose` unpacks into one (``R, b = pose``, or
:attr:`Pose.pair`) and :meth:`Pose.of` reads any of the accepted forms.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._validate import as_array, fail, numbers_from_text
from .rotations import euler_from_rotation, rotation_from_euler, rotation_from_quaternion
from .se3 import compose as se3_compose
from .se3 import inverse as se3_inverse
from .se3 import log_error as se3_log_error
from .so3 import rotation_angle

__all__ = ["Pose", "POSE_AXES"]

Array = NDArray[np.float64]

#: names of the six pose values, in order (m, m, m, degrees, degrees, degrees)
POSE_AXES = ("x", "y", "z", "roll", "pitch", "yaw")


@dataclass(frozen=True, eq=False)
class Pose:
    """A rigid-body pose: rotation (3, 3) body → earth and position (3,) m.

    Parameters
    ----------
    rotation : array_like, shape (3, 3)
        R, body → earth (not re-orthonormalised).
    position : array_like, shape (3,)
        b, m, earth frame.

    The arrays are copied; treat them as read-only.
    """

    rotation: Array
    position: Array

    def __post_init__(self) -> None:
        object.__setattr__(self, "rotation",
                           as_array(self.rotation, "pose.rotation", (3, 3)).copy())
        object.__setattr__(self, "position",
                           as_array(self.position, "pose.position", (3,)).copy())

    # ---------------------------------------------------------------- reading, writing
    @classmethod
    def from_values(cls, values: Any, field: str = "pose") -> Pose:
        """The pose of x, y, z (m), roll, pitch, yaw (degrees).

        Parameters
        ----------
        values : six numbers: a sequence, an array of shape (6,), or comma-separated
            text such as ``"1.25,0,2.2,0,0,90"`` (magnitudes at most
            :data:`~geoauv._validate.MAX_MAGNITUDE`).
        field : the field's name, for the error message.

        Returns
        -------
        Pose
            R = R_z(yaw) R_y(pitch) R_x(roll) and b = (x, y, z).

        Raises
        ------
        InputError
            naming ``field``, for anything but six finite numbers.
        """
        if isinstance(values, str):
            values = numbers_from_text(values, 6, field, bounded=True)
        v = as_array(values, field, (6,))
        return cls(rotation_from_euler(*np.radians(v[3:])), v[:3])

    @classmethod
    def of(cls, value: Any, field: str = "pose") -> Pose:
        """A pose from any of the forms the library accepts.

        Parameters
        ----------
        value : a :class:`Pose`; an ``(R, b)`` tuple; seven numbers x, y, z (m), qw, qx,
            qy, qz (a quaternion, scalar first, any nonzero scale); or the six values of
            :meth:`from_values` (sequence, array or text).
        field : the field's name, for the error message (``field.rotation`` and
            ``field.position`` for a tuple).

        Returns
        -------
        Pose
            The pose.

        Raises
        ------
        InputError
            naming ``field``, for anything else.
        """
        if isinstance(value, Pose):
            return value
        if isinstance(value, tuple) and len(value) == 2:
            return cls(as_array(value[0], f"{field}.rotation", (3, 3)),
                       as_array(value[1], f"{field}.position", (3,)))
        if not isinstance(value, str):
            try:
                arr = np.asarray(value, dtype=float)
            except (TypeError, ValueError, OverflowError, RecursionError):
                arr = None  # from_values names the field
            if arr is not None and arr.shape == (7,):
                arr = as_array(arr, field, (7,))
                if not np.linalg.norm(arr[3:]) > 1e-12:
                    fail(field, "x, y, z, qw, qx, qy, qz with a nonzero quaternion", arr)
                return cls(rotation_from_quaternion(arr[3:]), arr[:3])
        return cls.from_values(value, field)

    def to_values(self) -> list[float]:
        """x, y, z (m), roll, pitch, yaw (degrees): the inverse of :meth:`from_values`.

        Returns
        -------
        list of float
            Six numbers; angles in (−180°, 180°], pitch in [−90°, 90°].
        """
        return [float(x) for x in self.position] + [
            float(x) for x in np.degrees(euler_from_rotation(self.rotation))]

    @property
    def pair(self) -> tuple[Array, Array]:
        """The ``(R, b)`` tuple the rest of the library computes with."""
        return self.rotation, self.position

    def __iter__(self) -> Iterator[Array]:
        """``R, b = pose``."""
        return iter((self.rotation, self.position))

    # ---------------------------------------------------------------- group operations
    def compose(self, other: Pose) -> Pose:
        """The group product self · other.

        Parameters
        ----------
        other : a pose expressed in this pose's body frame.

        Returns
        -------
        Pose
            (R₁ R₂, b₁ + R₁ b₂).
        """
        return Pose(*se3_compose(self.rotation, self.position, other.rotation, other.position))

    def inverse(self) -> Pose:
        """The group inverse.

        Returns
        -------
        Pose
            (Rᵀ, −Rᵀ b).
        """
        return Pose(*se3_inverse(self.rotation, self.position))

    # ---------------------------------------------------------------- errors
    def log_error(self, other: Pose) -> Array:
        """The SE(3) error log(self⁻¹ · other) of ``other`` against this pose.

        Parameters
        ----------
        other : the reached pose.

        Returns
        -------
        numpy.ndarray, shape (6,)
            ξ = (ν, Ω) (m, rad) in this pose's body frame with other = self · exp(ξ);
            its norm is the planner's "final pose error".
        """
        return se3_log_error(self.rotation, self.position, other.rotation, other.position)

    def position_error(self, other: Pose) -> float:
        """Distance ‖b_other − b_self‖ (m).

        Parameters
        ----------
        other : the reached pose.

        Returns
        -------
        float
            m.
        """
        return float(np.linalg.norm(other.position - self.position))

    def attitude_error(self, other: Pose) -> float:
        """Rotation angle of R_selfᵀ R_other (rad, in [0, π]).

        Parameters
        ----------
        other : the reached pose.

        Returns
        -------
        float
            rad (:func:`~geoauv.geometry.so3.rotation_angle`).
        """
        return float(rotation_angle(self.rotation, other.rotation))

    def attitude_error_deg(self, other: Pose) -> float:
        """:meth:`attitude_error` in degrees: the attitude error every report quotes.

        Parameters
        ----------
        other : the reached pose.

        Returns
        -------
        float
            degrees, in [0, 180].
        """
        return float(np.degrees(self.attitude_error(other)))

    def axis_errors(self, other: Pose) -> dict[str, float]:
        """Per-axis errors of ``other`` against this pose, for display.

        Parameters
        ----------
        other : the reached pose.

        Returns
        -------
        dict of str to float
            x, y, z: m, earth frame, other − self; roll, pitch, yaw: degrees, the ZYX
            Euler differences wrapped to [−180°, 180°).
        """
        d_e = np.degrees(euler_from_rotation(other.rotation) - euler_from_rotation(self.rotation))
        d_e = (d_e + 180.0) % 360.0 - 180.0
        return {a: float(x) for a, x in zip(POSE_AXES, np.concatenate(
            [other.position - self.position, d_e]), strict=True)}
