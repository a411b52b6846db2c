"""Benchmark: missions that arrive (the mission issue's done-when).

* 20 random goals for ODIN with its vertical thrusters (inputs {3,4,5}): start at rest
  2 m deep; goal within ±4 m horizontally and 0.5–6 m deep, roll and pitch within
  ±60°, any yaw;
* 20 random goals for the BlueROV2 Heavy with random single and double thruster
  failures (same goal box);
* 30 fresh random goals for the BlueROV2 Heavy with random double failures (same goal
  box, a generator seed no other benchmark or test uses; issue 20's refinement bound);

each planned, refined against its flown execution and flown open loop on the full
model (the allocated, discretised thruster schedule ``geoauv run`` flies) through
:func:`geoauv.mission.execute`.  Reported: how many were planned, how many runs are ok
(final position ≤ 0.1 m, attitude ≤ 2°, no saturation, below the surface), how many
surfaced, the worst flown errors, and the planning time including refinement (median,
p90 and max, wall and CPU; the baseline measured in the same run is the best of three
warm kinematic plans of the seed's pitch–heave mission).

Determinism: one mission is planned twice, the second time while two busy processes
load both cores; the plan JSON must be identical byte for byte.

Run: python benchmarks/bench_missions.py [--goals N] [--json]
"""

from __future__ import annotations

import json
import multiprocessing as mp
import sys
import time
from typing import Any

import numpy as np

from geoauv.mission import execute, mission_from_dict

DT = 0.02           # integrator step of the flights (the shipped missions use 0.01 s)


def random_goals(rng: np.random.Generator, n: int) -> list[list[float]]:
    """Goals of the issue: ±4 m horizontally, 0.5–6 m deep, roll/pitch ±60°, any yaw."""
    out = []
    for _ in range(n):
        xy = rng.uniform(-4.0, 4.0, size=2)
        z = rng.uniform(0.5, 6.0)
        rp = rng.uniform(-60.0, 60.0, size=2)
        yaw = rng.uniform(-180.0, 180.0)
        out.append([float(xy[0]), float(xy[1]), float(z), float(rp[0]), float(rp[1]),
                    float(yaw)])
    return out


def mission_dict(vehicle: str, inputs: dict[str, Any], goal: list[float]) -> dict[str, Any]:
    return {
        "mission": {"name": "random", "vehicle": vehicle},
        "inputs": inputs,
        "start": {"position": [0.0, 0.0, 2.0]},
        "goal": {"position": goal[:3], "euler_deg": goal[3:]},
        "controls": {"potential": "in-span"},
        "simulation": {"dt": DT},
    }


def _one(vehicle: str, inputs: dict[str, Any], goal: list[float]) -> dict[str, Any]:
    m = mission_from_dict(mission_dict(vehicle, inputs, goal), where="random")
    t0, c0 = time.perf_counter(), time.process_time()
    run = execute(m)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    f = run.flight
    return {
        "goal": goal, "inputs": inputs, "planned": bool(run.kinematic.feasible),
        "ok": bool(run.verdict.ok), "cause": run.verdict.cause, "wall_s": wall, "cpu_s": cpu,
        "position_error": None if f is None else f.final_position_error,
        "attitude_error_deg": None if f is None else f.final_attitude_error_deg,
        "surfaced": bool(f is not None and f.surfaced()),
        "refine_flights": None if run.refinement is None else run.refinement.iterations,
    }


def _busy(seconds: float) -> None:
    end = time.perf_counter() + seconds
    x = 0.0
    while time.perf_counter() < end:
        x += 1.0


def determinism(goal: list[float]) -> dict[str, Any]:
    """The same plan twice, the second under load on both cores."""
    from geoauv.mission import kinematic_plan

    m = mission_from_dict(mission_dict("odin", {"axes": [3, 4, 5]}, goal), where="det")
    a = json.dumps(kinematic_plan(m).to_json())
    procs = [mp.Process(target=_busy, args=(60.0,)) for _ in range(2)]
    for p in procs:
        p.start()
    try:
        b = json.dumps(kinematic_plan(m).to_json())
    finally:
        for p in procs:
            p.terminate()
            p.join()
    return {"identical": a == b, "bytes": len(a)}


def _baseline() -> float:
    from geoauv import load_vehicle
    from geoauv.planning import plan

    odin = load_vehicle("odin")
    plan(odin, [0, 0, 1.5, 0, 0, 0], [1.25, 0, 3.665, 0, 0, 0], axes=[3, 4, 5])  # warm
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        plan(odin, [0, 0, 1.5, 0, 0, 0], [1.25, 0, 3.665, 0, 0, 0], axes=[3, 4, 5])
        best = min(best, time.perf_counter() - t0)
    return best


def run(n_goals: int = 20, n_fresh: int = 30) -> dict[str, Any]:
    rng = np.random.default_rng(2026)
    odin_goals = random_goals(rng, n_goals)
    rov_goals = random_goals(rng, n_goals)
    failures = []
    for _ in range(n_goals):
        k = int(rng.integers(1, 3))
        failures.append(sorted(int(x) for x in rng.choice(np.arange(1, 9), size=k,
                                                           replace=False)))
    fresh = np.random.default_rng(73019)
    fresh_goals = random_goals(fresh, n_fresh)
    fresh_failures = [sorted(int(x) for x in fresh.choice(np.arange(1, 9), size=2,
                                                          replace=False))
                      for _ in range(n_fresh)]
    base = _baseline()
    cases: dict[str, list[dict[str, Any]]] = {"odin_345": [], "rov_failures": [],
                                              "rov_doubles_fresh": []}
    for g in odin_goals:
        cases["odin_345"].append(_one("odin", {"axes": [3, 4, 5]}, g))
    for g, fail in zip(rov_goals, failures, strict=True):
        cases["rov_failures"].append(_one("bluerov2-heavy", {"failed": fail}, g))
    for g, fail in zip(fresh_goals, fresh_failures, strict=True):
        cases["rov_doubles_fresh"].append(_one("bluerov2-heavy", {"failed": fail}, g))
    out: dict[str, Any] = {"baseline_chain_solve_s": base}
    for name, rows in cases.items():
        wall = np.array([r["wall_s"] for r in rows])
        cpu = np.array([r["cpu_s"] for r in rows])
        pos = [r["position_error"] for r in rows if r["position_error"] is not None]
        att = [r["attitude_error_deg"] for r in rows if r["attitude_error_deg"] is not None]
        out[name] = {
            "goals": len(rows), "planned": sum(r["planned"] for r in rows),
            "ok": sum(r["ok"] for r in rows), "surfaced": sum(r["surfaced"] for r in rows),
            "median_s": float(np.median(wall)), "max_s": float(wall.max()),
            "median_cpu_s": float(np.median(cpu)), "p90_cpu_s": float(np.percentile(cpu, 90)),
            "max_cpu_s": float(cpu.max()),
            "median_vs_baseline": float(np.median(wall) / base),
            "max_position_error": float(max(pos)) if pos else None,
            "max_attitude_error_deg": float(max(att)) if att else None,
            "not_ok": [{"goal": r["goal"], "inputs": r["inputs"], "cause": r["cause"]}
                       for r in rows if not r["ok"]],
        }
    out["determinism"] = determinism(odin_goals[0])
    return out


if __name__ == "__main__":
    n = int(sys.argv[sys.argv.index("--goals") + 1]) if "--goals" in sys.argv else 20
    res = run(n, n_fresh=30 if n >= 20 else n)
    if "--json" in sys.argv:
        print(json.dumps(res, indent=2))
    else:
        print(f"baseline (one chain solve) {res['baseline_chain_solve_s']:.3f} s")
        for name in ("odin_345", "rov_failures", "rov_doubles_fresh"):
            r = res[name]
            print(f"{name}: {r['planned']}/{r['goals']} planned, {r['ok']} ok, "
                  f"{r['surfaced']} surfaced; CPU median {r['median_cpu_s']:.2f} s, p90 "
                  f"{r['p90_cpu_s']:.2f} s, max {r['max_cpu_s']:.2f} s; worst "
                  f"{r['max_position_error']} m, "
                  f"{r['max_attitude_error_deg']}°")
            for bad in r["not_ok"]:
                print(f"   NOT OK {bad['inputs']} {np.round(bad['goal'], 2).tolist()}: "
                      f"{bad['cause']}")
        print(f"determinism: identical = {res['determinism']['identical']}")


def markdown(result: dict[str, Any]) -> list[str]:
    """The docs/benchmarks.md section of a :func:`run` result."""
    lines = [
        "## missions: random goals planned, refined and flown (issue 10)",
        "",
        "Written by `benchmarks/bench_missions.py`. Start at rest 2 m deep; goal within "
        "±4 m horizontally and 0.5–6 m deep, roll and pitch within ±60°, any yaw; each "
        "planned, refined against its flown execution and flown open loop on the full "
        f"model (integrator step {DT} s) through `geoauv.mission.execute`. *ok* is the "
        "run's verdict (final position ≤ 0.1 m, attitude ≤ 2°, no saturation, below the "
        "surface). Times include planning, refinement and the final flight; the baseline "
        "is the best of three warm kinematic plans of the seed's pitch–heave mission in "
        f"the same run ({result['baseline_chain_solve_s']:.3f} s).",
        "",
        "| case | planned | ok | surfaced | median s | max s | CPU median / p90 / max s "
        "| worst flown error m / ° |",
        "|---|---|---|---|---|---|---|---|",
    ]
    labels = (("odin_345", "ODIN {3,4,5}"),
              ("rov_failures", "BlueROV2 Heavy, random single/double failures"),
              ("rov_doubles_fresh", "BlueROV2 Heavy, fresh draw, random double failures"))
    for name, label in labels:
        if name not in result:
            continue
        r = result[name]
        worst = (f"{r['max_position_error']:.3g} / {r['max_attitude_error_deg']:.3g}"
                 if r["max_position_error"] is not None else "–")
        lines.append(f"| {label} | {r['planned']}/{r['goals']} | {r['ok']} | {r['surfaced']} "
                     f"| {r['median_s']:.2f} | {r['max_s']:.2f} | {r['median_cpu_s']:.2f} / "
                     f"{r['p90_cpu_s']:.2f} / {r['max_cpu_s']:.2f} | {worst} |")
    bads = [bad for name, _ in labels if name in result for bad in result[name]["not_ok"]]
    if bads:
        lines += ["", "Not ok, with the verdict's cause:", ""]
    else:
        lines += ["", "Every run is ok."]
    for bad in bads:
        goal = ", ".join(f"{x:.3g}" for x in bad["goal"])
        lines.append(f"- {bad['inputs']}, goal ({goal}): {bad['cause']}")
    det = result["determinism"]
    lines += ["", f"Determinism: the first ODIN mission planned twice, the second time with "
              f"both cores loaded by other processes: plan JSON identical = "
              f"{det['identical']} ({det['bytes']} bytes)."]
    return lines
