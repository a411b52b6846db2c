"""Benchmark: the first run against a warm one (issue 20: "compile less, once").

``geoauv demo`` is run in fresh processes, in interleaved rounds of three kinds:

* **installed**: the first run after ``pip install .`` — an empty ``NUMBA_CACHE_DIR``, and
  the kernels the build compiled (:mod:`geoauv._prebuild`, compiled once at the start of
  this benchmark, its CPU time recorded as what the install adds) shipped with the
  package and copied into the cache on first use;
* **cold**: an empty ``NUMBA_CACHE_DIR`` and no shipped kernels (an editable install, a
  build with ``GEOAUV_PREBUILD=0``, or a wheel compiled for another CPU or Numba):
  every kernel compiled;
* **warm**: the cold run's folder again: every kernel loaded.

The figure is each run's CPU time (user + system of the process, its threads included)
and the ratios installed ÷ warm and cold ÷ warm of the medians.  The cold runs also
record every kernel compiled, with its CPU time (Numba's compile events), and the time
from the first mission's line to the "compiling … once" notice.

Run: python benchmarks/bench_startup.py [--json] [--rounds N] [--command demo|run]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from _cpu import ChildCPU

ROOT = Path(__file__).resolve().parents[1]

#: Runs the CLI in a child process, recording Numba's compile events (kernel, CPU s) and
#: the times of the stderr lines.
_CHILD = r"""
import json, sys, time
from numba.core import event
records, stack = [], []
class L(event.Listener):
    def on_start(self, ev):
        stack.append(time.process_time())
    def on_end(self, ev):
        t = time.process_time() - stack.pop()
        f = getattr((ev.data or {}).get("dispatcher"), "py_func", None)
        if not stack and f is not None and f.__module__.startswith("geoauv"):
            records.append([f"{f.__module__}.{f.__qualname__}", t])
event.register("numba:compile", L())
if sys.argv[2] != "-":                   # the kernels a build shipped (the package's own
    from pathlib import Path             # folder, as an installed package has it)
    from geoauv import _jit
    _jit.SHIPPED = Path(sys.argv[2])
from geoauv.cli import main
try:
    rc = main(sys.argv[3:])
finally:
    json.dump(records, open(sys.argv[1], "w"))
"""


def _prebuild(out: Path) -> float:
    """Compile the kernels as ``pip install .`` does; the CPU time of it."""
    clock = ChildCPU()
    subprocess.run([sys.executable, "-m", "geoauv._prebuild", str(out)], check=True,
                   stdout=subprocess.DEVNULL, env=dict(os.environ,
                                                       GEOAUV_SHIPPED_KERNELS="0"))
    return clock.seconds()


def _run(argv: list[str], cache: Path, out: Path, shipped: Path | None = None
         ) -> dict[str, Any]:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache),
               GEOAUV_SHIPPED_KERNELS="0" if shipped is None else "1")
    log = out.with_suffix(".compiles.json")
    clock = ChildCPU()
    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-c", _CHILD, str(log),
                             "-" if shipped is None else str(shipped), *argv], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    first = notice = None
    assert proc.stderr is not None
    for line in proc.stderr:
        now = time.perf_counter() - t0
        if first is None and line.startswith("geoauv: [1/"):
            first = now
        if notice is None and "compiling the simulation core once" in line:
            notice = now
    rc = proc.wait()
    wall = time.perf_counter() - t0
    cpu = clock.seconds()
    compiles = json.loads(log.read_text()) if log.exists() else []
    return {"rc": rc, "cpu_s": cpu, "wall_s": wall, "compiles": compiles,
            "compile_cpu_s": sum(t for _, t in compiles),
            "notice_after_first_mission_s": (None if notice is None or first is None
                                             else notice - first)}


def run(rounds: int = 2, command: str = "demo") -> dict[str, Any]:
    """Interleaved installed, cold and warm runs (module doc)."""
    cold: list[dict[str, Any]] = []
    warm: list[dict[str, Any]] = []
    installed: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(tmp)
        prebuild_cpu = _prebuild(base / "shipped")
        for r in range(rounds):
            cache = base / f"cache{r}"
            cache.mkdir()
            argv = ([command, "--out", str(base / f"out{r}")] if command == "demo" else
                    ["run", str(ROOT / "examples" / "missions" / "odin-pitch-heave.toml"),
                     "--out", str(base / f"out{r}")])
            fresh = base / f"installed-cache{r}"
            fresh.mkdir()
            installed.append(_run(argv, fresh, base / f"installed{r}", base / "shipped"))
            cold.append(_run(argv, cache, base / f"cold{r}"))
            warm.append(_run(argv, cache, base / f"warm{r}"))

    def median(runs: list[dict[str, Any]]) -> float:
        return float(sorted(x["cpu_s"] for x in runs)[len(runs) // 2])

    med, wmed, imed = median(cold), median(warm), median(installed)
    kernels: dict[str, float] = {}
    for name, t in cold[-1]["compiles"]:
        kernels[name] = kernels.get(name, 0.0) + t
    return {"command": command, "rounds": rounds,
            "cold_cpu_s": [x["cpu_s"] for x in cold], "warm_cpu_s": [x["cpu_s"] for x in warm],
            "cold_wall_s": [x["wall_s"] for x in cold], "warm_wall_s": [x["wall_s"] for x in warm],
            "installed_cpu_s": [x["cpu_s"] for x in installed],
            "installed_wall_s": [x["wall_s"] for x in installed],
            "cold_over_warm": med / wmed, "installed_over_warm": imed / wmed,
            "prebuild_cpu_s": prebuild_cpu, "compile_cpu_s": cold[-1]["compile_cpu_s"],
            "warm_compiles": [len(x["compiles"]) for x in warm],
            "installed_compiles": [len(x["compiles"]) for x in installed],
            "notice_after_first_mission_s": [x["notice_after_first_mission_s"] for x in cold],
            "kernels_cpu_s": dict(sorted(kernels.items(), key=lambda kv: -kv[1])),
            "exit_codes": [x["rc"] for x in cold + warm + installed]}


def markdown(res: dict[str, Any]) -> list[str]:
    """The docs/benchmarks.md section."""
    notice = [x for x in res["notice_after_first_mission_s"] if x is not None]
    lines = [f"## startup: the first `geoauv {res['command']}` against a warm one (issue 20)", "",
             "Fresh processes in interleaved rounds: *installed*, the first run after "
             "`pip install .` (an empty `NUMBA_CACHE_DIR`; the build compiled the kernels "
             "and the package ships them); *cold*, an empty `NUMBA_CACHE_DIR` and no "
             "shipped kernels (an editable install, `GEOAUV_PREBUILD=0`, a wheel of another "
             "CPU or Numba); *warm*, the cold run's folder again. "
             f"{res['rounds']} round(s), CPU time of each process (every thread), on the "
             "shared 2-core machine (benchmarks/bench_startup.py).", "",
             "| run | CPU s | wall s |", "|---|---|---|"]
    for i, (c, w) in enumerate(zip(res["installed_cpu_s"], res["installed_wall_s"],
                                   strict=True)):
        lines.append(f"| installed {i + 1} | {c:.1f} | {w:.0f} |")
    for i, (c, w) in enumerate(zip(res["cold_cpu_s"], res["cold_wall_s"], strict=True)):
        lines.append(f"| cold {i + 1} | {c:.1f} | {w:.0f} |")
    for i, (c, w) in enumerate(zip(res["warm_cpu_s"], res["warm_wall_s"], strict=True)):
        lines.append(f"| warm {i + 1} | {c:.1f} | {w:.0f} |")
    lines += ["", f"Installed ÷ warm (medians, CPU): {res['installed_over_warm']:.2f}; the "
              f"installed runs compiled {res['installed_compiles']} kernels. What the "
              f"install adds: compiling the kernels at build, {res['prebuild_cpu_s']:.0f} "
              "CPU s (`python -m geoauv._prebuild`, which `pip install .` runs).", "",
              f"Cold ÷ warm (medians, CPU): {res['cold_over_warm']:.2f}. Compiling: "
              f"{res['compile_cpu_s']:.1f} CPU s in the last cold run; warm runs compiled "
              f"{res['warm_compiles']} kernels. The notice came "
              + (", ".join(f"{x:.2f} s" for x in notice) if notice else "never")
              + " after the first mission's line. Compile CPU time per kernel (with what "
              "it compiles inside it), the last cold run:", "",
              "| kernel | CPU s |", "|---|---|"]
    lines += [f"| `{k}` | {t:.1f} |" for k, t in res["kernels_cpu_s"].items() if t >= 0.5]
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--command", choices=("demo", "run"), default="demo")
    args = ap.parse_args(argv)
    doc = run(args.rounds, args.command)
    if args.json:
        print(json.dumps(doc, indent=2))
        return 0
    print(f"{args.command}: installed {doc['installed_cpu_s']} CPU-s (the build's compile "
          f"{doc['prebuild_cpu_s']:.0f} CPU-s), cold {doc['cold_cpu_s']} CPU-s, warm "
          f"{doc['warm_cpu_s']} CPU-s, installed ÷ warm {doc['installed_over_warm']:.2f}, "
          f"cold ÷ warm {doc['cold_over_warm']:.2f}; compiling {doc['compile_cpu_s']:.1f} "
          f"CPU-s; notice {doc['notice_after_first_mission_s']} s after the first mission")
    for k, t in doc["kernels_cpu_s"].items():
        print(f"  {t:7.2f}  {k}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
