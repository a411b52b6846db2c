"""The report page of one mission run (``report.html``), from its summary, its charts and
any PNG figures.

Order, most wanted first: on the first screen the verdict with its cause, what the
mission is (description, start and goal) and the final pose beside the start and the
goal with the error per axis; then the figures (the pose, wrench and thruster charts the
browser draws, :mod:`geoauv.report.charts`, and a 3D-path PNG when one was drawn); then
the outcome numbers, the plan, the 3D view, the actuation, the mission's settings, the
analysis of the input set; the vehicle's parameters last and collapsed (one click opens
them; each source document is cited once and referred to by number).  Numbers follow the
one display rule (:mod:`geoauv._display`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._display import direction, significant
from .._version import __version__
from ..geometry.pose import Pose
from ..vehicle.model import WRENCH_UNITS
from .html import (
    Chart,
    Image,
    KeyValue,
    Notes,
    Paragraph,
    Section,
    Table,
    Verdict,
    Viewer,
    displacement_text,
    fmt,
    named_thrusters,
    render_report,
    viewer_data,
)
from .vehicle import vehicle_blocks, vehicle_summary

__all__ = ["CHART_CAPTIONS", "FIGURE_CAPTIONS", "mission_page", "pose_text"]

_AXES = ("x", "y", "z", "roll", "pitch", "yaw")
_UNITS = ("m", "m", "m", "°", "°", "°")

#: the figures of a run, in the order shown, with their captions
FIGURE_CAPTIONS = {
    "pose.png": "Pose: planned (dashed) and simulated (solid) on the same axes, goal as a "
                "green star; still axes span at least 1 cm or 0.1°.",
    "wrench.png": "Control wrench σ1..σ6: planned (blue), produced by the thrusters (orange "
                  "steps) and the part the inputs cannot give (dotted red); dotted grey "
                  "lines separate the numbered motions.",
    "thrusters.png": "Every working, used thruster on the same axes: its thrust as a share of "
                     "its limit (top; ±100 % is the limit), its thrust in N with the limits "
                     "(dashed red) and its command; failed and idle thrusters are listed in "
                     "the legend.",
    "path3d.png": "Path in the NED frame (z down) with the simulated body axes, the goal "
                  "and the sea surface.",
}

#: the page's charts (:func:`geoauv.report.run._charts`, in this order) with their alt
#: text and captions; each stands for the PNG figure of the same concern
CHART_CAPTIONS = (
    ("pose.png", "pose against time",
     "Pose: planned (dashed blue) and simulated (orange) on the same axes, the goal a green "
     "star at the end; dotted lines separate the numbered motions; still axes span at "
     "least 1 cm or 0.1°. Point at a panel to read its values."),
    ("wrench.png", "control wrench against time",
     "Control wrench σ1..σ6: planned (blue), produced by the thrusters (orange steps) and "
     "the part the inputs cannot give (dotted red)."),
    ("thrusters.png", "thruster use against time",
     "Every working, used thruster: its thrust as a share of its limit (±100 % is the "
     "limit), its thrust in N with the limits (dashed red) and its command; failed and "
     "idle thrusters are named above the chart."),
)


def _q(x: Any, unit: str | None, digits: int = 4) -> str:
    """A cell: the number with its unit by the display rule, "—" for none."""
    if x is None or x == "":
        return "—"
    if isinstance(x, list | tuple | np.ndarray):
        return fmt([float(v) for v in np.ravel(x)], unit, digits)
    return fmt(float(x), unit, digits)


def pose_text(values: Any) -> str:
    """A pose for people: "x 1.25 m, y 0 m, z 3.67 m; roll 0°, pitch 0°, yaw 90°".

    Parameters
    ----------
    values : six numbers x, y, z (m), roll, pitch, yaw (degrees).

    Returns
    -------
    str
        The text.
    """
    v = [float(x) for x in values]
    return (", ".join(f"{a} {fmt(v[i], 'm')}" for i, a in enumerate(_AXES[:3])) + "; "
            + ", ".join(f"{a} {fmt(v[i + 3], '°')}" for i, a in enumerate(_AXES[3:])))


def _causes(verdict: dict[str, Any], problems: list[str]) -> list[Any]:
    """The verdict line, then the other causes as a short list."""
    line = (("OK: " if verdict["ok"] else "NOT OK: ")
            + (verdict.get("cause") or "; ".join(problems)) + ".")
    out: list[Any] = [Verdict(line, ok=bool(verdict["ok"]))]
    others = [c.get("text") for c in verdict.get("causes", [])[1:]
              if c.get("text") and c.get("text") not in line]
    if others:
        out.append(Notes(others, caption="Also:", numbered=False))
    return out


def _pose_table(s: dict[str, Any], pos_tol: float) -> Table | None:
    fp, goal, err = s.get("final_pose"), s.get("goal"), s.get("final_error_per_axis") or {}
    start = s.get("start")
    if not (fp and goal):
        return None
    tol = s.get("tolerance") or {}
    att_tol = tol.get("attitude_deg")
    rows = []
    for i, a in enumerate(_AXES):
        u = _UNITS[i]
        tcell = ""
        if i == 0:
            tcell = _q(pos_tol, "m") + " (distance)"
        elif i == 3 and att_tol is not None:
            tcell = _q(att_tol, "°") + " (rotation)"
        rows.append([a, _q(start[i] if start else None, u), _q(goal[i], u), _q(fp[i], u),
                     _q(err.get(a), u), tcell])
    return Table(["axis", "start", "goal", "final (simulated)", "error", "tolerance"], rows,
                 caption="Final pose beside the start and the goal (NED; ZYX Euler angles)")


def _outcome(s: dict[str, Any]) -> list[Any]:
    sim_s = s.get("simulation") or {}
    tsi = s.get("thrust_squared_integral") or {}
    refined = bool(s.get("refinement"))
    kv: list[Any] = [
        ("feasible", s["feasible"]),
        *([("plan produced by", {"polished": "the polish of the geometric chain",
                                 "direct": "the direct method from the SE(3) geodesic"}
            [s["method"]])] if s.get("method", "geometric") != "geometric" else []),
        ("planned duration", _q(s["total_time"], "s")),
        ("simulated duration", _q(sim_s.get("duration"), "s")),
        ("final position error |simulated − goal|", _q(s["final_position_error"], "m")),
        ("final attitude error (rotation angle)", _q(s["final_attitude_error"], "°")),
        ("max tracking deviation |planned − simulated|"
         + (" (the refined chain is aimed off the goal by the drift it absorbs)"
            if refined else ""), _q(s["max_tracking_deviation"], "m")),
        ("kinematic chain's end vs goal (position, attitude)"
         + (": the drift the refinement absorbs" if refined else ""),
         f"{_q(s.get('planner_final_position_error'), 'm')}, "
         f"{_q(s.get('planner_final_attitude_error_deg'), '°')}"),
        ("allocation status", s["allocation_status"]),
        ("saturation intervals", len(s["saturations"])),
        ("thrust² integral ∫u² dt (all thrusters)", _q(tsi.get("total"), "N²·s")),
    ]
    if s.get("energy_wh"):
        kv.append(("electrical energy (power model)", _q(s["energy_wh"]["total"], "Wh")))
    if s.get("min_depth") is not None:
        kv.append(("shallowest depth of the origin (NED z)", _q(s["min_depth"], "m")))
    if sim_s:
        kv.append(("simulation", f"{sim_s['status']}: {sim_s['message']}"))
    out: list[Any] = [KeyValue(kv, caption="Outcome")]
    fb = s.get("feedback")
    if fb:
        ol, cl = fb["open_loop"], fb["closed_loop"]
        bw = fb.get("bandwidth")
        out.append(Table(
            ["", "final position error", "final attitude error", "max tracking deviation",
             "verdict"],
            [["open loop (the verdict)", _q(ol["final_position_error"], "m"),
              _q(ol["final_attitude_error"], "°"), _q(ol["max_tracking_deviation"], "m"),
              "OK" if s["ok"] else "NOT OK"],
             [f"feedback ({fb['controller']}" + (f", bandwidth {fmt(bw, 'rad/s')})"
                                                  if bw is not None else ")"),
              _q(cl["final_position_error"], "m"), _q(cl["final_attitude_error"], "°"),
              _q(cl["max_tracking_deviation"], "m"), "OK" if fb["ok"] else "NOT OK"]],
            caption="Open loop and feedback side by side (the same refined plan and schedule)"))
    return out


def _optimisation(opt: dict[str, Any]) -> Section:
    """"Direct optimisation": which method produced the flown plan, every candidate beside
    the geometric plan (each flown on geoauv's simulator, with IPOPT's status), and how
    far the flown plan is from the geometric motion."""
    label = {"geometric": "the geometric chain",
             "polished": "the polished plan (from the geometric plan's flight)",
             "direct": "the direct method from the SE(3) geodesic"}[opt["method"]]
    blocks: list[Any] = [Paragraph(f"Flown: {label} ({opt['sentence']}).")]
    rows = []
    geo = opt.get("geometric")
    if geo:
        rows.append(["geometric (refined chain)", _q(geo["duration"], "s"),
                     _q(geo["effort"], "N²·s"), "yes" if geo["arrives"] else "no", "—", "—"])
    for key in ("polished", "direct", "fallback"):
        c = opt.get(key)
        if not c:
            continue
        solver = c["solver"]
        goal = "minimum time" if solver["options"]["objective"] == "time" else "minimum ∫u²"
        rows.append([f"{key} (from {solver['guess']}, {goal})"
                     + (", flown" if opt.get("kept") == key else ""),
                     _q(c["duration"], "s"), _q(c["effort"], "N²·s"),
                     ("yes" if c["arrives"] else "no") + ": ends "
                     f"{_q(c['final_position_error'], 'm')}, "
                     f"{_q(c['final_attitude_error_deg'], '°')}",
                     solver["return_status"], solver["iterations"]])
    blocks.append(Table(["plan", "motion time", "∫u² dt", "arrives (flown)", "IPOPT status",
                         "iterations"], rows,
                        caption="The geometric plan and the direct method side by side, "
                                "each flown on geoauv's simulator"))
    moved = opt.get("moved")
    if moved:
        blocks.append(KeyValue([
            ("largest position change (same fraction of the motion)",
             _q(moved["max_position"], "m")),
            ("RMS position change", _q(moved["rms_position"], "m")),
            ("largest attitude change", _q(moved["max_attitude_deg"], "°")),
            ("motion time change", _q(moved["duration"], "s")),
            ("∫u² change", _q(moved.get("effort"), "N²·s"))],
            caption="How far the flown plan is from the geometric motion"))
    blocks += [Paragraph(n[0].upper() + n[1:] + ".") for n in opt.get("notes", [])]
    return Section("Direct optimisation", blocks)


def _analysis(plan: Any, th_names: list[str], s: dict[str, Any]) -> list[Section]:
    """The controllability verdicts and the decoupling fields of the input set, collapsed
    (reference material), each with a one-line summary."""
    cj: dict[str, Any] = plan.controllability.to_json()
    dj = plan.decoupling.to_json()

    def named(val: Any) -> Any:
        if isinstance(val, list):
            return ", ".join(named(x) for x in val) or "none"
        if isinstance(val, dict) and "name" in val and "degree" in val:
            return (f"{named(val['name'])} (degree {val['degree']}, "
                    + ("neutralised)" if val.get("neutralised") else "NOT neutralised)"))
        if isinstance(val, dict):
            return ", ".join(f"{k} {named(x)}" for k, x in val.items())
        return named_thrusters(val, th_names) if isinstance(val, str) else val

    def bad_products(val: list[dict[str, Any]]) -> str:
        # the ones that decide the verdict by name; the neutralised ones counted by degree
        if not val:
            return "none"
        worst = [named(b) for b in val if not b.get("neutralised")]
        fine: dict[int, int] = {}
        for b in val:
            if b.get("neutralised"):
                fine[int(b["degree"])] = fine.get(int(b["degree"]), 0) + 1
        parts = ([f"{len(worst)} NOT neutralised: " + ", ".join(worst)] if worst else [])
        parts += [f"{n} of degree {d} neutralised" for d, n in sorted(fine.items())]
        return "; ".join(parts)

    def yes(key: str) -> str:
        val = cj.get(key)
        return "yes" if val is True else "no" if val is False else str(val)

    ctrl = Section("Controllability", [KeyValue(
        [(k.replace("_", " "), bad_products(val) if k == "bad_products" else named(val))
         for k, val in cj.items()])], collapsed=True,
        summary=f"accessible {yes('accessible')}; STLCC {yes('stlcc')}; kinematically "
                f"controllable {yes('kinematically_controllable')}")
    comps = [[c["name"], c["kind"], c["dimension"], "; ".join(c["equations"]),
              c["parametrization"]] for c in dj["components"]]
    dec: list[Any] = [KeyValue([
        ("inputs", dj["inputs"]), ("rank of the input span", dj["rank"]),
        ("exact arithmetic", dj["exact"]),
        ("every field decoupling", dj["every_field_decoupling"]),
        ("drag-relevant axes", ", ".join(dj["drag_relevant_axes"]) or "none")])]
    dec.append(Table(["component", "kind", "dimension", "equations", "fields"], comps,
                     caption="Decoupling vector fields") if comps
               else Paragraph("No decoupling vector fields."))
    dec += [Paragraph(n) for n in dj.get("notes", [])]
    names = ", ".join(c["name"] for c in dj["components"]) or "none"
    return [ctrl, Section("Decoupling vector fields", dec, collapsed=True,
                          summary=f"{len(dj['components'])} component(s): {names}")]


def _actuation(s: dict[str, Any]) -> Section:
    un = s["unattainable"] or {}
    peaks = un.get("peak_per_axis") or {}
    tsi = s.get("thrust_squared_integral") or {}
    act: list[Any] = [KeyValue([
        ("allocation status", s["allocation_status"]),
        ("max wrench residual", _q(s.get("allocation_max_residual"), "N or N·m")),
        ("wrench the inputs cannot give, peak norm", _q(un.get("max_norm"), "N or N·m")),
        ("… peak per axis", ", ".join(
            f"{k} {fmt(val, WRENCH_UNITS.get(k, ''), 3)}" for k, val in significant(
                {k: (x, WRENCH_UNITS.get(k, "")) for k, x in peaks.items()}).items())
         or "none"),
        ("schedule", f"{s['schedule']['steps']} steps, {s['schedule']['mode']}"
                     + ("" if s["schedule"]["step"] is None else
                        f", {_q(s['schedule']['step'], 's')} each")),
    ])]
    if s["saturations"]:
        act.append(Table(["thruster", "side", "start (s)", "end (s)", "requested (N)",
                          "limit (N)", "excess (N)"],
                         [[f"{x['number']}: {x['name']}", x["side"], x["start"], x["end"],
                           x["requested"], x["limit"], x["excess"]]
                          for x in s["saturations"]], caption="Saturations"))
    else:
        act.append(Paragraph("No thruster saturates."))
    per = tsi.get("per_thruster") or {}
    wh = (s.get("energy_wh") or {}).get("per_thruster") or {}
    act.append(Table(["thruster", "∫u² dt (N²·s)"] + (["energy (Wh)"] if wh else []),
                     [[k, val] + ([wh.get(k)] if wh else []) for k, val in per.items()],
                     caption="Thrust-squared integral per thruster"))
    return Section("Actuation", act)


def mission_page(run: Any, s: dict[str, Any], images: dict[str, bytes], *,
                 viewer: dict[str, Any] | None, failed: list[int],
                 written: str | None = None, charts: dict[str, Any] | None = None) -> str:
    """The report page of a run.

    Parameters
    ----------
    run : the :class:`~geoauv.mission.MissionRun`.
    s : its summary (:func:`geoauv.report.run.summarise` with ``files``).
    images : the figures by file name.
    viewer : the 3D view's data (:func:`geoauv.report.html.viewer_data`), None for none.
    failed : 0-based indices of the failed thrusters.
    written : when the page was written (ISO date and time), for its last line.
    charts : the page's charts (pose, wrench, thrusters, as :data:`CHART_CAPTIONS`),
        drawn by the browser; the PNG figures of those concerns are then not embedded
        again (they are files beside the page). None: the PNGs are shown instead.

    Returns
    -------
    str
        The HTML page.
    """
    from .run import POSITION_TOLERANCE

    mission, plan = run.mission, run.plan
    v = mission.vehicle
    verdict = s["verdict"]
    tol = s.get("tolerance") or {}
    pos_tol = tol.get("position", POSITION_TOLERANCE)
    start, goal = s["start"], s.get("goal")

    lead: list[Any] = _causes(verdict, s["problems"])
    lead.append(Paragraph(f"{mission.description or mission.name}. Start: {pose_text(start)}"
                          + (f"; goal: {pose_text(goal)}." if goal else ".")))
    table = _pose_table(s, pos_tol)
    if table is not None:
        lead.append(table)

    sections: list[Section] = []
    charted = set()
    figs: list[Any] = []
    if charts is not None:
        for k, (name, alt, caption) in enumerate(CHART_CAPTIONS[:len(charts["charts"])]):
            figs.append(Chart(k, alt, caption))
            charted.add(name)
    figs += [Image(images[name], alt=name, caption=FIGURE_CAPTIONS[name])
             for name in FIGURE_CAPTIONS if name in images and name not in charted]
    if figs:
        sections.append(Section("Figures", figs))
    sections.append(Section("Outcome", _outcome(s)))
    if s.get("optimisation"):
        sections.append(_optimisation(s["optimisation"]))

    seg_rows = [[k + 1, sj.get("component") or "", fmt(direction(sj["field"])),
                 displacement_text(sj["field"], sj["displacement"]),
                 _q(sj["start_time"], "s"), _q(sj["duration"], "s"), sj["scaling"]]
                for k, sj in enumerate(s["segments"])]
    method = s.get("method", "geometric")
    chain_caption = ("Kinematic motions (numbered as on the figures)" if method == "geometric"
                     else "Kinematic motions of the geometric chain the polish started from "
                     "(the flown plan is the polished one: see Direct optimisation)"
                     if method == "polished" else
                     "Kinematic motions of the geometric chain (the flown plan is the "
                     "direct method's from the SE(3) geodesic: see Direct optimisation)")
    sections.append(Section("Plan", [
        Table(["#", "name", "field (body twist)", "motion", "start", "duration", "scaling"],
              seg_rows, caption=chain_caption)
        if seg_rows else Paragraph("No segments" + ("." if not s["feasible"] else
                                                    ": " + (plan.reason or "no plan"))),
    ]))
    if viewer is not None:
        sections.append(Section("Motion in 3D", [Viewer(
            "Planned (dashed blue) and simulated (solid orange) motion in the NED frame, "
            "z down; the vehicle at its real size, thrust arrows scaled to the commands; "
            "drag to rotate, wheel to zoom.")]))
    if run.flight is not None and run.schedule is not None:
        sections.append(_actuation(s))

    sections.append(Section("Mission settings", [KeyValue([
        ("name", mission.name),
        ("file", s.get("mission_file", mission.path)),
        ("vehicle", v.name),
        ("inputs", mission.inputs.label),
        ("mode", "explicit segments" if mission.segments else "automatic planner"),
        ("potential compensation", mission.controls.potential),
        ("drag", mission.controls.drag),
        ("control sample step", _q(mission.controls.sample_dt, "s")),
        ("integrator", f"{mission.simulation.method}, dt {_q(mission.simulation.dt, 's')}"),
        ("extra simulated time", _q(s["extra_time"], "s")),
    ])]))
    sections += _analysis(plan, [th.name for th in v.thrusters], s)
    from ..vehicle import vehicle_to_json

    vj = vehicle_to_json(v)
    sections.append(Section("Vehicle", vehicle_blocks(
        v, failed, vj.get("description"), vj.get("source_file"), images),
        collapsed=True, summary=vehicle_summary(v, failed)))
    sections.append(Section("Files", [Paragraph(
        "Written next to this report: " + ", ".join(s["files"]) + "."), Paragraph(
        f"geoauv {__version__}" + (f", {written}" if written else "")
        + (f"; mission file {s['mission_file']}" if s.get("mission_file") else "") + ".")]))
    return render_report(sections, viewer, charts=charts, title=f"Mission {mission.name}",
                         subtitle=f"{v.name}, {mission.inputs.label} — "
                                  + ("OK" if verdict["ok"] else "NOT OK"), lead=lead)


def viewer_for(run: Any, flight: Any, sched: Any, max_samples: int) -> dict[str, Any]:
    """The 3D view's data of a flown run: planned and simulated motion, the start and
    goal, the vehicle's hull and its thrust arrows.

    Parameters
    ----------
    run : the :class:`~geoauv.mission.MissionRun`.
    flight : its open-loop flight.
    sched : its schedule.
    max_samples : at most this many samples per trajectory.

    Returns
    -------
    dict
        :func:`geoauv.report.html.viewer_data` with the hull shape and the thrust.
    """
    from ..vehicle.describe import vehicle_hull

    plan, v = run.plan, run.mission.vehicle
    sim, planned = flight.simulation, flight.planned
    kind, dims = vehicle_hull(v)
    vdata = viewer_data(planned=(planned.t, planned.positions, planned.rotations),
                        simulated=sim, start=Pose(*plan.start), goal=Pose(*plan.goal),
                        vehicle_name=v.name,
                        vehicle_size=(2 * dims[0],) * 3 if kind == "sphere" else dims,
                        max_samples=max_samples)
    vdata["vehicle"]["shape"] = kind
    vdata["thrust"] = _viewer_thrust(v, sched.t, flight.produced, vdata)
    return vdata


def _viewer_thrust(v: Any, tg: Any, produced: Any, vdata: dict[str, Any]) -> dict[str, Any]:
    """Thrusters for the 3D view: body positions and directions, the limit, and the thrust
    (N, the produced forces held as steps at the schedule times ``tg``) at the viewer's
    times."""
    times = np.asarray(vdata.get("t", []), dtype=float)
    idx = np.clip(np.searchsorted(tg, times, side="right") - 1, 0, tg.size - 1)
    forces = np.round(produced[idx], 3) if times.size else np.zeros((0, v.n_thrusters))
    lo, hi = v.thrust_limits
    scale = float(np.max(np.abs(np.concatenate([lo[np.isfinite(lo)], hi[np.isfinite(hi)]]))
                         )) if np.any(np.isfinite(lo)) or np.any(np.isfinite(hi)) else 1.0
    return {"names": [th.name for th in v.thrusters],
            "positions": [[round(float(x), 5) for x in th.position] for th in v.thrusters],
            "directions": [[round(float(x), 5) for x in th.direction] for th in v.thrusters],
            "limit": scale, "t": times, "forces": forces}
