"""Benchmark: how fast a bad argument is answered (issue 21: under 0.3 CPU-s).

Ten invocations with a mistake in their arguments or file names, each a fresh process
(``python -m geoauv …``), measured in CPU time (user + system of the child: the machine is
shared).  Baselines in the same interleaved rounds: Python's own start-up (``python -c
pass``) and a process that imports the model (``import geoauv.mission``: what answering
after the heavy imports would cost).  Every invocation must exit 2 with one line on
stderr.  Run: python benchmarks/bench_bad_arguments.py [--rounds N] [--json]
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from _cpu import ChildCPU

ROOT = Path(__file__).resolve().parents[1]
MISSION = str(ROOT / "examples" / "missions" / "odin-heave.toml")

#: (label, arguments): each must exit 2
CASES = [
    ("simulate --duration -5", ["simulate", "odin", "--duration=-5"]),
    ("simulate --method rk99", ["simulate", "odin", "--method", "rk99"]),
    ("show odn (unknown preset)", ["show", "odn"]),
    ("analyze --axes 3,x", ["analyze", "odin", "--axes", "3,x"]),
    ("plan --goal nan,…", ["plan", "--vehicle", "odin", "--goal", "nan,0,0,0,0,0"]),
    ("run missing.toml", ["run", "missing.toml", "--out", "res"]),
    ("run --out .", ["run", MISSION, "--out", "."]),
    ("montecarlo --samples 0", ["montecarlo", MISSION, "--samples", "0"]),
    ("montecarlo --workers 1000000", ["montecarlo", MISSION, "--workers", "1000000"]),
    ("fly (unknown command)", ["fly", "odin"]),
]
BASELINES = [
    ("python -c pass (Python's start-up)", ["-c", "pass"]),
    ("import geoauv.mission (the model)", ["-c", "import geoauv.mission"]),
]


def _cpu(argv: list[str], cwd: str) -> tuple[float, int, str]:
    clock = ChildCPU()
    proc = subprocess.run([sys.executable, *argv], cwd=cwd, capture_output=True, text=True,
                          check=False)
    return clock.seconds(), proc.returncode, proc.stderr


def run(rounds: int = 5) -> dict:
    """CPU seconds per invocation (median over ``rounds`` interleaved rounds).

    Parameters
    ----------
    rounds : int
        Interleaved rounds of every case and baseline.

    Returns
    -------
    dict
        ``cases`` (label, median and max CPU s, exit code, stderr lines), ``baselines``,
        ``max_cpu_s`` (the slowest case's median), ``median_cpu_s``.
    """
    times: dict[str, list[float]] = {label: [] for label, _ in CASES + BASELINES}
    info: dict[str, tuple[int, int]] = {}
    with tempfile.TemporaryDirectory() as cwd:
        for _ in range(rounds):
            for label, args in CASES:
                cpu, code, err = _cpu(["-m", "geoauv", *args], cwd)
                times[label].append(cpu)
                info[label] = (code, len(err.splitlines()))
            for label, argv in BASELINES:
                times[label].append(_cpu(argv, cwd)[0])
    cases = [{"case": label, "median_cpu_s": statistics.median(times[label]),
              "max_cpu_s": max(times[label]), "exit_code": info[label][0],
              "stderr_lines": info[label][1]} for label, _ in CASES]
    baselines = [{"case": label, "median_cpu_s": statistics.median(times[label])}
                 for label, _ in BASELINES]
    bad = [c["case"] for c in cases if (c["exit_code"], c["stderr_lines"]) != (2, 1)]
    if bad:
        raise AssertionError(f"expected exit 2 with one line: {bad}")
    medians = [c["median_cpu_s"] for c in cases]
    return {"rounds": rounds, "cases": cases, "baselines": baselines,
            "max_cpu_s": max(medians), "median_cpu_s": statistics.median(medians)}


def markdown(res: dict) -> list[str]:
    """The section of docs/benchmarks.md.

    Parameters
    ----------
    res : dict
        What :func:`run` returned.

    Returns
    -------
    list of str
        Markdown lines.
    """
    start = res["baselines"][0]["median_cpu_s"]
    lines = ["## Issue 21: a bad argument answered before the heavy imports", "",
             "CPU seconds (user + system) of a fresh `python -m geoauv …` process, median of",
             f"{res['rounds']} interleaved rounds on the shared 2-core machine (loaded by other "
             "jobs:",
             "absolute times are inflated, the ratio to Python's own start-up is what to",
             "compare); every case exits 2 with one line on stderr, before numpy is imported",
             "(tests/test_hostile.py checks that).", "",
             "| invocation | CPU s (median) | CPU s (max) | × Python's start-up |",
             "|---|---|---|---|"]
    for c in res["cases"]:
        lines.append(f"| `{c['case']}` | {c['median_cpu_s']:.3f} | {c['max_cpu_s']:.3f} | "
                     f"{c['median_cpu_s'] / start:.1f} |")
    for b in res["baselines"]:
        lines.append(f"| baseline: {b['case']} | {b['median_cpu_s']:.3f} | | "
                     f"{b['median_cpu_s'] / start:.1f} |")
    return lines


if __name__ == "__main__":
    n = int(sys.argv[sys.argv.index("--rounds") + 1]) if "--rounds" in sys.argv else 5
    result = run(n)
    if "--json" in sys.argv:
        print(json.dumps(result, indent=1))
    else:
        print("\n".join(markdown(result)))
