"""The geoauv command line: a thin layer over the library.

Exit codes: 0 ok, 1 infeasible / limits violated, 2 bad input (one line on stderr,
never a traceback).  ``--json`` prints machine-readable output on stdout only.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from . import __version__
from ._validate import INTEGRATORS, MAX_MAGNITUDE, MAX_RECORDS, MAX_STEPS, check_method, size_text
from .errors import GeoauvError, InfeasibleError, InputError, MissingDependencyError
from .io import check_output_file, finite_json, write_atomically

if TYPE_CHECKING:  # numpy is imported by the commands that need it, not by --help
    import numpy as np

__all__ = ["main"]

EXIT_OK, EXIT_INFEASIBLE, EXIT_BAD_INPUT, EXIT_INTERNAL = 0, 1, 2, 3


#: a number or comma-separated numbers with a leading minus ("-1,0,2,0,0,0", "-2.5e-3"):
#: an option's value, not an option (argparse alone accepts only a single "-1" or "-.5")
_NEGATIVE_NUMBERS = re.compile(
    r"^-(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
    r"(?:\s*,\s*[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)*\s*,?$")


class _Parser(argparse.ArgumentParser):
    """argparse that reports usage errors as one line and exit code 2, and takes values
    with a leading minus (``--goal -1,0,2,0,0,0``) as values."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBERS

    def error(self, message: str) -> None:  # type: ignore[override]
        raise InputError(f"{self.prog}: {message}")


def _floats(text: str, n: int | None, field: str, *, bounded: bool = False) -> list[float]:
    """Comma-separated finite numbers; ``bounded``: of magnitude at most MAX_MAGNITUDE."""
    try:
        values = [float(x) for x in text.replace(" ", "").split(",") if x != ""]
    except ValueError:
        raise InputError(f"{field}: expected comma-separated numbers, found {text!r}") from None
    if n is not None and len(values) != n:
        raise InputError(f"{field}: expected {n} comma-separated numbers, found {len(values)}")
    if not all(math.isfinite(x) for x in values):
        raise InputError(f"{field}: expected finite numbers, found {text!r}")
    if bounded and any(abs(v) > MAX_MAGNITUDE for v in values):
        raise InputError(f"{field}: expected numbers of magnitude at most {MAX_MAGNITUDE:g}, "
                         f"found {text!r}")
    return values


def _ints(text: str, field: str) -> list[int]:
    try:
        return [int(x) for x in text.replace(" ", "").split(",") if x != ""]
    except ValueError:
        raise InputError(f"{field}: expected comma-separated integers, found {text!r}") from None


def _n(x: Any, unit: str = "", digits: int = 4) -> str:
    """A number for people: ``digits`` significant digits, round-off (below 1e-9 of the
    unit) printed as 0, the unit after it ("0.65 N", "30°")."""
    import numpy as np

    from .report.html import fmt

    if isinstance(x, list | tuple | np.ndarray):
        return fmt([0.0 if abs(float(v)) < 1e-9 else float(v) for v in np.ravel(x)], unit or None,
                   digits)
    v = float(x)
    return fmt(0.0 if abs(v) < 1e-9 else v, unit or None, digits)


def _yes(flag: Any) -> str:
    return "yes" if flag is True else "no" if flag is False else str(flag)


_WRENCH_UNITS = {"surge": "N", "sway": "N", "heave": "N", "roll": "N·m", "pitch": "N·m",
                 "yaw": "N·m"}


def _thruster_names(text: str, vehicle: Any) -> str:
    """Input-field labels "T1", "T2" … (1-based thruster numbers) as the thrusters' names."""
    from .report.html import named_thrusters

    return named_thrusters(text, [t.name for t in getattr(vehicle, "thrusters", ())])


def _print_json(data: Any) -> None:
    sys.stdout.write(json.dumps(finite_json(data), indent=2, allow_nan=False) + "\n")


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

    return pose_from_values(_floats(text, 6, field, bounded=True), field)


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
    import numpy as np

    duration, dt, record_dt = args.duration, args.dt, args.record_dt
    for name, v in (("--duration", duration), ("--dt", dt), ("--record-dt", record_dt)):
        if not np.isfinite(v) or not v > 0:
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


def _cmd_simulate(args: argparse.Namespace) -> int:
    import numpy as np

    from .simulation import piecewise_constant, simulate, thruster_input
    from .simulation.export import TRAJECTORY_COLUMNS
    from .simulation.inputs import constant_wrench
    from .vehicle import load_vehicle

    check_method(args.method, "--method")
    _check_simulation_size(args)
    if args.out is not None:
        suffix = Path(args.out).suffix.lower()
        if suffix not in (".csv", ".json"):
            raise InputError(f"--out: expected a .csv or .json file name, found {args.out!r}")
        signature = (",".join(TRAJECTORY_COLUMNS) if suffix == ".csv"
                     else '{"summary": {"vehicle": ').encode()
        check_output_file(args.out, signature=signature, force=args.force)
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
    summary = {"vehicle": vehicle.name, "start_pose": _floats(args.start, 6, "--start"),
               **result.summary()}
    if args.out is not None:
        _write_trajectory(Path(args.out), result, summary)
        summary["output"] = str(args.out)
    if args.json:
        _print_json(summary)
    else:
        start = _floats(args.start, 6, "--start")
        fp, fe, tw = summary["final_position"], summary["final_euler_deg"], summary["final_twist"]
        print(f"vehicle {vehicle.name}: {result.status} ({result.message}), "
              f"method {result.method}, {result.t.size} samples over {_n(args.duration, 's')}")
        print(f"start pose:  x {_n(start[0], 'm')}, y {_n(start[1], 'm')}, "
              f"z {_n(start[2], 'm')}; attitude roll {_n(start[3], '°')}, "
              f"pitch {_n(start[4], '°')}, yaw {_n(start[5], '°')}")
        print(f"final pose:  x {_n(fp[0], 'm')}, y {_n(fp[1], 'm')}, z {_n(fp[2], 'm')}; "
              f"attitude roll {_n(fe[0], '°')}, pitch {_n(fe[1], '°')}, yaw {_n(fe[2], '°')}")
        print(f"final twist: nu ({_n(tw[0])}, {_n(tw[1])}, {_n(tw[2])}) m/s, "
              f"Omega ({_n(np.degrees(tw[3]))}, {_n(np.degrees(tw[4]))}, "
              f"{_n(np.degrees(tw[5]))}) deg/s")
        print(f"max speed {_n(summary['max_speed'], 'm/s')}, max angular speed "
              f"{_n(np.degrees(summary['max_angular_speed']), 'deg/s')}")
        if args.out is not None:
            print(f"trajectory written to {args.out}")
    return EXIT_OK if result.success else EXIT_INFEASIBLE


def _write_trajectory(path: Path, result: Any, summary: dict[str, Any]) -> None:
    import numpy as np

    from .simulation.export import trajectory_table

    if path.suffix.lower() == ".json":
        def write(tmp: Path) -> None:
            table = trajectory_table(result)
            tmp.write_text(json.dumps(finite_json({"summary": summary, "columns": table[0],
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
                terms = [f"{e[k]:+.4g} {names[k]}" for k in range(6) if abs(e[k]) > 1e-12]
                rows.append({"i": i + 1, "j": j + 1, "entry": " ".join(terms) or "0",
                             "vector": [float(x) for x in e]})
    if args.json:
        _print_json({"metric": label, "drag": not args.no_drag, "table": rows})
        return EXIT_OK
    kind = "Levi-Civita" if args.no_drag else "modified (drag) connection"
    print(f"{kind} for {label}: row i, column j holds (i, j) = nabla_(X_i) X_j "
          "(the layout of seed Table 4)")
    print("\n".join(_grid(rows)))
    return EXIT_OK


def _grid(rows: list[dict[str, Any]]) -> list[str]:
    """The 36 entries (i, j) as a 6 × 6 text table, rows i, columns j."""
    cell = {(r["i"], r["j"]): r["entry"] for r in rows}
    width = max([len(v) for v in cell.values()] + [6])
    head = "i \\ j".ljust(6) + " | " + " | ".join(f"X{j}".center(width) for j in range(1, 7))
    out = [head, "-" * len(head)]
    for i in range(1, 7):
        out.append(f"X{i}".ljust(6) + " | "
                   + " | ".join(cell[(i, j)].ljust(width) for j in range(1, 7)))
    return [line.rstrip() for line in out]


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
    if inputs.thrusters is not None:
        print("  input fields: " + ", ".join(
            f"{vehicle.thrusters[k].name} (thruster {k + 1})" for k in inputs.thrusters))
    print(f"  configuration accessible: {_yes(report.accessible)} "
          f"(rank {report.accessibility_rank}"
          + (f", misses {report.accessibility_missing})" if not report.accessible else ")"))
    print(f"  small-time locally configuration controllable: {report.stlcc_verdict}")
    for b in report.bad_products:          # the ones that decide, by name
        if not b.neutralised:
            print(f"    bad symmetric product {_thruster_names(b.name, vehicle)} "
                  f"(degree {b.degree}): NOT neutralised")
    fine: dict[int, int] = {}
    for b in report.bad_products:
        if b.neutralised:
            fine[b.degree] = fine.get(b.degree, 0) + 1
    for degree, count in sorted(fine.items()):
        print(f"    {count} bad symmetric product(s) of degree {degree}: neutralised "
              "(--json lists them)")
    kin = report.kinematically_controllable
    print(f"  kinematically controllable (Prop. 4.1): {_yes(kin)} (rank {report.kinematic_rank}"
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
              " (residuals, N or N·m per unit field: "
              + ", ".join(f"{k} {_n(v, '', 3)}" for k, v in chk["residual"].items()) + ")")
    return EXIT_OK


# ---------------------------------------------------------------------------
# plan
# ---------------------------------------------------------------------------
def _cmd_plan(args: argparse.Namespace) -> int:
    import numpy as np

    from .mission import kinematic_plan, load_mission, refine_plan
    from .planning import PlanOptions, plan, pose_to_values
    from .vehicle import load_vehicle

    flown = None
    if args.sample_dt is not None and not (np.isfinite(args.sample_dt) and args.sample_dt > 0):
        raise InputError(f"--sample-dt: expected a positive finite number (s), "
                         f"found {args.sample_dt:g}")
    if args.mission:
        if args.vehicle or args.goal:
            raise InputError("plan: give a MISSION file or --vehicle/--goal flags, not both")
        mission = load_mission(args.mission)
        result = kinematic_plan(mission)
        if mission.refine.enabled and result.feasible and result.chain is not None:
            # the plan a mission flies: refined against its simulated execution
            result, flown, refinement = refine_plan(mission, result)
        elif result.feasible and result.segments:
            from .mission import fly

            flown = fly(mission, result)
        potential, drag = mission.controls.potential, mission.controls.drag
        if args.sample_dt is None:
            args.sample_dt = mission.controls.sample_dt
        if mission.switches is not None:
            args.scaling, args.switches = "few-switch", mission.switches
    else:
        if not args.vehicle or not args.goal:
            raise InputError("plan: expected a MISSION file, or --vehicle and --goal")
        vehicle = load_vehicle(args.vehicle)
        inputs = _input_args(vehicle, args)
        start = _floats(args.start, 6, "--start", bounded=True)
        goal = _floats(args.goal, 6, "--goal", bounded=True)
        scaling = "time-optimal" if args.scaling == "few-switch" else args.scaling
        options = PlanOptions(scaling=scaling, time_limit=args.time_limit,
                              max_segments=args.max_segments)
        result = plan(vehicle, start, goal, inputs, options=options)
        potential, drag = args.potential, "mean"
    if args.sample_dt is None:
        args.sample_dt = 0.1
    samples = float(result.total_time or 0.0) / args.sample_dt
    if samples > MAX_RECORDS:
        raise InputError(f"--sample-dt: expected at most {MAX_RECORDS:,} control samples, "
                         f"found {result.total_time:g} s / {args.sample_dt:g} s = "
                         f"{samples:.3g} samples (about {size_text(samples * 8 * 64)}); "
                         "raise --sample-dt")
    data = result.to_json(sample_dt=args.sample_dt, potential=potential, drag=drag)
    if flown is not None:
        data["flown"] = {"final_pose": flown.final_pose,
                         "final_position_error": flown.final_position_error,
                         "final_attitude_error_deg": flown.final_attitude_error_deg,
                         "kinematic_end": pose_to_values(result.trajectory.end_pose())
                         if result.trajectory is not None else None}
    if args.scaling == "few-switch" and result.trajectory is not None:
        from .mission.few_switch import few_switch_schedules

        if args.switches < 0:
            raise InputError(f"--switches: expected a non-negative integer, found {args.switches}")
        data["few_switch"] = [s.to_json() for s in few_switch_schedules(
            result.vehicle, result.trajectory, result.inputs, args.switches,
            potential=potential)]
    if args.json:
        _print_json(data)
    else:
        from .report.html import displacement_text

        print(f"{result.vehicle.name}, inputs {result.inputs.label}: "
              + ("feasible" if result.feasible else f"NOT feasible: {result.reason}"))
        for k, seg in enumerate(result.segments):
            f = ", ".join(_n(x) for x in seg.field)
            print(f"  {k + 1}. t = {seg.start_time:7.2f} s  {seg.component}: field ({f}), "
                  f"{displacement_text(seg.field, seg.displacement)} in "
                  f"{_n(seg.duration, 's', 3)} ({seg.scaling.kind})")
        if result.feasible:
            print(f"  total time {_n(result.total_time, 's')}, final pose error "
                  f"{_n(result.final_pose_error, '', 3)} (SE(3) log norm, m and rad)")
            for note in result.notes:
                print(f"  note: {note}")
            if flown is not None:
                print(f"  flown (simulated, allocated, discretised): ends "
                      f"{flown.final_position_error:.3g} m and "
                      f"{flown.final_attitude_error_deg:.3g}° from the goal")
            for k, fs in enumerate(data.get("few_switch", [])):
                print(f"  few-switch {k + 1}: {fs['switchings']} switchings, "
                      f"{_n(fs['duration'], 's')} vs time-optimal {_n(fs['t_optimal'], 's')} "
                      f"(gap {100 * fs['gap_to_optimal']:.1f} %), final error "
                      f"{_n(fs['final_position_error'], 'm', 2)}, {fs['status']}")
            un = data.get("unattainable", {})
            if un.get("max_norm", 0.0) > 1e-9:
                peaks = ", ".join(f"{k} {_n(v, _WRENCH_UNITS.get(k, ''), 3)}"
                                  for k, v in un["peak_per_axis"].items() if v > 1e-9)
                print(f"  wrench outside the inputs, peak (potential '{potential}'): {peaks}")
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
                    "constant thruster forces, or a piecewise-constant CSV schedule.\n\n"
                    "--out FILE: an existing FILE is overwritten only if geoauv wrote it (a "
                    "trajectory CSV/JSON);\nanything else is refused (exit 2) unless "
                    "--force is given, and a folder never is.",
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
    p.add_argument("--start", default="0,0,0,0,0,0",
                   help="initial pose x,y,z,roll,pitch,yaw (m, degrees); default level at "
                        "the origin (e.g. 0,0,0,0,10,0 starts pitched 10 degrees: ODIN's "
                        "righting moment then makes it oscillate)")
    p.add_argument("--twist", default="0,0,0,0,0,0", help="initial body twist (m/s, rad/s)")
    p.add_argument("--method", default="rkmk4",
                   help="rkmk4 (fixed step, default) or a solve_ivp method: "
                        + ", ".join(INTEGRATORS[1:]))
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
    p.add_argument("--sample-dt", type=float, default=None,
                   help="control sampling step, s (default: the mission's [controls] "
                        "sample_dt, else 0.1)")
    p.add_argument("--time-limit", type=float, default=None,
                   help="optional wall-clock cap of the search, s (default none: the "
                        "search is bounded by work, so the same input gives the same plan)")
    p.add_argument("--max-segments", type=int, default=8, help="longest chain searched")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd_plan)

    from .report.commands import add_run_parsers
    from .study.commands import add_montecarlo_parser

    add_run_parsers(sub, _Parser)
    add_montecarlo_parser(sub, _Parser)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code.

    Python warnings (numpy's floating-point RuntimeWarnings and the like) never reach
    stderr: a problem they point at shows up as a result or an error of its own.  With
    ``-v`` they are shown.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return _main(argv)


def _main(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    verbose = 0
    try:
        args = parser.parse_args(argv)
        verbose = args.verbose
        if verbose >= 1:            # restored when main's warning context ends
            warnings.simplefilter("default")
        if not getattr(args, "func", None):
            parser.print_help(sys.stderr)
            sys.stderr.write("geoauv: error: expected a COMMAND (see the list above)\n")
            return EXIT_BAD_INPUT
        import numpy as np  # only once a command runs: `geoauv --help` stays fast

        with np.errstate(all="warn" if verbose >= 1 else "ignore"):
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
    except MemoryError:
        if verbose >= 2:
            raise
        sys.stderr.write("geoauv: error: out of memory: the request is too large for this "
                         "machine (smaller sizes, durations or sample counts)\n")
        return EXIT_BAD_INPUT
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
