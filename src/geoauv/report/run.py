"""Run a mission end to end and write its folder of results.

:func:`run_mission` chains the pipeline: load the mission file → plan → dynamic
controls (the mission's potential and drag options) → thrust allocation on the working
thrusters, within their limits → sample-and-hold steps of the forces → simulation of
the full nonlinear model driven by those forces (clipped to the limits, so saturation
and the out-of-span parts the thrusters cannot give show up in the motion) → comparison
of the planned and simulated motion.

The output folder holds ``summary.json``, ``planned.csv``, ``simulated.csv``,
``thrusters.csv`` / ``thrusters.json`` (thrust, command and PWM per thruster, the
export format of :mod:`geoauv.actuation.export`), ``allocation.json``, the figures
(``wrench.png``, ``pose.png``, ``thrusters.png``, ``path3d.png``) and a self-contained
``report.html``.  Everything is built in a temporary sibling folder that replaces the
output folder only at the end: a failure leaves the output folder as it was.

After the plan ends (``total_time``) the thrusters hold the forces that give the
plan's rest wrench (the potential compensation at the goal, zero when the potential
policy is "off") for the mission's ``simulation.extra_time``.

Conventions: docs/conventions.md (NED, body twists/wrenches, ZYX Euler for display).
"""

from __future__ import annotations

import csv
import json
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InfeasibleError
from ..geometry.rotations import euler_from_rotation, quaternion_from_rotation
from ..io import build_then_replace, replace_directory
from ..io import finite_json as _finite

__all__ = ["POSITION_TOLERANCE", "RUN_FILES", "MissionSchedule", "mission_schedule",
           "run_mission", "replace_directory"]

Array = NDArray[np.float64]
Progress = Callable[[str], None] | None

#: m: a simulated final position farther than this from the goal fails the run (exit 1).
POSITION_TOLERANCE = 0.1
#: share of a thrust limit by which a time-optimal profile may graze it (grid effect)
SATURATION_TOLERANCE = 0.02

#: The files a feasible run writes (an infeasible one without a trajectory writes the
#: first two only).
RUN_FILES = ("summary.json", "report.html", "planned.csv", "simulated.csv", "thrusters.csv",
             "thrusters.json", "allocation.json", "wrench.png", "pose.png", "thrusters.png",
             "path3d.png")

_POSE_HEADER = ["t", "x", "y", "z", "roll_deg", "pitch_deg", "yaw_deg", "qw", "qx", "qy",
                "qz", "nu1", "nu2", "nu3", "omega1", "omega2", "omega3"]


# ---------------------------------------------------------------------------- helpers
def _say(progress: Progress, text: str) -> None:
    if progress is not None:
        progress(text)


def _angle_deg(r_a: Array, r_b: Array) -> float:
    """Rotation angle (degrees) of r_aᵀ r_b."""
    from ..geometry.so3 import rotation_angle

    return float(np.degrees(rotation_angle(r_a, r_b)))


def _pose6(positions: Array, rotations: Array) -> Array:
    """(n, 6): x, y, z (m), roll, pitch, yaw (degrees)."""
    return np.column_stack([positions, np.degrees(euler_from_rotation(rotations))])


def _write_pose_csv(path: Path, t: Array, positions: Array, rotations: Array,
                    twists: Array) -> None:
    euler = np.degrees(euler_from_rotation(rotations))
    quat = quaternion_from_rotation(rotations)
    data = np.column_stack([t, positions, euler, quat, twists])
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(_POSE_HEADER)
        for row in data:
            w.writerow([repr(float(x)) for x in row])


def _write_json(path: Path, doc: Any) -> None:
    with open(path, "w", encoding="utf-8") as fh:
        json.dump(_finite(doc), fh, indent=1, allow_nan=False)
        fh.write("\n")


def planned_motion(plan: Any, t: Any) -> dict[str, Array]:
    """The plan sampled at times t (n,) s; after its end it rests at the final pose."""
    tt = np.asarray(t, dtype=float)
    total = float(plan.total_time)
    s = plan.trajectory.sample(np.minimum(tt, total))
    tw = np.array(s["twists"], dtype=float)
    tw[tt > total] = 0.0
    return {"t": tt, "positions": np.asarray(s["positions"], dtype=float),
            "rotations": np.asarray(s["rotations"], dtype=float), "twists": tw}


# ---------------------------------------------------------------------------- the run
def run_mission(mission_path: str | os.PathLike[str], out_dir: str | os.PathLike[str], *,
                progress: Progress = None, feedback: bool = False) -> dict[str, Any]:
    """Plan, allocate, simulate and report one mission; returns the summary dict.

    Parameters
    ----------
    mission_path : a mission TOML file (docs/mission-format.md).
    out_dir : the output folder (created, or replaced as a whole at the end).
    progress : optional callable receiving one short line per stage.
    feedback : also simulate the schedule with SE(3) PD feedback around the plan
        (:mod:`geoauv.study.feedback`, bandwidth 0.5 rad/s) and report its errors beside
        the open-loop ones under ``summary["feedback"]`` (``ok`` stays the open-loop
        verdict; the files show the open-loop run).

    Returns
    -------
    dict
        The content of ``summary.json``: ``mission``, ``vehicle``, ``feasible``,
        ``reason``, ``ok`` (feasible, simulation succeeded, no saturation and the final
        position within :data:`POSITION_TOLERANCE`), ``problems``, ``segments``,
        ``total_time`` (s), ``final_position_error`` (m), ``final_attitude_error``
        (degrees), ``max_tracking_deviation`` (m), ``saturations``, ``unattainable``,
        ``energy`` (N²·s), ``planner_final_pose_error``, ``files`` …

    Raises
    ------
    MissionError / InputError
        for a malformed mission (nothing is written).
    """
    from ..planning import load_mission, plan_mission

    started = time.perf_counter()
    path = Path(mission_path)
    _say(progress, f"loading mission {path}")
    mission = load_mission(path)
    _say(progress, f"planning {mission.name} ({mission.vehicle.name}, {mission.inputs.label})")
    plan = plan_mission(mission)
    result = _compute(mission, plan, progress, feedback=feedback)
    result["summary"]["mission_file"] = str(path)

    def build(tmp: Path) -> dict[str, Any]:
        _say(progress, "writing results")
        return _write_outputs(tmp, mission, plan, result, progress, started)

    summary = build_then_replace(out_dir, build, command="run")
    _say(progress, f"done: {Path(out_dir)} ({'ok' if summary['ok'] else 'not ok'})")
    return summary


def _compute(mission: Any, plan: Any, progress: Progress, feedback: bool = False
             ) -> dict[str, Any]:
    """Everything but the files: controls, allocation, schedule, simulation, metrics."""
    from ..actuation import command_schedule, thrust_squared_integral
    from ..simulation import simulate, thruster_input

    v = mission.vehicle
    ct, sim_opts = mission.controls, mission.simulation
    goal_r, goal_b = plan.goal
    summary: dict[str, Any] = {
        "mission": mission.name,
        "description": mission.description,
        "vehicle": v.name,
        "inputs": mission.inputs.label,
        "feasible": bool(plan.feasible),
        "reason": plan.reason,
        "ok": False,
        "problems": [],
        "segments": [s.to_json() for s in plan.segments],
        "total_time": float(plan.total_time),
        "extra_time": float(sim_opts.get("extra_time", 0.0)),
        "start": [float(x) for x in _pose_values(plan.start)],
        "goal": [float(x) for x in plan.goal_values],
        "planner_final_pose_error": float(plan.final_pose_error),
        "final_position_error": None,
        "final_attitude_error": None,
        "max_tracking_deviation": None,
        "saturations": [],
        "allocation_status": None,
        "unattainable": None,
        "energy": None,
        "simulation": None,
        "controls": {k: ct[k] for k in ("potential", "drag", "on_unattainable", "sample_dt")},
    }
    out: dict[str, Any] = {"summary": summary, "ran": False}
    if plan.trajectory is None or not plan.segments:
        summary["problems"].append(f"infeasible: {plan.reason or 'no trajectory'}")
        return out

    _say(progress, f"controls (potential {ct['potential']}, drag {ct['drag']})")
    try:
        sched = mission_schedule(mission, plan, progress=progress)
    except InfeasibleError as exc:
        summary["feasible"] = False
        summary["reason"] = str(exc)
        summary["problems"].append(f"infeasible: {exc}")
        return out
    controls, alloc = sched.controls, sched.allocation
    summary["unattainable"] = controls.unattainable_summary()
    step = sched.step
    tg, fg, duration = sched.t, sched.forces, sched.duration
    lo, hi = v.thrust_limits
    produced = np.clip(fg, lo, hi)
    schedule = command_schedule(v, tg, fg)

    _say(progress, f"simulating {duration:g} s (dt {sim_opts['dt']:g} s, {sim_opts['method']})")
    control = thruster_input(v.thruster_matrix, fg, tg, limits=v.thrust_limits)
    sim = simulate(v, duration, control, initial_pose=plan.start, dt=sim_opts["dt"],
                   method=sim_opts["method"])
    _say(progress, f"simulation {sim.status}: {sim.message}")

    planned = planned_motion(plan, sim.t)
    dev = np.linalg.norm(planned["positions"] - sim.positions, axis=1)
    pos_err = float(np.linalg.norm(sim.positions[-1] - goal_b))
    att_err = _angle_deg(goal_r, sim.rotations[-1])
    per, tot = thrust_squared_integral(tg, produced, hold=True, end=duration)
    summary.update({
        "final_position": [float(x) for x in sim.positions[-1]],
        "final_euler_deg": [float(x) for x in np.degrees(euler_from_rotation(sim.rotations[-1]))],
        "final_position_error": pos_err,
        "final_attitude_error": att_err,
        "max_tracking_deviation": float(dev.max()),
        "max_tracking_deviation_time": float(sim.t[int(np.argmax(dev))]),
        "saturations": [s.to_json() for s in alloc.saturations],
        "allocation_status": alloc.status,
        "allocation_max_residual": alloc.max_residual,
        "energy": _energy(v, tg, produced, duration, tot, per, schedule.names),
        "schedule": {"step": step, "mode": sched.mode, "steps": int(tg.size)},
        "simulation": {"status": sim.status, "message": sim.message, "method": sim.method,
                       "dt": float(sim_opts["dt"]), "duration": duration,
                       "samples": int(sim.t.size)},
        "position_tolerance": POSITION_TOLERANCE,
    })
    problems = summary["problems"]
    if not plan.feasible:
        problems.append(f"infeasible: {plan.reason}")
    if sim.status != "success":
        problems.append(f"simulation {sim.status}: {sim.message}")
    # A time-optimal profile rides the thrust limits and, between its grid nodes, grazes
    # them by a fraction of a newton; a few-switch run executes its own schedule (within
    # the limits by construction).  Saturations count when they exceed this share of the
    # limit, or always for polynomial plans.
    few = getattr(mission, "switches", None) is not None
    timed = any(seg.scaling.kind == "time-optimal" for seg in plan.segments)
    share = 1.0 if few else (SATURATION_TOLERANCE if timed else 0.0)
    serious = [x for x in alloc.saturations if x.excess > share * max(1e-12, abs(x.limit))]
    summary["saturation_tolerance"] = share
    if serious:
        problems.append(f"{len(serious)} thruster saturation interval(s)")
    if alloc.status == "unattainable" and serious:
        problems.append(f"allocation cannot produce the requested wrench (max residual "
                        f"{alloc.max_residual:.3g})")
    if not pos_err <= POSITION_TOLERANCE:
        problems.append(f"final position {pos_err:.3g} m from the goal "
                        f"(tolerance {POSITION_TOLERANCE:g} m)")
    summary["ok"] = bool(plan.feasible and sim.status == "success" and not serious
                         and pos_err <= POSITION_TOLERANCE)
    if feedback:
        summary["feedback"] = _feedback_run(mission, plan, sched, progress, pos_err, att_err,
                                            float(dev.max()), sim.status)
    out.update({"ran": True, "controls": controls, "allocation": alloc, "tg": tg, "fg": fg,
                "produced": produced, "schedule": schedule, "sim": sim, "planned": planned,
                "deviation": dev})
    return out


@dataclass(frozen=True)
class MissionSchedule:
    """The exported piecewise-constant thruster schedule of a planned mission.

    t : (k,) s, step start times (forces[i] holds on [t[i], t[i+1]); the last row — the
        plan's rest forces — holds to the end).  forces : (k, n) N, commanded thruster
        forces (not clipped to the limits; the simulator clips them).  duration : s, the
        simulated time (plan total time + ``simulation.extra_time``).  plan : the plan.
    controls : the plan's dynamic controls.  allocation : the Allocation of those
        controls.  rest : (n,) the forces held after the plan ends.
    """

    t: Array
    forces: Array
    duration: float
    plan: Any
    controls: Any
    allocation: Any = None
    rest: Array | None = None
    step: float | None = None
    mode: str = "hold"


def _energy(v: Any, tg: Array, produced: Array, duration: float, tot: float, per: Array,
            names: Any) -> dict[str, Any]:
    """Thrust-squared integral, and energy in Wh when every thruster has a power model."""
    out: dict[str, Any] = {"unit": "N^2 s", "total": tot,
                           "per_thruster": {name: float(x) for name, x in zip(
                               names, per, strict=True)}}
    if v.thrusters and all(t.power for t in v.thrusters):
        from ..actuation import actuation_energy

        rep = actuation_energy(tg, produced, power=[list(t.power) for t in v.thrusters],
                               hold=True, end=duration)
        out["energy_wh"] = rep.total_energy_wh
        out["energy_wh_per_thruster"] = {name: float(x) for name, x in zip(
            names, rep.energy_wh if rep.energy_wh is not None else [], strict=False)}
    return out


def mission_schedule(mission: Any, plan: Any, *, progress: Progress = None) -> MissionSchedule:
    """Controls → allocation → sample-and-hold thruster schedule of ``plan``.

    This is exactly the schedule :func:`run_mission` simulates and exports.

    Raises
    ------
    InfeasibleError
        when the plan has no trajectory or its controls cannot be computed.
    """
    from ..actuation import allocate, discretise

    if plan.trajectory is None or not plan.segments:
        raise InfeasibleError(f"infeasible: {plan.reason or 'no trajectory'}")
    v = mission.vehicle
    ct, sim_opts = mission.controls, mission.simulation
    controls = plan.controls(sample_dt=ct["sample_dt"], potential=ct["potential"],
                             drag=ct["drag"], on_unattainable=ct["on_unattainable"])
    # axis-based input sets use the thrusters whose wrench lies in their span
    working = mission.inputs.working_thrusters(v.thruster_matrix)
    _say(progress, f"allocation on {len(working)} thrusters")
    alloc = allocate(v, controls.wrench, working=working, times=controls.t)
    rest = allocate(v, controls.compensation[-1], working=working).forces[0]
    act = getattr(mission, "actuation", {}) or {}
    mode = act.get("step_mode", "hold")
    step = act.get("step", float(ct["sample_dt"]))
    if step == "auto":
        from ..actuation.schedules import choose_step

        # the largest step whose simulated discretisation error stays under the bounds
        # (the wrench is B·u: stepping the wrench and stepping the forces are the same)
        choice = choose_step(v, controls.t, alloc.achieved,
                             bound_position=act.get("step_bound_position", 0.01),
                             bound_attitude_deg=act.get("step_bound_attitude_deg", 0.5),
                             mode=mode, initial_pose=plan.start,
                             dt=float(sim_opts.get("dt", 0.01)))
        step = choice.step if choice.step is not None else float(ct["sample_dt"])
        _say(progress, f"schedule step chosen: {step:g} s")
    tg, fg = discretise(controls.t, alloc.forces, float(step), mode)
    step_used: float | None = float(step)
    mode_used = str(mode)
    switches = getattr(mission, "switches", None)
    if switches is not None:
        # few-switch: every motion flown as its piecewise-constant thrust schedule with at
        # most `switches` switchings (durations near the time-optimal ones)
        from ..planning.limits import few_switch_schedules

        _say(progress, f"few-switch schedules (at most {switches} switchings per motion)")
        arcs_t: list[float] = []
        arcs_f: list[Array] = []
        t0 = 0.0
        for seg in few_switch_schedules(v, plan.trajectory, mission.inputs, int(switches),
                                        potential=ct["potential"]):
            starts = [0.0, *[float(x) for x in seg["switch_times"]]]
            arcs_t += [t0 + x for x in starts]
            arcs_f += [np.asarray(row, dtype=float) for row in seg["forces"]]
            t0 += float(seg["duration"])
        tg, fg = np.asarray(arcs_t), np.vstack(arcs_f)
        if t0 > tg[-1]:
            tg, fg = np.append(tg, t0), np.vstack([fg, rest])
        step_used, mode_used = None, f"few-switch (k = {switches})"
        total_fs = t0
    else:
        total_fs = None
    total = float(plan.total_time) if total_fs is None else float(total_fs)
    if tg[-1] < total:
        tg = np.append(tg, total)
        fg = np.vstack([fg, rest])
    duration = total + float(sim_opts.get("extra_time", 0.0))
    return MissionSchedule(np.asarray(tg, dtype=float), np.asarray(fg, dtype=float), duration,
                           plan, controls, alloc, np.asarray(rest, dtype=float),
                           step=step_used, mode=mode_used)


def _feedback_run(mission: Any, plan: Any, sched: MissionSchedule, progress: Progress,
                  pos_err: float, att_err: float, dev_max: float, status: str
                  ) -> dict[str, Any]:
    """Simulate ``sched`` with feed-forward + SE(3) PD feedback; errors beside open loop."""
    from ..simulation import simulate
    from ..study.feedback import (
        DEFAULT_BANDWIDTH,
        TrackingController,
        feedback_input,
        plan_reference,
    )

    v, sim_opts = mission.vehicle, mission.simulation
    goal_r, goal_b = plan.goal
    _say(progress, f"simulating with feedback (bandwidth {DEFAULT_BANDWIDTH:g} rad/s)")
    ctl = TrackingController.for_mission(mission, sched, plan_reference(plan))
    sim = simulate(v, sched.duration, feedback_input(ctl, v.thruster_matrix),
                   initial_pose=plan.start, dt=sim_opts["dt"], method=sim_opts["method"])
    planned = planned_motion(plan, sim.t)
    dev = np.linalg.norm(planned["positions"] - sim.positions, axis=1)
    fb_pos = float(np.linalg.norm(sim.positions[-1] - goal_b))
    return {
        "controller": "feed-forward + SE(3) PD, Kp = G w^2, Kd = 2 G w",
        "bandwidth": DEFAULT_BANDWIDTH,
        "open_loop": {"final_position_error": pos_err, "final_attitude_error": att_err,
                      "max_tracking_deviation": dev_max, "status": status},
        "closed_loop": {"final_position_error": fb_pos,
                        "final_attitude_error": _angle_deg(goal_r, sim.rotations[-1]),
                        "max_tracking_deviation": float(dev.max()), "status": sim.status,
                        "message": sim.message},
        "final_position_error": fb_pos,
        "final_attitude_error": _angle_deg(goal_r, sim.rotations[-1]),
        "ok": bool(sim.status == "success" and fb_pos <= POSITION_TOLERANCE),
    }


def _pose_values(pose: tuple[Array, Array]) -> list[float]:
    r, b = pose
    return list(np.asarray(b, dtype=float)) + list(np.degrees(euler_from_rotation(r)))


# ---------------------------------------------------------------------------- files
def _write_outputs(tmp: Path, mission: Any, plan: Any, result: dict[str, Any],
                   progress: Progress, started: float) -> dict[str, Any]:
    from ..actuation import write_command_csv, write_command_json
    from .html import write_html

    summary = result["summary"]
    images: dict[str, bytes] = {}
    files = ["summary.json", "report.html"]
    if result["ran"]:
        sim, planned = result["sim"], result["planned"]
        _write_pose_csv(tmp / "planned.csv", planned["t"], planned["positions"],
                        planned["rotations"], planned["twists"])
        _write_pose_csv(tmp / "simulated.csv", sim.t, sim.positions, sim.rotations,
                        sim.twists)
        write_command_csv(tmp / "thrusters.csv", result["schedule"])
        write_command_json(tmp / "thrusters.json", result["schedule"])
        for name in ("thrusters.csv", "thrusters.json"):
            os.chmod(tmp / name, 0o644)
        _write_json(tmp / "allocation.json", result["allocation"].to_json(arrays=True))
        _say(progress, "figures")
        images = _figures(mission, plan, result)
        for name, png in images.items():
            (tmp / name).write_bytes(png)
        files = list(RUN_FILES)
    summary["files"] = files
    _say(progress, "report")
    text = _report_html(mission, plan, result, images)
    write_html(tmp / "report.html", text)
    summary["run_time"] = time.perf_counter() - started
    _write_json(tmp / "summary.json", summary)
    return summary


def _figures(mission: Any, plan: Any, result: dict[str, Any]) -> dict[str, bytes]:
    from . import figures

    v = mission.vehicle
    sim, planned, controls = result["sim"], result["planned"], result["controls"]
    tg, produced, schedule = result["tg"], result["produced"], result["schedule"]
    duration = float(sim.t[-1])
    t_app = np.append(tg, duration) if tg[-1] < duration else tg
    w_app = produced @ v.thruster_matrix.T
    if t_app.size > tg.size:
        w_app = np.vstack([w_app, w_app[-1]])
    f_plot = np.vstack([result["fg"], result["fg"][-1]]) if t_app.size > tg.size \
        else result["fg"]
    c_plot = np.vstack([schedule.command, schedule.command[-1]]) if t_app.size > tg.size \
        else schedule.command
    units = {u for u in schedule.units if u}
    every = max(1, sim.t.size // 12)
    return {
        "wrench.png": figures.wrench_figure(controls.t, controls.wrench, w_app, t_applied=t_app),
        "pose.png": figures.pose_figure(planned["t"],
                                        _pose6(planned["positions"], planned["rotations"]),
                                        sim.t, _pose6(sim.positions, sim.rotations)),
        "thrusters.png": figures.thruster_figure(
            t_app, f_plot, v.thrust_limits, schedule.names, commands=c_plot,
            command_unit=units.pop() if len(units) == 1 else "command",
            command_ranges=schedule.command_ranges),
        "path3d.png": figures.path3d_figure(planned["positions"], sim.positions,
                                            sim.rotations, every),
    }


def _report_html(mission: Any, plan: Any, result: dict[str, Any],
                 images: dict[str, bytes]) -> str:
    from ..vehicle import vehicle_to_json
    from .html import Image, KeyValue, Paragraph, Section, Table, Viewer, render_report, viewer_data

    s = result["summary"]
    v = mission.vehicle
    sections: list[Section] = []
    verdict = ("OK: the simulated vehicle reaches the goal within "
               f"{POSITION_TOLERANCE:g} m without saturating a thruster." if s["ok"]
               else "NOT OK: " + "; ".join(s["problems"]) + ".")
    outcome: list[Any] = [Paragraph(verdict)]
    if not s["feasible"]:
        outcome.append(Paragraph(f"The mission is infeasible: {s['reason']}"))
    outcome.append(KeyValue([
        ("feasible", s["feasible"]),
        ("planned duration", s["total_time"], "s"),
        ("simulated duration", (s["simulation"] or {}).get("duration"), "s"),
        ("final position error (simulated vs goal)", s["final_position_error"], "m"),
        ("final attitude error (simulated vs goal)", s["final_attitude_error"], "°"),
        ("max tracking deviation |planned − simulated|", s["max_tracking_deviation"], "m"),
        ("planner's final pose error (SE(3) log norm)", s["planner_final_pose_error"]),
        ("allocation status", s["allocation_status"]),
        ("saturation intervals", len(s["saturations"])),
        ("thrust² integral (total)", (s["energy"] or {}).get("total"), "N²·s"),
        ("simulation", None if s["simulation"] is None
         else f"{s['simulation']['status']}: {s['simulation']['message']}"),
    ], caption="Outcome"))
    sections.append(Section("Outcome", outcome))

    sections.append(Section("Mission", [KeyValue([
        ("name", mission.name),
        ("description", mission.description or "—"),
        ("file", s.get("mission_file", mission.path)),
        ("vehicle", v.name),
        ("inputs", mission.inputs.label),
        ("start (x, y, z m; roll, pitch, yaw °)", s["start"]),
        ("goal (x, y, z m; roll, pitch, yaw °)", s["goal"]),
        ("mode", "explicit segments" if mission.segments else "automatic planner"),
        ("potential compensation", mission.controls["potential"]),
        ("drag", mission.controls["drag"]),
        ("control sample step", mission.controls["sample_dt"], "s"),
        ("integrator", f"{mission.simulation['method']}, dt {mission.simulation['dt']:g} s"),
        ("extra simulated time", s["extra_time"], "s"),
    ])]))

    vj = vehicle_to_json(v)
    prov = sorted(vj.get("provenance", {}).items())
    sections.append(Section("Vehicle", [
        KeyValue([("name", v.name), ("description", vj.get("description") or "—"),
                  ("file", vj.get("source_file") or "—"), ("mass", vj["mass"], "kg"),
                  ("thrusters", ", ".join(th.name for th in v.thrusters))]),
        Table(["parameter", "source"], [[k, t] for k, t in prov],
              caption="Provenance of every parameter") if prov
        else Paragraph("No provenance recorded."),
    ]))

    cj = plan.controllability.to_json()
    dj = plan.decoupling.to_json()
    sections.append(Section("Controllability", [KeyValue(
        [(k.replace("_", " "), val if not isinstance(val, list) else
          (", ".join(map(str, val)) or "none")) for k, val in cj.items()])]))
    comps = [[c["name"], c["kind"], c["dimension"], "; ".join(c["equations"]),
              c["parametrization"]] for c in dj["components"]]
    dec_blocks: list[Any] = [KeyValue([
        ("inputs", dj["inputs"]), ("rank of the input span", dj["rank"]),
        ("exact arithmetic", dj["exact"]),
        ("every field decoupling", dj["every_field_decoupling"]),
        ("drag-relevant axes", ", ".join(dj["drag_relevant_axes"]) or "none")])]
    dec_blocks.append(Table(["component", "kind", "dimension", "equations", "fields"], comps,
                            caption="Decoupling vector fields") if comps
                      else Paragraph("No decoupling vector fields."))
    dec_blocks += [Paragraph(n) for n in dj.get("notes", [])]
    sections.append(Section("Decoupling vector fields", dec_blocks))

    seg_rows = [[k + 1, sj.get("component") or "", sj["field"], sj["displacement"],
                 sj["start_time"], sj["duration"], sj["scaling"]]
                for k, sj in enumerate(s["segments"])]
    sections.append(Section("Plan", [
        Table(["#", "name", "field (body twist)", "displacement (m or rad)", "start (s)",
               "duration (s)", "scaling"], seg_rows, caption="Kinematic motions")
        if seg_rows else Paragraph("No segments: " + (plan.reason or "no plan")),
    ]))

    if result["ran"]:
        un = s["unattainable"] or {}
        act: list[Any] = [KeyValue([
            ("allocation status", s["allocation_status"]),
            ("max wrench residual", s.get("allocation_max_residual"), "N, N·m"),
            ("unattainable / dropped part, peak norm", un.get("max_norm")),
            ("… peak per axis", ", ".join(f"{k} {val:.3g}" for k, val in
                                          (un.get("peak_per_axis") or {}).items())),
            ("schedule", f"{s['schedule']['steps']} steps, {s['schedule']['mode']}"
                         + ("" if s["schedule"]["step"] is None else
                            f", {s['schedule']['step']:g} s each")),
        ])]
        if s["saturations"]:
            act.append(Table(["thruster", "side", "start (s)", "end (s)", "requested (N)",
                              "limit (N)", "excess (N)"],
                             [[f"{x['number']}: {x['name']}", x["side"], x["start"], x["end"],
                               x["requested"], x["limit"], x["excess"]]
                              for x in s["saturations"]], caption="Saturations"))
        else:
            act.append(Paragraph("No thruster saturates."))
        energy = s["energy"]["per_thruster"]
        act.append(Table(["thruster", "∫u² dt (N²·s)"], [[k, val] for k, val in energy.items()],
                         caption="Thrust-squared integral"))
        sections.append(Section("Actuation", act))
        captions = {
            "wrench.png": "Control wrench σ1..σ6: planned (blue) and produced by the "
                          "thrusters (orange steps).",
            "pose.png": "Pose: planned (dashed) and simulated (solid).",
            "thrusters.png": "Thruster forces (steps) with their limits (dashed red); "
                             "commands in grey.",
            "path3d.png": "Path in the NED frame with the simulated body axes.",
        }
        sections.append(Section("Figures", [Image(png, alt=name, caption=captions.get(name))
                                            for name, png in images.items()]))
        sim, planned = result["sim"], result["planned"]
        vdata = viewer_data(planned=(planned["t"], planned["positions"], planned["rotations"]),
                            simulated=sim, start=(plan.start[1], plan.start[0]),
                            goal=(plan.goal[1], plan.goal[0]),
                            vehicle_name=v.name)
        sections.append(Section("Motion in 3D", [Viewer(
            "Planned (dashed blue) and simulated (solid orange) motion in the NED frame, "
            "z down; drag to rotate.")]))
    else:
        vdata = None
    sections.append(Section("Files", [Paragraph(
        "Written next to this report: " + ", ".join(s["files"]) + ".")]))
    return render_report(sections, vdata, title=f"Mission {mission.name}",
                         subtitle=f"{v.name}, {mission.inputs.label}")
