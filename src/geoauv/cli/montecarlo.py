"""``geoauv montecarlo``: robustness of a mission's exported schedule under perturbations.

Exit codes: 0 when the 95th percentile of the final position error is within
``--tolerance`` (default 0.1 m; with ``--feedback`` the closed-loop one) and no sample
diverged, 1 otherwise, 2 bad input.  Progress goes to stderr only, so ``--json`` output
on stdout stays parseable.
"""

from __future__ import annotations

import argparse
import sys
from contextlib import nullcontext
from pathlib import Path
from typing import Any

from .._files import check_mission_argument
from .._validate import MIN_STEP, check_scheduler, check_workers, size_text
from ..errors import InputError
from ..io import OUT_RULE
from ..report.contents import STUDY_FILES, study_bytes
from ..report.montecarlo import REPORT_FILE, STATS_FILE, TABLE_FILE, write_study
from .common import (
    EXAMPLES,
    EXIT_NOT_OK,
    EXIT_OK,
    add_output_dir_flags,
    integer,
    note,
    number,
    output_dir,
    print_json,
    wrap,
)

__all__ = ["DEFAULT_TOLERANCE", "MAX_SAMPLES", "add_parser", "command", "judge_study"]

#: m: the p95 final position error allowed by default
DEFAULT_TOLERANCE = 0.1
#: Largest study the CLI starts (the perturbations of all samples are drawn up front).
MAX_SAMPLES = 10_000_000
#: Rough memory per sample: drawn perturbations, final states and the table row.
_BYTES_PER_SAMPLE = 8 * 96

_DESCRIPTION = (
    "Run a mission's exported thruster schedule (the one `geoauv run` writes) on N "
    "perturbed vehicles with the vectorised simulator and report the final position and "
    "attitude errors (mean, p50, p90, p95, p99, max), the probability that a thruster "
    "saturates, and which parameter drives the error (Spearman rank correlation). "
    "Perturbations come from the mission's [montecarlo.perturb] table and from "
    "--perturb NAME=DIST (docs/montecarlo.md). Parameters: added_mass, drag, "
    "thruster_gain (relative); buoyancy (N), cb_z (m), thruster_deadband (N), current "
    "(m/s), initial_position (m), initial_attitude (deg). Distributions: normal(mean,std), "
    "uniform(low,high), constant(value).\n\n"
    "Chunks of samples run in this process, or as Dask tasks with --scheduler ADDRESS or "
    "--workers K; the results are identical for the same seed.\n\n"
    "With --out DIR the samples, statistics and a report go to DIR, built aside and "
    "swapped in at the end. " + OUT_RULE + "\n\n"
    "Exit codes: 0 the 95th percentile of the final position error is within "
    "--tolerance (with --feedback: the closed-loop one) and no sample diverged; 1 "
    "otherwise; 2 bad input.")

_EPILOG = (
    "Examples:\n"
    "  geoauv montecarlo examples/missions/odin-heave.toml --samples 1000 \\\n"
    "      --perturb 'added_mass=normal(0,0.1)' --perturb 'current=normal(0,0.05)'\n"
    "  geoauv montecarlo examples/missions/odin-pitch-heave.toml --samples 10000 \\\n"
    "      --perturb 'thruster_gain=normal(0,0.05)' --workers 4 --out mc --json\n"
    "  geoauv montecarlo mission.toml --samples 500 --feedback --perturb "
    "'current=normal(0,0.05)'\n"
    "  geoauv montecarlo mission.toml --scheduler tcp://10.0.0.5:8786 --samples 100000")


def _positive_int(text: str) -> int:
    return integer(text, 1)


def _seed(text: str) -> int:
    v = integer(text, 0)
    if v >= 2 ** 128:
        raise argparse.ArgumentTypeError(f"expected an integer below 2**128, found {text!r}")
    return v


def add_parser(sub: Any) -> None:
    """Add ``montecarlo`` to the CLI's subparsers.

    Parameters
    ----------
    sub : the action returned by ``add_subparsers`` of the CLI's parser.
    """
    p = sub.add_parser("montecarlo", help="robustness of a mission under perturbations",
                       description=wrap(_DESCRIPTION), epilog=_EPILOG,
                       formatter_class=EXAMPLES)
    p.add_argument("mission", metavar="MISSION", help="mission TOML file")
    p.add_argument("--samples", metavar="N", type=_positive_int, default=None,
                   help=f"number of samples, at most {MAX_SAMPLES:,} (default montecarlo.samples, "
                        "else 1000)")
    p.add_argument("--seed", metavar="S", type=_seed, default=None,
                   help="random seed >= 0 (default montecarlo.seed, else 0)")
    p.add_argument("--perturb", metavar="NAME=DIST", action="append", default=[],
                   help="a perturbation, e.g. 'added_mass=normal(0,0.1)' (quoted: the "
                        "shell reads parentheses); repeatable; "
                        "overrides the mission's entry of the same name")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="run the chunks on this dask.distributed scheduler")
    where.add_argument("--workers", metavar="K", type=_positive_int,
                       help="start a local Dask cluster of K worker processes (at most 64 "
                            "per core; more than the samples are cut to their number)")
    p.add_argument("--chunk-size", metavar="M", type=_positive_int, default=None,
                   help="samples per vectorised batch / task (default 2000)")
    p.add_argument("--dt", metavar="SECONDS", type=float, default=None,
                   help="integration step (default montecarlo.dt, else simulation.dt)")
    p.add_argument("--feedback", action="store_true", default=None,
                   help="also run feed-forward + feedback (finite-horizon LQR along the "
                        "plan; [montecarlo] feedback_law = \"pd\" for constant PD gains) "
                        "on every sample")
    p.add_argument("--tolerance", metavar="METRES", type=float, default=None,
                   help="p95 final position error allowed for exit code 0 "
                        "(default montecarlo.tolerance, else 0.1)")
    add_output_dir_flags(p, f"write {TABLE_FILE} (one row per sample), {STATS_FILE} and "
                            f"{REPORT_FILE} into DIR: new, or one geoauv wrote")
    p.add_argument("--json", action="store_true", help="print the statistics as JSON")
    p.set_defaults(func=command)


def _text(doc: dict[str, Any]) -> list[str]:
    def block(name: str, st: dict[str, Any]) -> list[str]:
        pe, ae = st["position_error"], st["attitude_error"]

        def fmt(d: dict[str, Any], unit: str) -> str:
            return ", ".join(f"{k} {number(d[k], unit, 3)}"
                             for k in ("mean", "p50", "p95", "p99", "max") if d[k] is not None)

        sens = st["sensitivity"]
        top = sens["most_influential"]
        rho = sens["rho"].get(top) if top else None
        return [f"  {name}: position error {fmt(pe, 'm')}",
                f"  {'':{len(name)}}  attitude error {fmt(ae, '°')}",
                f"  {'':{len(name)}}  P(saturation) "
                f"{number(st['probability_of_saturation'], '', 3)}; "
                f"diverged {st['diverged']}; most influential: "
                + (f"{top} (rho {rho:+.2f})" if top else "none")]

    lines = [f"{doc['mission']}: {doc['samples']} samples, seed {doc['seed']}, "
             f"dt {number(doc['dt'], 's')}, {doc['executed']}, "
             f"{number(doc['wall_time'], 's', 3)}"]
    lines += block("open loop", doc)
    if doc.get("feedback") and isinstance(doc.get("closed_loop"), dict):
        lines += block("feedback", doc["closed_loop"])
    lines.append("  " + ("ok" if doc["ok"] else "NOT OK: " + "; ".join(doc["problems"])))
    return lines


def judge_study(doc: dict[str, Any], tolerance: float) -> dict[str, Any]:
    """The study's verdict: ok when the p95 final position error (closed loop with
    feedback) is within ``tolerance`` and no sample diverged.

    Parameters
    ----------
    doc : the statistics document (``MonteCarloResult.to_json()``).
    tolerance : m, the p95 final position error allowed.

    Returns
    -------
    dict
        ``tolerance``, ``judged`` ("feedback" or "open loop"), ``ok`` and ``problems``
        (texts), to add to ``doc``.
    """
    judged = doc["closed_loop"] if doc["feedback"] else doc
    p95 = judged["position_error"]["p95"]
    problems: list[str] = []
    if p95 is None or not p95 <= tolerance:
        problems.append(f"p95 final position error {number(p95, 'm', 3)} exceeds the "
                        f"tolerance {number(tolerance, 'm')}" if p95 is not None
                        else "no finite position error")
    if judged["diverged"]:
        problems.append(f"{judged['diverged']} sample(s) diverged")
    return {"tolerance": tolerance, "judged": "feedback" if doc["feedback"] else "open loop",
            "ok": not problems, "problems": problems}


def _study(args: argparse.Namespace, quiet: bool, out: str | None) -> dict[str, Any]:
    """Run, judge and (with ``--out``) write the study; returns its document."""
    from ..mission import load_mission
    from ..study.montecarlo import montecarlo_options, run_montecarlo

    mission = load_mission(Path(args.mission))
    opts = montecarlo_options(mission)
    tol = getattr(args, "tolerance", None)
    tol = float(opts.get("tolerance", DEFAULT_TOLERANCE) if tol is None else tol)
    if not (tol > 0 and tol < float("inf")):
        raise InputError(f"--tolerance: expected a positive finite number (m), found {tol}")
    dt = getattr(args, "dt", None)
    step = opts.get("dt") if dt is None else dt
    if step is not None and not (MIN_STEP <= step < float("inf")):
        raise InputError(f"{'--dt' if dt is not None else 'montecarlo.dt'}: expected a finite "
                         f"step of at least {MIN_STEP:g} s, found {step}")
    samples = getattr(args, "samples", None)
    n = int(opts.get("samples", 1000) if samples is None else samples)
    if n > MAX_SAMPLES:
        field = "--samples" if samples is not None else "montecarlo.samples"
        raise InputError(f"{field}: expected at most {MAX_SAMPLES:,} samples, found {n:,} "
                         f"(about {size_text(n * _BYTES_PER_SAMPLE)} of memory); run "
                         "several smaller studies with different seeds")
    workers = getattr(args, "workers", None)
    if workers is not None and workers > n:
        note(f"--workers {workers:,} is more than the {n:,} samples; starting {n:,} "
             "worker(s)")
        workers = n
    from .._jit import announce_compiling
    from ..mission.pipeline import kernel_groups
    from .common import progress_printer

    announce_compiling(kernel_groups(feedback=bool(getattr(args, "feedback", None))),
                       None if quiet else progress_printer(args))
    result = run_montecarlo(
        mission, getattr(args, "samples", None), seed=getattr(args, "seed", None),
        perturbations=list(getattr(args, "perturb", None) or []),
        chunk_size=getattr(args, "chunk_size", None),
        scheduler=getattr(args, "scheduler", None), workers=workers,
        feedback=getattr(args, "feedback", None), dt=getattr(args, "dt", None),
        progress=None if quiet else True)
    doc = result.to_json()
    doc.update(judge_study(doc, tol))
    if out is not None:
        files = write_study(out, result, doc)
        doc["out_dir"] = str(out)
        doc["files"] = files
        if not quiet:
            sys.stderr.write(f"geoauv: wrote {Path(out) / TABLE_FILE} and "
                             f"{Path(out) / STATS_FILE}\n")
    return doc


def command(args: argparse.Namespace) -> int:
    """Run the study, judge it, optionally write ``--out``, print the statistics.

    Parameters
    ----------
    args : the parsed arguments.

    Returns
    -------
    int
        The exit code: 0 ok, 1 not ok.
    """
    quiet = bool(getattr(args, "quiet", False))
    out = getattr(args, "out", None)
    check_mission_argument(args.mission)            # before the heavy imports
    tol = getattr(args, "tolerance", None)
    if tol is not None and not (tol > 0 and tol < float("inf")):
        raise InputError(f"--tolerance: expected a positive finite number (m), found {tol}")
    if args.dt is not None and not (MIN_STEP <= args.dt < float("inf")):
        raise InputError(f"--dt: expected a finite step of at least {MIN_STEP:g} s, found "
                         f"{args.dt}")
    if args.workers is not None:
        check_workers(args.workers, "--workers")
    if args.scheduler is not None:
        check_scheduler(args.scheduler, "--scheduler")
    if args.scheduler is not None or args.workers is not None:
        from .._optional import require

        # before any work: a missing extra is said at once, not after the planning
        require("distributed", "--workers / --scheduler (Monte-Carlo on Dask)", "dask")
    samples = getattr(args, "samples", None)
    size = study_bytes(samples if samples is not None else 1000)
    with (output_dir(out, args, expected=STUDY_FILES, size=size) if out is not None
          else nullcontext()):
        doc = _study(args, quiet, out)               # the folder checked before any work
    if getattr(args, "json", False):
        print_json(doc)
    else:
        print("\n".join(_text(doc)))
    return EXIT_OK if doc["ok"] else EXIT_NOT_OK
