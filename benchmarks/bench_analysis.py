"""Benchmark: exact classification of all 63 coordinate input sets, and numeric
classification of every single and double thruster failure of both presets.

Baseline in the same run: the numeric classification of the same 63 sets (the exact
figure is printed as a ratio to it).  Run: python benchmarks/bench_analysis.py [--json]
"""

from __future__ import annotations

import itertools
import json
import sys
import time

import numpy as np

from geoauv import load_vehicle
from geoauv.analysis import coordinate_input_sets, decoupling_fields, input_set

UNIQUE = np.diag([190.0, 196.0, 202.0, 5.0, 4.5, 4.75])


def _time_all(fn, items) -> float:
    t0 = time.perf_counter()
    for it in items:
        fn(it)
    return time.perf_counter() - t0


def run() -> dict:
    sets = coordinate_input_sets()
    decoupling_fields(UNIQUE, [1], exact=True)  # warm up imports
    out = {
        "exact_63_unique_s": _time_all(lambda a: decoupling_fields(UNIQUE, list(a), exact=True),
                                       sets),
        "numeric_63_unique_s": _time_all(
            lambda a: decoupling_fields(UNIQUE, list(a), exact=False), sets),
    }
    odin = load_vehicle("odin")
    out["exact_63_odin_s"] = _time_all(lambda a: decoupling_fields(odin, list(a), exact=True),
                                       sets)
    for name in ("odin", "bluerov2-heavy"):
        v = load_vehicle(name)
        n = v.n_thrusters
        failures = [(k,) for k in range(1, n + 1)] + list(
            itertools.combinations(range(1, n + 1), 2))
        out[f"numeric_failures_{name}_s"] = _time_all(
            lambda f, v=v: decoupling_fields(v, input_set(v, failed=list(f)), exact=False),
            failures)
        out[f"numeric_failures_{name}_count"] = len(failures)
    out["exact_vs_numeric_ratio"] = out["exact_63_unique_s"] / out["numeric_63_unique_s"]
    return out


if __name__ == "__main__":
    res = run()
    if "--json" in sys.argv:
        print(json.dumps(res, indent=2))
    else:
        for k, v in res.items():
            print(f"{k:<40} {v:10.4f}")
