"""The ``run`` and ``demo`` subcommands of the CLI.

:func:`add_run_parsers` adds them to the CLI's subparsers; their ``func`` defaults are
:func:`cmd_run` and :func:`cmd_demo`, which return the exit code: 0 ok, 1 infeasible
or limits violated (a thruster saturates, the simulation fails, or the simulated final
position is more than :data:`geoauv.report.run.POSITION_TOLERANCE` from the goal).
Bad input raises :class:`~geoauv.errors.InputError` / ``MissionError``, which the CLI
turns into exit code 2.  Progress goes to stderr, one short line per stage (never to
stdout, so ``--json`` output stays parseable).
"""

from __future__ import annotations

import argparse
import json
import sys
import textwrap
from typing import Any

from ..io import OUT_RULE, allow_replacing, check_output_dir

__all__ = ["add_run_parsers", "cmd_demo", "cmd_run"]

EXIT_OK = 0
EXIT_NOT_OK = 1


def _progress(args: argparse.Namespace) -> Any:
    if getattr(args, "quiet", False):
        return None

    def say(text: str) -> None:
        sys.stderr.write(f"geoauv: {text}\n")
        sys.stderr.flush()

    return say


def add_run_parsers(sub: Any, parser_class: Any = None) -> None:
    """Add ``run`` and ``demo`` to ``sub`` (from ``parser.add_subparsers``).

    parser_class : the parser class for the new subparsers (the CLI's own); default
        whatever ``sub`` uses.
    """
    kw: dict[str, Any] = {"formatter_class": argparse.RawDescriptionHelpFormatter}
    previous = getattr(sub, "_parser_class", None)
    if parser_class is not None and previous is not None:
        sub._parser_class = parser_class        # the class add_parser instantiates
    try:
        _add_both(sub, kw)
    finally:
        if previous is not None:
            sub._parser_class = previous


def _wrap(text: str) -> str:
    return "\n\n".join(textwrap.fill(par, 78) for par in text.split("\n\n"))


def _add_both(sub: Any, kw: dict[str, Any]) -> None:
    p = sub.add_parser("run", **kw,
             help="plan, allocate, simulate and report one mission",
             description=_wrap("Run a mission end to end: plan the motion, compute the controls, "
                         "allocate them to the working thrusters within their limits, "
                         "simulate the full nonlinear model driven by the thrusters, and "
                         "compare planned and simulated motion. Writes summary.json, "
                         "planned.csv, simulated.csv, thrusters.csv/.json, figures and a "
                         "self-contained report.html into DIR (replaced as a whole; left "
                         "untouched when the run fails). " + OUT_RULE
                         + "\n\nExit codes: 0 ok; 1 infeasible, "
                         "a thruster saturates or the simulated final position misses the "
                         "goal by more than 0.1 m; 2 bad input."),
             epilog="Examples:\n"
                    "  geoauv run examples/missions/odin-heave.toml --out runs/odin-heave\n"
                    "  geoauv run examples/missions/bluerov2-return-home.toml --out out "
                    "--json\n"
                    "  geoauv run my-mission.toml --out out --check-browser")
    p.add_argument("mission", metavar="MISSION", help="mission TOML file")
    p.add_argument("--out", metavar="DIR", required=True,
                   help="output folder: new, or one geoauv wrote")
    p.add_argument("--force", action="store_true",
                   help="replace an existing DIR even if geoauv did not write it")
    p.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")
    p.add_argument("--check-browser", action="store_true",
                   help="load report.html in headless Chromium and check the 3D view")
    p.add_argument("--feedback", action="store_true",
                   help="also simulate with SE(3) PD feedback around the plan (bandwidth "
                        "0.5 rad/s); summary.json reports both errors under 'feedback'")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("demo", **kw,
             help="run every example mission and write an index of the reports",
             description=_wrap("Run every example mission shipped with geoauv (such as ODIN heave, "
                         "pitch-heave, pitch, planned yaw; BlueROV2 Heavy returning home "
                         "with a failed thruster) into DIR/<mission>/ and write "
                         "DIR/index.html linking the reports. " + OUT_RULE
                         + "\n\nExit codes: 0 every mission "
                         "ok; 1 some mission infeasible or outside its limits (the reports "
                         "say why); 2 bad input."),
             epilog="Examples:\n  geoauv demo\n  geoauv demo --out /tmp/geoauv-demo")
    p.add_argument("--out", metavar="DIR", default="geoauv-demo",
                   help="output folder: new, or one geoauv wrote (default: geoauv-demo)")
    p.add_argument("--force", action="store_true",
                   help="replace an existing DIR even if geoauv did not write it")
    p.add_argument("--json", action="store_true", help="print the summaries as JSON on stdout")
    p.set_defaults(func=cmd_demo)


def _text_summary(s: dict[str, Any]) -> list[str]:
    """The run's verdict with its cause first, then its numbers, each with its unit."""
    from .html import fmt
    from .run import summary_verdict

    verdict = summary_verdict(s)
    lines = [f"{s['mission']}: " + (("OK: " + verdict["cause"] if verdict.get("cause") else "OK")
                                    if verdict["ok"] else
                                    "NOT OK: " + (verdict.get("cause") or "no cause given")),
             f"  {s['vehicle']}, {s['inputs']}, "
             f"{'feasible' if s['feasible'] else 'infeasible'}"]
    if s["final_position_error"] is not None:
        lines.append(f"  planned {fmt(s['total_time'], 's')}; simulated final error "
                     f"{fmt(s['final_position_error'], 'm', 3)}, "
                     f"{fmt(s['final_attitude_error'], '°', 3)}; max tracking deviation "
                     f"{fmt(s['max_tracking_deviation'], 'm', 3)}")
        tsi = s.get("thrust_squared_integral") or s.get("energy") or {}
        wh = (s.get("energy_wh") or {}).get("total")
        lines.append(f"  thrust² integral {fmt(tsi.get('total'), 'N²·s')}"
                     + (f", energy {fmt(wh, 'Wh')}" if wh is not None else "")
                     + f"; {len(s['saturations'])} saturation interval(s)")
    fb = s.get("feedback")
    if fb:
        lines.append(f"  with feedback: final error {fmt(fb['final_position_error'], 'm', 3)}, "
                     f"{fmt(fb['final_attitude_error'], '°', 3)} "
                     f"({'ok' if fb['ok'] else 'not ok'})")
    return lines


def cmd_run(args: argparse.Namespace) -> int:
    """``geoauv run MISSION --out DIR [--json] [--check-browser]``; returns the exit code."""
    from pathlib import Path

    from .run import run_mission

    say = _progress(args)
    force = bool(getattr(args, "force", False))
    out_dir = check_output_dir(args.out, force=force)      # before any work
    with allow_replacing(*([out_dir] if force else [])):
        summary = run_mission(args.mission, args.out, progress=say,
                              feedback=bool(getattr(args, "feedback", False)))
    code = EXIT_OK if summary["ok"] else EXIT_NOT_OK
    out: dict[str, Any] = dict(summary)
    out["out_dir"] = str(args.out)
    if getattr(args, "check_browser", False):
        from .browser import check_page_in_chromium

        if say:
            say("checking report.html in headless Chromium")
        check = check_page_in_chromium(Path(args.out) / "report.html")
        out["browser"] = {"available": check.available, "ok": check.ok,
                          "message": check.message}
        if not check.available:
            sys.stderr.write(f"geoauv: browser check skipped: {check.message}\n")
        elif not check.ok and summary.get("final_position_error") is not None:
            sys.stderr.write(f"geoauv: browser check failed: {check.message}\n")
            code = EXIT_NOT_OK
        elif say:
            say(f"browser check: {check.message}")
    if getattr(args, "json", False):
        sys.stdout.write(json.dumps(out, indent=2, allow_nan=False) + "\n")
    else:
        print("\n".join(_text_summary(summary)))
        print(f"  report: {Path(args.out) / 'report.html'}")
    return code


def cmd_demo(args: argparse.Namespace) -> int:
    """``geoauv demo [--out DIR]``; returns the exit code."""
    from .demo import run_demo

    out = getattr(args, "out", None)
    out = "geoauv-demo" if out is None else out
    force = bool(getattr(args, "force", False))
    out_dir = check_output_dir(out, force=force)           # before any work
    with allow_replacing(*([out_dir] if force else [])):
        result = run_demo(out, progress=_progress(args))
    if getattr(args, "json", False):
        sys.stdout.write(json.dumps(result, indent=2, allow_nan=False) + "\n")
    else:
        for s in result["missions"]:
            print("\n".join(_text_summary(s)))
        print(f"index: {result['index']}")
    # every shipped mission is expected to be ok (the seed's reproductions against their
    # stated miss): one that is not fails the demo
    return EXIT_OK if all(s["ok"] for s in result["missions"]) else EXIT_NOT_OK
