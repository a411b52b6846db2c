"""The vehicle section of a report: one table of values with units, the thruster table,
the layout figure and the footnotes of their provenance, each source cited once.

Every provenance text of a vehicle names the document it comes from ("von Benzon et
al. 2022, J. Mar. Sci. Eng. 10(12):1898, doi:…, Table A1: …"); most name the same one
or two documents.  :func:`cited_works` lists each document once (S1, S2, …) and
:func:`short_provenance` writes a value's provenance with the document as its number
("S1, Table A1: …"), so a page shows a citation once instead of in every footnote.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .html import Cell, Image, KeyValue, Notes, Table, fmt

__all__ = ["cited_works", "short_provenance", "vehicle_blocks", "vehicle_summary"]

#: where a citation's locator starts: ", Table A1", ", Eq. 5.46", ", App. B.3", …
_LOCATOR = re.compile(r",\s*(?:Table|Tab\.|Eqs?\.|App\.|Appendix|[Ss]ec\.|[Ss]ection|Fig\.|"
                      r"footnote|p\.|pp\.|[Cc]h\.|Chapter)\b")


def _work(source: str) -> str:
    """The document a source text cites: the text before its first locator (or before
    ": " when it has none)."""
    m = _LOCATOR.search(source)
    if m is not None:
        return source[:m.start()].strip()
    return source.split(": ", 1)[0].strip()


def cited_works(provenance: Mapping[str, Any]) -> list[str]:
    """The documents the ``source`` fields cite, each once, in the order of first use.

    Parameters
    ----------
    provenance : dotted field path → :class:`~geoauv.vehicle.model.Provenance`.

    Returns
    -------
    list of str
        The citations (S1 is the first).
    """
    works: list[str] = []
    for key in sorted(provenance):
        src = getattr(provenance[key], "source", "") or ""
        if src:
            w = _work(src)
            if w and w not in works:
                works.append(w)
    return works


def short_provenance(p: Any, works: Sequence[str]) -> str:
    """A value's provenance with each cited document written as its number ("S1").

    Parameters
    ----------
    p : a :class:`~geoauv.vehicle.model.Provenance`.
    works : :func:`cited_works` of the vehicle.

    Returns
    -------
    str
        "S1, App. B.3: …", "derived: … (S1, Table A1) …", "ESTIMATED: … [S1, …]".
    """
    def short(text: str) -> str:
        for k, w in sorted(enumerate(works, 1), key=lambda kw: -len(kw[1])):
            text = text.replace(w, f"S{k}")
        return text

    src = short(p.source) if p.source else ""
    if p.estimated:
        return f"ESTIMATED: {short(p.how)}" + (f" [{src}]" if src else "")
    if p.derived:
        return f"derived: {short(p.how)}" + (f" [{src}]" if src else "")
    return src or "(no source given)"


def vehicle_summary(v: Any, failed: Sequence[int]) -> str:
    """One line for the collapsed vehicle section: thrusters, failures, how many values
    are cited, derived and estimated.

    Parameters
    ----------
    v : the vehicle.
    failed : 0-based indices of the failed thrusters.

    Returns
    -------
    str
        The line.
    """
    prov = v.provenance
    est = sum(bool(p.estimated) for p in prov.values())
    der = sum(bool(p.derived) and not p.estimated for p in prov.values())
    names = [v.thrusters[k].name for k in failed if 0 <= k < v.n_thrusters]
    return (f"{v.name}: {v.n_thrusters} thrusters"
            + (f" ({', '.join(names)} failed)" if names else "")
            + f"; {len(prov)} values with their source: {len(prov) - est - der} cited, "
              f"{der} derived, {est} estimated")


def vehicle_blocks(v: Any, failed: Sequence[int], description: str | None,
                   source_file: str | None, images: Mapping[str, bytes]) -> list[Any]:
    """The blocks of the vehicle section.

    Parameters
    ----------
    v : the vehicle.
    failed : 0-based indices of the failed thrusters.
    description : the vehicle's description, or None.
    source_file : the vehicle file, None for a built-in preset.
    images : the report's figures by file name (``layout.png`` is shown when present).

    Returns
    -------
    list
        KeyValue, the parameter and thruster tables, the layout figure, the sources
        (each document once) and the numbered footnotes.
    """
    from ..vehicle.describe import vehicle_hull
    from ..vehicle.model import AXIS_NAMES

    prov = dict(v.provenance)
    works = cited_works(prov)
    notes: list[str] = []
    used: set[str] = set()

    def src(*paths: str) -> Cell:
        keys = [k for k in sorted(prov) if any(k == p or k.startswith(p + ".") for p in paths)]
        used.update(keys)
        nums: list[int] = []
        for k in keys:
            text = short_provenance(prov[k], works)
            if text not in notes:
                notes.append(text)
            n = notes.index(text) + 1
            if n not in nums:
                nums.append(n)
        est = any(prov[k].estimated for k in keys)
        label = (", ".join(f"[{n}]" for n in nums) or "—") + (" est." if est else "")
        return Cell(label, title=" | ".join(dict.fromkeys(
            short_provenance(prov[k], works) for k in keys)) or None)

    net = v.weight - v.buoyancy
    rows: list[list[Any]] = [
        ["density ρ", v.density, "kg/m³", src("environment.density")],
        ["gravity g", v.gravity, "m/s²", src("environment.gravity")],
        ["mass m", v.mass, "kg", src("rigid_body.mass")],
        ["weight W", v.weight, "N", src("rigid_body.weight")],
        ["buoyancy B", v.buoyancy, "N", src("rigid_body.buoyancy")],
        ["W − B", net, "N " + ("(rises)" if net < 0 else "(sinks)" if net > 0 else "(neutral)"),
         Cell("derived")],
        ["displaced volume V", v.displaced_volume, "m³", src("rigid_body.displaced_volume")],
        ["centre of gravity r_G", np.asarray(v.cg), "m", src("rigid_body.cg")],
        ["centre of buoyancy r_B", np.asarray(v.cb), "m", src("rigid_body.cb")],
        ["inertia J (diagonal)", np.diag(v.inertia), "kg·m²", src("rigid_body.inertia")],
        ["added mass (diagonal)", np.diag(v.added_mass), "kg ×3, kg·m² ×3", src("added_mass")],
        ["linear damping (diagonal)", np.diag(v.linear_damping), "N·s/m ×3, N·m·s ×3",
         src("damping.linear")],
        ["quadratic damping at 0 speed", np.asarray(v.quadratic_damping.at_zero_speed()),
         "kg/m ×3, kg·m² ×3", src("damping.quadratic")],
    ]
    qd = v.quadratic_damping
    for axis, (speed, coef) in sorted(qd.tables.items()):
        name = AXIS_NAMES[axis]
        rot = axis >= 3
        speeds = np.degrees(np.asarray(speed, dtype=float)) if rot else np.asarray(speed)
        rows.append([f"{name} drag table: D at speeds {fmt(list(speeds))} "
                     + ("°/s" if rot else "m/s"), np.asarray(coef), "kg·m²" if rot else "kg/m",
                     src(f"damping.quadratic_table.{name}")])
    kind, dims = vehicle_hull(v)
    bad = set(failed)
    th_rows = []
    for k, th in enumerate(v.thrusters):
        cm = th.command_map
        th_rows.append([k + 1, th.name, "failed" if k in bad else "working",
                        np.asarray(th.position), np.asarray(th.direction),
                        f"{fmt(th.min_thrust)} … {fmt(th.max_thrust)}",
                        "—" if cm is None else
                        f"{cm.kind}, {fmt(cm.command_range[0])} … {fmt(cm.command_range[1])} "
                        f"{cm.unit}",
                        src(f"thrusters.{th.name}")])
    rest = sorted(set(prov) - used)
    if rest:
        rows.append(["other entries: " + ", ".join(rest), "", "", src(*rest)])
    hull_text = (f"sphere of radius {fmt(dims[0], 'm', 3)} (the displaced volume)"
                 if kind == "sphere" else
                 "box " + " × ".join(fmt(d, None, 3) for d in dims)
                 + " m (uniform box with the vehicle's mass and inertia)")
    blocks: list[Any] = [
        KeyValue([("name", v.name), ("description", description or "—"),
                  ("file", source_file or "built-in preset"),
                  ("drawn as", hull_text)]),
        Table(["parameter", "value", "unit", "source"], rows,
              caption="Parameters (SI, body frame NED; hover a note number for its text)"),
        Table(["#", "name", "status", "position (m)", "direction", "thrust range (N)",
               "command map", "source"], th_rows, caption="Thrusters"),
    ]
    if "layout.png" in images:
        blocks.append(Image(images["layout.png"], alt="thruster layout",
                            caption="Thruster positions and directions seen from above and "
                                    "from starboard; failed thrusters crossed out in red."))
    if works:
        blocks.append(Notes([f"S{k}: {w}" for k, w in enumerate(works, 1)],
                            caption="Sources (cited once; the notes refer to them as S1, "
                                    "S2, …)", numbered=False))
    if notes:
        blocks.append(Notes(notes, caption="Notes (est. marks estimated values)"))
    return blocks
