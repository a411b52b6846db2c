"""The vehicle: rigid body, added mass, damping, restoring and thrusters.

A :class:`Vehicle` is built from a TOML description (see docs/vehicle-format.md and
:func:`geoauv.vehicle.load_vehicle`).  Only primary quantities are stored; the
kinetic-energy metric and the thruster configuration matrix are derived here, never
typed in (seed Eqs. 2.43–2.48).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from ..geometry.so3 import hat3

__all__ = [
    "Provenance",
    "CommandMap",
    "Thruster",
    "QuadraticDamping",
    "Vehicle",
    "AXIS_NAMES",
    "WRENCH_UNITS",
]

#: Names of the six body axes in twist/wrench order (docs/conventions.md).
AXIS_NAMES = ("surge", "sway", "heave", "roll", "pitch", "yaw")
#: the unit of each wrench component by axis name: forces in N, moments in N·m
WRENCH_UNITS = dict(zip(AXIS_NAMES, ("N", "N", "N", "N·m", "N·m", "N·m"), strict=True))


@dataclass(frozen=True)
class Provenance:
    """Where a number came from.

    ``source`` cites a document (with equation/table), or ``estimated`` is true and
    ``how`` says how the estimate was made.  ``derived`` marks values computed from
    other given values (``how`` says from which).
    """

    source: str = ""
    estimated: bool = False
    derived: bool = False
    how: str = ""

    def text(self) -> str:
        """Where the value comes from, in one line.

        Returns
        -------
        str
            "ESTIMATED: how [source]", "derived: how [source]", or the source.
        """
        if self.estimated:
            return f"ESTIMATED: {self.how}" + (f" [{self.source}]" if self.source else "")
        if self.derived:
            return f"derived: {self.how}" + (f" [{self.source}]" if self.source else "")
        return self.source or "(no source given)"


@dataclass(frozen=True)
class CommandMap:
    """Thrust ↔ command relation of one thruster.

    ``kind`` is ``"table"`` (piecewise linear through ``command``/``thrust`` samples,
    command strictly increasing) or ``"polynomial"`` (thrust = Σ c_k u^k with
    ``coefficients`` in increasing powers).  ``unit`` is ``"V"`` or ``"normalised"``;
    ``command_range`` bounds the command.  ``deadband`` is a command interval around 0
    in which the thruster gives no thrust.
    """

    kind: str
    unit: str
    command_range: tuple[float, float]
    command: tuple[float, ...] = ()
    thrust: tuple[float, ...] = ()
    coefficients: tuple[float, ...] = ()
    deadband: tuple[float, float] = (0.0, 0.0)


@dataclass(frozen=True)
class Thruster:
    """One thruster: a force of magnitude u along ``direction`` applied at ``position``.

    position : (3,) body frame, m, relative to the body origin O_B.
    direction : (3,) body frame, unit vector; positive thrust pushes the vehicle along it.
    min_thrust, max_thrust : N, min_thrust <= max_thrust (asymmetric allowed).
    power : optional coefficients c0, c1, … of the electrical power P(|F|) = Σ c_k |F|^k
        in W (F in N), used to report mission energy in Wh.
    """

    name: str
    position: NDArray[np.float64]
    direction: NDArray[np.float64]
    min_thrust: float
    max_thrust: float
    command_map: CommandMap | None = None
    power: tuple[float, ...] = ()

    @property
    def wrench_direction(self) -> NDArray[np.float64]:
        """(6,) body wrench of unit thrust: (d, p × d)."""
        return np.concatenate([self.direction, np.cross(self.position, self.direction)])


@dataclass(frozen=True)
class QuadraticDamping:
    """Per-axis quadratic drag, force_i = D_i(|v_i|) · v_i · |v_i| (seed Eq. 2.76).

    ``coefficients`` (6,) are the values used when an axis has no table
    (kg/m for axes 1–3, kg·m² for axes 4–6).  ``tables`` maps an axis index 0..5 to
    (speeds, values): D_i is interpolated piecewise-linearly in |v_i| and held constant
    beyond the ends (seed App. B.1: D3 = 115 kg/m at 0.3125 m/s).
    """

    coefficients: NDArray[np.float64]
    tables: dict[int, tuple[NDArray[np.float64], NDArray[np.float64]]] = field(
        default_factory=dict
    )

    def at_speed(self, speed: NDArray[np.float64]) -> NDArray[np.float64]:
        """Coefficients at absolute per-axis speeds.

        Parameters
        ----------
        speed : (…, 6) array
            Speeds (signs ignored).

        Returns
        -------
        (…, 6) ndarray
            D_i from the speed table of axis i where there is one, else the constant.
        """
        speed = np.abs(np.asarray(speed, dtype=float))
        out = np.broadcast_to(self.coefficients, speed.shape).copy()
        for axis, (s, d) in self.tables.items():
            out[..., axis] = np.interp(speed[..., axis], s, d)
        return out

    def at_zero_speed(self) -> NDArray[np.float64]:
        """The coefficients at zero speed.

        Returns
        -------
        (6,) ndarray
            The table's first value where a table exists, else the constant.
        """
        return self.at_speed(np.zeros(6))

    @property
    def has_tables(self) -> bool:
        """Whether any axis has a speed table."""
        return bool(self.tables)


@dataclass(frozen=True)
class Vehicle:
    """A submerged rigid body with thrusters (all SI, body frame, docs/conventions.md).

    mass : kg.  inertia : (3, 3) rigid-body inertia about the CG, kg·m².
    cg, cb : (3,) positions of the centres of gravity and buoyancy relative to O_B, m.
    density : fluid density, kg/m³.  gravity : m/s².
    weight, buoyancy : N (W = m g unless given; B = ρ g V).
    added_mass : (6, 6) symmetric positive semi-definite M_A.
    linear_damping : (6, 6) D_L, wrench −D_L ξ.
    quadratic_damping : per-axis D_Q.
    thrusters : the thrusters, numbered 1.. at the CLI and 0.. in Python.
    provenance : dotted field path → :class:`Provenance`.
    """

    name: str
    mass: float
    inertia: NDArray[np.float64]
    cg: NDArray[np.float64]
    cb: NDArray[np.float64]
    density: float
    gravity: float
    weight: float
    buoyancy: float
    added_mass: NDArray[np.float64]
    linear_damping: NDArray[np.float64]
    quadratic_damping: QuadraticDamping
    thrusters: tuple[Thruster, ...]
    description: str = ""
    provenance: dict[str, Provenance] = field(default_factory=dict)
    source_file: str = ""

    # ---- derived quantities -------------------------------------------------
    @cached_property
    def inertia_origin(self) -> NDArray[np.float64]:
        """(3, 3) rigid-body inertia about O_B: J_CG − m r̂_G r̂_G (parallel axes)."""
        rg = hat3(self.cg)
        return self.inertia - self.mass * rg @ rg

    @cached_property
    def rigid_body_metric(self) -> NDArray[np.float64]:
        """(6, 6) M_RB = [[m I, −m r̂_G], [m r̂_G, J_O]] (seed Eq. 2.43)."""
        m = self.mass
        rg = hat3(self.cg)
        top = np.hstack([m * np.eye(3), -m * rg])
        bottom = np.hstack([m * rg, self.inertia_origin])
        return np.vstack([top, bottom])

    @cached_property
    def metric(self) -> NDArray[np.float64]:
        """(6, 6) kinetic-energy metric G = M_RB + M_A (seed Eqs. 2.45, 2.48)."""
        g = self.rigid_body_metric + self.added_mass
        return 0.5 * (g + g.T)

    @cached_property
    def metric_inverse(self) -> NDArray[np.float64]:
        """(6, 6) G⁻¹."""
        return np.asarray(np.linalg.inv(self.metric), dtype=np.float64)

    @cached_property
    def thruster_matrix(self) -> NDArray[np.float64]:
        """(6, n) configuration matrix; column k = (d_k, p_k × d_k)."""
        if not self.thrusters:
            return np.zeros((6, 0))
        return np.column_stack([t.wrench_direction for t in self.thrusters])

    @property
    def n_thrusters(self) -> int:
        """The number of thrusters n."""
        return len(self.thrusters)

    @cached_property
    def thrust_limits(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(min (n,), max (n,)) thrust in N."""
        lo = np.array([t.min_thrust for t in self.thrusters], dtype=float)
        hi = np.array([t.max_thrust for t in self.thrusters], dtype=float)
        return lo, hi

    @property
    def displaced_volume(self) -> float:
        """m³, B / (ρ g)."""
        return self.buoyancy / (self.density * self.gravity)

    def thruster_index(self, name_or_number: str | int) -> int:
        """0-based index of a thruster given its name or 1-based number.

        Parameters
        ----------
        name_or_number : str or int
            The thruster's name, or its number from 1 (as at the CLI and in files).

        Returns
        -------
        int
            The index from 0.

        Raises
        ------
        InputError
            No such thruster.
        """
        if isinstance(name_or_number, int):
            if not 1 <= name_or_number <= self.n_thrusters:
                from ..errors import InputError

                raise InputError(
                    f"thruster: expected a number in 1..{self.n_thrusters}, "
                    f"found {name_or_number}"
                )
            return name_or_number - 1
        for k, t in enumerate(self.thrusters):
            if t.name == name_or_number:
                return k
        from ..errors import InputError

        names = ", ".join(t.name for t in self.thrusters)
        raise InputError(f"thruster: expected one of {names}, found {name_or_number!r}")
