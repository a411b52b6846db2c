"""Benchmark: what the figures cost in the warm demo (issue 20).

The demo (every shipped mission, open loop and with feedback, each written as a report)
is run in this process after a warm-up run (the Numba caches loaded, matplotlib
imported, the reused figures built), with ``figures="all"``, ``"essential"`` and
``"none"`` in interleaved rounds.  Measured, CPU time of this process (the machine is
shared; CPU time is what a loaded machine does not inflate much):

* the whole demo per mode (the best of the rounds);
* the figures inside it: the CPU time spent in ``geoauv.report.run._figures`` (timed by a
  wrapper in the same runs), and its share of the demo;
* the same share under ``cProfile`` in one more run of the "all" demo (the profiler's
  cumulative time of ``_figures`` over the whole run), which is how issue 20 measured it
  (44–46 % before this benchmark's changes);
* the baseline, in the same rounds: the demo without any figure ("none"); the ratios
  are each mode's demo CPU over it.

Run: python benchmarks/bench_figures.py [--rounds N] [--quick] [--json]
"""

from __future__ import annotations

import cProfile
import json
import pstats
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

MODES = ("all", "essential", "none")


def _timed_figures() -> tuple[dict[str, float], Any]:
    """Wrap ``geoauv.report.run._figures`` to add its CPU time into the returned dict."""
    from geoauv.report import run as report_run

    spent = {"cpu": 0.0}
    original = report_run._figures

    def timed(*args: Any, **kwargs: Any) -> Any:
        t0 = time.process_time()
        try:
            return original(*args, **kwargs)
        finally:
            spent["cpu"] += time.process_time() - t0

    report_run._figures = timed
    return spent, original


def _demo(out: Path, missions: list[Path] | None, figures: str) -> None:
    from geoauv.report.demo import run_demo

    run_demo(out, missions=missions, figures=figures)


def run(rounds: int = 2, quick: bool = False) -> dict[str, Any]:
    """Measure the figures' share of the warm demo.

    Parameters
    ----------
    rounds : interleaved rounds of the three modes.
    quick : two missions instead of all (a smoke test).

    Returns
    -------
    dict
        ``missions``, ``rounds``, per mode ``demo_cpu_s``, ``figures_cpu_s``, ``share``
        and ``ratio_to_none``, and ``share_all_profiled`` (cProfile).
    """
    from geoauv.report import run as report_run
    from geoauv.report.demo import example_missions

    missions = example_missions()
    if quick:
        missions = [p for p in missions if p.stem in ("odin-pitch-heave",
                                                     "bluerov2-return-home")]
        rounds = 1
    spent, original = _timed_figures()
    try:
        with tempfile.TemporaryDirectory() as tmp:
            _demo(Path(tmp) / "warm", missions, "all")          # warm-up, not counted
            demo_cpu: dict[str, list[float]] = {m: [] for m in MODES}
            fig_cpu: dict[str, list[float]] = {m: [] for m in MODES}
            for k in range(rounds):
                for mode in MODES:
                    spent["cpu"] = 0.0
                    t0 = time.process_time()
                    _demo(Path(tmp) / f"{mode}-{k}", missions, mode)
                    demo_cpu[mode].append(time.process_time() - t0)
                    fig_cpu[mode].append(spent["cpu"])
            report_run._figures = original
            prof = cProfile.Profile()
            prof.enable()
            _demo(Path(tmp) / "profiled", missions, "all")
            prof.disable()
    finally:
        report_run._figures = original
    stats = pstats.Stats(prof)
    total = max(v[3] for v in stats.stats.values())               # cumulative of the top
    figs = sum(v[3] for key, v in stats.stats.items() if key[2] == "_figures")
    out: dict[str, Any] = {"missions": len(missions), "rounds": rounds}
    base = min(demo_cpu["none"])
    for mode in MODES:
        best = min(range(rounds), key=lambda i: demo_cpu[mode][i])
        d, f = demo_cpu[mode][best], fig_cpu[mode][best]
        out[mode] = {"demo_cpu_s": d, "figures_cpu_s": f, "share": f / d if d > 0 else None,
                     "ratio_to_none": d / base if base > 0 else None}
    out["share_all_profiled"] = figs / total if total > 0 else None
    return out


def markdown(result: dict[str, Any]) -> list[str]:
    """The docs/benchmarks.md section of a :func:`run` result."""
    lines = [
        "## figures: their share of the warm demo (issue 20)",
        "",
        "Written by `benchmarks/bench_figures.py`: the demo's "
        f"{result['missions']} missions (open loop and with feedback, each written as a "
        "report) run in one process after a warm-up run, in "
        f"{result['rounds']} interleaved round(s) of `--figures all`, `essential` and "
        "`none` (the baseline); CPU time of the process, best round. The figures' time is "
        "the CPU spent in `geoauv.report.run._figures`, timed in the same runs. The "
        "machine was shared with other jobs (2 cores, loaded), which inflates the times; "
        "the shares and ratios are what to compare.",
        "",
        "| figures | demo CPU s | figures CPU s | figures' share | demo ÷ no figures |",
        "|---|---|---|---|---|",
    ]
    for mode in MODES:
        r = result[mode]
        share = "–" if r["share"] is None else f"{100 * r['share']:.1f} %"
        lines.append(f"| {mode} | {r['demo_cpu_s']:.2f} | {r['figures_cpu_s']:.2f} | {share} "
                     f"| {r['ratio_to_none']:.2f} |")
    prof = result.get("share_all_profiled")
    if prof is not None:
        lines += ["", f"Under cProfile (one more `all` run, as issue 20 measured it: 44–46 % "
                      f"before) the figures are {100 * prof:.1f} % of the demo."]
    return lines


if __name__ == "__main__":
    argv = sys.argv[1:]
    rounds = int(argv[argv.index("--rounds") + 1]) if "--rounds" in argv else 2
    res = run(rounds=rounds, quick="--quick" in argv)
    if "--json" in argv:
        print(json.dumps(res, indent=1))
    else:
        print("\n".join(markdown(res)))
