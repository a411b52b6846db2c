"""``geoauv run``: plan, allocate, simulate and report one mission.

Exit codes: 0 ok; 1 infeasible or not ok (a thruster saturates, the simulation fails,
or the simulated final pose is outside the mission's tolerance); 2 bad input.
Progress goes to stderr, one short line per stage (never to stdout, so ``--json``
output stays parseable).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from .._files import check_mission_argument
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

__all__ = ["add_direct_flags", "add_parser", "command", "direct_flags", "text_summary"]


def add_parser(sub: Any) -> None:
    """Add ``run`` to the CLI's subparsers.

    Parameters
    ----------
    sub : the action returned by ``add_subparsers`` of the CLI's parser.
    """
    p = sub.add_parser(
        "run", formatter_class=EXAMPLES,
        help="plan, allocate, simulate and report one mission",
        description=wrap("Run a mission end to end: plan the motion, compute the controls, "
                         "allocate them to the working thrusters within their limits, "
                         "simulate the full nonlinear model driven by the thrusters, and "
                         "compare planned and simulated motion. Writes summary.json, "
                         "planned.csv, simulated.csv, thrusters.csv/.json, figures and a "
                         "self-contained report.html into DIR (swapped in at the end; the "
                         "previous results are left untouched when the run fails). " + OUT_RULE
                         + "\n\nExit codes: 0 ok; 1 infeasible, "
                         "a thruster saturates or the simulated final position misses the "
                         "goal by more than 0.1 m; 2 bad input."),
        epilog="Examples:\n"
               "  geoauv run examples/missions/odin-heave.toml --out runs/odin-heave\n"
               "  geoauv run examples/missions/bluerov2-return-home.toml --out out "
               "--json\n"
               "  geoauv run my-mission.toml --out out --check-browser")
    p.add_argument("mission", metavar="MISSION", help="mission TOML file")
    add_output_dir_flags(p, "output folder: new, or one geoauv wrote", required=True)
    p.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")
    add_figures_flag(p)
    p.add_argument("--check-browser", action="store_true",
                   help="load report.html in headless Chromium and check the 3D view")
    p.add_argument("--feedback", action="store_true",
                   help="also simulate with feedback around the plan (finite-horizon LQR "
                        "on the working inputs); summary.json reports both errors under "
                        "'feedback'")
    add_direct_flags(p)
    p.set_defaults(func=command)


def add_direct_flags(p: Any) -> None:
    """Add ``--polish`` and ``--fallback`` (the direct method, ``geoauv[optimal]``).

    Parameters
    ----------
    p : a command's parser.
    """
    p.add_argument("--polish", choices=["time", "effort", "off"], default=None,
                   help="polish the refined geometric plan by direct optimisation (CasADi + "
                        "IPOPT, pip install 'geoauv[optimal]'): minimum motion time, or "
                        "minimum thrust² integral at the geometric time; kept only if it "
                        "flies to the goal (default: the mission's [planner] polish)")
    p.add_argument("--fallback", action=argparse.BooleanOptionalAction, default=None,
                   help="when no geometric chain arrives, try the direct method from the "
                        "SE(3) geodesic (default: the mission's [planner] fallback, on "
                        "whenever the polish is)")


def direct_flags(args: argparse.Namespace) -> tuple[str | None, bool | None]:
    """``--polish`` and ``--fallback`` as given, after checking that the extra they need
    is installed (before any work).

    Parameters
    ----------
    args : the parsed arguments.

    Returns
    -------
    tuple
        (polish or None, fallback or None).

    Raises
    ------
    MissingDependencyError
        CasADi is not installed (the CLI prints one line and exits 2).
    """
    polish = getattr(args, "polish", None)
    fallback = getattr(args, "fallback", None)
    if (polish not in (None, "off")) or fallback:
        from .._optional import require

        require("casadi", "--polish" if polish not in (None, "off") else "--fallback",
                "optimal")
    return polish, fallback


def text_summary(s: dict[str, Any]) -> list[str]:
    """The run's verdict with its cause first, then its numbers, each with its unit.

    Parameters
    ----------
    s : a run summary (:func:`geoauv.report.run.run_mission`).

    Returns
    -------
    list of str
        The lines printed.
    """
    from ..report.html import fmt

    verdict = s["verdict"]
    cause = verdict.get("cause") or ""
    lines = [f"{s['mission']}: " + (("OK: " + cause if cause else "OK") if verdict["ok"] else
                                    "NOT OK: " + (cause or "no cause given")),
             f"  {s['vehicle']}, {s['inputs']}, "
             f"{'feasible' if s['feasible'] else 'infeasible'}"]
    if s["final_position_error"] is not None:
        lines.append(f"  planned {fmt(s['total_time'], 's')}; simulated final error "
                     f"{fmt(s['final_position_error'], 'm', 3)}, "
                     f"{fmt(s['final_attitude_error'], '°', 3)}; max tracking deviation "
                     f"{fmt(s['max_tracking_deviation'], 'm', 3)}")
        tsi = s.get("thrust_squared_integral") or {}
        wh = (s.get("energy_wh") or {}).get("total")
        lines.append(f"  thrust² integral {fmt(tsi.get('total'), 'N²·s')}"
                     + (f", energy {fmt(wh, 'Wh')}" if wh is not None else "")
                     + f"; {len(s['saturations'])} saturation interval(s)")
    opt = s.get("optimisation")
    if opt:
        lines.append(f"  plan: {opt['method']} ({opt['sentence']})")
    fb = s.get("feedback")
    if fb:
        lines.append(f"  with feedback: final error {fmt(fb['final_position_error'], 'm', 3)}, "
                     f"{fmt(fb['final_attitude_error'], '°', 3)} "
                     f"({'ok' if fb['ok'] else 'not ok'})")
    return lines


def command(args: argparse.Namespace) -> int:
    """Run the mission into ``--out`` and print its verdict (or the summary as JSON).

    Parameters
    ----------
    args : the parsed arguments.

    Returns
    -------
    int
        The exit code: 0 ok, 1 not ok (or the browser check failed).
    """
    from ..report.contents import DEFAULT_FIGURES, RUN_BYTES, run_files

    say = progress_printer(args)
    check_mission_argument(args.mission)            # before the heavy imports
    polish, fallback = direct_flags(args)
    figures = getattr(args, "figures", DEFAULT_FIGURES)
    with output_dir(args.out, args, expected=run_files(figures),          # before any work
                    size=RUN_BYTES):
        from ..report.run import run_mission

        summary = run_mission(args.mission, args.out, progress=say,
                              feedback=bool(getattr(args, "feedback", False)),
                              figures=figures,
                              polish=polish, fallback=fallback)
    code = EXIT_OK if summary["ok"] else EXIT_NOT_OK
    out: dict[str, Any] = dict(summary)
    out["out_dir"] = str(args.out)
    if getattr(args, "check_browser", False):
        from ..report.browser import check_page_in_chromium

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
        print_json(out)
    else:
        print("\n".join(text_summary(summary)))
        print(f"  report: {Path(args.out) / 'report.html'}")
    return code
