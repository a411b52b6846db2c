"""``geoauv plan``: a chain of kinematic motions to a goal, with its controls."""

from __future__ import annotations

import argparse
import math
from typing import Any

from .._files import check_mission_argument, check_vehicle_argument
from .._validate import MAX_RECORDS, size_text
from ..errors import InputError
from .common import (
    EXAMPLES,
    EXIT_INFEASIBLE,
    EXIT_OK,
    add_input_flags,
    check_input_flags,
    floats,
    input_set_from,
    number,
    print_json,
    progress_printer,
)

__all__ = ["add_parser", "command"]


def add_parser(sub: Any) -> None:
    """Add ``plan`` to the CLI's subparsers.

    Parameters
    ----------
    sub : the action returned by ``add_subparsers`` of the CLI's parser.
    """
    p = sub.add_parser(
        "plan", help="plan a chain of kinematic motions to a goal",
        description="Plan a chain of kinematic motions (integral curves of decoupling "
                    "fields) from a mission file, or from flags.",
        epilog="Examples:\n  geoauv plan examples/missions/odin-pitch-heave.toml\n"
               "  geoauv plan --vehicle odin --axes 3,4,5 --start 0,0,0,0,0,0 "
               "--goal 1.25,0,2.2,0,0,90 --json\n"
               "  geoauv plan --vehicle bluerov2-heavy --failed 5,6,7,8 --goal 1,0,0,0,0,0",
        formatter_class=EXAMPLES)
    p.add_argument("mission", nargs="?", help="mission TOML file")
    p.add_argument("--vehicle", help="preset name or vehicle TOML file")
    add_input_flags(p)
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
    from .run import add_direct_flags

    add_direct_flags(p)
    p.set_defaults(func=command)


def command(args: argparse.Namespace) -> int:
    """Plan from a mission file or from flags; print the chain (or its JSON).

    Parameters
    ----------
    args : the parsed arguments.

    Returns
    -------
    int
        The exit code: 0 feasible, 1 infeasible.
    """
    from .run import direct_flags

    # the arguments and files first: a mistake is answered before the heavy imports
    if args.sample_dt is not None and not (math.isfinite(args.sample_dt)
                                           and args.sample_dt > 0):
        raise InputError(f"--sample-dt: expected a positive finite number (s), "
                         f"found {args.sample_dt:g}")
    polish, fallback = direct_flags(args)
    mission = None
    if args.mission:
        if args.vehicle or args.goal:
            raise InputError("plan: give a MISSION file or --vehicle/--goal flags, not both")
        check_mission_argument(args.mission)
    else:
        if not args.vehicle or not args.goal:
            raise InputError("plan: expected a MISSION file, or --vehicle and --goal")
        check_input_flags(args)
        floats(args.start, 6, "--start", bounded=True)
        floats(args.goal, 6, "--goal", bounded=True)
        check_vehicle_argument(args.vehicle)

    from ..geometry.pose import Pose
    from ..mission import kinematic_plan, load_mission, prepare_flights, refine_plan
    from ..planning import plan

    flown = None
    opt = None
    if args.mission:
        mission = load_mission(args.mission)
    elif polish not in (None, "off") or fallback:
        # the direct method polishes a refined, flown plan: the flags become a mission
        mission = _flags_mission(args)
    if mission is not None:
        say = progress_printer(args)
        if polish is not None or fallback is not None:
            from ..mission.polish import with_direct_options

            mission = with_direct_options(mission, polish, fallback)
        result = kinematic_plan(mission)
        if result.feasible and result.segments:
            prepare_flights(mission, result, say)   # too large: refused before any flight
        if mission.refine.enabled and result.feasible and result.chain is not None:
            # the plan a mission flies: refined against its simulated execution
            if say:
                say("refining the chain against the flown execution")
            result, flown, refinement = refine_plan(mission, result, progress=say)
        elif result.feasible and result.segments:
            from ..mission import fly

            flown = fly(mission, result, progress=say)
        if mission.polish != "off" or mission.fallback:
            from ..mission.polish import optimise
            from ..mission.verdict import judge, judge_infeasible

            verdict = (judge(mission, result, flown) if flown is not None else
                       judge_infeasible(result.reason or "no trajectory"))
            opt = optimise(mission, result, flown, verdict)
        potential, drag = mission.controls.potential, mission.controls.drag
        if args.sample_dt is None:
            args.sample_dt = mission.controls.sample_dt
        if mission.switches is not None:
            args.scaling, args.switches = "few-switch", mission.switches
    else:
        vehicle, inputs, start, goal, options = _flags_problem(args)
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
    if opt is not None:
        data["optimisation"] = opt.to_json()
    if flown is not None:
        data["flown"] = {"final_pose": flown.final_pose,
                         "final_position_error": flown.final_position_error,
                         "final_attitude_error_deg": flown.final_attitude_error_deg,
                         "kinematic_end": Pose(*result.trajectory.end_pose()).to_values()
                         if result.trajectory is not None else None}
    if args.scaling == "few-switch" and result.trajectory is not None:
        from ..mission.few_switch import few_switch_schedules

        if args.switches < 0:
            raise InputError(f"--switches: expected a non-negative integer, found {args.switches}")
        data["few_switch"] = [s.to_json() for s in few_switch_schedules(
            result.vehicle, result.trajectory, result.inputs, args.switches,
            potential=potential)]
    if args.json:
        print_json(data)
    else:
        _print_text(result, flown, data, potential)
    if opt is not None:
        if not args.json:
            print(f"  direct optimisation: {opt.method} plan ({opt.sentence})")
            for note in opt.notes:
                print(f"    {note}")
        return EXIT_OK if result.feasible or opt.method == "direct" else EXIT_INFEASIBLE
    return EXIT_OK if result.feasible else EXIT_INFEASIBLE


def _flags_problem(args: argparse.Namespace) -> tuple[Any, Any, Any, Any, Any]:
    """The planning problem of the flags (``--vehicle``, inputs, ``--start``, ``--goal``,
    ``--scaling``, ``--max-segments``, ``--time-limit``): vehicle, inputs, start, goal
    and planner options."""
    from ..planning import PlanOptions
    from ..vehicle import load_vehicle

    if not args.vehicle or not args.goal:
        raise InputError("plan: expected a MISSION file, or --vehicle and --goal")
    vehicle = load_vehicle(args.vehicle)
    inputs = input_set_from(vehicle, args)
    start = floats(args.start, 6, "--start", bounded=True)
    goal = floats(args.goal, 6, "--goal", bounded=True)
    scaling = "time-optimal" if args.scaling == "few-switch" else args.scaling
    options = PlanOptions(scaling=scaling, time_limit=args.time_limit,
                          max_segments=args.max_segments)
    return vehicle, inputs, start, goal, options


def _flags_mission(args: argparse.Namespace) -> Any:
    """A planner mission from the flags (:func:`_flags_problem`) with the mission
    defaults."""
    from ..geometry.pose import Pose
    from ..mission.spec import Mission

    vehicle, inputs, start, goal, options = _flags_problem(args)
    return Mission(f"{vehicle.name} to {args.goal}", "", vehicle, inputs,
                   Pose.from_values(start, "--start").pair,
                   Pose.from_values(goal, "--goal").pair, list(goal), (), options,
                   switches=args.switches if args.scaling == "few-switch" else None)


def _print_text(result: Any, flown: Any, data: dict[str, Any], potential: str) -> None:
    from .._display import direction, significant
    from ..report.html import displacement_text
    from ..vehicle.model import WRENCH_UNITS

    print(f"{result.vehicle.name}, inputs {result.inputs.label}: "
          + ("feasible" if result.feasible else f"NOT feasible: {result.reason}"))
    for k, seg in enumerate(result.segments):
        f = ", ".join(number(x) for x in direction(seg.field))
        print(f"  {k + 1}. t = {seg.start_time:7.2f} s  {seg.component}: field ({f}), "
              f"{displacement_text(seg.field, seg.displacement)} in "
              f"{number(seg.duration, 's', 3)} ({seg.scaling.kind})")
    if not result.feasible:
        return
    end = result.end_errors
    print(f"  total time {number(result.total_time, 's')}; the chain ends "
          f"{number(end[0], 'm', 3)} and {number(end[1], '°', 3)} from the goal "
          "(kinematic model)")
    for note in result.notes:
        print(f"  note: {note}")
    if flown is not None:
        print(f"  flown (simulated, allocated, discretised): ends "
              f"{number(flown.final_position_error, 'm', 3)} and "
              f"{number(flown.final_attitude_error_deg, '°', 3)} from the goal")
    for k, fs in enumerate(data.get("few_switch", [])):
        print(f"  few-switch {k + 1}: {fs['switchings']} switchings, "
              f"{number(fs['duration'], 's')} vs time-optimal {number(fs['t_optimal'], 's')} "
              f"(gap {number(100 * fs['gap_to_optimal'], '%', 3)}), final error "
              f"{number(fs['final_position_error'], 'm', 2)}, {fs['status']}")
    un = data.get("unattainable", {})
    kept = significant({k: (v, WRENCH_UNITS.get(k, ""))
                        for k, v in (un.get("peak_per_axis") or {}).items()})
    peaks = ", ".join(f"{k} {number(v, WRENCH_UNITS.get(k, ''), 3)}" for k, v in kept.items())
    if peaks:
        print(f"  wrench outside the inputs, peak (potential '{potential}'): {peaks}")
