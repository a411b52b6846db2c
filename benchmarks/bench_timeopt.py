"""Benchmark: time-optimal scaling (phase plane) against the brute-force reference.

For ODIN heave (2.5 m), ODIN pitch (30°) and BlueROV2 Heavy surge (2 m), all from rest
at the identity attitude: wall time per motion of ``time_optimal`` (best and median
of several runs, each a complete solve from the path and zonotope: model calls,
two passes, scaling, checks), its duration T, and its accuracy against

* the closed-form bang-bang solution (heave only),
* a converged solve on 8× as many grid intervals,
* ``brute_force_time_optimal`` (dynamic programming on an (s, ṡ²) lattice), with
  that reference's own wall time.

Peer (issue 20): toppra (``pip install toppra``; skipped when not installed) on the same
paths, set up as a careful toppra user would: the path q(s) = s (one degree of freedom),
``SecondOrderConstraint`` with geoauv's exact path dynamics as its inverse dynamics and
the working thrusters' zonotope Z (its facets in wrench space, ``Zonotope.halfspaces``)
as F w ≤ g, the same number of grid points, the ``seidel`` solver.  toppra assumes the
form a s̈ + b ṡ² + c (it reads b at ṡ = 1), so a linear-damping term ∝ ṡ is lumped into
b; its duration is reported beside geoauv's.  CPU time (process_time) of one complete
solve, best of the repeats, interleaved.

Wait policy: ``--threads`` runs the geoauv-vs-toppra comparison in fresh processes with
the environment as it is (geoauv's default), with ``OMP_WAIT_POLICY=PASSIVE`` and with
``OMP_WAIT_POLICY=ACTIVE`` (threads that spin), and prints the ratio in each.

Run: python benchmarks/bench_timeopt.py [--json] [--repeat N] [--threads]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time
from typing import Any

import numpy as np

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


def toppra_available() -> bool:
    """Whether toppra can be imported."""
    try:
        import toppra  # noqa: F401
    except ImportError:
        return False
    return True


def toppra_time_optimal(path: KinematicPath, zon: Zonotope, n_grid: int = DEFAULT_GRID):
    """toppra's time-optimal parametrisation of the same path (module doc); its duration."""
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    ta.setup_logging("WARNING")
    length = float(path.length)
    geo = ta.SplineInterpolator([0.0, length], [[0.0], [length]])
    normals, offsets = zon.halfspaces()

    def inv_dyn(q, qd, qdd):
        return path.wrench(float(q[0]), float(qd[0]), float(qdd[0]))

    cnst = constraint.SecondOrderConstraint(
        inv_dyn, lambda q: normals, lambda q: offsets, dof=1,
        discretization_scheme=constraint.DiscretizationType.Interpolation)
    inst = algo.TOPPRA([cnst], geo, gridpoints=np.linspace(0.0, length, n_grid + 1),
                       solver_wrapper="seidel")
    traj = inst.compute_trajectory(0.0, 0.0)
    return None if traj is None else float(traj.duration)


def _cases():
    odin = load_vehicle("odin")
    blue = load_vehicle("bluerov2-heavy")
    z_odin = Zonotope.from_vehicle(odin)
    z_blue = Zonotope.from_vehicle(blue)
    return [
        ("ODIN heave 2.5 m", KinematicPath(odin, [0, 0, 1, 0, 0, 0], 2.5,
                                           drag_coefficients=[115.0] * 6), z_odin),
        ("ODIN pitch 30 deg", KinematicPath(odin, [0, 0, 0, 0, 1, 0], math.pi / 6), z_odin),
        ("BlueROV2 surge 2 m", KinematicPath(blue, [1, 0, 0, 0, 0, 0], 2.0), z_blue),
    ], odin


def versus_toppra(repeat: int = 9) -> dict[str, Any]:
    """CPU ms of geoauv's time_optimal and of toppra per case, interleaved; best of the
    repeats, and the ratio geoauv ÷ toppra."""
    cases, _ = _cases()
    out: dict[str, Any] = {}
    for name, path, zon in cases:
        time_optimal(path, zon)
        d_top = toppra_time_optimal(path, zon)
        geo, top = [], []
        for _ in range(repeat):
            t0 = time.process_time()
            res = time_optimal(path, zon)
            geo.append(time.process_time() - t0)
            t0 = time.process_time()
            toppra_time_optimal(path, zon)
            top.append(time.process_time() - t0)
        out[name] = {"geoauv_cpu_ms": 1e3 * min(geo), "toppra_cpu_ms": 1e3 * min(top),
                     "ratio": min(geo) / min(top), "geoauv_duration_s": res.duration,
                     "toppra_duration_s": d_top}
    return out


def wait_policies(repeat: int = 9) -> dict[str, Any]:
    """:func:`versus_toppra` in fresh processes under three thread settings (module doc)."""
    import os
    import subprocess
    import sys

    out: dict[str, Any] = {}
    for label, extra in (("default", {}), ("passive", {"OMP_WAIT_POLICY": "PASSIVE"}),
                         ("active", {"OMP_WAIT_POLICY": "ACTIVE"})):
        env = {k: v for k, v in os.environ.items() if k != "OMP_WAIT_POLICY"}
        env.update(extra)
        r = subprocess.run([sys.executable, __file__, "--toppra-json", "--repeat",
                            str(repeat)], env=env, capture_output=True, text=True,
                           check=True)
        out[label] = json.loads(r.stdout)
    return out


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
    parser.add_argument("--threads", action="store_true",
                        help="the toppra comparison under three thread wait policies")
    parser.add_argument("--toppra-json", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.toppra_json:
        print(json.dumps(versus_toppra(args.repeat)))
        return
    if args.threads:
        doc = wait_policies(args.repeat)
        for label, cases in doc.items():
            print(label + ": " + ", ".join(f"{k} {v['ratio']:.2f}" for k, v in cases.items()))
        return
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
