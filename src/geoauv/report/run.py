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
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..actuation import actuation_energy, command_schedule, thrust_squared_integral
from ..geometry.rotations import euler_from_rotation, quaternion_from_rotation
from ..io import build_then_replace, replace_directory
from ..io import finite_json as _finite
from ..mission import Flight, MissionRun, execute, load_mission

__all__ = ["POSITION_TOLERANCE", "RUN_FILES", "run_mission", "replace_directory", "summarise"]

Array = NDArray[np.float64]
Progress = Callable[[str], None] | None

#: m: the default tolerance of the final position (a mission's [tolerance] may set its own).
POSITION_TOLERANCE = 0.1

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




# ---------------------------------------------------------------------------- the run
def run_mission(mission_path: str | os.PathLike[str], out_dir: str | os.PathLike[str], *,
                progress: Progress = None, feedback: bool = False) -> dict[str, Any]:
    """Run one mission through the pipeline (:func:`geoauv.mission.execute`) and write
    its folder of results; returns the summary dict.

    Parameters
    ----------
    mission_path : a mission TOML file (docs/mission-format.md).
    out_dir : the output folder (created, or replaced as a whole at the end).
    progress : optional callable receiving one short line per stage.
    feedback : also fly the plan with feed-forward + SE(3) PD tracking
        (:mod:`geoauv.mission.tracking`) and report it beside the open loop under
        ``summary["feedback"]`` (``ok`` stays the open-loop verdict; the files show the
        open-loop run).

    Returns
    -------
    dict
        The content of ``summary.json``: ``mission``, ``vehicle``, ``feasible``,
        ``reason``, ``ok`` and ``verdict`` (the rules of :mod:`geoauv.mission.verdict`:
        ``cause`` is its first line, ``causes`` every rule broken and every explanation),
        ``problems`` (the causes' texts), ``segments``, ``total_time`` (s),
        ``final_pose``, ``goal``, ``final_error_per_axis``, ``final_position_error`` (m),
        ``final_attitude_error`` (degrees), ``tolerance``, ``refinement``,
        ``max_tracking_deviation`` (m), ``min_depth`` (m), ``saturations``,
        ``unattainable``, ``energy`` (∫u² dt, N²·s), ``planner_final_pose_error``,
        ``files`` …

    Raises
    ------
    MissionError / InputError
        for a malformed mission (nothing is written).
    """
    started = time.perf_counter()
    path = Path(mission_path)
    _say(progress, f"loading mission {path}")
    mission = load_mission(path)
    run = execute(mission, feedback=feedback, progress=progress)
    result = _render_inputs(run)
    result["summary"]["mission_file"] = str(path)

    def build(tmp: Path) -> dict[str, Any]:
        _say(progress, "writing results")
        return _write_outputs(tmp, mission, run.plan, result, progress, started)

    summary = build_then_replace(out_dir, build, command="run")
    _say(progress, f"done: {Path(out_dir)} ({'ok' if summary['ok'] else 'not ok'})")
    return summary


def _flight_errors(flight: Flight) -> dict[str, Any]:
    return {"final_position_error": flight.final_position_error,
            "final_attitude_error": flight.final_attitude_error_deg,
            "max_tracking_deviation": flight.max_tracking_deviation,
            "min_depth": flight.min_depth,
            "status": flight.simulation.status, "message": flight.simulation.message}


def summarise(run: MissionRun) -> dict[str, Any]:
    """The summary dict of a run (what ``summary.json`` holds, less ``files`` and
    ``run_time``)."""
    mission, plan = run.mission, run.plan
    ct, sim_opts, tol = mission.controls, mission.simulation, mission.tolerance
    summary: dict[str, Any] = {
        "mission": mission.name,
        "description": mission.description,
        "vehicle": mission.vehicle.name,
        "inputs": mission.inputs.label,
        "feasible": bool(plan.feasible and run.schedule is not None),
        "reason": plan.reason if plan.feasible or not plan.reason else plan.reason,
        "ok": run.verdict.ok,
        "verdict": run.verdict.to_json(),
        "problems": [c.text for c in run.verdict.causes
                     if c.kind not in ("unattainable", "unstable")],
        "segments": [s.to_json() for s in plan.segments],
        "total_time": float(plan.total_time),
        "extra_time": float(sim_opts.extra_time),
        "start": [float(x) for x in _pose_values(plan.start)],
        "goal": [float(x) for x in plan.goal_values],
        "tolerance": {"position": tol.position, "attitude_deg": tol.attitude_deg,
                      "allow_surface": tol.allow_surface},
        "expect": None if mission.expect is None else {
            "final_position_error": mission.expect.final_position_error,
            "final_attitude_error_deg": mission.expect.final_attitude_error_deg,
            "note": mission.expect.note},
        "planner_final_pose_error": float(plan.final_pose_error),
        "kinematic_chain": {"segments": [s.to_json() for s in run.kinematic.segments],
                            "total_time": float(run.kinematic.total_time)},
        "refinement": None if run.refinement is None else run.refinement.to_json(),
        "assessment": None if plan.assessment is None else plan.assessment.to_json(),
        "notes": list(plan.notes),
        "final_position_error": None,
        "final_attitude_error": None,
        "max_tracking_deviation": None,
        "saturations": [],
        "allocation_status": None,
        "unattainable": None,
        "energy": None,
        "simulation": None,
        "controls": {"potential": ct.potential, "drag": ct.drag,
                     "on_unattainable": ct.on_unattainable, "sample_dt": ct.sample_dt},
    }
    if not plan.feasible or run.schedule is None:
        summary["feasible"] = False
        summary["reason"] = run.verdict.causes[0].text.removeprefix("infeasible: ")
    flight, sched = run.flight, run.schedule
    if flight is None or sched is None:
        return summary
    v = mission.vehicle
    sim = flight.simulation
    names = [t.name for t in v.thrusters]
    per, tot = thrust_squared_integral(sched.t, flight.produced, hold=True, end=sched.duration)
    summary.update({
        "final_pose": flight.final_pose,
        "final_position": flight.final_pose[:3],
        "final_euler_deg": flight.final_pose[3:],
        "final_error_per_axis": flight.error_per_axis,
        "final_position_error": flight.final_position_error,
        "final_attitude_error": flight.final_attitude_error_deg,
        "max_tracking_deviation": flight.max_tracking_deviation,
        "max_tracking_deviation_time": flight.max_tracking_deviation_time,
        "min_depth": flight.min_depth,
        "min_depth_time": flight.min_depth_time,
        "saturations": [x.to_json() for x in sched.allocation.saturations],
        "allocation_status": sched.allocation.status,
        "allocation_max_residual": sched.allocation.max_residual,
        "unattainable": sched.controls.unattainable_summary(),
        "energy": _energy(v, sched.t, flight.produced, sched.duration, tot, per, names),
        "schedule": {"step": sched.step, "mode": sched.mode, "steps": int(sched.t.size)},
        "simulation": {"status": sim.status, "message": sim.message, "method": sim.method,
                       "dt": float(sim_opts.dt), "duration": sched.duration,
                       "samples": int(sim.t.size)},
        "position_tolerance": tol.position,
    })
    if run.feedback is not None and run.feedback_verdict is not None:
        fb = run.feedback
        summary["feedback"] = {
            "controller": "feed-forward + SE(3) PD, Kp = G w^2, Kd = 2 G w",
            "bandwidth": float(fb.controller.bandwidth) if fb.controller is not None
            else None,
            "open_loop": _flight_errors(flight),
            "closed_loop": _flight_errors(fb),
            "final_position_error": fb.final_position_error,
            "final_attitude_error": fb.final_attitude_error_deg,
            "ok": run.feedback_verdict.ok,
            "verdict": run.feedback_verdict.to_json(),
        }
    return summary


def _render_inputs(run: MissionRun) -> dict[str, Any]:
    """What the files and the report are drawn from."""
    out: dict[str, Any] = {"summary": summarise(run), "ran": False, "run": run}
    flight, sched = run.flight, run.schedule
    if flight is None or sched is None:
        return out
    pm = flight.planned
    dev = np.linalg.norm(pm.positions - flight.simulation.positions, axis=1)
    out.update({"ran": True, "controls": sched.controls, "allocation": sched.allocation,
                "tg": sched.t, "fg": sched.forces, "produced": flight.produced,
                "schedule": command_schedule(run.mission.vehicle, sched.t, sched.forces),
                "sim": flight.simulation,
                "planned": {"t": pm.t, "positions": pm.positions, "rotations": pm.rotations,
                            "twists": pm.twists},
                "deviation": dev})
    return out


def _energy(v: Any, tg: Array, produced: Array, duration: float, tot: float, per: Array,
            names: Any) -> dict[str, Any]:
    """Thrust-squared integral, and energy in Wh when every thruster has a power model."""
    out: dict[str, Any] = {"unit": "N^2 s", "total": tot,
                           "per_thruster": {name: float(x) for name, x in zip(
                               names, per, strict=True)}}
    if v.thrusters and all(t.power for t in v.thrusters):
        rep = actuation_energy(tg, produced, power=[list(t.power) for t in v.thrusters],
                               hold=True, end=duration)
        out["energy_wh"] = rep.total_energy_wh
        out["energy_wh_per_thruster"] = {name: float(x) for name, x in zip(
            names, rep.energy_wh if rep.energy_wh is not None else [], strict=False)}
    return out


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
    verdict = s["verdict"]["cause"]
    outcome: list[Any] = [Paragraph(verdict)]
    outcome += [Paragraph(c["text"]) for c in s["verdict"]["causes"][1:]]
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
        ("potential compensation", mission.controls.potential),
        ("drag", mission.controls.drag),
        ("control sample step", mission.controls.sample_dt, "s"),
        ("integrator", f"{mission.simulation.method}, dt {mission.simulation.dt:g} s"),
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
