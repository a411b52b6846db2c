"""``geoauv atlas``: every thruster failure of a vehicle, analysed, planned and flown.

Exit codes: 0 the atlas is written and every case was analysed and every run ran (goals
not reached are results, not errors); 1 the atlas is written but some case's analysis or
some run raised (the atlas names them); 2 bad input.  Progress goes to stderr only, so
``--json`` output on stdout stays parseable.
"""

from __future__ import annotations

import argparse
import functools
from typing import Any

from ..io import OUT_RULE
from .common import (
    EXAMPLES,
    EXIT_NOT_OK,
    EXIT_OK,
    add_output_dir_flags,
    integer,
    output_dir,
    print_json,
    wrap,
)

__all__ = ["REPORTS", "add_parser", "command", "text_table"]

#: the choices of --reports (:data:`geoauv.report.atlas.REPORT_CHOICES`, written here so
#: that building the parser imports nothing heavy)
REPORTS = ("none", "failed", "all")

_DESCRIPTION = (
    "The failure atlas of a vehicle: for the intact vehicle and every failure of up to "
    "--max-failed thrusters (default 2: 37 cases for 8 thrusters), the analysis of the "
    "working thrusters (kinematic controllability, the decoupling families as `geoauv "
    "analyze` names them) and, for every goal of a goal set, the whole `geoauv run` "
    "pipeline — plan, refine, allocate, fly open loop on the full model — and its "
    "verdict: reached or not, the final errors, and the cause when not.\n\n"
    "The standard goal set (docs/atlas.md): from rest 2 m deep, 1 m along each of x, y "
    "and z, a 90° yaw, and a return home from a pose 2 m away yawed 60°; --goals FILE "
    "gives your own. A case whose analysis or a run that raises is recorded with its "
    "error and the atlas goes on.\n\n"
    "Writes DIR/atlas.json, DIR/index.html (the matrix of cases × goals), a page per "
    "case and the run reports (as `geoauv run` writes them) of the goals --reports "
    "names, built aside and swapped in at the end. " + OUT_RULE + "\n\n"
    "Cases run on local worker processes (--workers K, default one per core) or on a "
    "Dask cluster (--scheduler ADDRESS); the atlas is the same wherever it ran.\n\n"
    "Exit codes: 0 written, every case analysed and every run ran; 1 written, but some "
    "analysis or run raised (named in the atlas); 2 bad input.")

_EPILOG = (
    "Examples:\n"
    "  geoauv atlas bluerov2-heavy --out atlas-rov\n"
    "  geoauv atlas odin --out atlas-odin --workers 2 --reports all\n"
    "  geoauv atlas bluerov2-heavy --out a --case none --case 5,6 --case 7,8\n"
    "  geoauv atlas my-rov.toml --out a --goals my-goals.toml --max-failed 3\n"
    "  geoauv atlas bluerov2-heavy --out a --fallback     (needs geoauv[optimal])\n"
    "  geoauv atlas odin --out a --scheduler tcp://10.0.0.5:8786 --json")


def add_parser(sub: Any) -> None:
    """Add ``atlas`` to the CLI's subparsers.

    Parameters
    ----------
    sub : the action returned by ``add_subparsers`` of the CLI's parser.
    """
    p = sub.add_parser("atlas", help="every thruster failure: analysed, planned and flown",
                       description=wrap(_DESCRIPTION), epilog=_EPILOG,
                       formatter_class=EXAMPLES)
    p.add_argument("vehicle", metavar="VEHICLE", help="preset name or vehicle TOML file")
    add_output_dir_flags(p, "output folder: new, or one geoauv wrote", required=True)
    which = p.add_mutually_exclusive_group()
    which.add_argument("--max-failed", metavar="K", type=functools.partial(integer, minimum=0),
                       default=None,
                       help="every failure of up to K thrusters (default 2)")
    which.add_argument("--case", metavar="F", action="append", default=None,
                       help="only this case: failed thrusters as numbers or names, e.g. "
                            "5,6, or 'none' for the intact vehicle; repeatable")
    p.add_argument("--goals", metavar="FILE",
                   help="a goals file (TOML, docs/atlas.md) instead of the standard goals")
    p.add_argument("--reports", choices=REPORTS, default="failed",
                   help="run reports for the goals not reached (failed, default), every "
                        "goal (all: a few CPU-seconds each) or none")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", metavar="K", type=functools.partial(integer, minimum=1),
                       help="local worker processes (default one per core; 1 runs here)")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="run the cases on this dask.distributed scheduler")
    p.add_argument("--fallback", action="store_true",
                   help="when no geometric chain arrives, fly the direct method (CasADi + "
                        "IPOPT from the SE(3) geodesic; extra geoauv[optimal]) before a goal "
                        "counts as not reached (docs/planning.md)")
    p.add_argument("--json", action="store_true", help="print atlas.json on stdout")
    p.set_defaults(func=command)


def text_table(doc: dict[str, Any]) -> list[str]:
    """The atlas as text: one line per case (✔ reached, ✘ not, ⚠ raised), then the cases
    whose analysis raised and the goals not reached (flown or raised) with their causes.

    Parameters
    ----------
    doc : the atlas document (``AtlasResult.to_json()``).

    Returns
    -------
    list of str
        The lines printed.
    """
    goals = [g["name"] for g in doc["goals"]]
    s, a = doc["summary"], doc["atlas"]
    width = max([len("case")] + [len(c["name"]) for c in doc["cases"]])
    cols = [max(len(g), 1) for g in goals]
    lines = [f"{a['vehicle']}: {s['cases']} cases × {len(goals)} goals, {s['reached']} of "
             f"{s['runs']} reached; {s['controllable']} cases kinematically controllable "
             f"({a['executed']}, {a['wall_time']:.0f} s)",
             "  " + "case".ljust(width) + "  ctrl  fam  " + "  ".join(
                 g.ljust(w) for g, w in zip(goals, cols, strict=True))]
    for c in doc["cases"]:
        ctrl = ("⚠" if c["analysis_error"] else "") + {True: "yes", False: "no",
                                                        None: "?"}[c["controllable"]]
        fam = "?" if c["families"] is None else str(len(c["families"]))
        marks = ["✔" if g["reached"] else "⚠" if g["status"] in ("error", "not run")
                 else "✘" for g in c["goals"]]
        lines.append("  " + c["name"].ljust(width) + f"  {ctrl:<4}  {fam:<3}  " + "  ".join(
            m.ljust(w) for m, w in zip(marks, cols, strict=True)))
    broken = [c for c in doc["cases"] if c["analysis_error"]]
    if broken:
        lines.append("  analysis raised (⚠):")
        lines += [f"    {c['name']}: {c['analysis_error']}" for c in broken]
    missed = [(c["name"], g) for c in doc["cases"] for g in c["goals"] if not g["reached"]
              and g["status"] != "not run"]
    if missed:
        lines.append("  not reached:")
        lines += [f"    {name} {g['goal']}: {g['cause']}" for name, g in missed]
    return lines


def command(args: argparse.Namespace) -> int:
    """Run the atlas into ``--out`` and print its table (or its JSON).

    Parameters
    ----------
    args : the parsed arguments.

    Returns
    -------
    int
        The exit code: 0 complete, 1 some analysis or run raised.
    """
    from pathlib import Path

    from ..report.atlas import ATLAS_FILE, INDEX_FILE, write_atlas

    quiet = bool(getattr(args, "quiet", False))
    from .run import direct_flags

    fallback = bool(direct_flags(args)[1])                 # a missing extra: before any work
    cases = getattr(args, "case", None)
    max_failed = getattr(args, "max_failed", None)
    with output_dir(args.out, args):                       # checked before any work
        result = write_atlas(args.out, args.vehicle, goals=getattr(args, "goals", None),
                             max_failed=2 if max_failed is None else max_failed,
                             cases=cases, workers=getattr(args, "workers", None),
                             scheduler=getattr(args, "scheduler", None),
                             reports=getattr(args, "reports", "failed"),
                             progress=None if quiet else True, fallback=fallback)
    doc = result.to_json()
    if getattr(args, "json", False):
        print_json(doc)
    else:
        print("\n".join(text_table(doc)))
        print(f"  atlas: {Path(args.out) / INDEX_FILE} (data: {Path(args.out) / ATLAS_FILE})")
    return EXIT_OK if result.complete else EXIT_NOT_OK
