"""Benchmark: geoauv's planner, a direct trajectory optimisation (CasADi + IPOPT), and
geoauv's plans polished by it (issue 22).

The same goals are solved three ways and every answer is flown on geoauv's own
simulator (:func:`geoauv.simulation.simulate`, RKMK4, dt 0.01 s) from rest:

* **geoauv**: the mission pipeline — the automatic planner with time-optimal scalings
  (``planner.scaling = "time-optimal"``, potential "in-span"), the chain refined against
  its flown execution (:func:`geoauv.mission.plan_mission`), the allocated
  sample-and-hold thruster schedule (``mission_schedule``).
* **direct**: what a careful user of CasADi would write instead, and nothing from
  geoauv's planner: :func:`geoauv.planning.direct.solve_direct` — multiple shooting on the
  full model (N = 40 intervals × 3 RK4 steps, the working thrusters' forces piecewise
  constant within their limits), minimum T + 1e-5·∫u² over a free T ∈ [0.2, 60] s, rest
  to rest, below the surface, every twist component within 3 m/s or rad/s; unknowns
  scaled to O(1); the standard initial guess — poses along the SE(3) geodesic
  g0·exp(s(t)·log(g0⁻¹g1)) with a cubic s, the matching twists, and least-squares thrust
  of the wrench the model needs along it (clipped to the limits), T₀ = 4 s + 2 s/m ·
  distance + 2 s/rad · angle; IPOPT (MUMPS) with up to 3000 iterations.  It is exactly
  the fallback of the mission pipeline (:func:`geoauv.mission.polish.direct_plan`).
* **polish+fallback**: geoauv's plan above, then ``[planner] polish = "time"`` with the
  fallback (:func:`geoauv.mission.polish.optimise`): the refined chain's flight is the
  warm start of the same direct problem (at most 500 iterations), which is also solved
  from the geodesic (the direct row's solve: the same deterministic problem, not solved
  twice); every answer is flown, and the shortest that arrives is kept when it is
  shorter than the geometric plan; when no geometric plan arrives, the direct method
  above is the fallback.  The per-goal rows give both starts ("warm", "geodesic"), so
  what the geometric warm start contributes on its own is visible too.

A goal counts as *reached* only by its flight: the flown end pose within 0.1 m and 2° of
the goal and the flown path never above the surface — whatever IPOPT's return status
(reported per goal with its iteration count).  Motion time is the planned duration,
∫u² the thrust-squared integral of the flown (clipped) schedule over that time, compute
time the CPU time of planning (geoauv: planning, refinement and schedule; direct: the
NLP; polish: the optimisation after the geometric plan, including the flights that
judge it) — CPU time, because the machine is shared.

Goals: issue 10's random goals (start at rest 2 m deep; goal within ±4 m horizontally,
0.5–6 m deep, roll and pitch within ±60°, any yaw): ODIN with axes {3,4,5}, the BlueROV2
Heavy with random single (first half) and double failures; the benchmark's draw (seed
10) and a fresh draw (seed 22), 20 of each vehicle each.

Run: python benchmarks/bench_direct.py [--quick] [--goals N] [--draw NAME] [--json]

``--goals N`` takes the first N goals of each vehicle in each draw (the full benchmark is
N = 20, several CPU-hours); ``--draw benchmark`` or ``--draw fresh`` runs one draw, so the
two can run as two processes, and ``--combine a.json b.json`` joins their ``--json``
outputs into one result (the summary and aims recomputed over all goals).
"""

from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from geoauv.geometry.rotations import rotation_from_euler
from geoauv.geometry.so3 import log_so3
from geoauv.planning.direct import DirectOptions
from geoauv.simulation import simulate, thruster_input

POSITION_TOL = 0.1  # m
ATTITUDE_TOL_DEG = 2.0
SEEDS = {"benchmark": 10, "fresh": 22}
#: the polish's motion time where both it and the direct method arrive: at most this
#: many times the direct method's (issue 22)
TIME_RATIO_AIM = 1.05


# =====================================================================================
# goals
# =====================================================================================
@dataclass(frozen=True)
class Case:
    """One benchmark goal: vehicle preset, failed thrusters (1-based) or axes, start
    and goal as (x, y, z m, roll, pitch, yaw deg)."""

    vehicle: str
    label: str
    axes: tuple[int, ...] | None
    failed: tuple[int, ...] | None
    start: tuple[float, ...]
    goal: tuple[float, ...]


def _goal(rng: np.random.Generator) -> tuple[float, ...]:
    x, y = rng.uniform(-4.0, 4.0, size=2)
    z = rng.uniform(0.5, 6.0)
    roll, pitch = rng.uniform(-60.0, 60.0, size=2)
    yaw = rng.uniform(-180.0, 180.0)
    return tuple(float(v) for v in (x, y, z, roll, pitch, yaw))


def cases(n_odin: int = 20, n_rov: int = 20, seed: int = SEEDS["benchmark"]) -> list[Case]:
    """The goals of issue 10: ODIN with axes {3,4,5}; the BlueROV2 Heavy with random
    single and double thruster failures (half each); start at rest 2 m deep."""
    rng = np.random.default_rng(seed)
    start = (0.0, 0.0, 2.0, 0.0, 0.0, 0.0)
    out = [Case("odin", "ODIN {3,4,5}", (3, 4, 5), None, start, _goal(rng))
           for _ in range(n_odin)]
    for k in range(n_rov):
        count = 1 if k < (n_rov + 1) // 2 else 2
        failed = tuple(sorted(int(i) for i in rng.choice(np.arange(1, 9), count,
                                                         replace=False)))
        out.append(Case("bluerov2-heavy", f"BlueROV2 failed {failed}", None, failed, start,
                        _goal(rng)))
    return out


def _pose(values: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray]:
    r = rotation_from_euler(*np.radians(values[3:]))
    return np.asarray(r), np.asarray(values[:3], dtype=float)


def mission_of(case: Case) -> Any:
    """The case as a planner mission (time-optimal scalings, potential "in-span")."""
    from geoauv.mission import mission_from_dict

    inputs = ({"axes": list(case.axes)} if case.axes is not None else
              {"failed": list(case.failed or ())})
    return mission_from_dict({
        "mission": {"name": case.label, "vehicle": case.vehicle},
        "inputs": inputs,
        "start": {"position": list(case.start[:3]), "euler_deg": list(case.start[3:])},
        "goal": {"position": list(case.goal[:3]), "euler_deg": list(case.goal[3:])},
        "planner": {"scaling": "time-optimal", "polish": "time"},
        "controls": {"potential": "in-span"},
    })


# =====================================================================================
# outcome, flown on geoauv's simulator
# =====================================================================================
@dataclass(frozen=True)
class Outcome:
    """What one method did for one goal."""

    solved: bool  # an answer came back (planner feasible / IPOPT converged)
    reached: bool  # the flown end pose within the tolerances, below the surface
    motion_time: float  # s (nan when nothing was returned)
    effort: float  # ∫ Σ u² dt, N²·s
    compute_time: float  # CPU s
    position_error: float  # m, flown
    attitude_error_deg: float  # flown
    min_depth: float  # m, flown (z ≥ 0 is below the surface)
    note: str = ""  # IPOPT's return status and iterations, or why nothing came back
    method: str = ""  # polish+fallback: which method's plan is flown


def fly(vehicle: Any, case: Case, times: np.ndarray, forces: np.ndarray, duration: float,
        dt: float = 0.01) -> tuple[float, float, float, float]:
    """Simulate a piecewise-constant schedule (forces (k, n) from times (k,)) from rest
    at the start; (position error m, attitude error deg, min depth m, ∫u² N²·s)."""
    from geoauv.actuation import thrust_squared_integral

    lo, hi = vehicle.thrust_limits
    ctl = thruster_input(vehicle.thruster_matrix, forces, times, limits=(lo, hi))
    run = simulate(vehicle, duration, ctl, initial_pose=_pose(case.start), dt=dt)
    rg, bg = _pose(case.goal)
    pos = float(np.linalg.norm(run.positions[-1] - bg))
    att = float(np.degrees(np.linalg.norm(log_so3(rg.T @ run.rotations[-1]))))
    effort = thrust_squared_integral(times, np.clip(forces, lo, hi), hold=True,
                                     end=duration)[1]
    ok = run.status == "success"
    return (pos if ok else math.inf, att if ok else math.inf,
            float(np.min(run.positions[:, 2])), float(effort))


def _outcome(vehicle: Any, case: Case, solved: bool, times: np.ndarray, forces: np.ndarray,
             duration: float, compute: float, note: str = "", method: str = "") -> Outcome:
    if not (math.isfinite(duration) and duration > 0 and np.all(np.isfinite(forces))):
        return _failed(compute, note or "no finite answer")
    pos, att, depth, effort = fly(vehicle, case, times, forces, duration)
    reached = pos <= POSITION_TOL and att <= ATTITUDE_TOL_DEG and depth >= 0.0
    return Outcome(solved, bool(reached), duration, effort, compute, pos, att, depth, note,
                   method)


def _failed(compute: float, note: str) -> Outcome:
    nan = float("nan")
    return Outcome(False, False, nan, nan, compute, nan, nan, nan, note)


def _ipopt(sol: Any) -> str:
    return f"{sol.return_status}, {sol.iterations} it"


# =====================================================================================
# the three methods
# =====================================================================================
@dataclass
class Geometric:
    """geoauv's plan of one goal, kept for the polish."""

    mission: Any
    plan: Any
    flight: Any
    verdict: Any
    outcome: Outcome


def geoauv_solve(case: Case) -> Geometric:
    """Plan with geoauv (time-optimal scalings), refine the chain against its flown
    execution, build the schedule ``geoauv run`` flies, fly it."""
    from geoauv.mission import fly_schedule, judge, mission_schedule, plan_mission
    from geoauv.mission.verdict import judge_infeasible

    mission = mission_of(case)
    t0 = time.process_time()
    try:
        plan = plan_mission(mission)
        sched = mission_schedule(mission, plan) if plan.feasible else None
    except Exception as exc:  # the benchmark records failures, it does not stop
        failed = _failed(time.process_time() - t0, f"{type(exc).__name__}: {exc}")
        # as the pipeline does (execute): a chain refused late (e.g. too long to fly)
        # leaves the kinematic plan on record, so the direct method and the fallback
        # are still tried on the goal
        return Geometric(mission, _kinematic(mission), None, judge_infeasible(str(exc)),
                         failed)
    compute = time.process_time() - t0
    if sched is None:
        return Geometric(mission, plan, None, judge_infeasible(plan.reason),
                         _failed(compute, f"infeasible: {plan.reason}"))
    flight = fly_schedule(mission, plan, sched)
    verdict = judge(mission, plan, flight)
    out = _outcome(mission.vehicle, case, True, sched.t, sched.forces,
                   float(plan.total_time), compute, method="geometric")
    return Geometric(mission, plan, flight, verdict, out)


def _kinematic(mission: Any) -> Any:
    """The unrefined kinematic plan (what ``execute`` keeps when a later stage refuses
    the chain), or None when planning itself raised."""
    from geoauv.mission.pipeline import kinematic_plan

    try:
        return kinematic_plan(mission)
    except Exception:  # the benchmark records failures, it does not stop
        return None


def direct_solve(case: Case, geo: Geometric) -> tuple[Outcome, Any]:
    """The direct method from the SE(3) geodesic (module doc; the pipeline's fallback),
    its piecewise-constant thrust flown on geoauv's simulator; also the DirectPlan (the
    polish's second start is this very problem)."""
    from geoauv.mission.polish import direct_plan

    t0 = time.process_time()
    dp = direct_plan(geo.mission, geo.plan)
    compute = time.process_time() - t0
    sched = dp.schedule
    return _outcome(geo.mission.vehicle, case, dp.solution.ok, sched.t, sched.forces,
                    dp.duration, compute, _ipopt(dp.solution), "direct"), dp


def polished_solve(case: Case, geo: Geometric, direct: Outcome, dp: Any
                   ) -> tuple[Outcome, dict[str, Any] | None]:
    """geoauv's plan polished for minimum time, with the direct-method fallback
    (:func:`geoauv.mission.polish.optimise`).  Its second start, the direct method from
    the geodesic, is the direct row's solve (the same deterministic problem, not solved
    twice); compute time is the optimisation's (the geometric plan's is the geoauv
    row's) plus that solve's when the optimisation used it.  Also the warm start's own
    answer (None when there was no geometric plan to start from)."""
    from geoauv.mission.polish import optimise

    if geo.plan is None:
        return _failed(0.0, geo.outcome.note), None
    t0 = time.process_time()
    opt = optimise(geo.mission, geo.plan, geo.flight, geo.verdict, geodesic=dp)
    compute = time.process_time() - t0
    if dp is not None and (dp is opt.direct or dp is opt.fallback):
        compute += direct.compute_time
    notes = []
    for name, cand in (("warm", opt.polished), ("geodesic", opt.direct),
                       ("fallback", opt.fallback)):
        if cand is not None:
            notes.append(f"{name} {_ipopt(cand.solution)}, T {cand.duration:.3g}, "
                         f"{'arrives' if cand.arrives else 'misses'}")
    note = "; ".join(notes)
    warm = None
    if opt.polished is not None:
        sched = opt.polished.schedule
        w = _outcome(geo.mission.vehicle, case, opt.polished.solution.ok, sched.t,
                     sched.forces, opt.polished.duration, float("nan"))
        warm = {"reached": w.reached, "motion_time": w.motion_time,
                "status": opt.polished.solution.return_status,
                "iterations": opt.polished.solution.iterations}
    kept = opt.kept
    if kept is None:
        g = geo.outcome
        return Outcome(g.solved, g.reached, g.motion_time, g.effort, compute,
                       g.position_error, g.attitude_error_deg, g.min_depth, note,
                       "geometric"), warm
    return _outcome(geo.mission.vehicle, case, kept.solution.ok, kept.schedule.t,
                    kept.schedule.forces, kept.duration, compute, note, opt.method), warm


METHODS = ("geoauv", "direct", "polish+fallback")


# =====================================================================================
# table
# =====================================================================================
def _summary(rows: list[Outcome]) -> dict[str, float]:
    ok = [r for r in rows if r.reached]

    def med(values: list[float]) -> float:
        return float(np.median(values)) if values else float("nan")

    return {
        "goals": len(rows),
        "solved": sum(r.solved for r in rows),
        "reached": len(ok),
        "motion_time_median_s": med([r.motion_time for r in ok]),
        "effort_median_N2s": med([r.effort for r in ok]),
        "compute_median_s": med([r.compute_time for r in rows]),
        "compute_max_s": float(max((r.compute_time for r in rows), default=float("nan"))),
    }


def _group(c: Case, draw: str) -> str:
    return ("ODIN {3,4,5}" if c.vehicle == "odin" else "BlueROV2 failures") + f", {draw}"


def run(n_goals: int = 20, quick: bool = False, verbose: bool = True,
        draws: tuple[str, ...] = tuple(SEEDS), rows: str | None = None) -> dict[str, Any]:
    """The three methods on the first ``n_goals`` goals of each vehicle in each of
    ``draws``; per group a summary, per goal the rows, and the aims of issue 22
    (``verbose``: a line per goal and method on stderr, the run takes hours; ``rows``: a
    file each goal's row is appended to as one JSON line when it is done)."""
    n = 2 if quick else int(n_goals)
    unknown = [d for d in draws if d not in SEEDS]
    if unknown:
        raise ValueError(f"draws: expected some of {sorted(SEEDS)}, found {unknown}")
    todo = [(draw, c) for draw in draws for c in cases(n, n, SEEDS[draw])]
    per_goal = []
    for draw, c in todo:
        group = _group(c, draw)
        geo = geoauv_solve(c)
        try:
            direct, dp = direct_solve(c, geo)
        except Exception as exc:  # the benchmark records failures, it does not stop
            direct, dp = _failed(float("nan"), f"{type(exc).__name__}: {exc}"), None
        try:
            pf, warm = polished_solve(c, geo, direct, dp)
        except Exception as exc:
            pf, warm = _failed(float("nan"), f"{type(exc).__name__}: {exc}"), None
        outs = {"geoauv": geo.outcome, "direct": direct, "polish+fallback": pf}
        row: dict[str, Any] = {"case": f"{c.label} -> {np.round(c.goal, 2).tolist()}",
                               "group": group, "warm": warm}
        for name, out in outs.items():
            row[name] = asdict(out)
            if verbose:
                print(f"{name:15s} {row['case']}: reached={out.reached} T={out.motion_time:.3g} "
                      f"pos={out.position_error:.3g} att={out.attitude_error_deg:.3g} "
                      f"cpu={out.compute_time:.3g} {out.method} {out.note}", file=sys.stderr,
                      flush=True)
        g, d, p = row["geoauv"], row["direct"], row["polish+fallback"]
        if g["reached"] and d["reached"]:
            row["time_ratio_direct_over_geoauv"] = d["motion_time"] / g["motion_time"]
        if p["reached"] and d["reached"]:
            row["time_ratio_polished_over_direct"] = p["motion_time"] / d["motion_time"]
        if warm is not None and warm["reached"] and d["reached"]:
            row["time_ratio_warm_over_direct"] = warm["motion_time"] / d["motion_time"]
        per_goal.append(row)
        if rows is not None:
            with open(rows, "a", encoding="utf-8") as fh:
                fh.write(json.dumps(row, default=float) + "\n")
    return _result(per_goal, {**DirectOptions().to_json(), "quick": quick,
                              "goals_per_vehicle_and_draw": n,
                              "seeds": {d: SEEDS[d] for d in draws}, "commit": _commit()})


def _commit() -> str | None:
    """The checkout's commit (the figures belong to that code), None outside git."""
    import subprocess
    from pathlib import Path

    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                             text=True, cwd=Path(__file__).parent, check=True)
    except (OSError, subprocess.CalledProcessError):
        return None
    return out.stdout.strip() or None


def _result(per_goal: list[dict[str, Any]], settings: dict[str, Any]) -> dict[str, Any]:
    """Summary per group and the aims, computed from the per-goal rows."""
    groups: dict[str, dict[str, list[Outcome]]] = {}
    for row in per_goal:
        for name in METHODS:
            groups.setdefault(row["group"], {}).setdefault(name, []).append(
                Outcome(**row[name]))
    summary = {grp: {name: _summary(rows) for name, rows in by.items()}
               for grp, by in groups.items()}
    out = {"summary": summary, "aims": _aims(summary, per_goal), "settings": settings,
           "goals": per_goal}
    n = int(settings.get("goals_per_vehicle_and_draw", 20))
    if n < 20:  # benchmarks/run.py puts this beside the aims measured on this sample
        out["reduced"] = (f"reduced run: {n} goals per vehicle and draw, "
                          f"{len(per_goal)} in all")
    return out


def combine(results: list[dict[str, Any]]) -> dict[str, Any]:
    """One result from several :func:`run` results with the same settings and disjoint
    draws (e.g. the two draws run as two processes)."""
    base = {k: v for k, v in results[0]["settings"].items() if k != "seeds"}
    seeds: dict[str, int] = {}
    for res in results:
        other = {k: v for k, v in res["settings"].items() if k != "seeds"}
        if other != base:
            raise ValueError(f"settings differ: {base} and {other}")
        if set(seeds) & set(res["settings"]["seeds"]):
            raise ValueError(f"a draw twice: {sorted(seeds)} and "
                             f"{sorted(res['settings']['seeds'])}")
        seeds.update(res["settings"]["seeds"])
    return _result([row for res in results for row in res["goals"]],
                   {**base, "seeds": seeds})


def _aims(summary: dict[str, Any], per_goal: list[dict[str, Any]]) -> dict[str, Any]:
    """Issue 22's aims, measured: per group, reached by polish+fallback minus the better
    of the other two; where polish+fallback and direct both arrive, the largest ratio of
    motion times; the polish's compute time beside the geometric plan's."""
    margin = {grp: by["polish+fallback"]["reached"]
              - max(by["geoauv"]["reached"], by["direct"]["reached"])
              for grp, by in summary.items()}
    ratios = [r["time_ratio_polished_over_direct"] for r in per_goal
              if "time_ratio_polished_over_direct" in r]
    warm = [r["time_ratio_warm_over_direct"] for r in per_goal
            if "time_ratio_warm_over_direct" in r]
    warm_reached = sum(bool(r["warm"] and r["warm"]["reached"]) for r in per_goal)
    geo_cpu = [r["geoauv"]["compute_time"] for r in per_goal]
    pol_cpu = [r["polish+fallback"]["compute_time"] for r in per_goal]
    return {
        "reached_margin_min": float(min(margin.values())) if margin else float("nan"),
        "reached_margin": margin,
        "both_reached": len(ratios),
        "time_ratio_polished_over_direct_max": float(max(ratios)) if ratios else float("nan"),
        "time_ratio_polished_over_direct_median": float(np.median(ratios)) if ratios
        else float("nan"),
        "time_ratio_over_aim": int(sum(r > TIME_RATIO_AIM for r in ratios)),
        "warm_reached": int(warm_reached),
        "warm_both_reached": len(warm),
        "time_ratio_warm_over_direct_median": float(np.median(warm)) if warm
        else float("nan"),
        "time_ratio_warm_over_direct_max": float(max(warm)) if warm else float("nan"),
        "warm_over_aim": int(sum(r > TIME_RATIO_AIM for r in warm)),
        "geometric_compute_median_s": float(np.median(geo_cpu)),
        "geometric_compute_max_s": float(np.max(geo_cpu)),
        "polish_compute_median_s": float(np.median(pol_cpu)),
        "polish_compute_max_s": float(np.max(pol_cpu)),
    }


def table(result: dict[str, Any]) -> list[str]:
    """The summary Markdown table of a :func:`run` result."""
    lines = ["| goals | method | reached (flown ≤ 0.1 m, 2°) | IPOPT / planner success | "
             "motion time median s | ∫u² median N²·s | compute median CPU s | "
             "compute max CPU s |",
             "|---|---|---|---|---|---|---|---|"]
    for grp, by in result["summary"].items():
        for name, s in by.items():
            lines.append(
                f"| {grp} | {name} | {s['reached']}/{s['goals']} | {s['solved']}/{s['goals']} "
                f"| {s['motion_time_median_s']:.3g} | {s['effort_median_N2s']:.4g} "
                f"| {s['compute_median_s']:.3g} | {s['compute_max_s']:.3g} |")
    return lines


def _wins(result: dict[str, Any]) -> list[str]:
    """Per group, which of geoauv and direct did better on each figure (from the numbers)."""
    out = []
    for grp, by in result["summary"].items():
        g, d = by["geoauv"], by["direct"]
        parts = []
        for key, label, better in (("reached", "goals reached", max),
                                   ("motion_time_median_s", "median motion time", min),
                                   ("effort_median_N2s", "median ∫u²", min),
                                   ("compute_median_s", "median compute time", min)):
            gv, dv = g[key], d[key]
            if not (math.isfinite(gv) and math.isfinite(dv)) or gv == dv:
                parts.append(f"{label}: tie or not comparable (geoauv {gv:.3g}, "
                             f"direct {dv:.3g})")
                continue
            who = "geoauv" if better(gv, dv) == gv else "direct"
            ratio = (max(gv, dv) / min(gv, dv)) if min(gv, dv) > 0 else float("inf")
            parts.append(f"{label}: {who} (geoauv {gv:.3g}, direct {dv:.3g}: ×{ratio:.2g})"
                         if key != "reached" else
                         f"{label}: {who} (geoauv {gv:.0f}, direct {dv:.0f})")
        out.append(f"- {grp} — " + "; ".join(parts) + ".")
    return out


def _methods(result: dict[str, Any]) -> list[str]:
    """Per group, how often polish+fallback flew the geometric, the polished (warm start)
    and the direct (geodesic start) plan."""
    out = []
    for grp in result["summary"]:
        count: dict[str, int] = {}
        for row in result["goals"]:
            if row["group"] == grp:
                method = row["polish+fallback"]["method"] or "none"
                count[method] = count.get(method, 0) + 1
        out.append(f"- {grp}: " + ", ".join(f"{k} {v}" for k, v in sorted(count.items())))
    return out


def _statuses(result: dict[str, Any], warm: bool = False) -> list[str]:
    """How often each IPOPT return status came back for the direct method (``warm``:
    for the polish's warm start from the geometric plan), per group."""
    out = []
    for grp in result["summary"]:
        count: dict[str, int] = {}
        for row in result["goals"]:
            if row["group"] == grp:
                if warm:
                    status = row["warm"]["status"] if row["warm"] else "no geometric plan"
                else:
                    status = row["direct"]["note"].split(",")[0] or "no answer"
                count[status] = count.get(status, 0) + 1
        out.append(f"- {grp}: " + ", ".join(f"{k} {v}" for k, v in sorted(count.items())))
    return out


def markdown(result: dict[str, Any]) -> list[str]:
    """The docs/benchmarks.md section of a :func:`run` result."""
    st, aims = result["settings"], result["aims"]
    n = int(st.get("goals_per_vehicle_and_draw", 20))
    draws = ", ".join(f"{d} (seed {seed})" for d, seed in st["seeds"].items())
    scope = (f"**A reduced run**: {n} goals of each vehicle in each draw — "
             f"{len(result['goals'])} goals in all ({draws}), not the benchmark's 20 per "
             "vehicle and draw (those take several CPU-hours); the figures below are "
             f"for these {len(result['goals'])} goals only. The ODIN goals are the first "
             f"{n} of the 20-goal run's; the BlueROV2 goals are not a subset of its "
             f"BlueROV2 goals (:func:`cases` draws them after the {n} ODIN goals from the "
             f"same stream, {(n + 1) // 2} single and {n // 2} double failures), but a "
             "draw of the same distribution."
             if n < 20 else f"{len(result['goals'])} goals ({draws}).")
    if st.get("commit"):
        scope += f" Measured at commit {st['commit']}."
    lines = [
        "## direct: geoauv, a direct trajectory optimisation (CasADi + IPOPT), and the "
        "polish (issue 22)",
        "",
        "Written by `benchmarks/bench_direct.py` (its docstring has the full problems). "
        "Issue 10's random goals (start at rest 2 m deep; goal within ±4 m horizontally, "
        f"0.5–6 m deep, roll and pitch within ±60°, any yaw); draws: {draws}. "
        "*geoauv*: the planner with time-optimal scalings, refined against its flight. "
        "*direct*: multiple shooting on the same model (`geoauv.planning.direct`: "
        f"{st['intervals']} intervals × {st['substeps']} RK4 steps, piecewise-constant "
        f"forces of the working thrusters within their limits, minimum T + "
        f"{st['effort_weight']:g}·∫u² over a free T ∈ [{st['t_min']:g}, {st['t_max']:g}] s, "
        "unknowns scaled to O(1), from the SE(3)-geodesic guess with matching twists and "
        f"least-squares thrust, IPOPT up to {st['max_iter']} iterations) — nothing from "
        "geoauv's planner. *polish+fallback*: geoauv's plan with `[planner] polish = "
        "\"time\"`: its flight is IPOPT's warm start (at most 500 iterations), the same "
        "problem is also solved from the geodesic (the direct row's solve), every answer "
        "is flown and the shortest that arrives is kept if it beats the geometric plan; "
        "the direct method is the fallback when no geometric plan arrives. "
        "Every answer is flown on geoauv's simulator; *reached* counts only the flight: "
        "end pose within 0.1 m and 2°, never above the surface, whatever IPOPT's status. "
        "Motion time and ∫u² are medians over the goals that method reached; compute "
        "time is CPU time over all goals (polish: the optimisation after the geometric "
        "plan, its flights included). The machine was shared with other jobs.",
        "",
        scope,
        "",
        *table(result),
        "",
        "Issue 22's aims, measured:",
        "",
        "- reached by polish+fallback minus max(geoauv, direct), per group: "
        + ", ".join(f"{grp} {m:+d}" for grp, m in aims["reached_margin"].items())
        + f" (smallest {aims['reached_margin_min']:+.0f}; aim ≥ 0: "
        + ("holds" if aims["reached_margin_min"] >= 0 else "does not hold")
        + f"{' on this sample' if n < 20 else ''}).",
        f"- goals where polish+fallback and direct both arrive: {aims['both_reached']}; "
        "there the polished motion time is at most "
        f"{aims['time_ratio_polished_over_direct_max']:.4g}× the direct method's (median "
        f"{aims['time_ratio_polished_over_direct_median']:.4g}×; "
        f"{aims['time_ratio_over_aim']} above the aim of {TIME_RATIO_AIM:g}×: "
        + ("not measurable, no such goal" if not aims["both_reached"] else
           "holds" if aims["time_ratio_over_aim"] == 0 else "does not hold")
        + f"{' on this sample' if n < 20 else ''}).",
        "  Both aims are partly by construction: the polish's candidates include the "
        "direct method's own solve from the geodesic, and the shortest that arrives is "
        "kept; what the geometric warm start achieves by itself is the next line.",
        f"- the warm start alone (the geometric plan's flight, without the geodesic "
        f"start): arrives on {aims['warm_reached']} goals; where it and direct both arrive "
        f"({aims['warm_both_reached']}) its motion time is median "
        f"{aims['time_ratio_warm_over_direct_median']:.4g}×, at most "
        f"{aims['time_ratio_warm_over_direct_max']:.4g}× the direct method's "
        f"({aims['warm_over_aim']} above {TIME_RATIO_AIM:g}×).",
        f"- compute, CPU s: geometric plan median {aims['geometric_compute_median_s']:.3g}, "
        f"max {aims['geometric_compute_max_s']:.3g}; polish (and fallback) on top of it "
        f"median {aims['polish_compute_median_s']:.3g}, "
        f"max {aims['polish_compute_max_s']:.3g}.",
        "",
        "Where geoauv and the direct method each win in this run:",
        "",
        *_wins(result),
        "",
        "Which method's plan polish+fallback flies, per group:",
        "",
        *_methods(result),
        "",
        "IPOPT's return statuses of the direct method (from the geodesic guess):",
        "",
        *_statuses(result),
        "",
        "IPOPT's return statuses of the polish's warm start (from the geometric plan's "
        "flight, at most 500 iterations; whatever the status, its answer is flown and "
        "kept only if it arrives):",
        "",
        *_statuses(result, warm=True),
        "",
        "| goal | geoauv: reached, T s, flown error m / °, CPU s | direct: reached, T s, "
        "flown error m / °, CPU s, IPOPT | polish+fallback: plan flown, reached, T s, "
        "flown error m / °, CPU s, IPOPT |",
        "|---|---|---|---|",
    ]

    def cell(o: dict[str, Any], note: bool) -> str:
        text = (f"{'yes' if o['reached'] else 'no'}, {o['motion_time']:.3g}, "
                f"{o['position_error']:.2g} / {o['attitude_error_deg']:.2g}, "
                f"{o['compute_time']:.3g}")
        if note and o["note"]:
            text += f", {o['note']}"
        return text

    for row in result["goals"]:
        p = row["polish+fallback"]
        lines.append(f"| {row['group'].rsplit(',', 1)[1].strip()}: {row['case']} "
                     f"| {cell(row['geoauv'], not row['geoauv']['solved'])} "
                     f"| {cell(row['direct'], True)} | {p['method'] or '—'}: "
                     f"{cell(p, True)} |")
    return lines


def _arg(name: str) -> str | None:
    return sys.argv[sys.argv.index(name) + 1] if name in sys.argv else None


if __name__ == "__main__":
    if "--combine" in sys.argv:
        files = sys.argv[sys.argv.index("--combine") + 1:]
        res = combine([json.loads(open(f, encoding="utf-8").read()) for f in files])
        print(json.dumps(res, indent=1, default=float))
        sys.exit(0)
    draw = _arg("--draw")
    res = run(int(_arg("--goals") or 20), quick="--quick" in sys.argv, verbose=True,
              draws=(draw,) if draw else tuple(SEEDS), rows=_arg("--rows"))
    if "--json" in sys.argv:
        print(json.dumps(res, indent=1, default=float))
    else:
        print("\n".join(table(res)))
