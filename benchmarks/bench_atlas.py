"""Benchmark: the failure atlas of both presets (issue 19 item 6).

For each vehicle (BlueROV2 Heavy, ODIN), ``geoauv atlas VEHICLE --out DIR --json`` is run
as a user runs it (a child process, the standard goal set, every single and double
failure: 37 cases × 5 goals, run reports for the goals not reached), three times:

  local — 2 local worker processes (``--workers 2``, the default on this 2-core machine)
  dask  — ``--scheduler ADDRESS`` of a ``LocalCluster`` of 2 worker processes (one thread
          each) that the benchmark starts beforehand (its start-up is not timed; each
          worker loads the compiled core at its first case, as the local workers do)
  fallback — local again with ``--fallback`` (the direct method where no geometric chain
          arrives; skipped without CasADi), with how many plans each method produced

Reported per vehicle: cases, runs, goals reached (of all cases, and of the kinematically
controllable ones), analyses and runs that raised, the wall time of each atlas, and the
CPU time its cases took (the work itself, nearly independent of the machine's load: the
baseline measured in the same run; wall × workers / CPU is what the load and the parallel
overhead cost), and whether the two atlases agree (the same JSON but for times and where
they ran).  Per case: controllable, families, goals reached and the causes of the misses.

Run: python benchmarks/bench_atlas.py [--quick] [--vehicles bluerov2-heavy odin]
     [--no-dask] [--no-fallback] [--json]
(``--quick``: three cases per vehicle.)  The atlases take a while: tens of minutes each on
a loaded 2-core machine.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path
from typing import Any

from geoauv.study.atlas import comparable

VEHICLES = ("bluerov2-heavy", "odin")
WORKERS = 2
QUICK_CASES = ("none", "1", "5,6")


def _atlas(vehicle: str, out: Path, where: list[str], cases: tuple[str, ...] | None,
           log: Path) -> tuple[dict[str, Any], float, int]:
    argv = [sys.executable, "-m", "geoauv", "atlas", vehicle, "--out", str(out), "--json",
            *where]
    for c in cases or ():
        argv += ["--case", c]
    t0 = time.perf_counter()
    with open(log, "w", encoding="utf-8") as err:
        done = subprocess.run(argv, stdout=subprocess.PIPE, stderr=err, text=True,
                              check=False)
    wall = time.perf_counter() - t0
    if done.returncode not in (0, 1):
        raise RuntimeError(f"{' '.join(argv)} exited {done.returncode}: see {log}")
    return json.loads(done.stdout), wall, done.returncode


def _cases(doc: dict[str, Any]) -> list[dict[str, Any]]:
    out = []
    for c in doc["cases"]:
        missed = {g["goal"]: g["cause"] for g in c["goals"] if not g["reached"]}
        out.append({"case": c["name"], "controllable": c["controllable"],
                    "families": None if c["families"] is None else len(c["families"]),
                    "reached": c["reached"], "goals": len(c["goals"]),
                    "analysis_error": c["analysis_error"], "missed": missed,
                    "cpu_time": c["cpu_time"]})
    return out


def run(vehicles: tuple[str, ...] = VEHICLES, quick: bool = False, no_dask: bool = False,
        keep: str | None = None, no_fallback: bool = False) -> dict[str, Any]:
    """The atlas rows of every vehicle (see the module doc)."""
    cases = QUICK_CASES if quick else None
    fallback = not no_fallback
    if fallback:
        try:
            import casadi  # noqa: F401
        except ImportError:
            sys.stderr.write("CasADi not installed: skipping the --fallback atlases\n")
            fallback = False
    root = Path(keep) if keep else Path(tempfile.mkdtemp(prefix="geoauv-bench-atlas-"))
    root.mkdir(parents=True, exist_ok=True)
    cluster, cluster_start = None, 0.0
    if not no_dask:
        try:
            import distributed
        except ImportError:
            sys.stderr.write("dask.distributed not installed: skipping the dask rows\n")
            no_dask = True
        else:
            t0 = time.perf_counter()
            cluster = distributed.LocalCluster(n_workers=WORKERS, threads_per_worker=1,
                                               dashboard_address=None)
            cluster_start = time.perf_counter() - t0
    rows = []
    try:
        for v in vehicles:
            local, wall_local, code = _atlas(v, root / f"{v}-local",
                                             ["--workers", str(WORKERS)], cases,
                                             root / f"{v}-local.log")
            s = local["summary"]
            row: dict[str, Any] = {
                "name": v, "cases": s["cases"], "runs": s["runs"], "reached": s["reached"],
                "controllable_cases": s["controllable"],
                "controllable_runs": s["controllable_runs"],
                "controllable_reached": s["controllable_reached"],
                "controllable_reached_share": (s["controllable_reached"]
                                               / s["controllable_runs"]
                                               if s["controllable_runs"] else None),
                "analysis_errors": s["analysis_errors"], "run_errors": s["errors"],
                "exit_code": code, "local_wall_s": wall_local,
                "local_cpu_s": local["atlas"]["cpu_time"],
                "local_efficiency": local["atlas"]["cpu_time"] / (WORKERS * wall_local),
                "per_case": _cases(local), "out": str(root / f"{v}-local"),
            }
            if fallback:
                fb, wall_fb, _ = _atlas(v, root / f"{v}-fallback",
                                        ["--workers", str(WORKERS), "--fallback"], cases,
                                        root / f"{v}-fallback.log")
                fs = fb["summary"]
                methods = Counter(str(g.get("method")) for c in fb["cases"]
                                  for g in c["goals"])
                row.update({"fallback_reached": fs["reached"],
                            "fallback_controllable_reached_share": (
                                fs["controllable_reached"] / fs["controllable_runs"]
                                if fs["controllable_runs"] else None),
                            "fallback_wall_s": wall_fb, "fallback_cpu_s": fb["atlas"]["cpu_time"],
                            "fallback_methods": dict(methods)})
            if cluster is not None:
                remote, wall_dask, _ = _atlas(v, root / f"{v}-dask",
                                              ["--scheduler", cluster.scheduler_address],
                                              cases, root / f"{v}-dask.log")
                row.update({"dask_wall_s": wall_dask, "dask_cluster_start_s": cluster_start,
                            "dask_cpu_s": remote["atlas"]["cpu_time"],
                            "dask_vs_local_wall": wall_dask / wall_local,
                            "dask_identical_to_local": comparable(remote) == comparable(local)})
            rows.append(row)
    finally:
        if cluster is not None:
            cluster.close()
    return {"workers": WORKERS, "quick": quick, "cases_given": list(cases or []),
            "goals": [g["name"] for g in local["goals"]], "vehicles": rows}


def markdown(res: dict[str, Any]) -> list[str]:
    """The section of docs/benchmarks.md."""
    lines = [
        "## Failure atlas (issue 19 item 6)",
        "",
        "`geoauv atlas VEHICLE --out DIR` as a user runs it (benchmarks/bench_atlas.py): "
        "the intact vehicle and every single and double thruster failure, each flown on "
        f"the standard goals ({', '.join(res['goals'])}; docs/atlas.md), open loop on the "
        "full model, reached = the run's verdict is ok (0.1 m, 2°, no saturation, below "
        f"the surface). Local: {res['workers']} worker processes; Dask: a LocalCluster of "
        f"{res['workers']} worker processes started beforehand (its start-up, "
        + ", ".join(f"{r['dask_cluster_start_s']:.0f} s" for r in res["vehicles"][:1]
                    if "dask_cluster_start_s" in r)
        + ", is not in its wall time; the local atlas starts its workers inside its own). "
        "The machine (2 cores) was "
        "shared with other jobs: wall times are inflated by the load; the cases' CPU time "
        "is the work itself. " + ("Quick run: cases " + ", ".join(res["cases_given"]) + "."
                                  if res["quick"] else ""),
        "",
        "| vehicle | cases | goals reached | of controllable cases | analyses that raised "
        "| wall, local | wall, Dask | Dask / local | CPU of the cases | same atlas "
        "| reached with `--fallback` | `--fallback` wall / CPU | plans by method |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in res["vehicles"]:
        share = r["controllable_reached_share"]
        lines.append(
            f"| {r['name']} | {r['cases']} ({r['controllable_cases']} controllable) | "
            f"{r['reached']}/{r['runs']} | {r['controllable_reached']}/"
            f"{r['controllable_runs']}" + (f" ({100 * share:.0f} %)" if share is not None
                                            else "") + f" | {r['analysis_errors']} | "
            f"{r['local_wall_s']:.0f} s | "
            + (f"{r['dask_wall_s']:.0f} s | {r['dask_vs_local_wall']:.2f} | "
               if "dask_wall_s" in r else "— | — | ")
            + f"{r['local_cpu_s']:.0f} s | "
            + ({True: "yes", False: "no"}.get(r.get("dask_identical_to_local"), "—")) + " | "
            + (f"{r['fallback_reached']}/{r['runs']} | {r['fallback_wall_s']:.0f} s / "
               f"{r['fallback_cpu_s']:.0f} s | " + ", ".join(
                   f"{k} {n}" for k, n in sorted(r["fallback_methods"].items())) + " |"
               if "fallback_reached" in r else "— | — | — |"))
    for r in res["vehicles"]:
        lines += ["", f"### {r['name']}: the cases", "",
                  "| case | controllable | families | reached | not reached: cause |",
                  "|---|---|---|---|---|"]
        for c in r["per_case"]:
            ctrl = {True: "yes", False: "no", None: "?"}[c["controllable"]]
            fam = "?" if c["families"] is None else str(c["families"])
            why = "; ".join(f"{g}: {_short(t)}" for g, t in c["missed"].items())
            if c["analysis_error"]:
                ctrl = "⚠ " + ctrl
                why = f"⚠ analysis raised {_short(c['analysis_error'])}" + (
                    f"; {why}" if why else "")
            lines.append(f"| {c['case']} | {ctrl} | {fam} | {c['reached']}/{c['goals']} | "
                         f"{why.replace('|', '/')} |")
    return lines


def _short(text: str | None, n: int = 140) -> str:
    text = " ".join((text or "").split())
    return text if len(text) <= n else text[:n - 1] + "…"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--no-dask", action="store_true")
    ap.add_argument("--no-fallback", action="store_true",
                    help="skip the --fallback atlases (they need geoauv[optimal])")
    ap.add_argument("--vehicles", nargs="+", default=list(VEHICLES))
    ap.add_argument("--keep", metavar="DIR", help="write the atlases into DIR")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    res = run(tuple(args.vehicles), quick=args.quick, no_dask=args.no_dask, keep=args.keep,
              no_fallback=args.no_fallback)
    if args.json:
        print(json.dumps(res, indent=1))
    else:
        print("\n".join(markdown(res)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
