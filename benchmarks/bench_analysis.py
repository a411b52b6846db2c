"""Benchmark: exact classification of all 63 coordinate input sets, numeric
classification of every single and double thruster failure of both presets, and
``geoauv analyze`` as a user runs it on each of those 74 cases (issue 19).

Baselines in the same run: the numeric classification of the same 63 sets (the exact
figure is printed as a ratio to it), and, interleaved with every ``geoauv analyze``
process, a process that only imports numpy and scipy.linalg (what any numeric Python
tool pays before its first line).  CPU time of the child processes (user + system):
the machine is shared.  Run: python benchmarks/bench_analysis.py [--json] [--quick]
"""

from __future__ import annotations

import itertools
import json
import os
import statistics
import subprocess
import sys
import time

import numpy as np
from _cpu import ChildCPU

from geoauv import load_vehicle
from geoauv.analysis import coordinate_input_sets, decoupling_fields, input_set

UNIQUE = np.diag([190.0, 196.0, 202.0, 5.0, 4.5, 4.75])


def _time_all(fn, items) -> float:
    t0 = time.perf_counter()
    for it in items:
        fn(it)
    return time.perf_counter() - t0


def _child_cpu(cmd: list[str]) -> float:
    """CPU seconds (user + system) of one child process."""
    clock = ChildCPU()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                   env={**os.environ, "PYTHONWARNINGS": "ignore"})
    return clock.seconds()


def _cases() -> list[tuple[str, tuple[int, ...]]]:
    out = []
    for name in ("odin", "bluerov2-heavy"):
        n = load_vehicle(name).n_thrusters
        out += [(name, ())] + [(name, (k,)) for k in range(1, n + 1)]
        out += [(name, f) for f in itertools.combinations(range(1, n + 1), 2)]
    return out


def analyze_cases(quick: bool = False) -> dict:
    """``geoauv analyze`` on the intact vehicle and every single and double failure of
    both presets (CLI, CPU per process) and the same analysis in-process (decoupling,
    controllability and the JSON the CLI prints), median and max."""
    from geoauv.analysis import controllability

    cases = _cases()
    if quick:
        cases = cases[::9]
    cli, base, inproc, worst = [], [], [], ("", 0.0)
    exe = [sys.executable, "-m", "geoauv", "analyze"]
    for name, failed in cases:
        base.append(_child_cpu([sys.executable, "-c", "import numpy, scipy.linalg"]))
        args = [name] + (["--failed", ",".join(map(str, failed))] if failed else [])
        cpu = _child_cpu(exe + args + ["--json"])
        cli.append(cpu)
        if cpu > worst[1]:
            worst = (f"{name} {'+'.join(map(str, failed)) or 'intact'}", cpu)
        v = load_vehicle(name)
        t0 = time.process_time()
        iset = input_set(v, failed=list(failed))
        res = decoupling_fields(v, iset)
        rep = controllability(v.metric, iset, res.spans())
        json.dumps({"c": rep.to_json(), "d": res.to_json()})
        inproc.append(time.process_time() - t0)
    return {"cases": len(cases),
            "cli_median_cpu_s": statistics.median(cli), "cli_max_cpu_s": max(cli),
            "cli_max_case": worst[0],
            "import_baseline_median_cpu_s": statistics.median(base),
            "cli_median_over_import_baseline": statistics.median(cli) / statistics.median(base),
            "inprocess_median_cpu_s": statistics.median(inproc),
            "inprocess_max_cpu_s": max(inproc)}


def run(quick: bool = False) -> dict:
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
    out["analyze_74"] = analyze_cases(quick)
    return out


if __name__ == "__main__":
    res = run(quick="--quick" in sys.argv)
    if "--json" in sys.argv:
        print(json.dumps(res, indent=2))
    else:
        for k, v in res.items():
            if isinstance(v, dict):
                for k2, v2 in v.items():
                    print(f"{k + '.' + k2:<40} {v2}")
            else:
                print(f"{k:<40} {v:10.4f}")
