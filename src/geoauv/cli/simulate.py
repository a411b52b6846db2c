"""``geoauv simulate``: the full model under a constant or scheduled input."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .._files import check_vehicle_argument
from .._validate import INTEGRATORS, MAX_RECORDS, MAX_STEPS, check_method, size_text
from .._work import (
    ADAPTIVE_RECORDS_PER_SECOND,
    ANNOUNCE_AFTER,
    STEPS_PER_SECOND,
    announce,
    check_memory,
    simulation_bytes,
)
from ..errors import InputError
from ..io import check_output_file, finite_json, record_output_file, write_csv, write_text
from .common import (
    EXAMPLES,
    EXIT_INFEASIBLE,
    EXIT_OK,
    floats,
    number,
    print_json,
    progress_printer,
    share_printer,
)

if TYPE_CHECKING:
    import numpy as np

__all__ = ["add_parser", "command"]

#: columns of a trajectory file (t, pose, quaternion, twist, wrench and up to 64 thrusts;
#: :data:`geoauv.simulation.export.TRAJECTORY_COLUMNS` plus the thrusts)
_TRAJECTORY_WIDTH = 90
#: bytes per number in a trajectory file (10 significant digits, sign, exponent, comma)
_BYTES_PER_NUMBER = 18


def add_parser(sub: Any) -> None:
    """Add ``simulate`` to the CLI's subparsers.

    Parameters
    ----------
    sub : the action returned by ``add_subparsers`` of the CLI's parser.
    """
    p = sub.add_parser(
        "simulate", help="simulate a vehicle under a constant or scheduled input",
        description="Simulate the full nonlinear model under a constant body wrench, "
                    "constant thruster forces, or a piecewise-constant CSV schedule.\n\n"
                    "--out FILE: an existing FILE is overwritten only if geoauv wrote it and "
                    "it is unchanged since (a hidden .FILE.geoauv-output.json beside it "
                    "records it);\nanything else is refused (exit 2) unless --force is "
                    "given, and a folder never is.",
        epilog="Examples:\n  geoauv simulate odin --start 0,0,0,0,10,0 --duration 20\n"
               "  geoauv simulate odin --wrench 0,0,20,0,0,0 --duration 10 --json\n"
               "  geoauv simulate bluerov2-heavy --thrust 10,10,-10,-10,0,0,0,0 "
               "--out run.csv\n"
               "  geoauv simulate odin --schedule controls.csv   "
               "(columns t,f1,f2,f3,m1,m2,m3)",
        formatter_class=EXAMPLES)
    p.add_argument("vehicle", help="preset name or vehicle TOML file")
    p.add_argument("--duration", type=float, default=20.0, help="seconds (default 20)")
    p.add_argument("--wrench", help="constant body wrench f1,f2,f3,m1,m2,m3 (N, N·m)")
    p.add_argument("--thrust", help="constant thruster forces u1,...,un (N), clipped to limits")
    p.add_argument("--schedule", help="CSV of a piecewise-constant schedule: t then values")
    p.add_argument("--schedule-kind", choices=["wrench", "thrust"], default="wrench",
                   help="what the schedule's value columns are (default wrench)")
    p.add_argument("--start", default="0,0,0,0,0,0",
                   help="initial pose x,y,z,roll,pitch,yaw (m, degrees); default level at "
                        "the origin (e.g. 0,0,0,0,10,0 starts pitched 10 degrees: ODIN's "
                        "righting moment then makes it oscillate)")
    p.add_argument("--twist", default="0,0,0,0,0,0",
                   help="initial body twist nu1,nu2,nu3 (m/s), Omega1,Omega2,Omega3 (deg/s); "
                        "default at rest")
    p.add_argument("--method", default="rkmk4",
                   help="rkmk4 (fixed step, default) or a solve_ivp method: "
                        + ", ".join(INTEGRATORS[1:]) + " (any letter case)")
    p.add_argument("--dt", type=float, default=0.01,
                   help=f"integration step, s (at most {MAX_STEPS:,} steps)")
    p.add_argument("--record-dt", type=float, default=0.1,
                   help=f"output interval, s (at most {MAX_RECORDS:,} samples)")
    p.add_argument("--out", metavar="FILE",
                   help="write the trajectory to FILE.csv or FILE.json; an existing FILE is "
                        "overwritten only if geoauv wrote it (--force overwrites any regular "
                        "file, never a folder)")
    p.add_argument("--force", action="store_true",
                   help="overwrite an existing --out file that geoauv did not write")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=command)


def _read_schedule_csv(path: str, width: int) -> tuple[np.ndarray, np.ndarray]:
    import numpy as np

    p = Path(path)
    if not p.is_file():
        raise InputError(f"--schedule: expected a CSV file, found no file at {path}")
    try:
        data = np.loadtxt(p, delimiter=",", comments="#", ndmin=2,
                          skiprows=1 if not _first_line_numeric(p) else 0)
    except ValueError as exc:
        raise InputError(f"--schedule: expected numeric CSV rows, found {exc}") from None
    if data.shape[1] != width + 1:
        raise InputError(f"--schedule: expected {width + 1} columns (t and {width} values), "
                         f"found {data.shape[1]}")
    return data[:, 0], data[:, 1:]


def _first_line_numeric(p: Path) -> bool:
    with p.open() as fh:
        for line in fh:
            if line.strip() and not line.startswith("#"):
                try:
                    [float(x) for x in line.split(",")]
                    return True
                except ValueError:
                    return False
    return True


def _check_simulation_size(args: argparse.Namespace) -> None:
    """Refuse, before any work, a simulation too large to record or to finish."""
    duration, dt, record_dt = args.duration, args.dt, args.record_dt
    for name, v in (("--duration", duration), ("--dt", dt), ("--record-dt", record_dt)):
        if not math.isfinite(v) or not v > 0:
            raise InputError(f"{name}: expected a positive finite number (s), found {v:g}")
    records = duration / record_dt + 1
    if records > MAX_RECORDS:
        size = size_text(records * 8 * 64)
        raise InputError(f"--record-dt: expected at most {MAX_RECORDS:,} recorded samples, "
                         f"found --duration {duration:g} s / --record-dt {record_dt:g} s = "
                         f"{records:.3g} samples (about {size}); raise --record-dt or "
                         "shorten --duration")
    steps = duration / dt
    if args.method == "rkmk4" and steps > MAX_STEPS:
        raise InputError(f"--dt: expected at most {MAX_STEPS:,} integration steps, found "
                         f"--duration {duration:g} s / --dt {dt:g} s = {steps:.3g} steps; "
                         "raise --dt or shorten --duration")


def command(args: argparse.Namespace) -> int:
    """Simulate and print the summary (or its JSON); optionally write the trajectory.

    Parameters
    ----------
    args : the parsed arguments.

    Returns
    -------
    int
        The exit code: 0 when the simulation succeeded, 1 when it diverged or failed.
    """
    # the arguments and files first: a mistake is answered before the heavy imports
    args.method = check_method(args.method, "--method")      # rk45 is RK45
    _check_simulation_size(args)
    if args.out is not None:
        suffix = Path(args.out).suffix.lower()
        if suffix not in (".csv", ".json"):
            raise InputError(f"--out: expected a .csv or .json file name, found {args.out!r}")
        rows = args.duration / args.record_dt + 1
        check_output_file(args.out, force=args.force,
                          size=rows * _TRAJECTORY_WIDTH * _BYTES_PER_NUMBER)
    given = [x is not None for x in (args.wrench, args.thrust, args.schedule)]
    if sum(given) > 1:
        raise InputError("simulate: expected at most one of --wrench, --thrust, --schedule")
    start = floats(args.start, 6, "--start", bounded=True)
    twist = floats(args.twist, 6, "--twist")
    if args.wrench is not None:
        floats(args.wrench, 6, "--wrench")
    if args.thrust is not None:
        floats(args.thrust, None, "--thrust")
    if args.schedule is not None and not Path(args.schedule).is_file():
        raise InputError(f"--schedule: expected a CSV file, found no file at {args.schedule}")
    check_vehicle_argument(args.vehicle)

    import numpy as np

    from ..geometry.pose import Pose
    from ..simulation import piecewise_constant, simulate, thruster_input
    from ..simulation.inputs import constant_wrench
    from ..vehicle import load_vehicle

    vehicle = load_vehicle(args.vehicle)
    if args.thrust is not None:
        control = thruster_input(vehicle.thruster_matrix,
                                 floats(args.thrust, vehicle.n_thrusters, "--thrust"),
                                 limits=vehicle.thrust_limits)
    elif args.schedule is not None:
        width = 6 if args.schedule_kind == "wrench" else vehicle.n_thrusters
        times, values = _read_schedule_csv(args.schedule, width)
        control = (piecewise_constant(times, values) if args.schedule_kind == "wrench" else
                   thruster_input(vehicle.thruster_matrix, values, times,
                                  limits=vehicle.thrust_limits))
    else:
        control = constant_wrench(floats(args.wrench or "0,0,0,0,0,0", 6, "--wrench"))
    pose = Pose.from_values(args.start, "--start").pair
    # the work, known before it starts: its memory bounded, its time said when long
    steps = args.duration / args.dt if args.method == "rkmk4" else 0.0
    records = args.duration / args.record_dt + 1
    check_memory(simulation_bytes(steps, records, vehicle.n_thrusters),
                 "--record-dt" if records > steps else "--dt",
                 f"{steps:.3g} steps and {records:.3g} recorded samples",
                 "raise --record-dt or --dt, or shorten --duration")
    if args.method == "rkmk4":
        seconds = steps / STEPS_PER_SECOND
        what = f"simulating {args.duration:g} s in {steps:.3g} steps of {args.dt:g} s"
    else:
        seconds = records / ADAPTIVE_RECORDS_PER_SECOND
        what = (f"simulating {args.duration:g} s with {args.method} ({records:.3g} recorded "
                "samples; its steps are chosen as it goes)")
    from .._jit import announce_compiling

    say = progress_printer(args)
    announce_compiling(("flight",) if args.method == "rkmk4" else ("adaptive",), say)
    announce(say, what, seconds)
    progress = (share_printer(args, f"simulating {vehicle.name}", args.duration)
                if seconds > ANNOUNCE_AFTER else None)
    # Ω is typed in deg/s (as it is printed); the model's twist is in rad/s
    twist_si = [*twist[:3], *(math.radians(w) for w in twist[3:])]
    result = simulate(vehicle, args.duration, control, initial_pose=pose,
                      initial_twist=twist_si,
                      method=args.method, dt=args.dt, record_dt=args.record_dt,
                      progress=progress)
    summary = {"vehicle": vehicle.name, "start_pose": start,
               **result.summary(), **_surface(result)}
    if args.out is not None:
        _write_trajectory(Path(args.out), result, summary)
        record_output_file(args.out, "simulate")
        summary["output"] = str(args.out)
    if args.json:
        print_json(summary)
    else:
        fp, fe, tw = summary["final_position"], summary["final_euler_deg"], summary["final_twist"]
        n = number
        print(f"vehicle {vehicle.name}: {result.status} ({result.message}), "
              f"method {result.method}, {result.t.size} samples over {n(args.duration, 's')}")
        print(f"start pose:  x {n(start[0], 'm')}, y {n(start[1], 'm')}, "
              f"z {n(start[2], 'm')}; attitude roll {n(start[3], '°')}, "
              f"pitch {n(start[4], '°')}, yaw {n(start[5], '°')}")
        print(f"final pose:  x {n(fp[0], 'm')}, y {n(fp[1], 'm')}, z {n(fp[2], 'm')}; "
              f"attitude roll {n(fe[0], '°')}, pitch {n(fe[1], '°')}, yaw {n(fe[2], '°')}")
        print(f"final twist: nu ({n(tw[0])}, {n(tw[1])}, {n(tw[2])}) m/s, "
              f"Omega ({n(np.degrees(tw[3]))}, {n(np.degrees(tw[4]))}, "
              f"{n(np.degrees(tw[5]))}) deg/s")
        print(f"max speed {n(summary['max_speed'], 'm/s')}, max angular speed "
              f"{n(np.degrees(summary['max_angular_speed']), 'deg/s')}")
        if args.out is not None:
            print(f"trajectory written to {args.out}")
    if summary["surfaced"]:
        sys.stderr.write(f"geoauv: warning: {summary['surface_warning']}\n")
    return EXIT_OK if result.success else EXIT_INFEASIBLE


def _surface(result: Any) -> dict[str, Any]:
    """Whether the run breaks the surface, by the rule of ``geoauv run`` (the origin more
    than :data:`~geoauv.mission.flight.SURFACE_ALLOWANCE` above NED z = 0): ``min_depth``
    (m, the smallest z), ``min_depth_time`` (s), ``surfaced`` and, when it does, the
    ``surface_warning`` printed on stderr."""
    import numpy as np

    from ..mission.flight import SURFACE_ALLOWANCE

    z = np.asarray(result.positions, dtype=float)[:, 2]
    k = int(np.argmin(z))
    out: dict[str, Any] = {"min_depth": float(z[k]), "min_depth_time": float(result.t[k]),
                           "surfaced": bool(z[k] < -SURFACE_ALLOWANCE)}
    if out["surfaced"]:
        out["surface_warning"] = (
            f"the vehicle breaks the surface: its origin rises {number(-z[k], 'm', 3)} above "
            f"it (z = {number(z[k], 'm', 3)} at t = {number(result.t[k], 's', 3)}); the model "
            "assumes it stays submerged, so the motion after that is not physical")
    return out


def _write_trajectory(path: Path, result: Any, summary: dict[str, Any]) -> None:
    """The trajectory table (:func:`geoauv.simulation.export.trajectory_table`) as CSV,
    or as JSON with the summary."""
    from ..simulation.export import trajectory_table

    header, rows = trajectory_table(result)
    if path.suffix.lower() == ".json":
        write_text(path, json.dumps(finite_json({"summary": summary, "columns": header,
                                                 "units": _column_units(header),
                                                 "rows": rows}), allow_nan=False))
    elif path.suffix.lower() == ".csv":
        write_csv(path, header, rows)
    else:
        raise InputError(f"--out: expected a .csv or .json file name, found {path.name}")


def _column_units(header: list[str]) -> dict[str, str]:
    """The unit of each trajectory column (:data:`~geoauv.simulation.export.TRAJECTORY_COLUMNS`)."""
    units = {"t": "s", "x": "m", "y": "m", "z": "m", "roll_deg": "deg", "pitch_deg": "deg",
             "yaw_deg": "deg", "qw": "1", "qx": "1", "qy": "1", "qz": "1", "nu1": "m/s",
             "nu2": "m/s", "nu3": "m/s", "omega1_deg_s": "deg/s", "omega2_deg_s": "deg/s",
             "omega3_deg_s": "deg/s", "f1": "N", "f2": "N", "f3": "N", "m1": "N·m",
             "m2": "N·m", "m3": "N·m"}
    return {c: units.get(c, "N" if c.startswith("thrust") else "") for c in header}
