"""Benchmark: what the figures cost in the warm demo (issue 20).

The demo (every shipped mission, open loop and with feedback, each written as a report)
is run in this process after a warm-up run (the Numba caches loaded, matplotlib
imported, the reused figures built), in interleaved rounds of four modes:

* ``none`` — the default: no PNG file; the page carries its pose, wrench and thruster
  charts as data and the browser draws them (:mod:`geoauv.report.charts`);
* ``essential`` and ``all`` — the same page, and PNG files drawn by matplotlib;
* ``bare`` — the baseline: no PNG and no charts (``_charts`` returns nothing), so the
  demo's work without any figure.

Measured, CPU time of this process (the machine is shared; CPU time is what a loaded
machine does not inflate much), best round per mode:

* the whole demo;
* the figures inside it: the demo's CPU time beyond the ``bare`` baseline (which holds
  everything a figure costs), or, when the machine's noise makes that difference smaller,
  the CPU time timed by wrappers in the same runs inside ``geoauv.report.run._figures``
  (the PNGs), ``_charts`` (the charts' data) and ``embed_json`` of the charts' data (its
  JSON in the page);
* the same share under ``cProfile`` in one more run of the "all" demo (the profiler's
  cumulative time of ``_figures`` over the whole run), which is how issue 20 measured it
  (44–46 % before this benchmark's changes).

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

MODES = ("all", "essential", "none", "bare")


def _timed(module: Any, name: str, spent: dict[str, float], *, drop: bool = False) -> Any:
    """Wrap ``module.name`` to add its CPU time into ``spent[name]`` (``drop``: call
    nothing and return None instead); the original."""
    original = getattr(module, name)

    def timed(*args: Any, **kwargs: Any) -> Any:
        if drop:
            return None
        t0 = time.process_time()
        try:
            return original(*args, **kwargs)
        finally:
            spent[name] += time.process_time() - t0

    setattr(module, name, timed)
    return original


def _timed_chart_json(spent: dict[str, float]) -> Any:
    """Wrap ``geoauv.report.html.embed_json`` to add into ``spent["embed"]`` the CPU time
    of writing the charts' data into a page; the original."""
    from geoauv.report import html

    original = html.embed_json

    def timed(data: Any) -> str:
        t0 = time.process_time()
        try:
            return original(data)
        finally:
            if isinstance(data, dict) and "charts" in data:
                spent["embed"] += time.process_time() - t0

    html.embed_json = timed
    return original


def _demo(out: Path, missions: list[Path] | None, mode: str) -> None:
    from geoauv.report.demo import run_demo

    run_demo(out, missions=missions, figures="none" if mode == "bare" else mode)


def run(rounds: int = 2, quick: bool = False) -> dict[str, Any]:
    """Measure the figures' share of the warm demo.

    Parameters
    ----------
    rounds : interleaved rounds of the four modes.
    quick : two missions instead of all (a smoke test).

    Returns
    -------
    dict
        ``missions``, ``rounds``, per mode ``demo_cpu_s``, ``figures_cpu_s`` (beyond
        ``bare``, at least ``png_cpu_s + charts_cpu_s``), ``png_cpu_s``, ``charts_cpu_s``
        (the data and its JSON), ``share`` and ``ratio_to_bare``, and
        ``share_all_profiled`` (cProfile).
    """
    from geoauv.report import run as report_run
    from geoauv.report.demo import example_missions

    missions = example_missions()
    if quick:
        missions = [p for p in missions if p.stem in ("odin-pitch-heave",
                                                     "bluerov2-return-home")]
        rounds = 1
    from geoauv.report import html

    spent = {"_figures": 0.0, "_charts": 0.0, "embed": 0.0}
    originals = {name: getattr(report_run, name) for name in ("_figures", "_charts")}
    embed = _timed_chart_json(spent)
    demo_cpu: dict[str, list[float]] = {m: [] for m in MODES}
    part_cpu: dict[str, list[tuple[float, float]]] = {m: [] for m in MODES}
    try:
        with tempfile.TemporaryDirectory() as tmp:
            _demo(Path(tmp) / "warm", missions, "all")          # warm-up, not counted
            for k in range(rounds):
                for mode in MODES:
                    for name in originals:
                        setattr(report_run, name, originals[name])
                        _timed(report_run, name, spent, drop=mode == "bare"
                               and name == "_charts")
                    spent.update(dict.fromkeys(spent, 0.0))
                    t0 = time.process_time()
                    _demo(Path(tmp) / f"{mode}-{k}", missions, mode)
                    demo_cpu[mode].append(time.process_time() - t0)
                    part_cpu[mode].append((spent["_figures"],
                                           spent["_charts"] + spent["embed"]))
            for name, fn in originals.items():
                setattr(report_run, name, fn)
            prof = cProfile.Profile()
            prof.enable()
            _demo(Path(tmp) / "profiled", missions, "all")
            prof.disable()
    finally:
        for name, fn in originals.items():
            setattr(report_run, name, fn)
        html.embed_json = embed
    stats = pstats.Stats(prof)
    total = max(v[3] for v in stats.stats.values())               # cumulative of the top
    figs = sum(v[3] for key, v in stats.stats.items() if key[2] == "_figures")
    out: dict[str, Any] = {"missions": len(missions), "rounds": rounds}
    base = min(demo_cpu["bare"])
    for mode in MODES:
        best = min(range(rounds), key=lambda i: demo_cpu[mode][i])
        d = demo_cpu[mode][best]
        png, charts = part_cpu[mode][best]
        # what the figures cost: the demo beyond the baseline, or (when the machine's noise
        # makes that difference smaller) the CPU timed inside the figures' own code
        extra = max(d - base, png + charts)
        out[mode] = {"demo_cpu_s": d, "figures_cpu_s": extra, "png_cpu_s": png,
                     "charts_cpu_s": charts, "share": extra / d if d > 0 else None,
                     "ratio_to_bare": d / base if base > 0 else None}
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
        f"{result['rounds']} interleaved round(s) of `--figures none` (the default: the "
        "page draws its charts in the browser from the data it carries), `essential` and "
        "`all` (PNG files as well), and `bare` (the baseline: no PNG and no charts); CPU "
        "time of the process, best round. The figures' CPU is the demo's beyond the "
        "baseline, or the CPU timed inside the figures' own code when noise makes that "
        "difference smaller: the PNGs (`_figures`) and the charts' data (`_charts` and its "
        "JSON written into the page), timed in the same runs. The machine was shared with "
        "other jobs (2 cores, loaded), which inflates the times; the shares and ratios are "
        "what to compare.",
        "",
        "| mode | demo CPU s | figures CPU s | figures' share | PNG CPU s "
        "| charts' data CPU s | demo ÷ bare |",
        "|---|---|---|---|---|---|---|",
    ]
    for mode in MODES:
        r = result[mode]
        share = "–" if r["share"] is None else f"{100 * r['share']:.1f} %"
        lines.append(f"| {mode} | {r['demo_cpu_s']:.2f} | {r['figures_cpu_s']:.2f} | {share} "
                     f"| {r['png_cpu_s']:.2f} | {r['charts_cpu_s']:.3f} "
                     f"| {r['ratio_to_bare']:.2f} |")
    prof = result.get("share_all_profiled")
    if prof is not None:
        lines += ["", f"Under cProfile (one more `all` run, as issue 20 measured it: 44–46 % "
                      f"before) the PNG figures are {100 * prof:.1f} % of the demo."]
    return lines


if __name__ == "__main__":
    argv = sys.argv[1:]
    rounds = int(argv[argv.index("--rounds") + 1]) if "--rounds" in argv else 2
    res = run(rounds=rounds, quick="--quick" in argv)
    if "--json" in argv:
        print(json.dumps(res, indent=1))
    else:
        print("\n".join(markdown(res)))
