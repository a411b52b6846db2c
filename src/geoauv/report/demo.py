"""The demo: run every example mission shipped with the package and link the reports.

The missions are package data (``geoauv/report/missions/*.toml``, copies of the
repository's ``examples/missions``), so ``geoauv demo`` works from an installed
package.  Each mission gets its own folder (``<out>/<mission file stem>/``, see
:func:`geoauv.report.run.run_mission`) and ``<out>/index.html`` links the reports
with a one-line status each.  The whole folder is built aside and moved into place
at the end, like a single run.
"""

from __future__ import annotations

import datetime
import os
import shlex
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from ..io import build_then_replace
from .contents import DEFAULT_FIGURES, MISSION_BYTES, demo_files, example_missions
from .run import run_mission

__all__ = ["example_missions", "run_demo"]


def _status(summary: dict[str, Any]) -> str:
    """One line for the index: the verdict and its cause first, then the numbers."""
    from .html import fmt
    verdict = summary["verdict"]
    cause = verdict.get("cause") or ""
    head = (("OK" + (f": {cause}" if cause else "")) if verdict["ok"]
            else "NOT OK: " + (cause or "no cause given"))
    if not summary["feasible"]:
        return head
    parts = [f"{fmt(summary['total_time'], 's', 3)} planned"]
    if summary["final_position_error"] is not None:
        parts.append(f"final error {fmt(summary['final_position_error'], 'm', 3)}, "
                     f"{fmt(summary['final_attitude_error'], '°', 3)}")
    if summary["saturations"]:
        parts.append(f"{len(summary['saturations'])} saturation(s)")
    fb = summary.get("feedback")
    if fb:
        parts.append(f"with feedback {fmt(fb['final_position_error'], 'm', 3)}, "
                     f"{fmt(fb['final_attitude_error'], '°', 3)}")
    return head + " — open loop: " + ", ".join(parts)


def _index_lead(summaries: Sequence[dict[str, Any]], command_line: str) -> list[Any]:
    """The index's first lines: the totals, then when, by which version and command."""
    from .._version import __version__
    from .html import KeyValue, Verdict

    n, ok = len(summaries), sum(bool(s["ok"]) for s in summaries)
    fb = [s["feedback"] for s in summaries if s.get("feedback")]
    total = f"{ok}/{n} ok" + ("" if ok == n else f": {n - ok} NOT OK (their reports say why)")
    if fb:
        total += f"; with feedback {sum(bool(f['ok']) for f in fb)}/{len(fb)} ok"
    when = datetime.datetime.now().astimezone().isoformat(sep=" ", timespec="seconds")
    return [Verdict(total, ok=ok == n),
            KeyValue([("written", when), ("geoauv version", __version__),
                      ("command", command_line)])]


def run_demo(out_dir: str | os.PathLike[str] = "geoauv-demo", *,
             missions: Sequence[str | os.PathLike[str]] | None = None,
             progress: Callable[[str], None] | None = None,
             command_line: str | None = None, figures: str = DEFAULT_FIGURES) -> dict[str, Any]:
    """Run the example missions (or ``missions``) into ``out_dir`` with an index page.

    Parameters
    ----------
    out_dir : the output folder (new, or one geoauv wrote; :mod:`geoauv.io`).
    missions : mission files to run instead of :func:`example_missions`.
    progress : optional callable receiving one short line per stage.
    command_line : the command that ran the demo, shown on the index page (default
        ``geoauv demo --out OUT_DIR``).
    figures : the PNG figures of each report (:data:`geoauv.report.run.FIGURE_SETS`).

    Returns
    -------
    dict
        ``{"out_dir", "index", "ok" (every mission ok), "missions": [summary, …]}``;
        each summary (:func:`geoauv.report.run.run_mission`) also has ``"folder"``
        (relative to out_dir).
    """
    from .html import render_index, write_html

    paths = [Path(p) for p in (missions if missions is not None else example_missions())]
    out = Path(out_dir)

    def build(tmp: Path) -> list[dict[str, Any]]:
        summaries = []
        for k, path in enumerate(paths, 1):
            if progress is not None:
                progress(f"[{k}/{len(paths)}] {path.stem}")
            # open loop (the verdict) and with tracking feedback, side by side
            summary = run_mission(path, tmp / path.stem, progress=progress, feedback=True,
                                  figures=figures)
            summary["folder"] = path.stem
            summaries.append(summary)
        entries = [{"href": f"{s['folder']}/report.html", "title": s["mission"],
                    "description": s.get("description") or None, "status": _status(s),
                    "ok": bool(s["ok"])} for s in summaries]
        write_html(tmp / "index.html", render_index(
            entries, title="geoauv demo",
            subtitle="Example missions: plan, thrust allocation and simulation of the full "
                     "model", lead=_index_lead(summaries, command_line or
                                               shlex.join(["geoauv", "demo", "--out",
                                                           str(out)]))))
        return summaries

    summaries = build_then_replace(out, build, command="demo",
                                   expected=demo_files(paths, figures),
                                   size=MISSION_BYTES * len(paths))
    return {"out_dir": str(out), "index": str(out / "index.html"),
            "ok": all(s["ok"] for s in summaries), "missions": summaries}
