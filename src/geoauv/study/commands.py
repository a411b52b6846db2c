"""The ``montecarlo`` subcommand of the CLI.

:func:`add_montecarlo_parser` adds it to the CLI's subparsers; its ``func`` default is
:func:`cmd_montecarlo`, which returns the exit code: 0 when the 95th percentile of the
final position error is within ``--tolerance`` (default 0.1 m; with ``--feedback`` the
closed-loop one), 1 otherwise (or when some sample diverged).  Bad input raises
:class:`~geoauv.errors.InputError` (exit code 2 in the CLI).  Progress goes to stderr
only, so ``--json`` output on stdout stays parseable.
"""

from __future__ import annotations

import argparse
import json
import sys
import textwrap
from pathlib import Path
from typing import Any

from .._validate import MIN_STEP, size_text
from ..io import OUT_RULE, allow_replacing, build_then_replace, check_output_dir, finite_json

__all__ = ["add_montecarlo_parser", "cmd_montecarlo", "TABLE_FILE", "STATS_FILE"]

EXIT_OK = 0
EXIT_NOT_OK = 1

#: Files written into ``--out DIR``.
TABLE_FILE = "samples.csv"
STATS_FILE = "montecarlo.json"
REPORT_FILE = "report.html"
DEFAULT_TOLERANCE = 0.1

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
    "      --perturb added_mass=normal(0,0.1) --perturb current=normal(0,0.05)\n"
    "  geoauv montecarlo examples/missions/odin-pitch-heave.toml --samples 10000 \\\n"
    "      --perturb thruster_gain=normal(0,0.05) --workers 4 --out mc --json\n"
    "  geoauv montecarlo mission.toml --samples 500 --feedback --perturb "
    "current=normal(0,0.05)\n"
    "  geoauv montecarlo mission.toml --scheduler tcp://10.0.0.5:8786 --samples 100000")


def _wrap(text: str) -> str:
    return "\n\n".join(textwrap.fill(par, 78) for par in text.split("\n\n"))


#: Largest study the CLI starts (the perturbations of all samples are drawn up front).
MAX_SAMPLES = 10_000_000
#: Rough memory per sample: drawn perturbations, final states and the table row.
_BYTES_PER_SAMPLE = 8 * 96


def _integer(text: str, minimum: int) -> int:
    try:
        v = int(text)
    except ValueError:
        try:
            x = float(text)
        except ValueError:
            x = float("nan")
        if not (x == x and abs(x) < 1e300 and x.is_integer()):
            raise argparse.ArgumentTypeError(f"expected an integer, found {text!r}") from None
        v = int(x)
    if v < minimum:
        what = "a positive integer" if minimum == 1 else f"an integer >= {minimum}"
        raise argparse.ArgumentTypeError(f"expected {what}, found {text!r}")
    return v


def _positive_int(text: str) -> int:
    return _integer(text, 1)


def _seed(text: str) -> int:
    v = _integer(text, 0)
    if v >= 2 ** 128:
        raise argparse.ArgumentTypeError(f"expected an integer below 2**128, found {text!r}")
    return v


def add_montecarlo_parser(sub: Any, parser_class: Any = None) -> None:
    """Add ``montecarlo`` to ``sub`` (from ``parser.add_subparsers``).

    parser_class : the parser class for the new subparser (the CLI's own); default
        whatever ``sub`` uses.
    """
    previous = getattr(sub, "_parser_class", None)
    if parser_class is not None and previous is not None:
        sub._parser_class = parser_class
    try:
        p = sub.add_parser("montecarlo", help="robustness of a mission under perturbations",
                           description=_wrap(_DESCRIPTION), epilog=_EPILOG,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
    finally:
        if previous is not None:
            sub._parser_class = previous
    p.add_argument("mission", metavar="MISSION", help="mission TOML file")
    p.add_argument("--samples", metavar="N", type=_positive_int, default=None,
                   help=f"number of samples, at most {MAX_SAMPLES:,} (default montecarlo.samples, "
                        "else 1000)")
    p.add_argument("--seed", metavar="S", type=_seed, default=None,
                   help="random seed >= 0 (default montecarlo.seed, else 0)")
    p.add_argument("--perturb", metavar="NAME=DIST", action="append", default=[],
                   help="a perturbation, e.g. added_mass=normal(0,0.1); repeatable; "
                        "overrides the mission's entry of the same name")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="run the chunks on this dask.distributed scheduler")
    where.add_argument("--workers", metavar="K", type=_positive_int,
                       help="start a local Dask cluster of K worker processes")
    p.add_argument("--chunk-size", metavar="M", type=_positive_int, default=None,
                   help="samples per vectorised batch / task (default 2000)")
    p.add_argument("--dt", metavar="SECONDS", type=float, default=None,
                   help="integration step (default montecarlo.dt, else simulation.dt)")
    p.add_argument("--feedback", action="store_true", default=None,
                   help="also run feed-forward + SE(3) PD feedback on every sample")
    p.add_argument("--tolerance", metavar="METRES", type=float, default=None,
                   help="p95 final position error allowed for exit code 0 "
                        "(default montecarlo.tolerance, else 0.1)")
    p.add_argument("--out", metavar="DIR",
                   help=f"write {TABLE_FILE} (one row per sample), {STATS_FILE} and "
                        f"{REPORT_FILE} into DIR: new, or one geoauv wrote")
    p.add_argument("--force", action="store_true",
                   help="replace an existing DIR even if geoauv did not write it")
    p.add_argument("--json", action="store_true", help="print the statistics as JSON")
    p.set_defaults(func=cmd_montecarlo)


def _text(doc: dict[str, Any]) -> list[str]:
    def block(name: str, st: dict[str, Any]) -> list[str]:
        pe, ae = st["position_error"], st["attitude_error"]

        def fmt(d: dict[str, Any], unit: str) -> str:
            return ", ".join(f"{k} {d[k]:.3g}" for k in ("mean", "p50", "p95", "p99", "max")
                             if d[k] is not None) + f" {unit}"

        sens = st["sensitivity"]
        top = sens["most_influential"]
        rho = sens["rho"].get(top) if top else None
        return [f"  {name}: position error {fmt(pe, 'm')}",
                f"  {'':{len(name)}}  attitude error {fmt(ae, 'deg')}",
                f"  {'':{len(name)}}  P(saturation) {st['probability_of_saturation']:.3g}; "
                f"diverged {st['diverged']}; most influential: "
                + (f"{top} (rho {rho:+.2f})" if top else "none")]

    lines = [f"{doc['mission']}: {doc['samples']} samples, seed {doc['seed']}, "
             f"dt {doc['dt']:g} s, {doc['executed']}, {doc['wall_time']:.3g} s"]
    lines += block("open loop", doc)
    if doc.get("feedback") and isinstance(doc.get("closed_loop"), dict):
        lines += block("feedback", doc["closed_loop"])
    lines.append("  " + ("ok" if doc["ok"] else "NOT OK: " + "; ".join(doc["problems"])))
    return lines


def _write_report(path: Path, result: Any, doc: dict[str, Any]) -> None:
    """A self-contained page: the statistics, the histograms and the sensitivity scatter."""
    from ..report.figures import montecarlo_figure
    from ..report.html import Image, KeyValue, Section, Table, render_report, write_html

    def row(label: str, stats: dict[str, Any], key: str, unit: str) -> list[str]:
        s = stats[key]
        return [label, key.replace("_", " ")] + [
            "—" if s.get(q) is None else f"{s[q]:.4g} {unit}"
            for q in ("mean", "p50", "p95", "p99", "max")]

    rows = [row("open loop", doc, "position_error", "m"),
            row("open loop", doc, "attitude_error", "deg")]
    if doc.get("feedback") and doc.get("closed_loop"):
        rows += [row("feedback", doc["closed_loop"], "position_error", "m"),
                 row("feedback", doc["closed_loop"], "attitude_error", "deg")]
    sens = doc.get("sensitivity", {})
    png = montecarlo_figure(result.table, doc, feedback=bool(doc.get("feedback")))
    sections = [
        Section("Study", [KeyValue([
            ("mission", doc["mission"]), ("vehicle", doc["vehicle"]),
            ("samples", str(doc["samples"])), ("seed", str(doc["seed"])),
            ("integrator", f"{doc['integrator']}, dt {doc['dt']} s"),
            ("executed", str(doc["executed"])),
            ("verdict", "ok" if doc.get("ok") else "; ".join(doc.get("problems", []))),
            ("probability of saturation", f"{doc['probability_of_saturation']:.3g}"),
        ]), KeyValue([(k, str(v)) for k, v in doc.get("perturbations", {}).items()],
                     caption="perturbations")]),
        Section("Final errors", [Table(["run", "error", "mean", "p50", "p95", "p99", "max"],
                                       rows),
                                 Image(png, "histograms and sensitivity scatter",
                                       caption="final errors over the samples; scatter "
                                               "against the most influential parameter")]),
        Section("Sensitivity", [Table(["parameter", "Spearman ρ with the position error"],
                                      [[k, "—" if v is None else f"{v:+.3f}"]
                                       for k, v in sens.get("rho", {}).items()])]),
    ]
    write_html(path, render_report(sections, None,
                                   title=f"Monte-Carlo study: {doc['mission']}"))


def cmd_montecarlo(args: argparse.Namespace) -> int:
    """``geoauv montecarlo MISSION …``; returns the exit code (0 or 1)."""
    from ..errors import InputError
    from ..mission import load_mission
    from .montecarlo import montecarlo_options, run_montecarlo

    quiet = bool(getattr(args, "quiet", False))
    out = getattr(args, "out", None)
    force = bool(getattr(args, "force", False))
    if out is not None:
        out_dir = check_output_dir(out, force=force)       # before any work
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
    result = run_montecarlo(
        mission, getattr(args, "samples", None), seed=getattr(args, "seed", None),
        perturbations=list(getattr(args, "perturb", None) or []),
        chunk_size=getattr(args, "chunk_size", None),
        scheduler=getattr(args, "scheduler", None), workers=getattr(args, "workers", None),
        feedback=getattr(args, "feedback", None), dt=getattr(args, "dt", None),
        progress=None if quiet else True)
    doc = result.to_json()
    judged = doc["closed_loop"] if doc["feedback"] else doc
    p95 = judged["position_error"]["p95"]
    problems: list[str] = []
    if p95 is None or not p95 <= tol:
        problems.append(f"p95 final position error {p95:.3g} m exceeds the tolerance "
                        f"{tol:g} m" if p95 is not None else "no finite position error")
    if judged["diverged"]:
        problems.append(f"{judged['diverged']} sample(s) diverged")
    doc.update({"tolerance": tol, "judged": "feedback" if doc["feedback"] else "open loop",
                "ok": not problems, "problems": problems})
    if out is not None:
        def build(tmp: Path) -> None:
            result.to_csv(tmp / TABLE_FILE)
            with open(tmp / STATS_FILE, "w", encoding="utf-8") as fh:
                json.dump(finite_json(doc), fh, indent=1, allow_nan=False)
                fh.write("\n")
            _write_report(tmp / REPORT_FILE, result, doc)

        with allow_replacing(*([out_dir] if force else [])):
            build_then_replace(out, build, command="montecarlo")
        doc["out_dir"] = str(out)
        doc["files"] = [TABLE_FILE, STATS_FILE, REPORT_FILE]
        if not quiet:
            sys.stderr.write(f"geoauv: wrote {Path(out) / TABLE_FILE} and "
                             f"{Path(out) / STATS_FILE}\n")
    if getattr(args, "json", False):
        sys.stdout.write(json.dumps(finite_json(doc), indent=2, allow_nan=False) + "\n")
    else:
        print("\n".join(_text(doc)))
    return EXIT_OK if doc["ok"] else EXIT_NOT_OK
