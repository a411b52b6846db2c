"""``geoauv demo``: every example mission, with an index page of the reports.

Every shipped mission is expected to be ok (the seed's reproductions judged against
their stated miss): one that is not fails the demo (exit code 1).
"""

from __future__ import annotations

import argparse
from typing import Any

from ..io import OUT_RULE
from .common import (
    EXAMPLES,
    EXIT_NOT_OK,
    EXIT_OK,
    add_figures_flag,
    add_output_dir_flags,
    output_dir,
    print_json,
    progress_printer,
    wrap,
)
from .run import text_summary

__all__ = ["add_parser", "command"]


def add_parser(sub: Any) -> None:
    """Add ``demo`` to the CLI's subparsers.

    Parameters
    ----------
    sub : the action returned by ``add_subparsers`` of the CLI's parser.
    """
    p = sub.add_parser(
        "demo", formatter_class=EXAMPLES,
        help="run every example mission and write an index of the reports",
        description=wrap("Run every example mission shipped with geoauv (such as ODIN heave, "
                         "pitch-heave, pitch, planned yaw; BlueROV2 Heavy returning home "
                         "with a failed thruster) into DIR/<mission>/ and write "
                         "DIR/index.html linking the reports. " + OUT_RULE
                         + "\n\nExit codes: 0 every mission "
                         "ok; 1 some mission infeasible or outside its limits (the reports "
                         "say why); 2 bad input."),
        epilog="Examples:\n  geoauv demo\n  geoauv demo --out /tmp/geoauv-demo")
    add_output_dir_flags(p, "output folder: new, or one geoauv wrote (default: geoauv-demo)",
                         default="geoauv-demo")
    p.add_argument("--json", action="store_true", help="print the summaries as JSON on stdout")
    add_figures_flag(p)
    p.set_defaults(func=command)


def command(args: argparse.Namespace) -> int:
    """Run the example missions into ``--out`` and print one verdict each (or JSON).

    Parameters
    ----------
    args : the parsed arguments.

    Returns
    -------
    int
        The exit code: 0 every mission ok, 1 otherwise.
    """
    from ..report.contents import DEFAULT_FIGURES, MISSION_BYTES, demo_files, example_missions

    out = getattr(args, "out", None)
    out = "geoauv-demo" if out is None else out
    missions = example_missions()
    figures = getattr(args, "figures", DEFAULT_FIGURES)
    with output_dir(out, args, expected=demo_files(missions, figures),      # before any work
                    size=MISSION_BYTES * len(missions)):
        from ..report.demo import run_demo

        result = run_demo(out, progress=progress_printer(args),
                          command_line=getattr(args, "command_line", None),
                          figures=figures)
    if getattr(args, "json", False):
        print_json(result)
    else:
        for s in result["missions"]:
            print("\n".join(text_summary(s)))
        print(f"index: {result['index']}")
    return EXIT_OK if all(s["ok"] for s in result["missions"]) else EXIT_NOT_OK
