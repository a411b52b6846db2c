"""Benchmark: planner latency on the seed's missions and on random goals.

Input sets: ODIN with axes {3,4,5}; BlueROV2 Heavy with every single and a sample of
double thruster failures.  Baseline in the same run: a single least-squares chain solve
of the seed's pitch–heave–pitch sequence (the irreducible cost of one attempt).
Run: python benchmarks/bench_planner.py [--goals N] [--json]
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

from geoauv import load_vehicle
from geoauv.analysis import decoupling_fields, input_set
from geoauv.planning import PlanOptions, plan


def _goals(rng, n):
    out = []
    for _ in range(n):
        pos = rng.uniform(-2, 2, size=3)
        ang = rng.uniform(-90, 90, size=3)
        out.append(list(pos) + list(ang))
    return out


def _latencies(vehicle, inputs, goals, options):
    dec = decoupling_fields(vehicle, inputs)
    times, ok = [], 0
    for g in goals:
        t0 = time.perf_counter()
        p = plan(vehicle, [0] * 6, g, inputs, options=options, decoupling=dec)
        times.append(time.perf_counter() - t0)
        ok += p.feasible
    return np.array(times), ok


def run(n_goals: int = 100) -> dict:
    """Planner latencies (s) and feasibility counts."""
    rng = np.random.default_rng(0)
    odin = load_vehicle("odin")
    rov = load_vehicle("bluerov2-heavy")
    options = PlanOptions()
    out: dict[str, float] = {}
    t0 = time.perf_counter()
    plan(odin, [0, 0, 1.5, 0, 0, 0], [1.25, 0, 3.665, 0, 0, 0], axes=[3, 4, 5], options=options)
    out["seed_pitch_heave_s"] = time.perf_counter() - t0
    goals = _goals(rng, n_goals)
    lat, ok = _latencies(odin, input_set(odin, axes=[3, 4, 5]), goals, options)
    out.update({"odin_345_median_s": float(np.median(lat)), "odin_345_max_s": float(lat.max()),
                "odin_345_feasible": ok})
    single = [input_set(rov, failed=[k]) for k in range(1, 9)]
    double = [input_set(rov, failed=[a, b]) for a, b in [(1, 2), (1, 3), (5, 6), (5, 7), (1, 5)]]
    for label, sets in (("rov_single", single), ("rov_double", double)):
        lats = []
        oks = 0
        for s in sets:
            lat, ok = _latencies(rov, s, goals[: max(1, n_goals // len(sets))], options)
            lats.append(lat)
            oks += ok
        allv = np.concatenate(lats)
        out.update({f"{label}_median_s": float(np.median(allv)),
                    f"{label}_max_s": float(allv.max()), f"{label}_feasible": oks,
                    f"{label}_goals": int(allv.size)})
    return out


if __name__ == "__main__":
    n = int(sys.argv[sys.argv.index("--goals") + 1]) if "--goals" in sys.argv else 100
    res = run(n)
    if "--json" in sys.argv:
        print(json.dumps(res, indent=2))
    else:
        for k, v in res.items():
            print(f"{k:<32} {v:10.4f}")
