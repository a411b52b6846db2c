"""The failure atlas: every thruster failure a vehicle can have, analysed, planned and flown.

:func:`run_atlas` takes a vehicle and, for the intact vehicle and every failure of up to
``max_failed`` thrusters (1 + 8 + 28 = 37 cases for 8 thrusters and two failures), records

* the analysis of the working thrusters: configuration accessibility, small-time local
  controllability, kinematic controllability (Proposition 4.1: the chains of decoupling
  motions reach every pose — the property the planner needs; the case's ``controllable``)
  and the decoupling families, named as ``geoauv analyze`` names them;
* for every goal of a goal set (:data:`STANDARD_GOALS` unless the caller gives its own,
  :func:`load_goals`), the whole mission pipeline :func:`geoauv.mission.execute` runs on
  it — plan, refine against the flown execution, allocate, discretise, fly open loop on
  the full model — and its verdict: reached (the run is ok: within the tolerance, 0.1 m
  and 2° by default, no saturation, below the surface), the final errors, and the
  verdict's cause when it is not.

A case whose analysis raises, or a run that raises, does not stop the atlas: the case
records the error (its type and text) and the atlas goes on.  When the decoupling analysis
of a case raises, its goals are not flown (every run would plan on that analysis); each
says so in its cause.  When only a component's parametrisation raises (the analysis as
``geoauv analyze`` prints it), the case records the error and its goals are flown on the
components the planner can use.

Cases are independent tasks (:mod:`geoauv.study.parallel`): on local worker processes by
default, in this process with ``workers=1``, or on a Dask cluster (``scheduler``).  Each
case's result depends only on the vehicle, the goals and its failed thrusters, so the atlas
is the same wherever it ran (except its wall and CPU times).  Schema: docs/atlas.md.
"""

from __future__ import annotations

import math
import os
import re
import time
import tomllib
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, replace
from itertools import combinations
from pathlib import Path
from typing import Any

from .._version import __version__
from ..errors import InputError
from ..geometry.pose import Pose
from ..vehicle import load_vehicle
from ..vehicle.model import Vehicle
from .parallel import Progress, TaskFailure, executed_text, run_tasks

__all__ = ["MAX_GOALS", "MAX_RUNS", "STANDARD_GOALS", "AtlasCase", "AtlasGoal", "AtlasResult",
           "GoalOutcome", "case_count", "case_from_text", "choose_cases", "comparable",
           "failure_cases",
           "goal_set", "goals_from_dict", "load_goals", "run_atlas"]

#: At most this many goals in a goal set.
MAX_GOALS = 100
#: At most this many runs (cases × goals) in one atlas.
MAX_RUNS = 100_000

#: The standard goal set, as a goals document (the format of :func:`load_goals`).  Every
#: goal starts at rest, level, 2 m deep (z is down), so that no motion meets the surface;
#: the mission options are a mission file's defaults (what ``geoauv run`` does with a
#: minimal mission), tolerance 0.1 m and 2°.
STANDARD_GOALS: dict[str, Any] = {"goals": [
    {"name": "surge-1m", "description": "1 m along x (ahead), same attitude",
     "start": {"position": [0.0, 0.0, 2.0]}, "goal": {"position": [1.0, 0.0, 2.0]}},
    {"name": "sway-1m", "description": "1 m along y (to starboard), same attitude",
     "start": {"position": [0.0, 0.0, 2.0]}, "goal": {"position": [0.0, 1.0, 2.0]}},
    {"name": "heave-1m", "description": "1 m along z (down), same attitude",
     "start": {"position": [0.0, 0.0, 2.0]}, "goal": {"position": [0.0, 0.0, 3.0]}},
    {"name": "yaw-90deg", "description": "a 90° yaw on the spot",
     "start": {"position": [0.0, 0.0, 2.0]},
     "goal": {"position": [0.0, 0.0, 2.0], "euler_deg": [0.0, 0.0, 90.0]}},
    {"name": "return-2m", "description": "home from a pose 2 m away, yawed 60°: back to "
                                         "the origin pose (a 2 m move and a −60° yaw)",
     "start": {"position": [1.2, -1.6, 2.0], "euler_deg": [0.0, 0.0, 60.0]},
     "goal": {"position": [0.0, 0.0, 2.0]}},
]}

_GOAL_DOC = ("options", "goals")
_GOAL_KEYS = ("name", "description", "start", "goal")
#: the mission tables a goal set may set, for every goal ([options]) or one goal
_OPTION_TABLES = ("planner", "controls", "simulation", "actuation", "tolerance", "refine")
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]{0,47}$")


# ---------------------------------------------------------------------------- goals
@dataclass(frozen=True)
class AtlasGoal:
    """One goal of the goal set.

    name : a short name (letters, digits, ``.``, ``_``, ``-``; the column of the atlas).
    description : what it asks, in words.  start, goal : x, y, z (m), roll, pitch, yaw
    (degrees; NED, ZYX Euler).  mission : the validated mission on the intact vehicle
    (each case flies it with its own inputs).
    """

    name: str
    description: str
    start: tuple[float, ...]
    goal: tuple[float, ...]
    mission: Any = field(repr=False, compare=False)

    def to_json(self) -> dict[str, Any]:
        """The goal as JSON-ready values.

        Returns
        -------
        dict
            name, description, start, goal and the tolerance the run is judged by.
        """
        tol = self.mission.tolerance
        return {"name": self.name, "description": self.description,
                "start": list(self.start), "goal": list(self.goal),
                "tolerance": {"position": tol.position, "attitude_deg": tol.attitude_deg,
                              "allow_surface": tol.allow_surface}}


def _where_fail(where: str, field_: str, expected: str, found: Any) -> None:
    text = found if isinstance(found, str) else repr(found)
    raise InputError(f"{where}: {field_}: expected {expected}, found {text}")


def goals_from_dict(data: Any, vehicle: Vehicle, *, where: str = "goals") -> list[AtlasGoal]:
    """Validate a goal set given as a dict (the parsed goals file).

    The document has an optional ``[options]`` table of mission tables applied to every
    goal (``planner``, ``controls``, ``simulation``, ``actuation``, ``tolerance``,
    ``refine``; docs/mission-format.md) and an array ``[[goals]]``, each with ``name``,
    optional ``description``, ``start`` (default at rest, level, 2 m deep), ``goal`` (a
    pose table as in a mission file) and optionally its own mission tables, which
    override the ones of ``[options]`` table by table.

    Parameters
    ----------
    data : dict
        The document.
    vehicle : Vehicle
        The vehicle (each goal is validated as a mission on it, intact).
    where : str
        Names the goal set in error messages.

    Returns
    -------
    list of AtlasGoal
        The goals, in the document's order.

    Raises
    ------
    InputError
        A field is missing or invalid (the message names it).
    """
    from ..mission.spec import mission_from_dict

    if not isinstance(data, dict):
        _where_fail(where, "document", "a table", type(data).__name__)
    for key in data:
        if key not in _GOAL_DOC:
            _where_fail(where, str(key), "one of " + ", ".join(_GOAL_DOC),
                        f"unknown key '{key}'")
    options = data.get("options", {})
    if not isinstance(options, dict):
        _where_fail(where, "options", "a table", type(options).__name__)
    for key in options:
        if key not in _OPTION_TABLES:
            _where_fail(where, f"options.{key}", "one of " + ", ".join(_OPTION_TABLES),
                        f"unknown key '{key}'")
    items = data.get("goals")
    if not isinstance(items, list) or not items:
        _where_fail(where, "goals", "an array of tables [[goals]] with at least one goal",
                    items if items is not None else "nothing")
    assert isinstance(items, list)
    if len(items) > MAX_GOALS:
        _where_fail(where, "goals", f"at most {MAX_GOALS} goals", f"{len(items)} goals")
    out: list[AtlasGoal] = []
    seen: set[str] = set()
    for k, item in enumerate(items):
        path = f"goals[{k}]"
        if not isinstance(item, dict):
            _where_fail(where, path, "a table", type(item).__name__)
        for key in item:
            if key not in _GOAL_KEYS + _OPTION_TABLES:
                _where_fail(where, f"{path}.{key}",
                            "one of " + ", ".join(_GOAL_KEYS + _OPTION_TABLES),
                            f"unknown key '{key}'")
        name = item.get("name")
        if not isinstance(name, str) or not _NAME.match(name):
            _where_fail(where, f"{path}.name", "a name of 1–48 letters, digits, '.', '_' or "
                        "'-' (starting with a letter or digit)", name if name is not None
                        else "nothing")
        assert isinstance(name, str)
        if name in seen:
            _where_fail(where, f"{path}.name", "a name no other goal has", repr(name))
        seen.add(name)
        description = item.get("description", "")
        if not isinstance(description, str):
            _where_fail(where, f"{path}.description", "a string", description)
        if "goal" not in item:
            _where_fail(where, f"{path}.goal", "a pose table (position, euler_deg)", "nothing")
        mission_doc: dict[str, Any] = {
            "mission": {"name": name, "description": description},
            "start": item.get("start", {"position": [0.0, 0.0, 2.0]}),
            "goal": item["goal"]}
        for table in _OPTION_TABLES:
            if table in item or table in options:
                mission_doc[table] = item.get(table, options.get(table))
        mission = mission_from_dict(mission_doc, where=f"{where}: {path}", vehicle=vehicle)
        start = Pose(*mission.start).to_values()
        assert mission.goal_values is not None
        out.append(AtlasGoal(name, description, tuple(float(x) for x in start),
                             tuple(float(x) for x in mission.goal_values), mission))
    return out


def load_goals(path: str | os.PathLike[str], vehicle: Vehicle) -> list[AtlasGoal]:
    """Read and validate a goals file (TOML; the format of :func:`goals_from_dict`).

    Parameters
    ----------
    path : str or path
        The file.
    vehicle : Vehicle
        The vehicle the goals are flown with.

    Returns
    -------
    list of AtlasGoal
        The goals.

    Raises
    ------
    InputError
        No such file, invalid TOML, or an invalid field (the message names it).
    """
    p = Path(path)
    if not p.is_file():
        raise InputError(f"goals: expected a TOML file, found no file at {p}")
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError, RecursionError) as exc:
        raise InputError(f"{p.name}: expected valid TOML, found {exc}") from None
    return goals_from_dict(data, vehicle, where=p.name)


def goal_set(vehicle: Vehicle, goals: Sequence[AtlasGoal] | str | os.PathLike[str] | None
             ) -> list[AtlasGoal]:
    """The goal set of an atlas: the standard one, a goals file's or a list given.

    Parameters
    ----------
    vehicle : the vehicle.
    goals : None (:data:`STANDARD_GOALS`), a goals file (:func:`load_goals`) or a list of
        :class:`AtlasGoal`.

    Returns
    -------
    list of AtlasGoal
        The goals.

    Raises
    ------
    InputError
        A bad goals file or list.
    """
    if goals is None:
        return goals_from_dict(STANDARD_GOALS, vehicle, where="standard goals")
    if isinstance(goals, str | os.PathLike):
        return load_goals(goals, vehicle)
    out = list(goals)
    if not out or not all(isinstance(g, AtlasGoal) for g in out):
        raise InputError("goals: expected a goals file or a non-empty list of AtlasGoal")
    return out


# ---------------------------------------------------------------------------- cases
def case_count(n_thrusters: int, max_failed: int) -> int:
    """The number of cases of :func:`failure_cases`: Σ_{k ≤ K} C(n, k).

    Parameters
    ----------
    n_thrusters : n.
    max_failed : K.

    Returns
    -------
    int
        The count.
    """
    return sum(math.comb(n_thrusters, k) for k in range(min(max_failed, n_thrusters) + 1))


def failure_cases(n_thrusters: int, max_failed: int = 2) -> list[tuple[int, ...]]:
    """The intact vehicle and every failure of 1 … ``max_failed`` thrusters.

    Parameters
    ----------
    n_thrusters : the vehicle's thruster count n.
    max_failed : K, 0 ≤ K ≤ n.

    Returns
    -------
    list of tuple of int
        The failed thrusters of each case (1-based, increasing): first (), then the
        single failures, then the pairs, … in lexicographic order.

    Raises
    ------
    InputError
        K outside 0 … n.
    """
    if isinstance(max_failed, bool) or not isinstance(max_failed, int) \
            or not 0 <= max_failed <= n_thrusters:
        raise InputError(f"max_failed: expected an integer in 0..{n_thrusters} (the "
                         f"vehicle's thrusters), found {max_failed!r}")
    return [c for k in range(max_failed + 1)
            for c in combinations(range(1, n_thrusters + 1), k)]


def case_from_text(text: str, vehicle: Vehicle) -> tuple[int, ...]:
    """One case from text: "none" (or "intact") or comma-separated failed thrusters,
    numbers 1 … n or names.

    Parameters
    ----------
    text : e.g. "5,6", "VFL", "none".
    vehicle : the vehicle (for the count and the names).

    Returns
    -------
    tuple of int
        The failed thrusters, 1-based, increasing.

    Raises
    ------
    InputError
        An unknown thruster or a repeated one.
    """
    words = [w.strip() for w in str(text).split(",") if w.strip()]
    if words in ([], ["none"], ["intact"]):
        return ()
    names = {t.name: k + 1 for k, t in enumerate(vehicle.thrusters)}
    out: list[int] = []
    for w in words:
        if w in names:
            k = names[w]
        else:
            try:
                k = int(w)
            except ValueError:
                k = 0
            if not 1 <= k <= vehicle.n_thrusters:
                raise InputError(f"case {text!r}: expected thruster numbers 1..."
                                 f"{vehicle.n_thrusters} or names ({', '.join(names)}), "
                                 f"found {w!r}")
        if k in out:
            raise InputError(f"case {text!r}: expected each thruster once, found {w!r} twice")
        out.append(k)
    return tuple(sorted(out))


def choose_cases(vehicle: Vehicle, *, max_failed: int = 2,
                 cases: Iterable[Sequence[int | str] | str] | None = None,
                 n_goals: int = 1) -> list[tuple[int, ...]]:
    """The cases of an atlas, checked: every failure of up to ``max_failed`` thrusters
    (:func:`failure_cases`), or the ``cases`` given, sorted the same way.

    Parameters
    ----------
    vehicle : the vehicle.
    max_failed : K (used when ``cases`` is None).
    cases : each a sequence of failed thrusters (numbers or names) or a text for
        :func:`case_from_text`.
    n_goals : the size of the goal set (for the :data:`MAX_RUNS` check).

    Returns
    -------
    list of tuple of int
        The failed thrusters of each case, 1-based.

    Raises
    ------
    InputError
        A bad count or case, or more than :data:`MAX_RUNS` runs.
    """
    v = vehicle
    if cases is None:
        count = case_count(v.n_thrusters, max_failed) if isinstance(max_failed, int) else 0
        if count * n_goals > MAX_RUNS:
            raise InputError(f"max_failed: expected at most {MAX_RUNS:,} runs, found "
                             f"{count:,} cases × {n_goals} goals; lower max_failed "
                             "or give the cases")
        return failure_cases(v.n_thrusters, max_failed)
    given = {case_from_text(c, v) if isinstance(c, str)
             else case_from_text(",".join(str(x) for x in c), v) for c in cases}
    if not given:
        raise InputError("cases: expected at least one case")
    chosen = sorted(given, key=lambda c: (len(c), c))
    if len(chosen) * n_goals > MAX_RUNS:
        raise InputError(f"cases: expected at most {MAX_RUNS:,} runs, found "
                         f"{len(chosen):,} cases × {n_goals} goals")
    return chosen


# ---------------------------------------------------------------------------- results
@dataclass
class GoalOutcome:
    """One goal flown in one case.

    goal : the goal's name.  planned : a kinematic chain to the goal was found.
    reached : the run is ok (its verdict: within the tolerance, no saturation, below the
    surface).  status : the verdict's status ("success", "infeasible", "missed",
    "diverged"), or "error" (the run raised) or "not run" (the case's analysis raised).
    final_position_error (m), final_attitude_error (deg) : of the open-loop flight (None
    without one).  cause : the verdict's cause when not reached (None when reached).
    cause_kinds : the kinds of the verdict's causes.  refine_flights : flights the
    refinement used.  plan_duration : the flown plan's duration (s).  wall_time,
    cpu_time : s, of the run.  report : the run report's path in the atlas folder (set
    by the writer, :mod:`geoauv.report.atlas`).  method : which method produced the flown
    plan ("geometric", "polished" or "direct": the latter two only with the direct
    method on, e.g. ``fallback``; None when the run raised).  attached : what the
    ``attach`` hook of
    :func:`run_atlas` returned for the run (not written to JSON); attach_error : the
    hook's error.
    """

    goal: str
    planned: bool
    reached: bool
    status: str
    final_position_error: float | None
    final_attitude_error: float | None
    cause: str | None
    cause_kinds: list[str] = field(default_factory=list)
    refine_flights: int | None = None
    plan_duration: float | None = None
    wall_time: float = 0.0
    cpu_time: float = 0.0
    report: str | None = None
    attached: Any = field(default=None, repr=False)
    attach_error: str | None = None
    method: str | None = None

    def to_json(self) -> dict[str, Any]:
        """The outcome as JSON-ready values (everything but ``attached``).

        Returns
        -------
        dict
            The fields of the class doc.
        """
        return {"goal": self.goal, "planned": self.planned, "reached": self.reached,
                "status": self.status, "final_position_error": self.final_position_error,
                "final_attitude_error": self.final_attitude_error, "cause": self.cause,
                "cause_kinds": list(self.cause_kinds), "refine_flights": self.refine_flights,
                "plan_duration": self.plan_duration, "method": self.method,
                "wall_time": self.wall_time,
                "cpu_time": self.cpu_time, "report": self.report,
                "report_error": self.attach_error}


@dataclass
class AtlasCase:
    """One case: a set of failed thrusters, its analysis and its goals.

    failed : failed thrusters, 1-based.  failed_names : their names.  inputs : the input
    set's label.  controllable : kinematically controllable (Proposition 4.1), None when
    the analysis raised.  accessible, stlcc : configuration accessibility and the STLCC
    verdict (text), None when they could not be computed.  families : the names of the
    decoupling families (as ``geoauv analyze`` prints them: a family that comes in one
    piece per drag sign pattern is named once), family_dimensions : their dimensions,
    family_pieces : how many pieces each has; None when the analysis raised.
    analysis_error : the analysis's error
    ("Type: text"), else None: either the decoupling analysis raised (then controllable
    and families are None and the goals are not flown) or a component's parametrisation,
    as ``geoauv analyze`` prints it, raised (then they are known and the goals are flown
    on what the planner can use).  error : the task itself failed (its worker was lost).
    goals : one :class:`GoalOutcome` per goal.  analysis_time, wall_time, cpu_time : s.
    """

    failed: list[int]
    failed_names: list[str]
    inputs: str
    controllable: bool | None
    accessible: bool | None
    stlcc: str | None
    families: list[str] | None
    family_dimensions: list[int] | None
    analysis_error: str | None
    goals: list[GoalOutcome]
    analysis_time: float = 0.0
    wall_time: float = 0.0
    cpu_time: float = 0.0
    error: str | None = None
    family_pieces: list[int] | None = None

    @property
    def name(self) -> str:
        """"intact", or "T5+T6" (the failed thrusters' numbers)."""
        return "intact" if not self.failed else "+".join(f"T{k}" for k in self.failed)

    @property
    def slug(self) -> str:
        """The case's folder name: "intact" or "failed-5-6"."""
        return "intact" if not self.failed else "failed-" + "-".join(map(str, self.failed))

    @property
    def reached(self) -> int:
        """How many of its goals the case reached."""
        return sum(g.reached for g in self.goals)

    def to_json(self) -> dict[str, Any]:
        """The case as JSON-ready values.

        Returns
        -------
        dict
            The fields of the class doc, with ``name`` and ``reached`` (a count).
        """
        return {"name": self.name, "failed": list(self.failed),
                "failed_names": list(self.failed_names), "inputs": self.inputs,
                "controllable": self.controllable, "accessible": self.accessible,
                "stlcc": self.stlcc, "families": self.families,
                "family_dimensions": self.family_dimensions,
                "family_pieces": self.family_pieces,
                "analysis_error": self.analysis_error, "error": self.error,
                "reached": self.reached, "goals": [g.to_json() for g in self.goals],
                "analysis_time": self.analysis_time, "wall_time": self.wall_time,
                "cpu_time": self.cpu_time}


@dataclass
class AtlasResult:
    """The atlas of one vehicle: its goal set, its cases, and how it ran (``info``:
    vehicle, thrusters, max_failed, executed, workers, wall_time, cpu_time, version)."""

    vehicle: str
    goals: list[AtlasGoal]
    cases: list[AtlasCase]
    info: dict[str, Any] = field(default_factory=dict)

    def summary(self) -> dict[str, Any]:
        """Counts over the cases.

        Returns
        -------
        dict
            cases, controllable (cases), analysis_errors, runs, reached, runs and reached
            of the controllable cases, errors (runs that raised or were not run).
        """
        runs = [g for c in self.cases for g in c.goals]
        ctrl = [g for c in self.cases if c.controllable for g in c.goals]
        return {"cases": len(self.cases),
                "controllable": sum(bool(c.controllable) for c in self.cases),
                "analysis_errors": sum(c.analysis_error is not None for c in self.cases),
                "runs": len(runs), "reached": sum(g.reached for g in runs),
                "controllable_runs": len(ctrl),
                "controllable_reached": sum(g.reached for g in ctrl),
                "errors": sum(g.status in ("error", "not run") for g in runs)}

    @property
    def complete(self) -> bool:
        """Whether every case was analysed and every run ran (no error recorded)."""
        s = self.summary()
        return s["analysis_errors"] == 0 and s["errors"] == 0 \
            and not any(c.error for c in self.cases)

    def to_json(self) -> dict[str, Any]:
        """The document written as ``atlas.json`` (docs/atlas.md).

        Returns
        -------
        dict
            ``atlas`` (how it ran), ``summary``, ``goals`` (the goal set) and ``cases``.
        """
        return {"atlas": {"vehicle": self.vehicle, **self.info}, "summary": self.summary(),
                "goals": [g.to_json() for g in self.goals],
                "cases": [c.to_json() for c in self.cases]}


def comparable(doc: Any) -> Any:
    """An atlas document (:meth:`AtlasResult.to_json`) without what depends on the
    machine: every ``*_time`` and where it ran (``executed``, ``workers``).  Two atlases of
    the same vehicle, goals and cases give equal results wherever they ran.

    Parameters
    ----------
    doc : the document, or any part of it.

    Returns
    -------
    Any
        The same data less those keys.
    """
    if isinstance(doc, dict):
        return {k: comparable(v) for k, v in doc.items()
                if not k.endswith("_time") and k not in ("executed", "workers",
                                                          "cpu_time_this_process")}
    if isinstance(doc, list):
        return [comparable(v) for v in doc]
    return doc


# ---------------------------------------------------------------------------- one case
@dataclass(frozen=True)
class _Job:
    """What every case needs (picklable)."""

    vehicle: Vehicle
    goals: tuple[AtlasGoal, ...]
    attach: Callable[[Any, GoalOutcome], Any] | None = None


def _error_text(exc: BaseException) -> str:
    return f"{type(exc).__name__}: " + (" ".join(str(exc).split()) or "(no message)")


def _fly(job: _Job, goal: AtlasGoal, inputs: Any, label: str) -> GoalOutcome:
    from ..mission.pipeline import execute

    mission = replace(goal.mission, inputs=inputs, name=f"{goal.name} ({label})")
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        run = execute(mission)
    except Exception as exc:
        return GoalOutcome(goal.name, False, False, "error", None, None,
                           f"the run raised {_error_text(exc)}", ["error"],
                           wall_time=time.perf_counter() - t0,
                           cpu_time=time.process_time() - c0)
    verdict, flight = run.verdict, run.flight
    out = GoalOutcome(
        goal.name, bool(run.kinematic.feasible), bool(verdict.ok), verdict.status,
        None if flight is None else float(flight.final_position_error),
        None if flight is None else float(flight.final_attitude_error_deg),
        None if verdict.ok else verdict.cause, [c.kind for c in verdict.causes],
        None if run.refinement is None else int(run.refinement.iterations),
        float(run.motion_time) if run.method != "geometric" else
        float(run.plan.total_time) if run.plan.feasible else None,
        wall_time=time.perf_counter() - t0, cpu_time=time.process_time() - c0,
        method=run.method)
    if job.attach is not None:
        try:
            out.attached = job.attach(run, out)
        except Exception as exc:
            out.attach_error = _error_text(exc)
    return out


def _run_case(job: _Job, failed: tuple[int, ...]) -> AtlasCase:
    """One case (a module-level function, so that it can be shipped to a worker)."""
    from ..analysis.controllable import controllability
    from ..analysis.inputs import input_set
    from ..planning.api import analysis_of

    t0, c0 = time.perf_counter(), time.process_time()
    v = job.vehicle
    names = [v.thrusters[k - 1].name for k in failed]
    inputs = (input_set(v, failed=list(failed)) if failed
              else input_set(v, thrusters=list(range(1, v.n_thrusters + 1))))
    case = AtlasCase(list(failed), names, inputs.label, None, None, None, None, None, None, [])
    try:
        dec, ctrl = analysis_of(v, inputs)
    except Exception as exc:
        case.analysis_error = _error_text(exc)
        try:                       # the verdicts that do not need the decoupling fields
            partial = controllability(v.metric, inputs)
        except Exception:
            pass
        else:
            case.accessible, case.stlcc = bool(partial.accessible), partial.stlcc_verdict
        case.analysis_time = time.perf_counter() - t0
        case.goals = [GoalOutcome(g.name, False, False, "not run", None, None,
                                  f"not flown: the analysis of {inputs.label} raised "
                                  f"{case.analysis_error}", ["error"]) for g in job.goals]
    else:
        case.controllable = bool(ctrl.kinematically_controllable)
        case.accessible, case.stlcc = bool(ctrl.accessible), ctrl.stlcc_verdict
        grouped = dec.families()
        case.families = [name for name, _, _ in grouped]
        case.family_dimensions = [int(dim) for _, dim, _ in grouped]
        case.family_pieces = [int(n) for _, _, n in grouped]
        try:
            # every component's parametrisation, as `geoauv analyze` (and a run report)
            # prints it: a component that cannot be parametrised is an analysis that
            # failed, even though the planner flies the components it can use
            dec.to_json()
        except Exception as exc:
            case.analysis_error = _error_text(exc)
        case.analysis_time = time.perf_counter() - t0
        case.goals = [_fly(job, g, inputs, case.name) for g in job.goals]
    case.wall_time = time.perf_counter() - t0
    case.cpu_time = time.process_time() - c0
    return case


def _lost(job: _Job, failed: tuple[int, ...], failure: TaskFailure) -> AtlasCase:
    """The record of a case whose task failed as a whole (e.g. its worker was lost)."""
    from ..analysis.inputs import input_set

    v = job.vehicle
    text = f"the case's task failed: {failure.kind}: {failure.text}"
    label = (input_set(v, failed=list(failed)) if failed
             else input_set(v, thrusters=list(range(1, v.n_thrusters + 1)))).label
    return AtlasCase(list(failed), [v.thrusters[k - 1].name for k in failed], label,
                     None, None, None, None, None, None,
                     [GoalOutcome(g.name, False, False, "error", None, None, text, ["error"])
                      for g in job.goals], error=text)


# ---------------------------------------------------------------------------- the atlas
def run_atlas(
    vehicle: Vehicle | str | os.PathLike[str],
    *,
    goals: Sequence[AtlasGoal] | str | os.PathLike[str] | None = None,
    max_failed: int = 2,
    cases: Iterable[Sequence[int | str] | str] | None = None,
    workers: int | None = None,
    scheduler: Any = None,
    progress: Any = None,
    attach: Callable[[Any, GoalOutcome], Any] | None = None,
    on_case: Callable[[AtlasCase], None] | None = None,
    fallback: bool = False,
) -> AtlasResult:
    """Analyse, plan and fly a goal set for every thruster failure of a vehicle.

    Parameters
    ----------
    vehicle : Vehicle, preset name or vehicle TOML file.
    goals : the goal set: a list of :class:`AtlasGoal`, a goals file
        (:func:`load_goals`), or None for :data:`STANDARD_GOALS`.
    max_failed : K: the intact vehicle and every failure of 1 … K thrusters
        (:func:`failure_cases`); default 2.
    cases : instead of ``max_failed``: the cases, each a sequence of failed thrusters
        (1-based numbers or names; empty for the intact vehicle) or a text for
        :func:`case_from_text`.
    workers : local worker processes (default: one per core, at most one per case;
        1 runs every case in this process).
    scheduler : the address of a dask.distributed scheduler, or a ``distributed.Client``:
        each case becomes one task there (instead of local processes).
    progress : True for a bar on stderr (tqdm, or one line per case), a callable
        ``(done, total)``, or None / False.
    attach : called in the worker as ``attach(run, outcome)`` after every run
        (:class:`~geoauv.mission.MissionRun`, :class:`GoalOutcome`); its return value
        is kept as ``outcome.attached`` (e.g. the files of a run report).  It must be
        picklable (a module-level function or a ``functools.partial`` of one).
    on_case : called in this process with each :class:`AtlasCase` as it finishes
        (cases finish in any order).
    fallback : every goal's mission with ``[planner] fallback`` on: when no geometric
        chain arrives, the direct method (CasADi + IPOPT, extra ``geoauv[optimal]``)
        is flown before the goal counts as not reached (:mod:`geoauv.mission.polish`).

    Returns
    -------
    AtlasResult
        The cases in the order of :func:`failure_cases` (or of ``cases``, sorted the same
        way, repeats dropped).

    Raises
    ------
    InputError
        Bad vehicle, goals, cases or counts (the message names the field), or more than
        :data:`MAX_RUNS` runs.
    MissingDependencyError
        A scheduler is given but dask.distributed is not installed, or ``fallback``
        without CasADi.
    """
    if scheduler is not None and workers is not None:
        raise InputError("scheduler and workers: give one or the other, not both")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):
        raise InputError(f"workers: expected a positive integer, found {workers!r}")
    v = vehicle if isinstance(vehicle, Vehicle) else load_vehicle(vehicle)
    goals_ = goal_set(v, goals)
    if fallback:
        from ..mission.polish import require_optimal

        require_optimal("fallback")
        goals_ = [replace(g, mission=replace(g.mission, fallback=True)) for g in goals_]
    chosen = choose_cases(v, max_failed=max_failed, cases=cases, n_goals=len(goals_))
    if scheduler is None:
        processes = min(workers or os.cpu_count() or 1, len(chosen))
    else:
        processes = None
    job = _Job(v, tuple(goals_), attach)
    # the cases with the most failed thrusters are the slowest: start them first, so that
    # no worker is left with one long case at the end (the results come back in order)
    order = sorted(range(len(chosen)), key=lambda i: (-len(chosen[i]), i))
    started, cpu0 = time.perf_counter(), time.process_time()
    bar = Progress(progress, len(chosen), f"atlas {v.name}", unit="case")

    def finished(i: int, value: Any) -> None:
        if isinstance(value, TaskFailure):
            value = _lost(job, chosen[i], value)
            results[i] = value
        if on_case is not None:
            on_case(value)

    results: list[Any] = [None] * len(chosen)
    try:
        done = run_tasks(_run_case, job, chosen, scheduler=scheduler,
                         processes=processes if processes and processes > 1 else None,
                         progress=bar, order=order, on_result=finished, capture_errors=True,
                         key="geoauv-atlas")
    finally:
        bar.close()
    out = [r if isinstance(r, AtlasCase) else results[i] for i, r in enumerate(done)]
    info = {
        "thrusters": [t.name for t in v.thrusters],
        "max_failed": None if cases is not None else max_failed,
        "executed": executed_text(scheduler=scheduler, processes=processes),
        "workers": processes if scheduler is None else None,
        "wall_time": time.perf_counter() - started,
        "cpu_time": sum(c.cpu_time for c in out),
        "cpu_time_this_process": time.process_time() - cpu0,
        "controllable_means": "kinematically controllable (Proposition 4.1)",
        "fallback": bool(fallback or any(g.mission.fallback for g in goals_)),
        "geoauv_version": __version__,
    }
    return AtlasResult(v.name, list(goals_), out, info)
