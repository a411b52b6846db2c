"""Mission files (TOML): vehicle, inputs, start and goal, segments or a planner goal,
the options of controls, actuation, simulation and refinement, the tolerances a run is
judged by, and (for reproductions of the seed's experiments) the miss it is expected to
show.  Schema: docs/mission-format.md.  Every table becomes a typed, frozen object."""

from __future__ import annotations

import math
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._validate import MAX_MAGNITUDE, MAX_RECORDS, MAX_STEPS, MIN_STEP, check_keys, check_method
from .._work import check_memory, flight_bytes
from ..analysis.inputs import InputSet, input_set
from ..errors import MissionError, VehicleError
from ..geometry.pose import Pose
from ..geometry.rotations import rotation_from_quaternion
from ..planning.controls import DRAG_MODES, POTENTIAL_POLICIES
from ..planning.planner import PlanOptions
from ..vehicle import load_vehicle
from ..vehicle.model import Vehicle

__all__ = ["Mission", "ControlOptions", "SimulationOptions", "ActuationOptions", "Tolerance",
           "Expectation", "RefineOptions", "POLISH_MODES", "load_mission", "mission_from_dict"]

Array = NDArray[np.float64]

_TOP = ("mission", "inputs", "start", "goal", "segments", "planner", "controls", "simulation",
        "actuation", "montecarlo", "tolerance", "expect", "refine")
_MISSION = ("name", "description", "vehicle")
_INPUTS = ("axes", "thrusters", "failed")
_POSE = ("position", "euler_deg", "quaternion")
_SEGMENT = ("field", "displacement", "displacement_deg", "duration", "scaling", "name")
_PLANNER = ("scaling", "max_speed", "max_angular_speed", "max_angular_speed_deg_s",
            "max_segments", "time_budget", "max_segment_rotation_deg",
            "time_limit", "max_chains", "max_iterations", "n_seeds", "n_solutions", "rank_by",
            "seed", "switches", "fit_to_limits", "stability_ratio", "min_depth", "polish",
            "fallback")
_TOLERANCE = ("position", "attitude_deg", "allow_surface")
_EXPECT = ("final_position_error", "final_attitude_error_deg", "note")
_REFINE = ("enabled", "max_iterations", "position", "attitude_deg")
_CONTROLS = ("potential", "drag", "on_unattainable", "sample_dt")
_SIMULATION = ("dt", "method", "extra_time")
_ACTUATION = ("step", "step_mode", "step_bound_position", "step_bound_attitude_deg")
_LENGTH_UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001}
_ANGLE_UNITS = {"deg": 1.0, "rad": 180.0 / np.pi}


@dataclass(frozen=True)
class ControlOptions:
    """``[controls]``: potential policy (seed Eq. 5.46: "full", "in-span", "off"), drag
    mode ("mean", "instantaneous"), on_unattainable ("report", "fail") and the control
    sample step sample_dt (s)."""

    potential: str = "full"
    drag: str = "mean"
    on_unattainable: str = "report"
    sample_dt: float = 0.05


@dataclass(frozen=True)
class SimulationOptions:
    """``[simulation]``: integrator step dt (s), method ("rkmk4" or a solve_ivp name) and
    extra_time (s) simulated after the plan ends, holding the rest forces."""

    dt: float = 0.01
    method: str = "rkmk4"
    extra_time: float = 0.0


@dataclass(frozen=True)
class ActuationOptions:
    """``[actuation]``: schedule step (s, or "auto": the largest step whose simulated
    discretisation error stays under the bounds), step_mode ("hold", "mean") and the
    bounds of "auto" (m, degrees).  step None: the control sample step."""

    step: float | str | None = None
    step_mode: str = "hold"
    step_bound_position: float = 0.01
    step_bound_attitude_deg: float = 0.5


@dataclass(frozen=True)
class Tolerance:
    """``[tolerance]``: a run is ok when the simulated final position is within
    ``position`` m and the attitude within ``attitude_deg`` degrees of the goal, no
    thruster saturates, and (unless ``allow_surface``) the vehicle stays below the
    surface."""

    position: float = 0.1
    attitude_deg: float = 2.0
    allow_surface: bool = False


@dataclass(frozen=True)
class Expectation:
    """``[expect]``: what a reproduction of a seed experiment is expected to show —
    the final position error as [low, high] m and optionally the attitude error as
    [low, high] degrees.  A run with an expectation is judged against it instead of the
    tolerance (it reproduces the experiment when the flown miss lies in the range)."""

    final_position_error: tuple[float, float] | None = None
    final_attitude_error_deg: tuple[float, float] | None = None
    note: str = ""


@dataclass(frozen=True)
class RefineOptions:
    """``[refine]``: refine the chain against the full simulated, allocated,
    discretised execution until it ends within ``position`` m and ``attitude_deg``
    degrees of the goal, at most ``max_iterations`` flights.  Default: on for planner
    missions, off for explicit segments (the seed's own controls)."""

    enabled: bool = True
    max_iterations: int = 40
    position: float = 0.02
    attitude_deg: float = 0.5


@dataclass(frozen=True)
class Mission:
    """A parsed mission.  Poses are (R (3, 3), b (3,)); ``goal`` may be None when explicit
    segments define the motion.  Every option table is a typed object; ``raw`` keeps the
    parsed TOML (for the ``[montecarlo]`` table, read by :mod:`geoauv.study`).
    ``polish`` ("off", "time", "effort") and ``fallback`` are ``[planner]``'s direct-method
    options (:mod:`geoauv.mission.polish`; fallback defaults to on when polish is)."""

    name: str
    description: str
    vehicle: Vehicle
    inputs: InputSet
    start: tuple[Array, Array]
    goal: tuple[Array, Array] | None
    goal_values: list[float] | None
    segments: tuple[dict[str, Any], ...]
    planner: PlanOptions
    controls: ControlOptions = field(default_factory=ControlOptions)
    simulation: SimulationOptions = field(default_factory=SimulationOptions)
    actuation: ActuationOptions = field(default_factory=ActuationOptions)
    raw: dict[str, Any] = field(default_factory=dict, repr=False)
    path: str = ""
    switches: int | None = None
    tolerance: Tolerance = field(default_factory=Tolerance)
    expect: Expectation | None = None
    refine: RefineOptions = field(default_factory=RefineOptions)
    polish: str = "off"
    fallback: bool = False


#: ``[planner] polish``: "off", "time" (minimum motion time) or "effort" (minimum ∫u² at
#: the geometric plan's time), :mod:`geoauv.mission.polish`
POLISH_MODES = ("off", "time", "effort")


def _fail(where: str, field_: str, expected: str, found: Any) -> None:
    text = found if isinstance(found, str) else repr(found)
    raise MissionError(f"{where}: {field_}: expected {expected}, found {text}")


def _keys(where: str, table: Any, allowed: tuple[str, ...], path: str) -> dict[str, Any]:
    if not isinstance(table, dict):
        _fail(where, path, "a table", type(table).__name__)
    check_keys(table, allowed, path, fail_with=lambda f, e, x: _fail(where, f, e, x))
    return table


def _number_list(where: str, value: Any, n: int, path: str, units: dict[str, float],
                 default_unit: str) -> list[float]:
    unit = default_unit
    if isinstance(value, dict):
        _keys(where, value, ("value", "unit"), path)
        unit = value.get("unit", default_unit)
        if unit not in units:
            _fail(where, f"{path}.unit", "one of " + ", ".join(units), repr(unit))
        value = value.get("value")
    if (not isinstance(value, list) or len(value) != n
            or not all(isinstance(x, int | float) and not isinstance(x, bool) for x in value)):
        _fail(where, path, f"a list of {n} numbers", value)
    arr = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(arr)):
        _fail(where, path, "finite numbers", value)
    if np.any(np.abs(arr) > MAX_MAGNITUDE):
        _fail(where, path, f"numbers of magnitude at most {MAX_MAGNITUDE:g}", value)
    return list(arr * units[unit])


def _pose(where: str, table: Any, path: str) -> tuple[tuple[Array, Array], list[float]]:
    _keys(where, table, _POSE, path)
    if "position" not in table:
        _fail(where, f"{path}.position", "3 numbers (m)", "nothing")
    pos = _number_list(where, table["position"], 3, f"{path}.position", _LENGTH_UNITS, "m")
    if "quaternion" in table and "euler_deg" in table:
        _fail(where, path, "euler_deg or quaternion", "both")
    if "quaternion" in table:
        q = _number_list(where, table["quaternion"], 4, f"{path}.quaternion", {"1": 1.0}, "1")
        if np.linalg.norm(q) < 1e-12:
            _fail(where, f"{path}.quaternion", "a nonzero quaternion", q)
        pose = Pose(rotation_from_quaternion(np.asarray(q)), np.asarray(pos, dtype=float))
        values = pose.to_values()
    else:
        e = _number_list(where, table.get("euler_deg", [0.0, 0.0, 0.0]), 3,
                         f"{path}.euler_deg", _ANGLE_UNITS, "deg")
        values = pos + e
        pose = Pose.from_values(values, path)
    return pose.pair, values


def load_mission(path: str | os.PathLike[str]) -> Mission:
    """Read and validate a mission TOML file (vehicle paths relative to the file).

    Parameters
    ----------
    path : str or path
        The file.

    Returns
    -------
    Mission
        The validated mission.

    Raises
    ------
    MissionError
        A field is invalid (the message names it).
    """
    p = Path(path)
    if not p.is_file():
        raise MissionError(f"mission: expected a TOML file, found no file at {p}")
    try:
        data = tomllib.loads(p.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError, RecursionError) as exc:
        raise MissionError(f"{p.name}: expected valid TOML, found {exc}") from None
    return mission_from_dict(data, where=p.name, base_dir=p.parent)


def mission_from_dict(data: dict[str, Any], *, where: str = "mission",
                      base_dir: Path | None = None, vehicle: Vehicle | None = None) -> Mission:
    """Validate a mission given as a dict (the parsed TOML).

    Parameters
    ----------
    data : dict
        The tables.
    where : str
        Names the mission in error messages.
    base_dir : Path, optional
        Directory that relative vehicle paths are read from (default the current one).
    vehicle : Vehicle, optional
        A loaded vehicle to fly instead of ``mission.vehicle`` (which may then be left
        out), e.g. one vehicle shared by many missions.

    Returns
    -------
    Mission
        The validated mission.

    Raises
    ------
    MissionError
        A field is invalid (the message names it).
    """
    _keys(where, data, _TOP, "")
    m = _keys(where, data.get("mission", {}), _MISSION, "mission")
    name = str(m.get("name", where))
    if vehicle is None:
        vehicle = _vehicle(where, m.get("vehicle"), base_dir)
    inp = _keys(where, data.get("inputs", {}), _INPUTS, "inputs")
    given = [k for k in _INPUTS if k in inp]
    if len(given) > 1:
        _fail(where, "inputs", "one of axes, thrusters or failed", ", ".join(given))
    try:
        if not given:
            inputs = input_set(vehicle, thrusters=list(range(1, vehicle.n_thrusters + 1)))
        else:
            key = given[0]
            vals = inp[key]
            if not isinstance(vals, list):
                _fail(where, f"inputs.{key}", "a list", vals)
            inputs = input_set(vehicle, **{key: vals})
    except MissionError:
        raise
    except ValueError as exc:
        raise MissionError(f"{where}: inputs: {exc}") from None
    start, _ = _pose(where, data.get("start", {"position": [0.0, 0.0, 0.0]}), "start")
    goal = goal_values = None
    if "goal" in data:
        goal, goal_values = _pose(where, data["goal"], "goal")
    segs = data.get("segments", [])
    if not isinstance(segs, list):
        _fail(where, "segments", "an array of tables [[segments]]", segs)
    segments = []
    for k, s in enumerate(segs):
        path = f"segments[{k}]"
        _keys(where, s, _SEGMENT, path)
        fld = _number_list(where, s.get("field"), 6, f"{path}.field", {"1": 1.0}, "1")
        if "displacement" in s and "displacement_deg" in s:
            _fail(where, path, "displacement or displacement_deg", "both")
        if "displacement_deg" in s:
            deg = _scalar(where, s["displacement_deg"], f"{path}.displacement_deg")
            disp = float(np.radians(deg))
        else:
            disp = _scalar(where, s.get("displacement"), f"{path}.displacement")
        dur = _scalar(where, s.get("duration"), f"{path}.duration")
        if dur <= 0:
            _fail(where, f"{path}.duration", "a positive number (s)", dur)
        scaling = s.get("scaling", "cubic")
        if scaling not in ("cubic", "quintic", "min-effort"):
            _fail(where, f"{path}.scaling", "'cubic', 'quintic' or 'min-effort'", scaling)
        segments.append({"field": fld, "displacement": disp, "duration": dur,
                         "scaling": scaling, "name": s.get("name", f"segment {k + 1}")})
    if goal is None and not segments:
        _fail(where, "goal", "a [goal] table or [[segments]]", "neither")
    pl = dict(_keys(where, data.get("planner", {}), _PLANNER, "planner"))
    if "max_angular_speed_deg_s" in pl:
        # degrees per second for people; max_angular_speed (rad/s) is kept for old files
        if "max_angular_speed" in pl:
            _fail(where, "planner.max_angular_speed_deg_s",
                  "either it or planner.max_angular_speed (rad/s), not both", "both")
        deg = _positive(where, pl.pop("max_angular_speed_deg_s"),
                        "planner.max_angular_speed_deg_s")
        pl["max_angular_speed"] = math.radians(deg)
    switches = None
    if pl.get("scaling") == "few-switch":
        # time-optimal motions, each also flown as a piecewise-constant thrust schedule
        # with at most `switches` switchings (reported against the time-optimal one)
        pl["scaling"] = "time-optimal"
        switches = pl.get("switches", 3)
        if isinstance(switches, bool) or not isinstance(switches, int) or switches < 0:
            _fail(where, "planner.switches", "a non-negative integer", switches)
    elif "switches" in pl:
        _fail(where, "planner.switches", "only with scaling = 'few-switch'", pl["switches"])
    tol_table = _keys(where, data.get("tolerance", {}), _TOLERANCE, "tolerance")
    tolerance = Tolerance(
        position=_positive(where, tol_table.get("position", 0.1), "tolerance.position"),
        attitude_deg=_positive(where, tol_table.get("attitude_deg", 2.0),
                               "tolerance.attitude_deg"),
        allow_surface=_flag(where, tol_table.get("allow_surface", False),
                            "tolerance.allow_surface"))
    if tolerance.allow_surface and "min_depth" not in pl:
        pl["min_depth"] = None
    polish = pl.get("polish", "off")
    if polish not in POLISH_MODES:
        _fail(where, "planner.polish", "'time', 'effort' or 'off'", repr(polish))
    fallback = _flag(where, pl.get("fallback", polish != "off"), "planner.fallback")
    if (polish != "off" or fallback) and (segments or goal is None):
        key = "planner.polish" if polish != "off" else "planner.fallback"
        _fail(where, key, "a planner mission ([goal], no [[segments]])",
              "explicit segments" if segments else "no goal")
    try:
        options = PlanOptions(**{k: v for k, v in pl.items()
                                 if k not in ("switches", "polish", "fallback")})
    except (TypeError, ValueError) as exc:
        raise MissionError(f"{where}: planner: {exc}") from None
    ct = dict(_keys(where, data.get("controls", {}), _CONTROLS, "controls"))
    ct.setdefault("potential", "full")
    ct.setdefault("drag", "mean")
    ct.setdefault("on_unattainable", "report")
    ct.setdefault("sample_dt", 0.05)
    if ct["potential"] not in POTENTIAL_POLICIES:
        _fail(where, "controls.potential", " or ".join(POTENTIAL_POLICIES), ct["potential"])
    if ct["drag"] not in DRAG_MODES:
        _fail(where, "controls.drag", " or ".join(DRAG_MODES), ct["drag"])
    if ct["on_unattainable"] not in ("report", "fail"):
        _fail(where, "controls.on_unattainable", "'report' or 'fail'", ct["on_unattainable"])
    ct["sample_dt"] = _scalar(where, ct["sample_dt"], "controls.sample_dt")
    if ct["sample_dt"] <= 0:
        _fail(where, "controls.sample_dt", "a positive number (s)", ct["sample_dt"])
    sim = dict(_keys(where, data.get("simulation", {}), _SIMULATION, "simulation"))
    sim.setdefault("dt", 0.01)
    sim.setdefault("method", "rkmk4")
    sim.setdefault("extra_time", 0.0)
    sim["dt"] = _scalar(where, sim["dt"], "simulation.dt")
    if sim["dt"] <= 0:
        _fail(where, "simulation.dt", "a positive number (s)", sim["dt"])
    sim["extra_time"] = _scalar(where, sim["extra_time"], "simulation.extra_time")
    if sim["extra_time"] < 0:
        _fail(where, "simulation.extra_time", "a number >= 0 (s)", sim["extra_time"])
    sim["method"] = check_method(sim["method"], f"{where}: simulation.method", MissionError)
    for key, step in (("controls.sample_dt", ct["sample_dt"]), ("simulation.dt", sim["dt"])):
        if step < MIN_STEP:
            _fail(where, key, f"a step of at least {MIN_STEP:g} s", step)
    total = sum(seg["duration"] for seg in segments) + sim["extra_time"]
    for key, step, most in (("controls.sample_dt", ct["sample_dt"], MAX_RECORDS),
                            ("simulation.dt", sim["dt"], MAX_STEPS)):
        if total / step > most:
            _fail(where, key, f"at most {most:,} steps over the {total:g} s of the segments "
                  "and simulation.extra_time", f"{total / step:.3g} steps of {step:g} s")
    # the flight the file already fixes (its segments and extra time; a planned chain
    # adds its own duration, checked once planned): within the memory of one flight
    check_memory(flight_bytes(total / sim["dt"], vehicle.n_thrusters),
                 f"{where}: simulation.dt",
                 f"a flight of {total:g} s in {total / sim['dt']:.3g} steps of {sim['dt']:g} s",
                 "raise simulation.dt, or shorten the flight (simulation.extra_time, the "
                 "segments' durations)", MissionError)
    act = dict(_keys(where, data.get("actuation", {}), _ACTUATION, "actuation"))
    act.setdefault("step", ct["sample_dt"])
    act.setdefault("step_mode", "hold")
    act.setdefault("step_bound_position", 0.01)
    act.setdefault("step_bound_attitude_deg", 0.5)
    if act["step"] != "auto":
        act["step"] = _scalar(where, act["step"], "actuation.step")
        if act["step"] <= 0:
            _fail(where, "actuation.step", "a positive number (s) or 'auto'", act["step"])
        if act["step"] < MIN_STEP:
            _fail(where, "actuation.step", f"a step of at least {MIN_STEP:g} s or 'auto'",
                  act["step"])
        if total / act["step"] > MAX_RECORDS:
            _fail(where, "actuation.step", f"at most {MAX_RECORDS:,} steps over the "
                  f"{total:g} s of the segments and simulation.extra_time",
                  f"{total / act['step']:.3g} steps of {act['step']:g} s")
    if act["step_mode"] not in ("hold", "mean"):
        _fail(where, "actuation.step_mode", "'hold' or 'mean'", act["step_mode"])
    for key in ("step_bound_position", "step_bound_attitude_deg"):
        act[key] = _scalar(where, act[key], f"actuation.{key}")
        if act[key] <= 0:
            _fail(where, f"actuation.{key}", "a positive number", act[key])
    exp_table = _keys(where, data.get("expect", {}), _EXPECT, "expect")
    expect = None
    if exp_table:
        expect = Expectation(
            final_position_error=_range(where, exp_table.get("final_position_error"),
                                        "expect.final_position_error"),
            final_attitude_error_deg=_range(where, exp_table.get("final_attitude_error_deg"),
                                            "expect.final_attitude_error_deg"),
            note=str(exp_table.get("note", "")))
    ref_table = _keys(where, data.get("refine", {}), _REFINE, "refine")
    max_it = ref_table.get("max_iterations", 40)
    if isinstance(max_it, bool) or not isinstance(max_it, int) or not 0 <= max_it <= 100:
        _fail(where, "refine.max_iterations", "an integer in 0..100", max_it)
    refine = RefineOptions(
        enabled=_flag(where, ref_table.get("enabled", not segments), "refine.enabled"),
        max_iterations=max_it,
        position=_positive(where, ref_table.get("position", 0.02), "refine.position"),
        attitude_deg=_positive(where, ref_table.get("attitude_deg", 0.5),
                               "refine.attitude_deg"))
    controls = ControlOptions(ct["potential"], ct["drag"], ct["on_unattainable"],
                              float(ct["sample_dt"]))
    simulation = SimulationOptions(float(sim["dt"]), str(sim["method"]),
                                   float(sim["extra_time"]))
    actuation = ActuationOptions(act["step"], act["step_mode"], act["step_bound_position"],
                                 act["step_bound_attitude_deg"])
    return Mission(name, str(m.get("description", "")), vehicle, inputs, start, goal,
                   goal_values, tuple(segments), options, controls, simulation, actuation,
                   raw=data, path=where, switches=switches, tolerance=tolerance,
                   expect=expect, refine=refine, polish=str(polish), fallback=fallback)


def _vehicle(where: str, vref: Any, base_dir: Path | None) -> Vehicle:
    """The vehicle ``mission.vehicle`` names: a preset, or a file (relative to base_dir)."""
    if not isinstance(vref, str) or not vref:
        _fail(where, "mission.vehicle", "a preset name or a vehicle file", vref)
    assert isinstance(vref, str)
    candidate = (base_dir / vref) if base_dir is not None else Path(vref)
    try:
        is_path = candidate.suffix.lower() == ".toml" or "/" in vref or os.sep in vref
        return load_vehicle(candidate if is_path else vref)
    except VehicleError as exc:
        raise MissionError(f"{where}: mission.vehicle: {exc}") from None


def _positive(where: str, value: Any, path: str) -> float:
    x = _scalar(where, value, path)
    if not x > 0:
        _fail(where, path, "a positive number", value)
    return x


def _flag(where: str, value: Any, path: str) -> bool:
    if not isinstance(value, bool):
        _fail(where, path, "true or false", value)
    return bool(value)


def _range(where: str, value: Any, path: str) -> tuple[float, float] | None:
    if value is None:
        return None
    if (not isinstance(value, list) or len(value) != 2
            or not all(isinstance(x, int | float) and not isinstance(x, bool) for x in value)):
        _fail(where, path, "[low, high], two numbers", value)
    lo, hi = float(value[0]), float(value[1])
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 <= lo <= hi):
        _fail(where, path, "0 ≤ low ≤ high, finite", value)
    return lo, hi


def _scalar(where: str, value: Any, path: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        _fail(where, path, "a number", value)
    x = float(value)
    if not np.isfinite(x):
        _fail(where, path, "a finite number", value)
    if abs(x) > MAX_MAGNITUDE:
        _fail(where, path, f"a number of magnitude at most {MAX_MAGNITUDE:g}", value)
    return x
