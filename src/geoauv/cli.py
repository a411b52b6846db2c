"""The geoauv command line: a thin layer over the library.

Exit codes: 0 ok, 1 infeasible / limits violated, 2 bad input (one line on stderr,
never a traceback).  ``--json`` prints machine-readable output on stdout only.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import __version__
from .errors import GeoauvError, InfeasibleError, InputError, MissingDependencyError

__all__ = ["main"]

EXIT_OK, EXIT_INFEASIBLE, EXIT_BAD_INPUT, EXIT_INTERNAL = 0, 1, 2, 3


class _Parser(argparse.ArgumentParser):
    """argparse that reports usage errors as one line and exit code 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise InputError(f"{self.prog}: {message}")


def _floats(text: str, n: int | None, field: str) -> list[float]:
    try:
        values = [float(x) for x in text.replace(" ", "").split(",") if x != ""]
    except ValueError:
        raise InputError(f"{field}: expected comma-separated numbers, found {text!r}") from None
    if n is not None and len(values) != n:
        raise InputError(f"{field}: expected {n} comma-separated numbers, found {len(values)}")
    if not all(np.isfinite(values)):
        raise InputError(f"{field}: expected finite numbers, found {text!r}")
    return values


def _ints(text: str, field: str) -> list[int]:
    try:
        return [int(x) for x in text.replace(" ", "").split(",") if x != ""]
    except ValueError:
        raise InputError(f"{field}: expected comma-separated integers, found {text!r}") from None


def _print_json(data: Any) -> None:
    sys.stdout.write(json.dumps(data, indent=2, allow_nan=False) + "\n")


def write_atomically(path: Path, writer: Callable[[Path], None]) -> None:
    """Write a file through a temporary name in the same folder, then move it in place.

    A failure leaves the previous file (if any) untouched and no partial file behind.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    os.close(fd)
    try:
        writer(Path(tmp))
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


# ---------------------------------------------------------------------------
# vehicles / show
# ---------------------------------------------------------------------------
def _cmd_vehicles(args: argparse.Namespace) -> int:
    from .vehicle import list_presets

    presets = list_presets()
    if args.json:
        _print_json(presets)
    else:
        for p in presets:
            print(f"{p['name']:<16} {p.get('description', '')}")
    return EXIT_OK


def _cmd_show(args: argparse.Namespace) -> int:
    from .vehicle import format_vehicle, load_vehicle, vehicle_to_json

    vehicle = load_vehicle(args.vehicle)
    if args.json:
        _print_json(vehicle_to_json(vehicle))
    else:
        print(format_vehicle(vehicle))
    return EXIT_OK


# ---------------------------------------------------------------------------
# simulate
# ---------------------------------------------------------------------------
def _pose_from_text(text: str, field: str) -> tuple[np.ndarray, np.ndarray]:
    from .geometry.rotations import rotation_from_euler

    x = _floats(text, 6, field)
    return rotation_from_euler(*np.radians(x[3:])), np.array(x[:3])


def _read_schedule_csv(path: str, width: int) -> tuple[np.ndarray, np.ndarray]:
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


def _cmd_simulate(args: argparse.Namespace) -> int:
    from .simulation import piecewise_constant, simulate, thruster_input
    from .simulation.inputs import constant_wrench
    from .vehicle import load_vehicle

    vehicle = load_vehicle(args.vehicle)
    given = [x is not None for x in (args.wrench, args.thrust, args.schedule)]
    if sum(given) > 1:
        raise InputError("simulate: expected at most one of --wrench, --thrust, --schedule")
    if args.thrust is not None:
        control = thruster_input(vehicle.thruster_matrix,
                                 _floats(args.thrust, vehicle.n_thrusters, "--thrust"),
                                 limits=vehicle.thrust_limits)
    elif args.schedule is not None:
        width = 6 if args.schedule_kind == "wrench" else vehicle.n_thrusters
        times, values = _read_schedule_csv(args.schedule, width)
        control = (piecewise_constant(times, values) if args.schedule_kind == "wrench" else
                   thruster_input(vehicle.thruster_matrix, values, times,
                                  limits=vehicle.thrust_limits))
    else:
        control = constant_wrench(_floats(args.wrench or "0,0,0,0,0,0", 6, "--wrench"))
    pose = _pose_from_text(args.start, "--start")
    twist = _floats(args.twist, 6, "--twist")
    result = simulate(vehicle, args.duration, control, initial_pose=pose, initial_twist=twist,
                      method=args.method, dt=args.dt, record_dt=args.record_dt)
    summary = {"vehicle": vehicle.name, **result.summary()}
    if args.out:
        _write_trajectory(Path(args.out), result, summary)
        summary["output"] = str(args.out)
    if args.json:
        _print_json(summary)
    else:
        print(f"vehicle {vehicle.name}: {result.status} ({result.message}), "
              f"method {result.method}, {result.t.size} samples")
        print("final position (m):  x={:.4f} y={:.4f} z={:.4f}".format(*summary["final_position"]))
        print("final attitude (deg): roll={:.3f} pitch={:.3f} yaw={:.3f}".format(
            *summary["final_euler_deg"]))
        print("final twist: nu=({:.4f}, {:.4f}, {:.4f}) m/s  Omega=({:.4f}, {:.4f}, {:.4f}) "
              "rad/s".format(*summary["final_twist"]))
        print(f"max speed {summary['max_speed']:.4f} m/s, "
              f"max angular speed {summary['max_angular_speed']:.4f} rad/s")
        if args.out:
            print(f"trajectory written to {args.out}")
    return EXIT_OK if result.success else EXIT_INFEASIBLE


def _write_trajectory(path: Path, result: Any, summary: dict[str, Any]) -> None:
    from .simulation.export import trajectory_table

    if path.suffix.lower() == ".json":
        def write(tmp: Path) -> None:
            table = trajectory_table(result)
            tmp.write_text(json.dumps({"summary": summary, "columns": table[0],
                                       "rows": table[1].tolist()}, allow_nan=False))
    elif path.suffix.lower() == ".csv":
        def write(tmp: Path) -> None:
            header, rows = trajectory_table(result)
            np.savetxt(tmp, rows, delimiter=",", header=",".join(header), comments="",
                       fmt="%.10g")
    else:
        raise InputError(f"--out: expected a .csv or .json file name, found {path.name}")
    write_atomically(path, write)


# ---------------------------------------------------------------------------
# parser
# ---------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="geoauv",
        description="Geometric control of underwater vehicles: model, analyse, plan, "
                    "actuate and simulate on SE(3).",
        epilog="Examples:\n  geoauv vehicles\n  geoauv show odin\n"
               "  geoauv simulate odin --start 0,0,0,0,10,0 --duration 20\n",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"geoauv {__version__}")
    parser.add_argument("-v", "--verbose", action="count", default=0,
                        help="more output (-vv shows tracebacks of internal errors)")
    parser.add_argument("-q", "--quiet", action="store_true", help="only errors and results")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    p = sub.add_parser("vehicles", help="list the built-in vehicle presets",
                       description="List the built-in vehicle presets.",
                       epilog="Examples:\n  geoauv vehicles\n  geoauv vehicles --json",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd_vehicles)

    p = sub.add_parser("show", help="print every parameter of a vehicle with provenance",
                       description="Print every parameter of a vehicle with its unit and "
                                   "provenance, and the derived metric and thruster matrix.",
                       epilog="Examples:\n  geoauv show odin\n  geoauv show my-rov.toml --json",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("vehicle", help="preset name or vehicle TOML file")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd_show)

    p = sub.add_parser(
        "simulate", help="simulate a vehicle under a constant or scheduled input",
        description="Simulate the full nonlinear model under a constant body wrench, "
                    "constant thruster forces, or a piecewise-constant CSV schedule.",
        epilog="Examples:\n  geoauv simulate odin --start 0,0,0,0,10,0 --duration 20\n"
               "  geoauv simulate odin --wrench 0,0,20,0,0,0 --duration 10 --json\n"
               "  geoauv simulate bluerov2-heavy --thrust 10,10,-10,-10,0,0,0,0 "
               "--out run.csv\n"
               "  geoauv simulate odin --schedule controls.csv   "
               "(columns t,f1,f2,f3,m1,m2,m3)",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("vehicle", help="preset name or vehicle TOML file")
    p.add_argument("--duration", type=float, default=20.0, help="seconds (default 20)")
    p.add_argument("--wrench", help="constant body wrench f1,f2,f3,m1,m2,m3 (N, N·m)")
    p.add_argument("--thrust", help="constant thruster forces u1,...,un (N), clipped to limits")
    p.add_argument("--schedule", help="CSV of a piecewise-constant schedule: t then values")
    p.add_argument("--schedule-kind", choices=["wrench", "thrust"], default="wrench",
                   help="what the schedule's value columns are (default wrench)")
    p.add_argument("--start", default="0,0,0,0,10,0",
                   help="initial pose x,y,z,roll,pitch,yaw (m, degrees); default pitched "
                        "10 degrees: ODIN's righting moment then makes it oscillate")
    p.add_argument("--twist", default="0,0,0,0,0,0", help="initial body twist (m/s, rad/s)")
    p.add_argument("--method", default="rkmk4",
                   help="rkmk4 (fixed step, default) or a solve_ivp method (RK45, DOP853...)")
    p.add_argument("--dt", type=float, default=0.01, help="integration step, s")
    p.add_argument("--record-dt", type=float, default=0.1, help="output interval, s")
    p.add_argument("--out", help="write the trajectory to FILE.csv or FILE.json")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=_cmd_simulate)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code."""
    parser = build_parser()
    verbose = 0
    try:
        args = parser.parse_args(argv)
        verbose = args.verbose
        if not getattr(args, "func", None):
            parser.print_help()
            return EXIT_BAD_INPUT
        return int(args.func(args))
    except SystemExit as exc:  # --help / --version
        return int(exc.code or 0)
    except InfeasibleError as exc:
        _one_line(exc)
        return EXIT_INFEASIBLE
    except MissingDependencyError as exc:
        _one_line(exc)
        return EXIT_BAD_INPUT
    except (GeoauvError, ValueError, OSError) as exc:
        _one_line(exc)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        sys.stderr.write("geoauv: interrupted\n")
        return 130
    except Exception as exc:  # noqa: BLE001 - last line of defence: one line, no traceback
        if verbose >= 2:
            raise
        _one_line(exc, prefix="internal error (rerun with -vv for details)")
        return EXIT_INTERNAL


def _one_line(exc: BaseException, prefix: str = "error") -> None:
    text = " ".join(str(exc).split()) or type(exc).__name__
    sys.stderr.write(f"geoauv: {prefix}: {text}\n")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
