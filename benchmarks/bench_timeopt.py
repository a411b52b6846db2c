"""Benchmark: time-optimal scaling (phase plane) against the brute-force reference.

For ODIN heave (2.5 m), ODIN pitch (30°) and BlueROV2 Heavy surge (2 m), all from rest
at the identity attitude: wall time per motion of ``time_optimal`` (best and median
of several runs, each a complete solve from the path and zonotope: model calls,
two passes, scaling, checks), its duration T, and its accuracy against

* the closed-form bang-bang solution (heave only),
* a converged solve on 8× as many grid intervals,
* ``brute_force_time_optimal`` (dynamic programming on an (s, ṡ²) lattice), with
  that reference's own wall time.

Run: python benchmarks/bench_timeopt.py [--json] [--repeat N]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time
from typing import Any

from geoauv import load_vehicle
from geoauv.actuation.path_dynamics import KinematicPath
from geoauv.actuation.timeopt import DEFAULT_GRID, time_optimal
from geoauv.actuation.timeopt_reference import brute_force_time_optimal
from geoauv.actuation.zonotope import Zonotope


def heave_closed_form(f_acc: float, f_brake: float, m: float, d: float,
                      length: float) -> float:
    """Bang-bang heave against quadratic drag (tanh / arctan closed forms)."""
    e = (f_acc + f_brake) / (f_acc + f_brake * math.exp(2.0 * d * length / m))
    v = math.sqrt(f_acc / d * (1.0 - e))
    t1 = m / math.sqrt(f_acc * d) * math.atanh(v / math.sqrt(f_acc / d))
    t2 = m / math.sqrt(f_brake * d) * math.atan(v / math.sqrt(f_brake / d))
    return t1 + t2


def _times(fn: Any, repeat: int) -> tuple[float, float, Any]:
    out = []
    result = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        out.append(time.perf_counter() - t0)
    return min(out), statistics.median(out), result


def run(repeat: int = 15) -> list[dict[str, Any]]:
    odin = load_vehicle("odin")
    blue = load_vehicle("bluerov2-heavy")
    z_odin = Zonotope.from_vehicle(odin)
    z_blue = Zonotope.from_vehicle(blue)
    cases = [
        ("ODIN heave 2.5 m", KinematicPath(odin, [0, 0, 1, 0, 0, 0], 2.5,
                                           drag_coefficients=[115.0] * 6), z_odin),
        ("ODIN pitch 30 deg", KinematicPath(odin, [0, 0, 0, 0, 1, 0], math.pi / 6), z_odin),
        ("BlueROV2 surge 2 m", KinematicPath(blue, [1, 0, 0, 0, 0, 0], 2.0), z_blue),
    ]
    rows = []
    for name, path, zon in cases:
        time_optimal(path, zon)  # warm-up (imports, caches of the vehicle)
        best, median, res = _times(lambda p=path, z=zon: time_optimal(p, z), repeat)
        fine = time_optimal(path, zon, n_grid=8 * DEFAULT_GRID)
        t_bf0 = time.perf_counter()
        bf = brute_force_time_optimal(path, zon, n_s=2000, n_v=100)
        t_bf = time.perf_counter() - t_bf0
        row: dict[str, Any] = {
            "case": name,
            "duration_s": res.duration,
            "ms_best": 1e3 * best,
            "ms_median": 1e3 * median,
            "switches": [[round(s, 6), kind] for s, kind in res.switches],
            "rel_err_vs_fine": res.duration / fine.duration - 1.0,
            "bruteforce_duration_s": bf.duration,
            "bruteforce_s": t_bf,
            "rel_diff_vs_bruteforce": res.duration / bf.duration - 1.0,
            "max_wrench_excess": res.max_wrench_excess,
            "method": res.method,
        }
        if name.startswith("ODIN heave"):
            lift = -(odin.weight - odin.buoyancy)
            ref = heave_closed_form(80.0 - lift, 80.0 + lift, 196.0, 115.0, 2.5)
            row["rel_err_vs_closed_form"] = res.duration / ref - 1.0
            row["bruteforce_rel_err_vs_closed_form"] = bf.duration / ref - 1.0
        rows.append(row)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print JSON")
    parser.add_argument("--repeat", type=int, default=15)
    args = parser.parse_args()
    rows = run(args.repeat)
    if args.json:
        print(json.dumps({"n_grid": DEFAULT_GRID, "cases": rows}, indent=2))
        return
    print(f"time_optimal (n_grid = {DEFAULT_GRID}) vs brute force (DP 2000 x 100)")
    head = (f"{'case':20s} {'T (s)':>9s} {'best ms':>8s} {'med ms':>7s} {'vs fine':>9s} "
            f"{'vs closed':>9s} {'BF T (s)':>9s} {'BF s':>6s} {'vs BF':>9s}")
    print(head)
    print("-" * len(head))
    for r in rows:
        closed = r.get("rel_err_vs_closed_form")
        closed_txt = f"{closed:+9.1e}" if closed is not None else f"{'-':>9s}"
        print(f"{r['case']:20s} {r['duration_s']:9.5f} {r['ms_best']:8.1f} "
              f"{r['ms_median']:7.1f} {r['rel_err_vs_fine']:+9.1e} {closed_txt} "
              f"{r['bruteforce_duration_s']:9.5f} {r['bruteforce_s']:6.2f} "
              f"{r['rel_diff_vs_bruteforce']:+9.1e}")
    print("vs fine: against the same solver on 8x the grid; vs BF: the first-order DP "
          "reference (its own error is about -h * const, see its rel. error vs closed form "
          "in --json)")


if __name__ == "__main__":
    main()
