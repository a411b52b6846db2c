"""Per-thruster command schedules (thrust → command → PWM) and their CSV/JSON files.

:func:`command_schedule` converts allocated forces (n_t, n) into each thruster's
command through its :class:`~geoauv.vehicle.model.CommandMap`
(:mod:`geoauv.actuation.command_maps`) and, for normalised-input thrusters (T200 /
ArduSub), into PWM pulse widths.  Forces beyond a map's thrust range are clipped and
counted (``clipped``).

CSV columns: ``t`` (s), then for each thruster ``<name>_thrust_N``,
``<name>_command_<unit>`` (``V`` or ``normalised``; omitted for a thruster without a
command map) and, for normalised-input thrusters, ``<name>_pwm_us``.  With an ArduSub
mapping, ``ardusub_mot<k>_pwm_us`` follow, in ArduSub motor order.

JSON: ``{"vehicle", "thrusters": [{"number", "name", "unit", "command_range",
"clipped_samples"}…], "t": [...], "thrust": [[...]], "command": [[...]], "pwm_us":
[[...]] | null, "ardusub": {...} (optional)}``; rows are samples, columns thrusters in
the vehicle's order; entries without a map / PWM are null; ``pwm_us`` is null when no
thruster takes a normalised input.

Files are written atomically (a temporary file in the same folder, then
``os.replace``), so a failure never leaves a partial file behind.
"""

from __future__ import annotations

import csv
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._validate import as_array, fail
from ..errors import ScheduleError
from ..io import write_atomically
from ..vehicle.model import Vehicle
from .command_maps import ArduSubMotor, pwm_from_normalised, thrust_to_command_detail

__all__ = ["CommandSchedule", "command_schedule", "write_command_csv", "write_command_json"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class CommandSchedule:
    """Thrust, command and PWM of every thruster on a time grid.

    t : (n_t,) s.  thrust : (n_t, n) N, the forces asked for.
    command : (n_t, n) in each thruster's unit (NaN for a thruster without a map).
    pwm_us : (n_t, n) µs for normalised-input thrusters, NaN for the others.
    names : thruster names; units : "V", "normalised" or "" (no map) per thruster.
    command_ranges : (lo, hi) per thruster, or None without a map.
    clipped : (n_t, n) bool, thrust beyond the map's range (command at its end).
    gap : (n_t, n) bool, nonzero thrust inside a deadband gap (command at its edge).
    vehicle : the vehicle name.
    """

    t: Array
    thrust: Array
    command: Array
    pwm_us: Array
    names: tuple[str, ...]
    units: tuple[str, ...]
    command_ranges: tuple[tuple[float, float] | None, ...]
    clipped: NDArray[np.bool_]
    gap: NDArray[np.bool_]
    vehicle: str = ""

    @property
    def has_pwm(self) -> tuple[bool, ...]:
        """Per thruster: whether it takes a normalised input (and so has a PWM)."""
        return tuple(u == "normalised" for u in self.units)

    def ardusub_pwm(self, mapping: Sequence[ArduSubMotor], **pwm_options: Any) -> Array:
        """PWM pulse widths in ArduSub motor order from the commands.

        Parameters
        ----------
        mapping : ArduSub motor → thruster and sense (:func:`derive_ardusub_mapping`).
        **pwm_options : passed to :func:`pwm_from_normalised` (neutral, range).

        Returns
        -------
        (n_t, m) array
            µs, column j for ``mapping[j].motor``.
        """
        cols = []
        for m in mapping:
            if m.thruster not in self.names:
                fail("ardusub.thruster", "one of " + ", ".join(self.names), m.thruster,
                     ScheduleError)
            k = self.names.index(m.thruster)
            if self.units[k] != "normalised":
                fail("ardusub.thruster", "a thruster with a normalised input",
                     f"{m.thruster} ({self.units[k] or 'no command map'})", ScheduleError)
            if m.sign not in (1, -1):
                fail("ardusub.sign", "+1 or -1", m.sign, ScheduleError)
            cols.append(m.sign * self.command[:, k])
        return pwm_from_normalised(np.column_stack(cols), **pwm_options)

    def to_json(self, ardusub: Sequence[ArduSubMotor] | None = None) -> dict[str, Any]:
        """The JSON document described in the module docstring.

        Parameters
        ----------
        ardusub : optional ArduSub motor mapping; adds the PWM columns.

        Returns
        -------
        dict
        """
        def rows(a: Array, keep: Sequence[bool]) -> list[list[float | None]]:
            return [[float(x) if ok and np.isfinite(x) else None
                     for x, ok in zip(r, keep, strict=True)] for r in a]

        n = len(self.names)
        has_map = [u != "" for u in self.units]
        out: dict[str, Any] = {
            "vehicle": self.vehicle,
            "thrusters": [
                {"number": k + 1, "name": self.names[k], "unit": self.units[k] or None,
                 "command_range": (None if self.command_ranges[k] is None
                                   else list(self.command_ranges[k] or ())),
                 "clipped_samples": int(self.clipped[:, k].sum()),
                 "gap_samples": int(self.gap[:, k].sum())}
                for k in range(n)
            ],
            "t": [float(x) for x in self.t],
            "thrust": rows(self.thrust, [True] * n),
            "command": rows(self.command, has_map),
            "pwm_us": rows(self.pwm_us, self.has_pwm) if any(self.has_pwm) else None,
        }
        if ardusub is not None:
            pwm = self.ardusub_pwm(ardusub)
            out["ardusub"] = {
                "frame": "vectored6dof",
                "motors": [{"motor": m.motor, "thruster": m.thruster, "sign": m.sign}
                           for m in ardusub],
                "pwm_us": [[float(x) for x in r] for r in pwm],
            }
        return out


def command_schedule(
    vehicle: Vehicle,
    times: Any,
    forces: Any,
    *,
    pwm_options: dict[str, Any] | None = None,
) -> CommandSchedule:
    """Commands and PWM of every thruster for a force schedule.

    Parameters
    ----------
    vehicle : the vehicle (its thrusters' command maps are used).
    times : (n_t,) s, strictly increasing.
    forces : (n_t, n) N in the vehicle's thruster order (e.g. ``Allocation.forces``).
    pwm_options : keyword arguments of :func:`~geoauv.actuation.command_maps.
        pwm_from_normalised` (e.g. ``{"deadband_us": 25}``).

    Returns
    -------
    CommandSchedule
    """
    n = vehicle.n_thrusters
    t = as_array(times, "times", (None,), error=ScheduleError)
    u = as_array(forces, "forces", (t.size, n), error=ScheduleError)
    if np.any(np.diff(t) <= 0):
        fail("times", "strictly increasing times", t, ScheduleError)
    command = np.full(u.shape, np.nan)
    pwm = np.full(u.shape, np.nan)
    clipped = np.zeros(u.shape, dtype=bool)
    gap = np.zeros(u.shape, dtype=bool)
    units: list[str] = []
    ranges: list[tuple[float, float] | None] = []
    for k, th in enumerate(vehicle.thrusters):
        cmap = th.command_map
        if cmap is None:
            units.append("")
            ranges.append(None)
            continue
        conv = thrust_to_command_detail(cmap, u[:, k])
        command[:, k] = conv.command
        clipped[:, k] = conv.clipped
        gap[:, k] = conv.gap
        units.append(cmap.unit)
        ranges.append((float(cmap.command_range[0]), float(cmap.command_range[1])))
        if cmap.unit == "normalised":
            pwm[:, k] = pwm_from_normalised(conv.command, **(pwm_options or {}))
    return CommandSchedule(t.copy(), u.copy(), command, pwm,
                           tuple(th.name for th in vehicle.thrusters), tuple(units),
                           tuple(ranges), clipped, gap, vehicle.name)


def _csv_table(schedule: CommandSchedule, ardusub: Sequence[ArduSubMotor] | None
               ) -> tuple[list[str], list[Array]]:
    header = ["t"]
    cols: list[Array] = [schedule.t]
    for k, name in enumerate(schedule.names):
        header.append(f"{name}_thrust_N")
        cols.append(schedule.thrust[:, k])
        unit = schedule.units[k]
        if unit:
            header.append(f"{name}_command_{unit}")
            cols.append(schedule.command[:, k])
        if unit == "normalised":
            header.append(f"{name}_pwm_us")
            cols.append(schedule.pwm_us[:, k])
    if ardusub is not None:
        pwm = schedule.ardusub_pwm(ardusub)
        for j, m in enumerate(ardusub):
            header.append(f"ardusub_mot{m.motor}_pwm_us")
            cols.append(pwm[:, j])
    return header, cols


def _write(path: Any, writer: Any) -> Path:
    target = Path(path)
    write_atomically(target, writer)
    return target


def write_command_csv(path: Any, schedule: CommandSchedule, *,
                      ardusub: Sequence[ArduSubMotor] | None = None) -> Path:
    """Write the schedule as CSV (columns in the module docstring), atomically.

    Parameters
    ----------
    path : the file to write (its folder is created).
    schedule : from :func:`command_schedule`.
    ardusub : optional ArduSub motor mapping (e.g. ``ARDUSUB_VECTORED6DOF``) adding
        ``ardusub_mot<k>_pwm_us`` columns.

    Returns
    -------
    Path of the file written.
    """
    header, cols = _csv_table(schedule, ardusub)
    data = np.column_stack(cols)

    def writer(tmp: Path) -> None:
        with open(tmp, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(header)
            for row in data:
                w.writerow([repr(float(x)) for x in row])

    return _write(path, writer)


def write_command_json(path: Any, schedule: CommandSchedule, *,
                       ardusub: Sequence[ArduSubMotor] | None = None) -> Path:
    """Write the schedule as JSON (:meth:`CommandSchedule.to_json`), atomically.

    Parameters
    ----------
    path : the file to write (its folder is created).
    schedule : from :func:`command_schedule`; rows of ``thrust`` (N), ``command``
        (V / normalised) and ``pwm_us`` (µs) are samples (n_t), columns thrusters (n).
    ardusub : optional ArduSub motor mapping adding an ``"ardusub"`` block with
        (n_t, m) pulse widths in motor order.

    Returns
    -------
    Path of the file written.
    """
    doc = schedule.to_json(ardusub)

    def writer(tmp: Path) -> None:
        with open(tmp, "w", encoding="utf-8") as fh:
            json.dump(doc, fh, indent=1, allow_nan=False)
            fh.write("\n")

    return _write(path, writer)
