"""Benchmark: Monte-Carlo throughput (vehicle-seconds simulated per wall second).

Mission: the seed's pitch–heave robustness example
(examples/missions/odin-pitch-heave-robustness.toml, 18 s), its exported thruster
schedule run open loop on N perturbed vehicles, fixed-step RKMK4 with dt = 0.05 s.
Perturbations: the mission's own ``[montecarlo.perturb]`` table (added mass, drag,
buoyancy, CB height, thruster gain, current, initial position).

Rows:
  baseline  — the same samples one by one with ``simulate`` (a subset, extrapolated to N)
  local     — ``run_montecarlo`` in-process, chunks of 1000 (--chunk-size)
  workers=K — ``run_montecarlo(workers=K)``: a LocalCluster of K processes started for the
              call (the start-up is included in the time)

Dask scaling (issue 20): the same study at 10³, 10⁴ and 5·10⁴ samples in-process and
on a 2-worker LocalCluster started and warmed beforehand (the cores shared out between
the workers' kernels), wall time; the cluster's fixed cost per study.

Feedback (issue 10): the same mission, 500 samples, each sample also flown with
feed-forward + feedback, once with the default finite-horizon LQR and once with the
constant PD gains of the mission's bandwidth; the p95 final position errors.

Run: python benchmarks/bench_montecarlo.py [--json] [--samples N] [--workers K]
     [--baseline-samples M] [--no-dask]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from _table import flat_section

from geoauv.dynamics import ModelParameters
from geoauv.mission import load_mission, mission_schedule, plan_mission
from geoauv.simulation import simulate
from geoauv.simulation.inputs import ControlInput
from geoauv.study.montecarlo import montecarlo_options, run_montecarlo
from geoauv.study.perturbations import apply, draw, perturbations_from

MISSION = (Path(__file__).resolve().parents[1] / "examples" / "missions"
           / "odin-pitch-heave-robustness.toml")
DT = 0.05
PERTURB: list[str] = []  # the mission's [montecarlo.perturb] table applies


def baseline(mission, n_total: int, m: int, seed: int) -> dict:
    """The first m samples simulated one at a time with ``simulate`` (same draws)."""
    plan = plan_mission(mission)
    s = mission_schedule(mission, plan)
    v = mission.vehicle
    lo, hi = v.thrust_limits
    b_mat = v.thruster_matrix
    perts = perturbations_from(montecarlo_options(mission).get("perturb"), PERTURB)
    d = draw(perts, n_total, v.n_thrusters, seed).take(0, m)
    batch = apply(ModelParameters.from_vehicle(v), d, plan.start)
    errors = []
    t0 = time.perf_counter()
    for i in range(m):
        p = batch.params.take(i)
        gain, dead = batch.gain[i], batch.deadband[i]
        f = gain * s.forces
        f = np.clip(np.where(np.abs(f) < dead, 0.0, f), lo, hi)
        w = f @ b_mat.T

        def wrench(t: float, w=w) -> np.ndarray:
            k = int(np.searchsorted(s.t, t, side="right")) - 1
            return w[min(max(k, 0), len(s.t) - 1)]

        sim = simulate(p, s.duration, ControlInput(wrench, s.t[1:].copy()),
                       initial_pose=(batch.initial_rotation[i], batch.initial_position[i]),
                       dt=DT, record_dt=s.duration)
        errors.append(float(np.linalg.norm(sim.positions[-1] - plan.goal[1])))
    wall = time.perf_counter() - t0
    per = wall / m
    return {"name": "baseline (simulate one by one)", "samples_run": m,
            "wall_time": per * n_total, "measured_wall_time": wall, "extrapolated": True,
            "throughput": s.duration / per, "errors": errors}


def run(samples: int = 10_000, workers: int = 2, baseline_samples: int = 20,
        chunk_size: int = 1000, no_dask: bool = False, quick: bool = False) -> dict:
    """Throughput rows (baseline, local, workers) as a dict (see module doc)."""
    if quick:
        samples, baseline_samples = 500, 5
    args = argparse.Namespace(samples=samples, workers=workers,
                              baseline_samples=baseline_samples, chunk_size=chunk_size,
                              no_dask=no_dask)
    mission = load_mission(MISSION)
    n, seed = args.samples, 0
    rows = []
    base = baseline(mission, n, min(args.baseline_samples, n), seed)
    rows.append(base)

    t0 = time.perf_counter()
    local = run_montecarlo(mission, n, seed=seed, perturbations=PERTURB, dt=DT,
                           chunk_size=args.chunk_size)
    wall = time.perf_counter() - t0
    duration = local.info["duration"]
    m = base["samples_run"]
    agree = float(np.max(np.abs(np.asarray(base.pop("errors"))
                                - local.table["position_error"][:m])))
    rows.append({"name": "local (in-process)", "samples_run": n, "wall_time": wall,
                 "extrapolated": False, "throughput": n * duration / wall})
    if not args.no_dask:
        try:
            import distributed  # noqa: F401
        except ImportError:
            sys.stderr.write("dask.distributed not installed: skipping the workers row\n")
        else:
            t0 = time.perf_counter()
            dist = run_montecarlo(mission, n, seed=seed, perturbations=PERTURB, dt=DT,
                                  chunk_size=args.chunk_size, workers=args.workers)
            wall = time.perf_counter() - t0
            same = all(np.array_equal(dist.table[k], local.table[k]) for k in local.table)
            rows.append({"name": f"workers={args.workers} (LocalCluster)", "samples_run": n,
                         "wall_time": wall, "extrapolated": False,
                         "throughput": n * duration / wall, "identical_to_local": same})
    scaling = None if args.no_dask else dask_scaling(mission, quick=quick)
    base_tp = rows[0]["throughput"]
    for r in rows:
        r["speedup_vs_baseline"] = r["throughput"] / base_tp
    # issue 10 item 5: the robustness example with its own [montecarlo] table, tracked
    # with each feedback law (the p95 final position error; aim: within 0.1 m)
    robust = load_mission(MISSION)
    n_fb = 100 if quick else 500
    feedback = {}
    for law in ("lqr", "pd"):
        t0 = time.perf_counter()
        r = run_montecarlo(robust, n_fb, seed=0, feedback=True, feedback_law=law, dt=DT)
        cl = r.statistics["closed_loop"]
        feedback[law] = {"samples": n_fb, "p95_position_error": cl["position_error"]["p95"],
                         "p95_attitude_error_deg": cl["attitude_error"]["p95"],
                         "probability_of_saturation": cl["probability_of_saturation"],
                         "open_loop_p95_position_error": r.statistics["position_error"]["p95"],
                         "wall_time": time.perf_counter() - t0}
    doc = {"mission": "odin-pitch-heave", "samples": n, "dt": DT,
           "simulated_duration": duration, "chunk_size": args.chunk_size,
           "integrator": "rkmk4 fixed step", "record": "final", "perturbations": PERTURB,
           "baseline_vs_batch_max_abs_difference_m": agree,
           "p95_position_error": local.statistics["position_error"]["p95"], "rows": rows,
           "robustness_feedback": feedback, "dask_scaling": scaling}
    return doc


def dask_scaling(mission, sizes=(1_000, 10_000, 50_000), workers: int = 2,
                 rounds: int = 2, quick: bool = False) -> dict | None:
    """Issue 20's Dask question, as a careful user of Dask would set it up: a
    LocalCluster of ``workers`` processes started (and warmed by one small study)
    beforehand, one thread per worker and the compiled kernels' threads shared out
    (``NUMBA_NUM_THREADS`` = cores // workers), against the in-process study (whose
    batch kernel runs a thread per core); wall time, interleaved rounds, best of each.
    Also the cluster's fixed cost per study (a 100-sample study on it, less the same
    in-process), from which the sample count where a cluster of more machines would win
    is estimated (module doc of run.py's montecarlo section)."""
    try:
        import distributed
    except ImportError:
        sys.stderr.write("dask.distributed not installed: skipping the Dask scaling\n")
        return None
    import os

    from geoauv.study.parallel import _cores

    if quick:
        sizes, rounds = (1_000,), 1
    cores = _cores()
    per = max(1, cores // workers)
    cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1,
                                       dashboard_address=None,
                                       env={"NUMBA_NUM_THREADS": str(per)})
    client = distributed.Client(cluster)
    out: dict = {"workers": workers, "cores": cores, "numba_threads_per_worker": per,
                 "local_numba_threads": int(os.environ.get("NUMBA_NUM_THREADS", cores)),
                 "sizes": {}}
    try:
        t0 = time.perf_counter()
        run_montecarlo(mission, 2_000, seed=1, perturbations=PERTURB, dt=DT,
                       scheduler=client)
        out["warm_up_wall_s"] = time.perf_counter() - t0

        def timed(n: int, **where) -> tuple[float, object]:
            t = time.perf_counter()
            r = run_montecarlo(mission, n, seed=0, perturbations=PERTURB, dt=DT, **where)
            return time.perf_counter() - t, r

        fixed = {"local": [], "dask": []}
        for _ in range(rounds):
            fixed["local"].append(timed(100)[0])
            fixed["dask"].append(timed(100, scheduler=client)[0])
        out["fixed_cost_s"] = min(fixed["dask"]) - min(fixed["local"])
        for n in sizes:
            walls = {"local": [], "dask": []}
            same = True
            for _ in range(rounds):
                w_l, r_l = timed(n)
                w_d, r_d = timed(n, scheduler=client)
                walls["local"].append(w_l)
                walls["dask"].append(w_d)
                same = same and all(np.array_equal(r_l.table[k], r_d.table[k])
                                    for k in r_l.table)
            best = {k: min(v) for k, v in walls.items()}
            out["sizes"][str(n)] = {"local_wall_s": best["local"],
                                    "dask_wall_s": best["dask"],
                                    "dask_over_local": best["dask"] / best["local"],
                                    "identical": same}
    finally:
        client.close()
        cluster.close()
    return out


def _dask_section(sc: dict) -> list[str]:
    """The Dask scaling (issue 20): the table and what it implies."""
    lines = ["## Monte-Carlo on Dask against one process (issue 20)", "",
             f"The robustness example (dt 0.05 s) in this process (its batch kernel on "
             f"{sc['local_numba_threads']} threads, one per core) and on a LocalCluster of "
             f"{sc['workers']} worker processes started and warmed beforehand (one thread "
             f"each, {sc['numba_threads_per_worker']} kernel thread(s) each: the "
             f"{sc['cores']} cores shared out); wall time, best of interleaved rounds "
             "(benchmarks/bench_montecarlo.py).", "",
             "| samples | in-process (s) | Dask (s) | Dask ÷ in-process | same table |",
             "|---|---|---|---|---|"]
    for n, r in sc["sizes"].items():
        lines.append(f"| {int(n):,} | {r['local_wall_s']:.2f} | {r['dask_wall_s']:.2f} | "
                     f"{r['dask_over_local']:.2f} | {'yes' if r['identical'] else 'no'} |")
    big = max(sc["sizes"], key=int)
    per = sc["sizes"][big]["local_wall_s"] / int(big)
    fixed = max(sc["fixed_cost_s"], 0.0)
    lines += ["", f"The cluster's fixed cost per study (a 100-sample study on it less the same "
              f"in this process): {fixed:.2f} s; one process here simulates a sample in "
              f"{1e3 * per:.3f} ms of wall time with every core. On one machine the cluster "
              "computes on the same cores as the in-process kernel, so it cannot win by "
              "more than what the in-process run leaves idle; with M such machines it would "
              f"take about {fixed:.2f} s + N × {1e3 * per:.3f} ms / M, ahead of one process "
              "from N > fixed cost ÷ (per-sample time × (1 − 1/M)): "
              + ", ".join(f"M = {m}: N > {fixed / (per * (1 - 1 / m)):,.0f}"
                          for m in (2, 4, 8))
              + " (an estimate from these two measurements, not a measured cluster).", ""]
    return lines


def markdown(figures: dict) -> list[str]:
    """The docs/benchmarks.md sections: the figures table, then the Dask scaling."""
    rest = {k: v for k, v in figures.items() if k != "dask_scaling"}
    lines = flat_section("montecarlo", rest)
    if figures.get("dask_scaling"):
        lines += _dask_section(figures["dask_scaling"])
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--samples", type=int, default=10_000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--baseline-samples", type=int, default=20)
    ap.add_argument("--chunk-size", type=int, default=1000)
    ap.add_argument("--no-dask", action="store_true")
    args = ap.parse_args(argv)
    doc = run(samples=args.samples, workers=args.workers,
              baseline_samples=args.baseline_samples, chunk_size=args.chunk_size,
              no_dask=args.no_dask)
    rows, duration, n, agree = doc["rows"], doc["simulated_duration"], doc["samples"], \
        doc["baseline_vs_batch_max_abs_difference_m"]
    if args.json:
        sys.stdout.write(json.dumps(doc, indent=2) + "\n")
        return 0
    print(f"Monte-Carlo throughput: odin-pitch-heave ({duration:g} s), N = {n}, dt = {DT} s, "
          f"RKMK4, record final")
    print(f"{'run':36s} {'wall (s)':>10s} {'veh-s / s':>12s} {'speedup':>9s}")
    for r in rows:
        wall_s = f"{r['wall_time']:.2f}" + ("*" if r["extrapolated"] else "")
        print(f"{r['name']:36s} {wall_s:>10s} {r['throughput']:12.4g} "
              f"{r['speedup_vs_baseline']:8.1f}x")
    print(f"* extrapolated from {rows[0]['samples_run']} samples; batch and one-by-one "
          f"final errors agree to {agree:.1e} m")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
