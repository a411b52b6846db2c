"""Self-contained HTML reports: one file, everything inline, opens offline.

A report is a list of :class:`Section` objects, each holding blocks —
:class:`Paragraph`, :class:`KeyValue`, :class:`Table`, :class:`Preformatted`,
:class:`Image` (PNG embedded as a base64 data URI) and :class:`Viewer` (the place of
the interactive 3D view). :func:`render_report` turns them into one HTML page with
inline CSS, the inline viewer script (``viewer.js``, package data) and the viewer's
data as JSON in ``<script type="application/json" id="geoauv-data">``.

The page carries a Content-Security-Policy that forbids every network load, so a
report that looks right in a browser is guaranteed not to depend on the network.

All text is escaped with :func:`html.escape`; numbers go through :func:`fmt` (the display
rule of :mod:`geoauv._display`: round-off below a unit's resolution reads 0).
"""

from __future__ import annotations

import base64
import html
import json
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any
from urllib.parse import quote, urlsplit

import numpy as np
from numpy.typing import NDArray

from .._display import fmt, shown
from ..errors import InputError, InternalError
from ..geometry.pose import Pose
from ..io import finite_json, write_text

__all__ = [
    "Cell",
    "Chart",
    "Image",
    "KeyValue",
    "Link",
    "Mark",
    "Notes",
    "Paragraph",
    "Preformatted",
    "Section",
    "Table",
    "Verdict",
    "Viewer",
    "charts_script",
    "displacement_text",
    "named_thrusters",
    "embed_json",
    "fmt",
    "render_index",
    "render_report",
    "viewer_data",
    "viewer_script",
    "write_html",
]

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
_DECIMALS = 6      # rounding of times (s) and positions (m) in the viewer data

#: no network at all: only inline scripts/styles and data: images
CSP = ("default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; "
       "img-src data:; base-uri 'none'; form-action 'none'")


# ---------------------------------------------------------------------------- blocks
@dataclass(frozen=True)
class Paragraph:
    """A paragraph of plain text (escaped; blank lines are not interpreted)."""

    text: str


@dataclass(frozen=True)
class KeyValue:
    """A two-column table. ``rows`` is a mapping or a sequence of ``(key, value)`` or
    ``(key, value, unit)``; values are formatted with :func:`fmt`."""

    rows: Mapping[str, Any] | Sequence[Sequence[Any]]
    caption: str | None = None


@dataclass(frozen=True)
class Table:
    """A table with a header row; cells are formatted with :func:`fmt` (numbers are
    right-aligned)."""

    header: Sequence[str]
    rows: Sequence[Sequence[Any]]
    caption: str | None = None


@dataclass(frozen=True)
class Preformatted:
    """Preformatted text (monospace, whitespace kept)."""

    text: str
    caption: str | None = None


@dataclass(frozen=True)
class Image:
    """A PNG figure: raw PNG bytes, alt text and an optional caption."""

    png: bytes
    alt: str
    caption: str | None = None


@dataclass(frozen=True)
class Chart:
    """Where chart ``index`` of the page's charts (:class:`geoauv.report.charts.ChartSet`,
    passed to :func:`render_report`) is drawn by ``charts.js``, with its alt text and
    caption."""

    index: int
    alt: str
    caption: str | None = None


@dataclass(frozen=True)
class Viewer:
    """Where the interactive 3D view goes (at most one per report). Without one,
    :func:`render_report` appends a section holding the viewer when it has data."""

    caption: str | None = None


@dataclass(frozen=True)
class Verdict:
    """The report's first line, marked as a pass (``ok``) or a failure."""

    text: str
    ok: bool


@dataclass(frozen=True)
class Notes:
    """A list of footnotes (e.g. one per distinct source of the parameters), numbered
    unless ``numbered`` is False (items that carry their own label, "S1: …")."""

    items: Sequence[str]
    caption: str | None = None
    numbered: bool = True


@dataclass(frozen=True)
class Cell:
    """A table cell with a hover text (``title``), e.g. a footnote number and its source."""

    value: Any
    title: str | None = None


@dataclass(frozen=True)
class Link:
    """A table cell (or a paragraph, as a block) holding a link to a relative ``href``
    (another page of the same folder), with an optional hover text."""

    text: str
    href: str
    title: str | None = None


@dataclass(frozen=True)
class Mark:
    """A table cell read at a glance: green when ``ok`` is True, red when False, grey when
    None; ``title`` is shown on hover, ``href`` (relative) makes the cell a link."""

    text: str
    ok: bool | None = None
    title: str | None = None
    href: str | None = None


Block = Paragraph | KeyValue | Table | Preformatted | Image | Viewer | Verdict | Notes | Link


@dataclass
class Section:
    """A titled part of the report. A plain ``str`` in ``blocks`` is a paragraph.

    ``collapsed`` renders it closed (``<details>``: the title and the one-line
    ``summary`` show, a click opens the blocks) — for reference material such as the
    vehicle's parameters, which would otherwise push the results off the first screens.
    """

    title: str
    blocks: list[Any] = field(default_factory=list)
    collapsed: bool = False
    summary: str | None = None


# ---------------------------------------------------------------------------- numbers
def displacement_text(field: Any, displacement: float) -> str:
    """A motion exp(s ξ) for people: "2.2 m" for a translation, "30°" for a rotation,
    "1 m and 30°" for a screw.

    Parameters
    ----------
    field : ξ, the body twist field (6,).
    displacement : s, the displacement along it.

    Returns
    -------
    str
        The text.
    """
    f = np.asarray(field, dtype=float).ravel()
    s = float(displacement)
    lin = shown(float(np.linalg.norm(f[:3])) * s, "m")
    ang = shown(math.degrees(float(np.linalg.norm(f[3:6])) * s), "°")
    parts = []
    if lin or not ang:
        parts.append(fmt(lin, "m"))
    if ang:
        parts.append(fmt(ang, "°"))
    return " and ".join(parts)


def named_thrusters(text: str, names: Sequence[str]) -> str:
    """Input-field labels "T1", "T2", … (1-based thruster numbers, as the analysis names
    them) replaced by the thrusters' own names, e.g. "<T1 : T3>" → "<HP : VF>".

    Parameters
    ----------
    text : a label.
    names : the thrusters' names, in order.

    Returns
    -------
    str
        The label with names.
    """
    import re

    def name(m: re.Match[str]) -> str:
        k = int(m.group(1))
        return names[k - 1] if 1 <= k <= len(names) else m.group(0)

    return re.sub(r"\bT(\d+)\b", name, text)


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(
        x, (bool, np.bool_))


# ---------------------------------------------------------------------------- JSON
def embed_json(data: Any) -> str:
    """JSON text safe inside ``<script type="application/json">``.

    ``<``, ``>`` and ``&`` (and U+2028/U+2029) are written as ``\\uXXXX`` escapes, so
    no string can close the script element or open a comment; ``JSON.parse`` restores
    them.

    Parameters
    ----------
    data : JSON-like data (numpy arrays and scalars allowed; non-finite numbers become
        null; any other object is a ``TypeError``).

    Returns
    -------
    str
        The JSON text.
    """
    text = json.dumps(finite_json(data, strict=True), ensure_ascii=False, separators=(",", ":"),
                      allow_nan=False)
    for ch, esc in (("<", "\\u003c"), (">", "\\u003e"), ("&", "\\u0026"),
                    ("\u2028", "\\u2028"), ("\u2029", "\\u2029")):
        text = text.replace(ch, esc)
    return text


def _package_script(name: str) -> str:
    """The JavaScript source ``geoauv/report/<name>`` (package data), checked to be safe
    inline."""
    text = resources.files("geoauv.report").joinpath(name).read_text(encoding="utf-8")
    if "</script" in text.lower() or "<!--" in text:
        raise InternalError(f"{name} must not contain '</script' or '<!--'")
    return text


def viewer_script() -> str:
    """The viewer's JavaScript source (package data ``geoauv/report/viewer.js``).

    Returns
    -------
    str
        The script.
    """
    return _package_script("viewer.js")


def charts_script() -> str:
    """The charts' JavaScript source (package data ``geoauv/report/charts.js``).

    Returns
    -------
    str
        The script.
    """
    return _package_script("charts.js")


def _decimate(n: int, max_samples: int | None) -> NDArray[np.intp]:
    """Indices of at most ``max_samples`` evenly spread samples, first and last kept."""
    if max_samples is None or n <= max_samples:
        return np.arange(n)
    return np.unique(np.round(np.linspace(0, n - 1, max(2, max_samples))).astype(np.intp))


def _trajectory(traj: Any, max_samples: int | None = None) -> dict[str, Any] | None:
    if traj is None:
        return None
    if isinstance(traj, Mapping):
        t, pos = traj["t"], traj["positions"]
        rot, quat = traj.get("rotations"), traj.get("quaternions")
    elif hasattr(traj, "positions"):          # a result object with t/positions/rotations
        t, pos = traj.t, traj.positions
        rot, quat = getattr(traj, "rotations", None), None
    else:
        t, pos, rot = traj
        quat = None
    t = np.asarray(t, float)
    keep = _decimate(t.shape[0], max_samples)
    out: dict[str, Any] = {"t": np.round(t[keep], _DECIMALS),
                           "positions": np.round(np.asarray(pos, float)[keep], _DECIMALS)}
    if quat is None and rot is not None:
        from geoauv.geometry.rotations import quaternion_from_rotation

        quat = quaternion_from_rotation(np.asarray(rot, float)[keep])
    elif quat is not None:
        quat = np.asarray(quat, float)[keep]
    if quat is not None:
        out["quaternions"] = np.round(quat, _DECIMALS + 1)
    return out


def _pose(p: Any) -> dict[str, Any] | None:
    if p is None:
        return None
    pos: Any
    rot: Any
    quat: Any
    if isinstance(p, Pose):
        pos, rot, quat = p.position, p.rotation, None
    elif isinstance(p, Mapping):
        pos, rot, quat = p["position"], p.get("rotation"), p.get("quaternion")
    else:
        pos, rot = p
        quat = None
    out: dict[str, Any] = {"position": np.asarray(pos, float)}
    if quat is None and rot is not None:
        from geoauv.geometry.rotations import quaternion_from_rotation

        quat = quaternion_from_rotation(np.asarray(rot, float))
    if quat is not None:
        out["quaternion"] = np.round(np.asarray(quat, float), _DECIMALS + 1)
    return out


def viewer_data(*, planned: Any = None, simulated: Any = None, start: Any = None,
                goal: Any = None, vehicle_name: str = "vehicle",
                vehicle_size: Sequence[float] | None = None,
                max_samples: int | None = 4000) -> dict[str, Any]:
    """Build the viewer's data object from trajectories and poses.

    Times and positions are rounded to 1e-6 (s, m), quaternions to 1e-7, and each
    trajectory is thinned to at most ``max_samples`` evenly spread samples (``None``
    keeps all), which bounds the page size for long runs.

    A trajectory is ``(t, positions, rotations)`` (shapes (n,), (n, 3), (n, 3, 3)), a
    mapping with ``t``, ``positions`` and ``rotations`` or ``quaternions``, or an
    object with attributes ``t``, ``positions``, ``rotations``. A pose is a
    :class:`~geoauv.geometry.pose.Pose`, ``(position, rotation)`` or a mapping with
    ``position`` and ``rotation`` or ``quaternion``.
    Rotations are body → earth (docs/conventions.md).

    Parameters
    ----------
    planned : the planned trajectory.
    simulated : the simulated trajectory.
    start : the start pose.
    goal : the goal pose.
    vehicle_name : the name shown in the view.
    vehicle_size : the vehicle's box (length, width, height) in m.
    max_samples : at most this many samples per trajectory (None: all).

    Returns
    -------
    dict
        The data object ``viewer.js`` reads.
    """
    data: dict[str, Any] = {}
    ts = []
    for key, traj in (("planned", planned), ("simulated", simulated)):
        tr = _trajectory(traj, max_samples)
        if tr is not None:
            data[key] = tr
            ts.append(tr["t"])
    if ts:
        data["t"] = np.unique(np.concatenate(ts))
    for key, p in (("start", start), ("goal", goal)):
        pp = _pose(p)
        if pp is not None:
            data[key] = pp
    data["vehicle"] = {"name": vehicle_name,
                       "size": None if vehicle_size is None else list(map(float, vehicle_size))}
    return data


# ---------------------------------------------------------------------------- HTML
_CSS = """
:root { color-scheme: light; --fg: #1f2933; --muted: #5b6773; --line: #d5dbe1;
  --accent: #1f6fd1; --bg: #ffffff; --soft: #f4f6f8; }
* { box-sizing: border-box; }
body { margin: 0; font: 15px/1.5 system-ui, -apple-system, "Segoe UI", Roboto, sans-serif;
  color: var(--fg); background: var(--bg); }
main { max-width: 1120px; margin: 0 auto; padding: 1.5rem 1.25rem 4rem; }
header h1 { font-size: 1.7rem; margin: 0 0 .25rem; }
header p { margin: 0; color: var(--muted); }
nav.toc { margin: .6rem 0 .8rem; padding: .35rem .8rem; background: var(--soft);
  border-radius: 6px; }
nav.toc ol { margin: .1rem 0; padding: 0; list-style: none; display: flex; flex-wrap: wrap;
  gap: .15rem 1.1rem; font-size: .9rem; }
section { margin-top: 1.4rem; }
h2 { font-size: 1.25rem; border-bottom: 1px solid var(--line); padding-bottom: .2rem; }
a { color: var(--accent); }
table { border-collapse: collapse; margin: .6rem 0 1rem; font-size: .92rem; }
caption { caption-side: top; text-align: left; color: var(--muted); padding-bottom: .2rem; }
th, td { border-bottom: 1px solid var(--line); padding: .25rem .7rem; text-align: left;
  vertical-align: top; }
th { background: var(--soft); font-weight: 600; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
table.kv th { background: none; font-weight: 500; color: var(--muted); }
pre { background: var(--soft); padding: .7rem .9rem; border-radius: 6px; overflow-x: auto;
  font-size: .85rem; line-height: 1.35; }
figure { margin: 1rem 0; text-align: center; }
figure img { max-width: 100%; height: auto; border: 1px solid var(--line); }
figcaption { color: var(--muted); font-size: .9rem; margin-top: .3rem; }
.geoauv-canvas { display: block; width: 100%; height: 540px; border: 1px solid var(--line);
  border-radius: 6px; cursor: grab; touch-action: none; background: #f8fafc; }
.geoauv-canvas:active { cursor: grabbing; }
.geoauv-controls { display: flex; flex-wrap: wrap; align-items: center; gap: .6rem;
  margin-top: .5rem; font-size: .9rem; }
.geoauv-controls input[type=range] { flex: 1 1 260px; }
.geoauv-controls button { font: inherit; padding: .2rem .8rem; }
.geoauv-time { font-variant-numeric: tabular-nums; min-width: 11em; }
.geoauv-hint { color: var(--muted); font-size: .82rem; }
.geoauv-error { color: #b00020; }
ul.index { list-style: none; padding: 0; }
ul.index li { padding: .55rem 0; border-bottom: 1px solid var(--line); }
.status { color: var(--muted); }
p.verdict { font-size: 1.08rem; font-weight: 600; padding: .5rem .8rem; border-radius: 6px; }
p.verdict.ok { background: #e8f5ec; color: #14633a; }
p.verdict.fail { background: #fdecee; color: #8c0018; }
ol.notes { font-size: .8rem; color: var(--muted); padding-left: 1.6rem; }
td.src { color: var(--muted); white-space: nowrap; cursor: help; }
td.mark { text-align: center; font-weight: 600; white-space: nowrap; cursor: help;
  min-width: 2.6em; border: 1px solid #fff; }
td.mark.ok { background: #cdebd6; color: #14633a; }
td.mark.fail { background: #f6c9cf; color: #8c0018; }
td.mark.none { background: var(--soft); color: var(--muted); }
td.mark a { color: inherit; text-decoration: none; display: block; }
.status.ok::before { content: "\\2714  "; color: #1a9850; }
.status.fail::before { content: "\\2718  "; color: #b00020; }
details > summary { cursor: pointer; list-style: revert; }
details > summary h2 { display: inline; border: none; }
details[open] > summary { margin-bottom: .6rem; border-bottom: 1px solid var(--line); }
ul.notes { font-size: .8rem; color: var(--muted); padding-left: 1.2rem; }
p.lead { margin: .35rem 0; }
.facts { color: var(--muted); font-size: .9rem; }
.geoauv-chart-box { margin: 1rem 0 1.4rem; }
.geoauv-chart-legend { display: flex; flex-wrap: wrap; justify-content: center;
  gap: .2rem 1.1rem; font-size: .85rem; margin-bottom: .2rem; }
.geoauv-swatch { display: inline-block; width: 24px; margin-right: .35rem;
  vertical-align: middle; border-top: 2px solid; }
.geoauv-chart-canvas { display: block; width: 100%; }
.geoauv-chart-readout { min-height: 1.5em; text-align: left; font-variant-numeric:
  tabular-nums; }
@media print { .geoauv-controls, nav.toc { display: none; } }
"""


def _e(s: Any) -> str:
    return html.escape(str(s), quote=True)


def _caption(c: str | None) -> str:
    return f"<caption>{_e(c)}</caption>" if c else ""


def _link(text: str, href: str | None) -> str:
    return _e(text) if href is None else f'<a href="{_e(_relative_href(href))}">{_e(text)}</a>'


def _cell(v: Any, tag: str = "td") -> str:
    if isinstance(v, Mark):
        cls = "mark " + ("none" if v.ok is None else "ok" if v.ok else "fail")
        title = f' title="{_e(v.title)}"' if v.title else ""
        return f'<{tag} class="{cls}"{title}>{_link(v.text, v.href)}</{tag}>'
    if isinstance(v, Link):
        title = f' title="{_e(v.title)}"' if v.title else ""
        return f"<{tag}{title}>{_link(v.text, v.href)}</{tag}>"
    if isinstance(v, Cell):
        title = f' title="{_e(v.title)}"' if v.title else ""
        return f"<{tag} class=\"src\"{title}>{_e(fmt(v.value))}</{tag}>"
    cls = ' class="num"' if _is_number(v) or isinstance(v, np.ndarray) else ""
    return f"<{tag}{cls}>{_e(fmt(v))}</{tag}>"


def _block(b: Any, viewer_html: str) -> str:
    if isinstance(b, str):
        b = Paragraph(b)
    if isinstance(b, Paragraph):
        return f"<p>{_e(b.text)}</p>"
    if isinstance(b, Link):
        title = f' title="{_e(b.title)}"' if b.title else ""
        return f"<p{title}>{_link(b.text, b.href)}</p>"
    if isinstance(b, Verdict):
        return f'<p class="verdict {"ok" if b.ok else "fail"}">{_e(b.text)}</p>'
    if isinstance(b, Notes):
        cap = f"<p class=\"geoauv-hint\">{_e(b.caption)}</p>" if b.caption else ""
        lis = "".join(f"<li>{_e(t)}</li>" for t in b.items)
        tag = "ol" if b.numbered else "ul"
        return f'{cap}<{tag} class="notes">{lis}</{tag}>'
    if isinstance(b, KeyValue):
        items = b.rows.items() if isinstance(b.rows, Mapping) else b.rows
        rows = []
        for row in items:
            key, value, *rest = row
            unit = rest[0] if rest else None
            cls = ' class="num"' if _is_number(value) else ""
            rows.append(f"<tr><th scope=\"row\">{_e(key)}</th>"
                        f"<td{cls}>{_e(fmt(value, unit))}</td></tr>")
        return f'<table class="kv">{_caption(b.caption)}<tbody>{"".join(rows)}</tbody></table>'
    if isinstance(b, Table):
        head = "".join(f'<th scope="col">{_e(h)}</th>' for h in b.header)
        body = "".join("<tr>" + "".join(_cell(v) for v in row) + "</tr>" for row in b.rows)
        return (f"<table>{_caption(b.caption)}<thead><tr>{head}</tr></thead>"
                f"<tbody>{body}</tbody></table>")
    if isinstance(b, Preformatted):
        pre = f"<pre>{_e(b.text)}</pre>"
        if not b.caption:
            return pre
        return f"<figure>{pre}<figcaption>{_e(b.caption)}</figcaption></figure>"
    if isinstance(b, Image):
        png = bytes(b.png)
        if not png.startswith(PNG_MAGIC):
            raise InputError(f"image {b.alt!r} is not PNG data")
        uri = "data:image/png;base64," + base64.b64encode(png).decode("ascii")
        cap = f"<figcaption>{_e(b.caption)}</figcaption>" if b.caption else ""
        return f'<figure><img src="{uri}" alt="{_e(b.alt)}">{cap}</figure>'
    if isinstance(b, Viewer):
        cap = f"<p class=\"geoauv-hint\">{_e(b.caption)}</p>" if b.caption else ""
        return viewer_html + cap
    if isinstance(b, Chart):
        cap = f"<figcaption>{_e(b.caption)}</figcaption>" if b.caption else ""
        return (f'<figure class="geoauv-chart-box"><div class="geoauv-chart" '
                f'data-chart="{int(b.index)}" role="img" aria-label="{_e(b.alt)}">'
                '<p class="geoauv-hint">This chart is drawn by JavaScript.</p></div>'
                f"{cap}</figure>")
    raise TypeError(f"unknown report block {type(b).__name__}")


def _section(sid: str, s: Section, viewer_html: str) -> str:
    blocks = "\n".join(_block(b, viewer_html) for b in s.blocks)
    if not s.collapsed:
        return f'<section id="{sid}">\n<h2>{_e(s.title)}</h2>\n{blocks}\n</section>'
    summary = f' <span class="geoauv-hint">{_e(s.summary)}</span>' if s.summary else ""
    return (f'<section id="{sid}">\n<details><summary><h2>{_e(s.title)}</h2>{summary}'
            f"</summary>\n{blocks}\n</details>\n</section>")


def _page(title: str, body: str, *, head_extra: str = "") -> str:
    return (
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
        f'<meta http-equiv="Content-Security-Policy" content="{_e(CSP)}">\n'
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        '<meta name="generator" content="geoauv">\n'
        '<link rel="icon" href="data:,">\n'
        f"<title>{_e(title)}</title>\n<style>{_CSS}</style>\n{head_extra}</head>\n"
        f"<body>\n<main>\n{body}\n</main>\n</body>\n</html>\n"
    )


def render_report(sections: Sequence[Section], viewer_data: Mapping[str, Any] | None, *,
                  title: str, subtitle: str | None = None, lead: Sequence[Any] = (),
                  charts: Mapping[str, Any] | None = None) -> str:
    """The whole report page as one self-contained HTML string.

    The view goes where a :class:`Viewer` block is, or into a final section
    "Motion in 3D".

    Parameters
    ----------
    sections : the report's sections, in order.
    viewer_data : the viewer's data object (see :func:`viewer_data` and ``viewer.js``),
        or None for a report without the 3D view.
    title : the page title.
    subtitle : an optional line under the title.
    lead : blocks shown under the title, before the contents (the first screen: a
        verdict, what the page is about).
    charts : the data object of the page's :class:`Chart` blocks
        (:meth:`geoauv.report.charts.ChartSet.to_json`), or None for none.

    Returns
    -------
    str
        The page.
    """
    sections = list(sections)
    has_slot = any(isinstance(b, Viewer) for s in sections for b in s.blocks)
    if viewer_data is not None and not has_slot:
        sections.append(Section("Motion in 3D", [Viewer(
            "Planned (dashed blue) and simulated (solid orange) motion in the NED frame, "
            "z down; the box is the vehicle at the current time.")]))
    if viewer_data is not None:
        viewer_html = ('<div id="geoauv-viewer" class="geoauv-viewer">'
                       "<p class=\"geoauv-hint\">The 3D view needs JavaScript.</p></div>")
    else:
        viewer_html = '<p class="geoauv-hint">No motion data for the 3D view.</p>'

    ids: list[str] = []
    parts = []
    for i, s in enumerate(sections, 1):
        sid = f"s{i}"
        ids.append(sid)
        parts.append(_section(sid, s, viewer_html))
    toc = ""
    if len(sections) > 1:
        items = "".join(f'<li><a href="#{sid}">{_e(s.title)}</a></li>'
                        for sid, s in zip(ids, sections, strict=True))
        toc = f'<nav class="toc" aria-label="contents"><ol>{items}</ol></nav>'
    sub = f"<p>{_e(subtitle)}</p>" if subtitle else ""
    first = "\n".join(_block(b, viewer_html) for b in lead)
    body = (f"<header><h1>{_e(title)}</h1>{sub}</header>\n{first}\n{toc}\n"
            + "\n".join(parts))
    if viewer_data is not None:
        body += ('\n<script type="application/json" id="geoauv-data">'
                 f"{embed_json(viewer_data)}</script>\n<script>\n{viewer_script()}\n</script>")
    if charts is not None:
        body += ('\n<script type="application/json" id="geoauv-charts">'
                 f"{embed_json(charts)}</script>\n<script>\n{charts_script()}\n</script>")
    return _page(title, body)


def _relative_href(href: str) -> str:
    parts = urlsplit(href)
    if parts.scheme or parts.netloc or href.startswith(("/", "\\")) or ":" in href.split("/")[0]:
        raise InputError(f"index links must be relative paths, got {href!r}")
    return quote(href, safe="/#?=&.-_~%")


def render_index(entries: Sequence[Mapping[str, Any]], *, title: str,
                 subtitle: str | None = None, lead: Sequence[Any] = ()) -> str:
    """A page linking to several reports with a one-line status each.

    Parameters
    ----------
    entries : each with ``href`` (a relative path, e.g. ``"odin-dive/report.html"``), and
        optionally ``title`` (default: the href), ``status`` (one line of text), ``ok``
        (``True``/``False`` marks the status with a tick or a cross) and ``description``.
    title : the page title.
    subtitle : an optional line under the title.
    lead : blocks shown between the title and the list (totals, date, version, the
        command line), any of the report blocks but :class:`Viewer`.

    Returns
    -------
    str
        The page.
    """
    items = []
    for entry in entries:
        href = _relative_href(str(entry["href"]))
        name = entry.get("title") or entry["href"]
        ok = entry.get("ok")
        cls = "status" + ("" if ok is None else " ok" if ok else " fail")
        status = entry.get("status")
        line = f'<div class="{cls}">{_e(status)}</div>' if status or ok is not None else ""
        desc = f"<div>{_e(entry['description'])}</div>" if entry.get("description") else ""
        items.append(f'<li><a href="{_e(href)}"><strong>{_e(name)}</strong></a>{desc}{line}</li>')
    sub = f"<p>{_e(subtitle)}</p>" if subtitle else ""
    first = "\n".join(_block(b, "") for b in lead)
    body = (f"<header><h1>{_e(title)}</h1>{sub}</header>\n{first}\n"
            f'<ul class="index">{"".join(items)}</ul>')
    return _page(title, body)


def write_html(path: str | os.PathLike[str], text: str) -> Path:
    """Write the page ``text`` (UTF-8) to ``path`` atomically (:func:`geoauv.io.write_text`).

    Parameters
    ----------
    path : the file to write.
    text : the page, from :func:`render_report` or :func:`render_index`.

    Returns
    -------
    Path
        ``path``.
    """
    return write_text(path, text)
