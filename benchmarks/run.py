"""Run every geoauv benchmark, print a table and JSON, and update docs/benchmarks.md.

Each benchmark module in this folder exposes ``run(**kwargs) -> dict`` and measures its
figures beside a baseline measured in the same run.  Usage:

    python benchmarks/run.py [--quick] [--json] [--no-write] [--doc-only] [--only NAME ...]

``--quick`` uses smaller problem sizes (for a smoke test); the figures recorded in
docs/benchmarks.md come from a full run.
"""

from __future__ import annotations

import importlib.util
import json
import os
import platform
import sys
import time
from pathlib import Path

from _table import flat_section, flatten

HERE = Path(__file__).resolve().parent
DOC = HERE.parent / "docs" / "benchmarks.md"
RESULTS = HERE / "results.json"

#: name → (module file, kwargs for a full run, kwargs for --quick)
BENCHMARKS = {
    "dynamics": ("bench_dynamics.py", {}, {"n_batch": (1_000,)}),
    "analysis": ("bench_analysis.py", {}, {"quick": True}),
    "planner": ("bench_planner.py", {"n_goals": 30}, {"n_goals": 5}),
    "timeopt": ("bench_timeopt.py", {}, {}),
    "montecarlo": ("bench_montecarlo.py", {}, {"quick": True}),
    "direct": ("bench_direct.py", {"n_goals": 20}, {"quick": True}),
    "missions": ("bench_missions.py", {"n_goals": 20}, {"n_goals": 4}),
    "atlas": ("bench_atlas.py", {}, {"quick": True}),
    "bad_arguments": ("bench_bad_arguments.py", {"rounds": 5}, {"rounds": 1}),
    "figures": ("bench_figures.py", {"rounds": 2}, {"quick": True}),
    "certify": ("bench_certify.py", {}, {"quick": True}),
    "feedback": ("bench_feedback.py", {}, {"samples": (200,), "rounds": 1}),
    "startup": ("bench_startup.py", {"rounds": 2}, {"rounds": 1}),
    "threads": ("bench_threads.py", {}, {"rounds": 1, "repeat": 1}),
}


#: (label, flattened key prefix, "<" or ">=", target)
AIMS = [
    ("issue 11: one RKMK4 step of one vehicle (simulate) cheaper than one baseline Euler "
     "step (speed-up ≥ 1)", "dynamics.speedup_vs_baseline.rkmk4_step_single", ">=", 1.0),
    ("issue 11: simulate_batch at N = 10,000, per vehicle-step, ≥ 100× faster than the "
     "baseline", "dynamics.speedup_vs_baseline.rkmk4_batch_10000", ">=", 100.0),
    ("issue 11: plain compiled kernel at N = 10,000, per vehicle-step, ≥ 100× faster than "
     "the baseline", "dynamics.speedup_vs_baseline.kernel_10000", ">=", 100.0),
    ("exact classification of all 63 coordinate input sets < 5 s",
     "analysis.exact_63_unique_s", "<", 5.0),
    ("issue 19: the analysis of each of the 74 preset cases (intact, single, double "
     "failures), warm, in-process: median CPU < 1 s", "analysis.analyze_74.inprocess_median_cpu_s",
     "<", 1.0),
    ("issue 19: … and no case over 5 s (in-process)", "analysis.analyze_74.inprocess_max_cpu_s",
     "<", 5.0),
    ("issue 19: geoauv analyze as a process (Python, numpy, scipy and geoauv imported, the "
     "answer printed), median CPU < 1 s", "analysis.analyze_74.cli_median_cpu_s", "<", 1.0),
    ("issue 19: … and no process over 5 s", "analysis.analyze_74.cli_max_cpu_s", "<", 5.0),
    ("planner median latency, ODIN {3,4,5}, random goals < 0.5 s",
     "planner.odin_345_median_s", "<", 0.5),
    ("planner latency, no goal over 5 s (ODIN {3,4,5})", "planner.odin_345_max_s", "<", 5.0),
    ("planner latency, no goal over 5 s (BlueROV2 double failures)",
     "planner.rov_double_max_s", "<", 5.0),
    ("time-optimal scaling < 50 ms per motion (median)", "timeopt[", "<", 0.0),
    ("issue 11: 10,000-sample Monte-Carlo of the pitch–heave robustness example < 5 s "
     "(in-process)", "montecarlo.rows[local (in-process)].wall_time", "<", 5.0),
    ("issue 10: the robustness example's Monte-Carlo p95 final position error with "
     "feedback (LQR) within its 0.1 m tolerance (m)",
     "montecarlo.robustness_feedback.lqr.p95_position_error", "<", 0.1),
    ("issue 10: 20 random ODIN {3,4,5} goals all ok open loop (count)",
     "missions.odin_345.ok", ">=", 20.0),
    ("issue 10: 20 random BlueROV2 single/double-failure goals all ok open loop (count)",
     "missions.rov_failures.ok", ">=", 20.0),
    ("issue 10: planning incl. refinement, median < 2 s (ODIN)",
     "missions.odin_345.median_s", "<", 2.0),
    ("issue 10: planning incl. refinement, max < 10 s (ODIN)",
     "missions.odin_345.max_s", "<", 10.0),
    ("issue 10: planning incl. refinement, median < 2 s (BlueROV2 failures)",
     "missions.rov_failures.median_s", "<", 2.0),
    ("issue 10: planning incl. refinement, max < 10 s (BlueROV2 failures)",
     "missions.rov_failures.max_s", "<", 10.0),
    ("issue 10: the same mission planned twice, once under load: identical JSON",
     "missions.determinism.identical", ">=", 1.0),
    ("issue 20: BlueROV2 double failures (fresh draw of 30), plan + refinement p90 < 5 "
     "CPU-s", "missions.rov_doubles_fresh.p90_cpu_s", "<", 5.0),
    ("issue 20: … and max < 20 CPU-s", "missions.rov_doubles_fresh.max_cpu_s", "<", 20.0),
    ("issue 20: BlueROV2 single/double failures, plan + refinement p90 < 5 CPU-s",
     "missions.rov_failures.p90_cpu_s", "<", 5.0),
    ("issue 20: … and max < 20 CPU-s", "missions.rov_failures.max_cpu_s", "<", 20.0),
    ("issue 19: atlas goals reached in the kinematically controllable cases, share "
     "(the lower of BlueROV2 Heavy and ODIN, aim 95 %)",
     "atlas.vehicles[*].controllable_reached_share", ">=", 0.95),
    ("issue 19: … the same with `geoauv atlas --fallback` (the direct method where no "
     "geometric chain arrives)", "atlas.vehicles[*].fallback_controllable_reached_share",
     ">=", 0.95),
    ("issue 19: the atlas on a 2-worker Dask cluster is the local atlas (1 = yes)",
     "atlas.vehicles[*].dask_identical_to_local", ">=", 1.0),
    ("issue 21: a bad argument answered in under 0.3 CPU-s (the slowest of 10 invocations, "
     "median of its rounds)", "bad_arguments.max_cpu_s", "<", 0.3),
    ("issue 20: the warm demo under 10 CPU-s (its 7 missions, open loop and with "
     "feedback, reports as `geoauv demo` writes them: charts drawn by the page, no PNG; "
     "in one process)", "figures.none.demo_cpu_s", "<", 10.0),
    ("issue 20: figures under 15 % of the warm demo (the default: the page's charts, "
     "their data's CPU beyond a demo without any figure)", "figures.none.share", "<", 0.15),
    ("issue 20: … the same with PNG files, `--figures all`", "figures.all.share", "<", 0.15),
    ("issue 20: … the same with PNG files, `--figures essential`", "figures.essential.share",
     "<", 0.15),
    ("issue 20: … the warm demo with PNG files, `--figures all`", "figures.all.demo_cpu_s",
     "<", 10.0),
    ("issue 20: `montecarlo --feedback` ÷ the open-loop study, 10⁴ samples (CPU), < 2 "
     "(a study with feedback flies every sample twice)",
     "feedback.rows[N = 10000].ratio", "<", 2.0),
    ("issue 20: Monte-Carlo, 10⁴ samples, on a 2-worker Dask cluster started beforehand ÷ "
     "in-process (wall), < 1", "montecarlo.dask_scaling.sizes.10000.dask_over_local", "<",
     1.0),
    ("issue 20: simulate_batch ÷ the hand-written Numba kernel of the same scheme, CPU per "
     "vehicle-step (the worst of N = 10³, 10⁴, 10⁵), aim 1.3",
     "dynamics.peers.sizes.*.ratios.simulate_batch_vs_hand", "<", 1.3),
    ("issue 20: simulate_batch ÷ JAX jit + vmap on the CPU (the worst N), < 1",
     "dynamics.peers.sizes.*.ratios.simulate_batch_vs_jax", "<", 1.0),
    ("issue 20: the first `geoauv demo` after `pip install .` ÷ a warm one (CPU; empty "
     "NUMBA_CACHE_DIR; the build compiled the kernels, ~2 CPU-min of the install), < 2",
     "startup.installed_over_warm", "<", 2.0),
    ("issue 20: cold ÷ warm `geoauv demo` with no kernels compiled at build (editable "
     "install, GEOAUV_PREBUILD=0, a wheel of another CPU; empty NUMBA_CACHE_DIR), < 2",
     "startup.cold_over_warm", "<", 2.0),
    ("issue 24: --certify certifies every case (ODIN coordinate sets, own metric and origin "
     "at the CB; BlueROV2 rational layout, rank < 6 failures): uncertified cases",
     "certify.not_certified_total", "<", 0.5),
    ("issue 22: goals reached by polish+fallback minus max(geoauv, direct), smallest over "
     "the four groups (≥ 0)", "direct.aims.reached_margin_min", ">=", 0.0),
    ("issue 22: polished motion time over the direct method's where both arrive, largest "
     "(≤ 1.05)", "direct.aims.time_ratio_polished_over_direct_max", "<", 1.0500001),
]


def _load(path: Path):
    spec = importlib.util.spec_from_file_location(path.stem, path)
    assert spec and spec.loader
    mod = importlib.util.module_from_spec(spec)
    sys.modules[path.stem] = mod  # dataclasses of the module look it up
    spec.loader.exec_module(mod)
    return mod


def main(argv: list[str]) -> int:
    if "--doc-only" in argv:  # rewrite docs/benchmarks.md from benchmarks/results.json
        saved = json.loads(RESULTS.read_text())
        _write_doc(saved["meta"], {k: saved["results"][k] for k in BENCHMARKS
                                   if k in saved["results"]})
        return 0
    quick = "--quick" in argv
    only = argv[argv.index("--only") + 1:] if "--only" in argv else list(BENCHMARKS)
    results: dict[str, dict] = {}
    for name, (file, full, small) in BENCHMARKS.items():
        if name not in only or not (HERE / file).exists():
            continue
        mod = _load(HERE / file)
        if not hasattr(mod, "run"):
            continue
        t0 = time.perf_counter()
        try:
            res = mod.run(**(small if quick else full))
        except TypeError:
            res = mod.run()
        results[name] = {"figures": res, "wall_s": time.perf_counter() - t0,
                         "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}
        flat: dict[str, float] = {}
        flatten("", res, flat)
        print(f"\n## {name} ({results[name]['wall_s']:.1f} s)")
        for k, v in flat.items():
            print(f"  {k:<52} {v:14.6g}")
        if name == "dynamics":
            _print_ratios(res)
    meta = {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
            "python": platform.python_version(), "machine": platform.machine(),
            "cores": os.cpu_count(), "quick": quick}
    if "--json" in argv:
        print(json.dumps({"meta": meta, "results": results}, indent=2))
    if "--no-write" not in argv and not quick:
        # a partial run (--only) updates its benchmarks and keeps the others' last figures
        previous = json.loads(RESULTS.read_text()) if RESULTS.exists() else {}
        merged = {**previous.get("results", {}), **results}
        RESULTS.write_text(json.dumps({"meta": meta, "results": merged}, indent=1,
                                      default=float))
        _write_doc(meta, {k: merged[k] for k in BENCHMARKS if k in merged})
    return 0


def _print_ratios(res: dict) -> None:
    """The issue-11 table: µs per step and the ratio to the baseline measured with it."""
    figs = res["figures_us"]
    base = figs["baseline_euler_step_us"]
    print(f"\n  {'per step (BlueROV2 heavy, dt 0.01 s)':<48}{'µs':>10}{'vs baseline':>14}")
    for k, v in figs.items():
        print(f"  {k:<48}{v:>10.3f}{base / v:>13.2f}×")


def _write_doc(meta: dict, results: dict) -> None:
    lines = [
        "# Benchmarks",
        "",
        "Written by `python benchmarks/run.py` (each figure beside the baseline measured in",
        "the same run). Timing figures depend on the machine and its load; the ratios are",
        "what to compare.",
        "",
        f"Last run: {meta['date']}, Python {meta['python']}, {meta['machine']}, "
        f"{meta['cores']} cores. A run may update only some benchmarks (`--only`); when "
        "each was measured:",
        "",
        *[f"- {name}: {res.get('date', 'before dates were recorded')}"
          for name, res in results.items()],
        "",
    ]
    allflat: dict[str, float] = {}
    for name, res in results.items():
        flatten(name, res["figures"], allflat)
    lines += ["## Aims", "", "| aim (from the issues) | measured | met |", "|---|---|---|"]
    for label, key, op, target in AIMS:
        pre, _, suf = key.partition("*")       # "a[*].b": every a[…].b
        vals = [v for k, v in allflat.items() if k.startswith(pre) and k.endswith(suf)]
        if key == "timeopt[":
            vals = [v for k, v in allflat.items() if k.startswith(key) and
                    k.endswith("ms_median")]
            target = 50.0
        if not vals:
            continue
        v = max(vals) if op == "<" else min(vals)
        ok = v < target if op == "<" else v >= target
        # a benchmark run on a reduced sample says so beside its aims
        reduced = results.get(key.split(".")[0], {}).get("figures", {}).get("reduced")
        if isinstance(reduced, str):
            label = f"{label} — {reduced}"
        lines.append(f"| {label} | {v:.4g} | {'yes' if ok else 'no'} |")
    lines.append("")
    if "dynamics" in results:
        figs = results["dynamics"]["figures"]["figures_us"]
        base = figs["baseline_euler_step_us"]
        lines += [
            "## Issue 11: the compiled core against the baseline",
            "",
            "Interleaved rounds in one process (medians); the baseline is the numpy",
            "forward-Euler step in the style of PythonVehicleSimulator",
            "(benchmarks/bench_dynamics.py). The machine was shared with other jobs, so",
            "absolute times are inflated; the ratios are what to compare.",
            "",
            "| per step (BlueROV2 heavy, dt 0.01 s) | µs | × faster than the baseline |",
            "|---|---|---|",
        ]
        names = {"baseline_euler_step_us": "baseline: numpy forward Euler, one vehicle",
                 "body_acceleration_us": "`body_acceleration`, one call (not a step)",
                 "rkmk4_step_single_us": "`simulate()`, one vehicle, per RKMK4 step"}
        for k, v in figs.items():
            label = names.get(k, k.replace("kernel_", "plain compiled kernel `fly_block`, N = ")
                              .replace("rkmk4_batch_", "`simulate_batch`, N = ")
                              .replace("_us_per_vehicle_step", ", per vehicle-step"))
            lines.append(f"| {label} | {v:.3f} | {base / v:.1f} |")
        lines += [
            "",
            "`--workers`: a `LocalCluster` on this 2-core machine costs its start-up and",
            "gains nothing over the in-process run, whose kernel already uses both cores;",
            "Dask pays off with more cores than one process uses, or several machines",
            "(`--scheduler`). See docs/simulation.md.",
            "",
        ]
    for name, res in results.items():
        # a module with its own Markdown (e.g. a side-by-side table) writes its section
        mod = _load(HERE / BENCHMARKS[name][0])
        if hasattr(mod, "markdown"):
            try:
                lines += [*mod.markdown(res["figures"]), ""]
            except (KeyError, TypeError, IndexError) as exc:
                # figures stored by an older version of the benchmark: say so, keep going
                lines += [f"## {name}", "", f"The stored figures of `{BENCHMARKS[name][0]}` "
                          f"({res.get('date', 'undated')}) predate its current table "
                          f"({type(exc).__name__}: {exc}); re-run "
                          f"`python benchmarks/run.py --only {name}`.", ""]
            continue
        lines += flat_section(name, res["figures"])
    DOC.write_text("\n".join(lines))


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
