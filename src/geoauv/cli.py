"""The geoauv command line: a thin layer over the library.

Exit codes: 0 ok, 1 infeasible / limits violated, 2 bad input (one line on stderr,
never a traceback).  ``--json`` prints machine-readable output on stdout only.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from . import __version__
from .errors import GeoauvError, InfeasibleError, InputError, MissingDependencyError

if TYPE_CHECKING:  # numpy is imported by the commands that need it, not by --help
    import numpy as np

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
    if not all(math.isfinite(x) for x in values):
        raise InputError(f"{field}: expected finite numbers, found {text!r}")
    return values


def _ints(text: str, field: str) -> list[int]:
    try:
        return [int(x) for x in text.replace(" ", "").split(",") if x != ""]
    except ValueError:
        raise InputError(f"{field}: expected comma-separated integers, found {text!r}") from None


def _json_safe(data: Any) -> Any:
    """``data`` with every non-finite float replaced by None (JSON null): a diverged run's
    summary (e.g. an infinite speed) still prints as valid JSON."""
    if isinstance(data, float):
        return data if math.isfinite(data) else None
    if isinstance(data, dict):
        return {k: _json_safe(v) for k, v in data.items()}
    if isinstance(data, list | tuple):
        return [_json_safe(v) for v in data]
    return data


def _print_json(data: Any) -> None:
    sys.stdout.write(json.dumps(_json_safe(data), indent=2, allow_nan=False) + "\n")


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
    from .planning.api import pose_from_values

    return pose_from_values(_floats(text, 6, field), field)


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
    import numpy as np

    from .simulation.export import trajectory_table

    if path.suffix.lower() == ".json":
        def write(tmp: Path) -> None:
            table = trajectory_table(result)
            tmp.write_text(json.dumps(_json_safe({"summary": summary, "columns": table[0],
                                                  "rows": table[1].tolist()}),
                                      allow_nan=False))
    elif path.suffix.lower() == ".csv":
        def write(tmp: Path) -> None:
            header, rows = trajectory_table(result)
            np.savetxt(tmp, rows, delimiter=",", header=",".join(header), comments="",
                       fmt="%.10g")
    else:
        raise InputError(f"--out: expected a .csv or .json file name, found {path.name}")
    write_atomically(path, write)



# ---------------------------------------------------------------------------
# connection / analyze
# ---------------------------------------------------------------------------
def _cmd_connection(args: argparse.Namespace) -> int:
    import numpy as np

    from .geometry.connection import connection_table
    from .vehicle import load_vehicle

    names = ["X1", "X2", "X3", "X4", "X5", "X6"]
    if args.vehicle == "symbolic" or args.symbolic:
        from ._optional import require

        sympy = require("sympy", "geoauv connection --symbolic", "exact")
        if args.vehicle == "symbolic":
            m1, m2, m3, j1, j2, j3 = sympy.symbols("m1 m2 m3 j1 j2 j3", positive=True)
            metric = sympy.diag(m1, m2, m3, j1, j2, j3)
            drag = list(sympy.symbols("D1:7", positive=True))
            label = "symbolic diagonal metric diag(m1, m2, m3, j1, j2, j3)"
        else:
            vehicle = load_vehicle(args.vehicle)
            metric = sympy.Matrix(6, 6, [sympy.nsimplify(repr(float(x)), rational=True)
                                         for x in vehicle.metric.ravel()])
            drag = [sympy.nsimplify(repr(float(x)), rational=True)
                    for x in vehicle.quadratic_damping.at_zero_speed()]
            label = f"{vehicle.name} (exact decimals of its data)"
        table = connection_table(metric, drag=None if args.no_drag else drag)
        rows = []
        for i in range(6):
            for j in range(6):
                entry = sympy.simplify(table[i][j])
                expr = sum((entry[k] * sympy.Symbol(names[k]) for k in range(6)), sympy.S(0))
                rows.append({"i": i + 1, "j": j + 1, "entry": sympy.sstr(sympy.simplify(expr))})
    else:
        vehicle = load_vehicle(args.vehicle)
        drag_v = None if args.no_drag else vehicle.quadratic_damping.at_zero_speed()
        table = connection_table(vehicle.metric, drag=drag_v)
        label = vehicle.name
        rows = []
        for i in range(6):
            for j in range(6):
                e = np.asarray(table[i][j])
                terms = [f"{e[k]:+.6g} {names[k]}" for k in range(6) if abs(e[k]) > 1e-12]
                rows.append({"i": i + 1, "j": j + 1, "entry": " ".join(terms) or "0",
                             "vector": [float(x) for x in e]})
    if args.json:
        _print_json({"metric": label, "drag": not args.no_drag, "table": rows})
        return EXIT_OK
    kind = "Levi-Civita" if args.no_drag else "modified (drag) connection"
    print(f"{kind}: (i, j) = nabla_(X_i) X_j for {label} (seed Table 4)")
    for r in rows:
        print(f"({r['i']}, {r['j']})  {r['entry']}")
    return EXIT_OK


def _input_args(vehicle: Any, args: argparse.Namespace) -> Any:
    from .analysis import input_set

    given = [x is not None for x in (args.axes, args.thrusters, args.failed)]
    if sum(given) > 1:
        raise InputError("inputs: expected one of --axes, --thrusters, --failed")
    if args.axes is not None:
        return input_set(vehicle, axes=_ints(args.axes, "--axes"))
    if args.thrusters is not None:
        return input_set(vehicle, thrusters=_ints(args.thrusters, "--thrusters"))
    if args.failed is not None:
        return input_set(vehicle, failed=_ints(args.failed, "--failed"))
    return input_set(vehicle, thrusters=list(range(1, vehicle.n_thrusters + 1)))


def _cmd_analyze(args: argparse.Namespace) -> int:
    import numpy as np

    from .analysis import controllability, decoupling_fields
    from .vehicle import load_vehicle

    vehicle = load_vehicle(args.vehicle)
    inputs = _input_args(vehicle, args)
    exact: bool | str = "auto" if args.exact is None else args.exact == "yes"
    result = decoupling_fields(vehicle, inputs, exact=exact)
    report = controllability(vehicle.metric, inputs, result.spans())
    out: dict[str, Any] = {"vehicle": vehicle.name, "controllability": report.to_json(),
                           "decoupling": result.to_json()}
    if args.check is not None:
        twist = np.array(_floats(args.check, 6, "--check"))
        res = result.residual(twist)
        out["check"] = {"twist": list(twist), "decoupling": result.is_decoupling(twist),
                        "residual": res}
    if args.json:
        _print_json(out)
        return EXIT_OK
    print(f"{vehicle.name}, inputs {inputs.label} (rank {inputs.rank}; "
          f"missing wrench directions: {inputs.missing_axes_text()})")
    print(f"  configuration accessible: {report.accessible} (rank {report.accessibility_rank}"
          + (f", misses {report.accessibility_missing})" if not report.accessible else ")"))
    print(f"  small-time locally configuration controllable: {report.stlcc_verdict}")
    for b in report.bad_products:
        print(f"    bad symmetric product {b.name} (degree {b.degree}): "
              f"{'neutralised' if b.neutralised else 'NOT neutralised'}")
    kin = report.kinematically_controllable
    print(f"  kinematically controllable (Prop. 4.1): {kin} (rank {report.kinematic_rank}"
          + (f", misses {report.kinematic_missing})" if not kin else ")"))
    mode = "exact" if result.exact else f"numeric, tol {result.tolerance:g}"
    print(f"  decoupling vector fields ({mode}), V = sum v_i X_i:")
    if not result.components:
        print("    none")
    for c in result.components:
        print(f"    - {c.name}: dimension {c.dimension}")
        for e in c.equations:
            print(f"        {e}")
        if c.signs is not None:
            print(f"        one-sided: {c.one_sided}; allowed sign patterns {list(c.signs)}")
    for note in result.notes:
        print(f"  note: {note}")
    if args.check is not None:
        chk = out["check"]
        print(f"  check {args.check}: {'decoupling' if chk['decoupling'] else 'NOT decoupling'}"
              f" (residuals: " + ", ".join(f"{k} {v:.3g}" for k, v in chk["residual"].items())
              + ")")
    return EXIT_OK


# ---------------------------------------------------------------------------
# plan
# ---------------------------------------------------------------------------
def _cmd_plan(args: argparse.Namespace) -> int:
    from .planning import PlanOptions, load_mission, plan, plan_mission
    from .vehicle import load_vehicle

    if args.mission:
        if args.vehicle or args.goal:
            raise InputError("plan: give a MISSION file or --vehicle/--goal flags, not both")
        mission = load_mission(args.mission)
        result = plan_mission(mission)
        potential, drag = mission.controls["potential"], mission.controls["drag"]
        if mission.switches is not None:
            args.scaling, args.switches = "few-switch", mission.switches
    else:
        if not args.vehicle or not args.goal:
            raise InputError("plan: expected a MISSION file, or --vehicle and --goal")
        vehicle = load_vehicle(args.vehicle)
        inputs = _input_args(vehicle, args)
        start = _floats(args.start, 6, "--start")
        goal = _floats(args.goal, 6, "--goal")
        scaling = "time-optimal" if args.scaling == "few-switch" else args.scaling
        options = PlanOptions(scaling=scaling, time_budget=args.time_budget,
                              max_segments=args.max_segments)
        result = plan(vehicle, start, goal, inputs, options=options)
        potential, drag = args.potential, "mean"
    data = result.to_json(sample_dt=args.sample_dt, potential=potential, drag=drag)
    if args.scaling == "few-switch" and result.trajectory is not None:
        from .planning.limits import few_switch_schedules

        if args.switches < 0:
            raise InputError(f"--switches: expected a non-negative integer, found {args.switches}")
        data["few_switch"] = few_switch_schedules(result.vehicle, result.trajectory,
                                                  result.inputs, args.switches,
                                                  potential=potential)
    if args.json:
        _print_json(data)
    else:
        print(f"{result.vehicle.name}, inputs {result.inputs.label}: "
              + ("feasible" if result.feasible else "NOT feasible"))
        if not result.feasible:
            print(f"  reason: {result.reason}")
        for k, seg in enumerate(result.segments):
            f = ", ".join(f"{x:.4g}" for x in seg.field)
            print(f"  {k + 1}. t = {seg.start_time:7.2f} s  {seg.component}: field ({f}), "
                  f"displacement {seg.displacement:.4g}, duration {seg.duration:.3g} s "
                  f"({seg.scaling.kind})")
        if result.feasible:
            print(f"  total time {result.total_time:.3f} s, final pose error "
                  f"{result.final_pose_error:.3g}")
            for note in result.notes:
                print(f"  note: {note}")
            for k, fs in enumerate(data.get("few_switch", [])):
                print(f"  few-switch {k + 1}: {fs['switchings']} switchings, "
                      f"{fs['duration']:.3f} s vs time-optimal {fs['t_optimal']:.3f} s "
                      f"(gap {100 * fs['gap_to_optimal']:.1f} %), final error "
                      f"{fs['final_position_error']:.2g} m, {fs['status']}")
            un = data.get("unattainable", {})
            if un.get("max_norm", 0.0) > 1e-9:
                peaks = ", ".join(f"{k} {v:.3g}" for k, v in un["peak_per_axis"].items()
                                  if v > 1e-9)
                print(f"  wrench outside the inputs (potential '{potential}'): {peaks}")
    return EXIT_OK if result.feasible else EXIT_INFEASIBLE

# ---------------------------------------------------------------------------
# parser
# ---------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="geoauv",
        description="Geometric control of underwater vehicles: model, analyse, plan, "
                    "actuate and simulate on SE(3).",
        epilog="Examples:\n  geoauv demo\n  geoauv vehicles\n  geoauv show odin\n"
               "  geoauv analyze odin --axes 3,4,5\n"
               "  geoauv plan --vehicle odin --axes 3,4,5 --goal 1.25,0,2.2,0,0,90\n"
               "  geoauv run examples/missions/odin-pitch-heave.toml --out out\n"
               "  geoauv montecarlo examples/missions/odin-heave.toml --samples 1000\n"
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

    p = sub.add_parser(
        "connection", help="print the connection table nabla_(X_i) X_j (seed Table 4)",
        description="Print the table of covariant derivatives of the basis fields X1..X6 "
                    "for the modified (drag) connection, or the Levi-Civita one.",
        epilog="Examples:\n  geoauv connection odin\n  geoauv connection symbolic\n"
               "  geoauv connection odin --symbolic --json",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("vehicle", help="preset, vehicle file, or 'symbolic' (diag(m1..j3))")
    p.add_argument("--symbolic", action="store_true", help="exact arithmetic (sympy)")
    p.add_argument("--no-drag", action="store_true", help="the Levi-Civita connection")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd_connection)

    def input_flags(q: argparse.ArgumentParser) -> None:
        q.add_argument("--axes", help="available body axes, 1-based, e.g. 3,4,5")
        q.add_argument("--thrusters", help="working thrusters, 1-based numbers")
        q.add_argument("--failed", help="failed thrusters, 1-based numbers")

    p = sub.add_parser(
        "analyze", help="controllability and decoupling vector fields of an input set",
        description="Controllability verdicts (accessibility, STLCC sufficient condition "
                    "with its bad symmetric products, kinematic controllability) and the "
                    "complete set of decoupling vector fields of an input set.",
        epilog="Examples:\n  geoauv analyze odin --axes 3,4,5\n"
               "  geoauv analyze bluerov2-heavy --failed 1,2 --json\n"
               "  geoauv analyze odin --axes 3,4,5 --check 0,0,1,0,0,0",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("vehicle", help="preset name or vehicle TOML file")
    input_flags(p)
    p.add_argument("--exact", choices=["yes", "no"], help="force exact or numeric arithmetic")
    p.add_argument("--check", help="is this twist v1,...,v6 decoupling? prints the residual")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd_analyze)

    p = sub.add_parser(
        "plan", help="plan a chain of kinematic motions to a goal",
        description="Plan a chain of kinematic motions (integral curves of decoupling "
                    "fields) from a mission file, or from flags.",
        epilog="Examples:\n  geoauv plan examples/missions/odin-pitch-heave.toml\n"
               "  geoauv plan --vehicle odin --axes 3,4,5 --start 0,0,0,0,0,0 "
               "--goal 1.25,0,2.2,0,0,90 --json\n"
               "  geoauv plan --vehicle bluerov2-heavy --failed 5,6,7,8 --goal 1,0,0,0,0,0",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("mission", nargs="?", help="mission TOML file")
    p.add_argument("--vehicle", help="preset name or vehicle TOML file")
    input_flags(p)
    p.add_argument("--start", default="0,0,0,0,0,0", help="x,y,z,roll,pitch,yaw (m, degrees)")
    p.add_argument("--goal", help="x,y,z,roll,pitch,yaw (m, degrees)")
    p.add_argument("--scaling", default="cubic",
                   choices=["cubic", "quintic", "time-optimal", "few-switch"],
                   help="rest-to-rest time scaling of each motion; few-switch also reports "
                        "a piecewise-constant thrust schedule per motion with at most "
                        "--switches switchings against the time-optimal one")
    p.add_argument("--switches", type=int, default=3, help="switchings for few-switch")
    p.add_argument("--potential", default="full", choices=["full", "in-span", "off"],
                   help="compensation of gravity and buoyancy in the controls")
    p.add_argument("--sample-dt", type=float, default=0.1, help="control sampling step, s")
    p.add_argument("--time-budget", type=float, default=5.0, help="search budget, s")
    p.add_argument("--max-segments", type=int, default=8, help="longest chain searched")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd_plan)

    from .report.commands import add_run_parsers
    from .study.commands import add_montecarlo_parser

    add_run_parsers(sub, _Parser)
    add_montecarlo_parser(sub, _Parser)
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
    except BrokenPipeError:
        # the reader went away (e.g. `geoauv show odin | head`): stop quietly
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        except OSError:
            pass
        return EXIT_OK
    except MissingDependencyError as exc:
        _one_line(exc)
        return EXIT_BAD_INPUT
    except (GeoauvError, OSError) as exc:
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
