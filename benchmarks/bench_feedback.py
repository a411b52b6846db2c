"""Benchmark: a Monte-Carlo study with feedback against the same study open loop (issue 20,
"LQR in one batch, feedback compiled end to end"; aim: ``montecarlo --feedback`` within 2×
the open-loop study at 10⁴ samples).

Mission: the seed's pitch–heave robustness example
(examples/missions/odin-pitch-heave-robustness.toml, 18 s, its own ``[montecarlo.perturb]``
table), fixed-step RKMK4, dt = 0.05 s, seed 0.  For each sample count, in interleaved
rounds in one process, the CPU time (``time.process_time``: every thread of the process)
of

* ``run_montecarlo(feedback=False)`` — the open-loop study (the baseline), and
* ``run_montecarlo(feedback=True)`` — what ``geoauv montecarlo --feedback`` computes: the
  same open-loop flights plus every sample flown again with feed-forward + the
  finite-horizon LQR tracking law (its gains linearised along the reference first),

and the ratio of their medians.  A study with feedback flies each sample twice, so a
ratio near 2 is what a feedback flight as cheap as an open-loop one gives.  The LQR gains
of the mission are timed on their own as well (``lqr_s``, median CPU s).

Run: python benchmarks/bench_feedback.py [--samples N ...] [--rounds R]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

MISSION = (Path(__file__).resolve().parents[1] / "examples" / "missions"
           / "odin-pitch-heave-robustness.toml")
DT = 0.05


def _cpu(fn) -> float:
    t0 = time.process_time()
    fn()
    return time.process_time() - t0


def _lqr_seconds(mission, rounds: int) -> float:
    """Median CPU s of the mission's LQR gains (the tracking controller's set-up)."""
    from geoauv.mission import mission_schedule, plan_mission
    from geoauv.mission.tracking import (
        TrackingController,
        integrator_times,
        tabulated_reference,
    )

    plan = plan_mission(mission)
    s = mission_schedule(mission, plan)
    _, stages = integrator_times(s.duration, DT, s.t[1:])
    ref = tabulated_reference(plan, stages)
    times = []
    for _ in range(rounds):
        times.append(_cpu(lambda: TrackingController.for_mission(mission, s, ref, 0.5,
                                                                 law="lqr", dt=DT)))
    return statistics.median(times)


def run(samples: tuple[int, ...] = (1_000, 10_000), rounds: int = 3) -> dict:
    """CPU seconds and ratios (see the module doc)."""
    from geoauv.mission import load_mission
    from geoauv.study.montecarlo import run_montecarlo

    mission = load_mission(MISSION)
    # warm-up: every kernel loaded or compiled before anything is timed
    run_montecarlo(mission, 16, seed=0, dt=DT, feedback=True)
    rows = []
    for n in samples:
        open_s: list[float] = []
        fb_s: list[float] = []
        for r in range(rounds):
            # interleaved, the order alternating from round to round
            order = (False, True) if r % 2 == 0 else (True, False)
            for fb in order:
                t = _cpu(lambda fb=fb, n=n: run_montecarlo(mission, n, seed=0, dt=DT,
                                                           feedback=fb))
                (fb_s if fb else open_s).append(t)
        o, f = statistics.median(open_s), statistics.median(fb_s)
        rows.append({"name": f"N = {n}", "samples": n, "rounds": rounds,
                     "open_loop_cpu_s": o, "feedback_cpu_s": f, "ratio": f / o,
                     "open_loop_cpu_s_all": open_s, "feedback_cpu_s_all": fb_s})
    return {"mission": "odin-pitch-heave-robustness", "dt": DT, "law": "lqr",
            "lqr_s": _lqr_seconds(mission, rounds), "rows": rows}


def markdown(res: dict) -> list[str]:
    """The docs/benchmarks.md section."""
    lines = ["## feedback: `montecarlo --feedback` against the open-loop study (issue 20)", "",
             f"{res['mission']}, dt = {res['dt']} s, the finite-horizon LQR law; CPU time of "
             "the whole process (every thread), medians of interleaved rounds in one run on "
             "the shared 2-core machine (benchmarks/bench_feedback.py). A study with "
             "feedback flies every sample twice (open loop and closed loop), so 2 is the "
             "floor of the ratio.", "",
             "| samples | open loop (CPU s) | with feedback (CPU s) | ratio | rounds |",
             "|---|---|---|---|---|"]
    for r in res["rows"]:
        lines.append(f"| {r['samples']} | {r['open_loop_cpu_s']:.3g} | "
                     f"{r['feedback_cpu_s']:.3g} | {r['ratio']:.2f} | {r['rounds']} |")
    last = res["rows"][-1]
    lines += ["", f"The mission's LQR gains (linearised along the reference in one call of "
              f"the compiled loop): {res['lqr_s']:.3g} CPU s (median). The closed-loop "
              f"flights alone (the study with feedback less the open-loop study) cost "
              f"{last['ratio'] - 1:.2f}× the open-loop flights at N = {last['samples']}: "
              "the tracking law (an SE(3) log and two 6 × 6 gains per stage) is the rest. "
              "Before the law ran inside the compiled loop and the LQR was linearised in one "
              "call, issue 20 measured 428 s for 10⁴ samples, 16.6× the open-loop "
              "study (another run, not this one)."]
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--samples", type=int, nargs="+", default=[1_000, 10_000])
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args(argv)
    res = run(tuple(args.samples), args.rounds)
    sys.stdout.write("\n".join(markdown(res)) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
