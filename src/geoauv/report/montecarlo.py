"""The folder of a Monte-Carlo study: the samples, the statistics and a report page.

:func:`write_study` builds it aside and swaps it in (:func:`geoauv.io.build_then_replace`,
the ``--out`` rule); :func:`study_page` is the self-contained page alone.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from ..io import build_then_replace, write_json, write_text
from .contents import STUDY_FILES, study_bytes

__all__ = ["REPORT_FILE", "STATS_FILE", "STUDY_FILES", "TABLE_FILE", "study_page",
           "write_study"]

#: Files written into the study's folder (:data:`geoauv.report.contents.STUDY_FILES`).
TABLE_FILE, STATS_FILE, REPORT_FILE = STUDY_FILES


def study_page(result: Any, doc: dict[str, Any]) -> str:
    """A self-contained page: the statistics, the histograms and the sensitivity scatter.

    Parameters
    ----------
    result : the study (:class:`geoauv.study.montecarlo.MonteCarloResult`), for its table.
    doc : its statistics document (``result.to_json()`` with the verdict: ``ok``,
        ``problems``).

    Returns
    -------
    str
        The HTML page.
    """
    from .figures import montecarlo_figure, plain_text
    from .html import Image, KeyValue, Section, Table, fmt, render_report

    def row(label: str, stats: dict[str, Any], key: str, unit: str) -> list[str]:
        s = stats[key]
        return [label, key.replace("_", " ")] + [
            fmt(s.get(q), unit) for q in ("mean", "p50", "p95", "p99", "max")]

    rows = [row("open loop", doc, "position_error", "m"),
            row("open loop", doc, "attitude_error", "°")]
    if doc.get("feedback") and doc.get("closed_loop"):
        rows += [row("feedback", doc["closed_loop"], "position_error", "m"),
                 row("feedback", doc["closed_loop"], "attitude_error", "°")]
    sens = doc.get("sensitivity", {})
    with plain_text():
        png = montecarlo_figure(result.table, doc, feedback=bool(doc.get("feedback")))
    sections = [
        Section("Study", [KeyValue([
            ("mission", doc["mission"]), ("vehicle", doc["vehicle"]),
            ("samples", str(doc["samples"])), ("seed", str(doc["seed"])),
            ("integrator", f"{doc['integrator']}, dt {fmt(doc['dt'], 's')}"),
            ("executed", str(doc["executed"])),
            ("verdict", "ok" if doc.get("ok") else "; ".join(doc.get("problems", []))),
            ("probability of saturation", fmt(doc["probability_of_saturation"], None, 3)),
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
    return render_report(sections, None, title=f"Monte-Carlo study: {doc['mission']}")


def write_study(out_dir: str | os.PathLike[str], result: Any, doc: dict[str, Any]) -> list[str]:
    """Write :data:`STUDY_FILES` into ``out_dir``, built aside and swapped in at the end.

    Parameters
    ----------
    out_dir : the output folder (new, or one geoauv wrote; see :mod:`geoauv.io`).
    result : the study, whose table goes to :data:`TABLE_FILE` (one row per sample).
    doc : the statistics document, written as :data:`STATS_FILE`.

    Returns
    -------
    list of str
        The names of the files written.
    """
    def build(tmp: Path) -> None:
        result.to_csv(tmp / TABLE_FILE)
        write_json(tmp / STATS_FILE, doc, indent=1)
        write_text(tmp / REPORT_FILE, study_page(result, doc))

    build_then_replace(out_dir, build, command="montecarlo", expected=STUDY_FILES,
                       size=study_bytes(len(result.table.get("sample", ()))))
    return list(STUDY_FILES)
