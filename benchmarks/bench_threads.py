"""Benchmark: Numba's threads and their wait policy (issue 20: "threads that do not spin").

geoauv's one parallel kernel (``fly_block``) runs on Numba's threading layer; with the
OpenMP layer (GNU libgomp) idle threads spin for a while after every parallel region
unless ``OMP_WAIT_POLICY=PASSIVE``, burning CPU while the serial code between regions
runs.  ``geoauv._jit`` sets PASSIVE unless the user set a policy.  Fresh processes, in
interleaved rounds, under three environments:

* ``default`` — no ``OMP_WAIT_POLICY`` in the environment (what a user gets: geoauv's
  default applies);
* ``passive`` — ``OMP_WAIT_POLICY=PASSIVE`` set by the user;
* ``active`` — ``OMP_WAIT_POLICY=ACTIVE`` (threads that spin: libgomp's behaviour
  without geoauv's default).

Each process measures, in CPU time of the whole process (every thread):

* geoauv's ``time_optimal`` against toppra on the same three paths
  (benchmarks/bench_timeopt.py ``versus_toppra``, interleaved in the process, best of
  the repeats): the ratio geoauv ÷ toppra per case (skipped without toppra);
* an open-loop Monte-Carlo study of the pitch–heave robustness example (2,000 samples,
  parallel ``fly_block`` chunks with serial Python between them), median of 3.

Run: python benchmarks/bench_threads.py [--rounds R] [--repeat N]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
POLICIES = (("default", None), ("passive", "PASSIVE"), ("active", "ACTIVE"))


def _child(repeat: int) -> dict:
    sys.path.insert(0, str(HERE))
    import numba
    from bench_timeopt import toppra_available, versus_toppra

    from geoauv.mission import load_mission
    from geoauv.study.montecarlo import run_montecarlo

    mission = load_mission(HERE.parent / "examples" / "missions"
                           / "odin-pitch-heave-robustness.toml")
    run_montecarlo(mission, 64, seed=0, dt=0.05)              # load the kernels
    mc = []
    for _ in range(3):
        t0 = time.process_time()
        run_montecarlo(mission, 2000, seed=0, dt=0.05)
        mc.append(time.process_time() - t0)
    out: dict = {"montecarlo_2000_cpu_s": statistics.median(mc),
                 "threading_layer": numba.threading_layer(),
                 "omp_wait_policy": os.environ.get("OMP_WAIT_POLICY")}
    if toppra_available():
        out["toppra"] = versus_toppra(repeat)
    return out


def run(rounds: int = 2, repeat: int = 5) -> dict:
    """Per policy: the median over rounds of each figure (module doc)."""
    got: dict[str, list[dict]] = {label: [] for label, _ in POLICIES}
    for r in range(rounds):
        order = POLICIES if r % 2 == 0 else POLICIES[::-1]
        for label, policy in order:
            env = {k: v for k, v in os.environ.items() if k != "OMP_WAIT_POLICY"}
            if policy is not None:
                env["OMP_WAIT_POLICY"] = policy
            p = subprocess.run([sys.executable, __file__, "--child", "--repeat", str(repeat)],
                               env=env, capture_output=True, text=True, check=True)
            got[label].append(json.loads(p.stdout))
    out: dict = {"rounds": rounds, "repeat": repeat, "policies": {}}
    for label, docs in got.items():
        row: dict = {"threading_layer": docs[0]["threading_layer"],
                     "omp_wait_policy_seen": docs[0]["omp_wait_policy"],
                     "montecarlo_2000_cpu_s": statistics.median(
                         d["montecarlo_2000_cpu_s"] for d in docs)}
        if "toppra" in docs[0]:
            row["geoauv_over_toppra"] = {
                case: statistics.median(d["toppra"][case]["ratio"] for d in docs)
                for case in docs[0]["toppra"]}
            row["geoauv_cpu_ms"] = {
                case: statistics.median(d["toppra"][case]["geoauv_cpu_ms"] for d in docs)
                for case in docs[0]["toppra"]}
        out["policies"][label] = row
    return out


def markdown(res: dict) -> list[str]:
    """The docs/benchmarks.md section."""
    pol = res["policies"]
    lines = ["## threads: Numba's wait policy (issue 20)", "",
             "Fresh processes per setting, interleaved rounds "
             f"({res['rounds']}), CPU time of the whole process, on the shared 2-core "
             "machine (benchmarks/bench_threads.py). `default` is what a user gets: no "
             "`OMP_WAIT_POLICY` set, so geoauv sets PASSIVE; `active` is libgomp's "
             f"spinning. Threading layer: {pol['default']['threading_layer']}.", ""]
    cases = list(pol["default"].get("geoauv_over_toppra", {}))
    head = "| setting | Monte-Carlo 2,000 samples, open loop (CPU s) |"
    head += "".join(f" time_optimal ÷ toppra, {c} |" for c in cases)
    lines += [head, "|" + "---|" * (2 + len(cases))]
    for label, row in pol.items():
        line = f"| {label} | {row['montecarlo_2000_cpu_s']:.3g} |"
        line += "".join(f" {row['geoauv_over_toppra'][c]:.2f} |" for c in cases)
        lines.append(line)
    d, pa, ac = (pol[k]["montecarlo_2000_cpu_s"] for k in ("default", "passive", "active"))
    lines += ["", f"`default` and `passive` are the same setting (geoauv sets PASSIVE), so "
              f"their difference ({abs(d - pa) / min(d, pa):.0%} on the Monte-Carlo row) is "
              f"this machine's noise; spinning threads (`active`) cost {ac / max(d, pa):.2f}× "
              f"to {ac / min(d, pa):.2f}× that. `time_optimal` launches no parallel kernel, "
              "so its ratio to toppra does not depend on the policy."]
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(_child(args.repeat)))
        return 0
    res = run(args.rounds, args.repeat)
    print("\n".join(markdown(res)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
