"""Describe a vehicle: a JSON-ready dict and a plain-text listing with provenance."""

from __future__ import annotations

import textwrap
from collections.abc import Iterable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .model import AXIS_NAMES, CommandMap, Thruster, Vehicle

__all__ = ["format_vehicle", "vehicle_hull", "vehicle_to_json"]

_WRENCH_ROWS = ("X", "Y", "Z", "K", "M", "N")
_WIDTH = 100


# --------------------------------------------------------------------------------------
# hull outline (for drawings)
# --------------------------------------------------------------------------------------
def vehicle_hull(v: Vehicle) -> tuple[str, tuple[float, ...]]:
    """A hull outline for drawings, from the vehicle's own data (no shape is stored).

    A vehicle whose rigid-body inertia is the same about every axis (within 2 %) is drawn
    as the sphere of its displaced volume, radius r = (3 V / (4 π))^(1/3) (ODIN:
    0.31 m); any other as the uniform box with its mass and principal inertia about the
    CG, J_x = m (b² + c²) / 12 and so on, i.e. a² = 6 (J_y + J_z − J_x) / m (BlueROV2
    Heavy: 0.39 × 0.42 × 0.23 m; the real frame is 0.46 × 0.58 × 0.25 m).

    Parameters
    ----------
    v : Vehicle
        The vehicle.

    Returns
    -------
    tuple
        ``("sphere", (radius,))`` or ``("box", (length x, width y, height z))``, m.
    """
    j = np.linalg.eigvalsh(np.asarray(v.inertia, dtype=float))
    diag = np.diag(np.asarray(v.inertia, dtype=float))
    volume = float(v.displaced_volume)
    radius = (3.0 * volume / (4.0 * np.pi)) ** (1.0 / 3.0) if volume > 0 else 0.0
    if float(j.max() - j.min()) <= 0.02 * float(j.max()) and radius > 0:
        return ("sphere", (float(radius),))
    m = float(v.mass)
    jx, jy, jz = (float(x) for x in diag)
    sq = np.array([jy + jz - jx, jx + jz - jy, jx + jy - jz]) * 6.0 / max(m, 1e-12)
    dims = np.sqrt(np.clip(sq, 0.0, None))
    if not np.all(dims > 0):
        side = 2.0 * radius if radius > 0 else 0.3
        dims = np.where(dims > 0, dims, side)
    return ("box", tuple(float(x) for x in dims))


# --------------------------------------------------------------------------------------
# JSON
# --------------------------------------------------------------------------------------
def _list(a: NDArray[np.float64]) -> Any:
    return np.asarray(a, dtype=float).tolist()


def _command_json(c: CommandMap) -> dict[str, Any]:
    out: dict[str, Any] = {
        "kind": c.kind,
        "unit": c.unit,
        "range": [float(c.command_range[0]), float(c.command_range[1])],
        "deadband": [float(c.deadband[0]), float(c.deadband[1])],
    }
    if c.kind == "table":
        out["command"] = [float(x) for x in c.command]
        out["thrust"] = [float(x) for x in c.thrust]
    else:
        out["coefficients"] = [float(x) for x in c.coefficients]
    return out


def _thruster_json(t: Thruster) -> dict[str, Any]:
    out: dict[str, Any] = {
        "name": t.name,
        "position": _list(t.position),
        "direction": _list(t.direction),
        "min": float(t.min_thrust),
        "max": float(t.max_thrust),
    }
    if t.command_map is not None:
        out["command"] = _command_json(t.command_map)
    return out


def vehicle_to_json(v: Vehicle) -> dict[str, Any]:
    """Every parameter of ``v`` (SI units) as plain JSON-serialisable Python objects.

    Parameters
    ----------
    v : Vehicle
        The vehicle.

    Returns
    -------
    dict
        Name, description, source file, environment, mass properties, the metric,
        damping, thrusters and provenance.
    """
    qd = v.quadratic_damping
    return {
        "name": v.name,
        "description": v.description,
        "source_file": v.source_file,
        "density": float(v.density),
        "gravity": float(v.gravity),
        "mass": float(v.mass),
        "weight": float(v.weight),
        "buoyancy": float(v.buoyancy),
        "displaced_volume": float(v.displaced_volume),
        "cg": _list(v.cg),
        "cb": _list(v.cb),
        "inertia": _list(v.inertia),
        "added_mass": _list(v.added_mass),
        "metric": _list(v.metric),
        "linear_damping": _list(v.linear_damping),
        "quadratic_damping": _list(qd.at_zero_speed()),
        "quadratic_damping_coefficients": _list(qd.coefficients),
        "quadratic_damping_tables": {
            AXIS_NAMES[axis]: {"speed": _list(s), "coefficient": _list(d)}
            for axis, (s, d) in sorted(qd.tables.items())
        },
        "thrusters": [_thruster_json(t) for t in v.thrusters],
        "thruster_matrix": _list(v.thruster_matrix),
        "provenance": {path: p.text() for path, p in sorted(v.provenance.items())},
    }


# --------------------------------------------------------------------------------------
# text
# --------------------------------------------------------------------------------------
def _num(x: float) -> str:
    x = float(x)
    return "0" if x == 0 else f"{x:.6g}"


def _vec(a: Iterable[float]) -> str:
    return "(" + ", ".join(_num(x) for x in a) + ")"


def _matrix(m: NDArray[np.float64], rows: Iterable[str] | None = None,
            cols: Iterable[str] | None = None, indent: str = "      ") -> list[str]:
    m = np.asarray(m, dtype=float)
    cells = [[_num(x) for x in row] for row in m]
    col_names = list(cols) if cols is not None else None
    width = max([len(c) for row in cells for c in row] + [len(c) for c in col_names or []])
    row_names = list(rows) if rows is not None else [""] * m.shape[0]
    lead = max(len(r) for r in row_names)
    out = []
    if col_names is not None:
        out.append(indent + " " * (lead + 1) + " ".join(c.rjust(width) for c in col_names))
    for name, row in zip(row_names, cells, strict=True):
        label = (name.ljust(lead) + " ") if lead else ""
        out.append(indent + label + " ".join(c.rjust(width) for c in row))
    return out


class _Writer:
    def __init__(self, v: Vehicle) -> None:
        self.v = v
        self.lines: list[str] = []
        self.shown: set[str] = set()

    def line(self, text: str = "") -> None:
        self.lines.append(text)

    def heading(self, text: str) -> None:
        self.line()
        self.line(text)
        self.line("-" * len(text))

    def param(self, label: str, value: str, unit: str, *paths: str) -> None:
        self.line(f"  {label:<34} {value} {unit}".rstrip())
        for path in paths:
            self.prov(path)

    def prov(self, path: str) -> None:
        """Provenance of ``path`` and of any entry below it (``path.*``)."""
        keys = [k for k in self.v.provenance
                if (k == path or k.startswith(path + ".")) and k not in self.shown]
        if not keys and path not in self.shown:
            self._wrap(f"[{path}] (no source given)")
        for key in sorted(keys):
            self.shown.add(key)
            self._wrap(f"[{key}] {self.v.provenance[key].text()}")

    def _wrap(self, text: str) -> None:
        self.lines.extend(textwrap.wrap(text, width=_WIDTH, initial_indent="      ",
                                        subsequent_indent="          ",
                                        break_long_words=False, break_on_hyphens=False))


def _command_text(c: CommandMap) -> list[str]:
    lo, hi = c.command_range
    head = f"command map: {c.kind}, command in {c.unit} on [{_num(lo)}, {_num(hi)}]"
    if c.deadband != (0.0, 0.0):
        head += f", deadband [{_num(c.deadband[0])}, {_num(c.deadband[1])}] {c.unit}"
    out = [head]
    if c.kind == "table":
        out.append(f"  command ({c.unit}): {_vec(c.command)}")
        out.append(f"  thrust (N):  {_vec(c.thrust)}")
    else:
        terms = " + ".join(f"{_num(a)} u^{k}" for k, a in enumerate(c.coefficients) if a != 0)
        out.append(f"  thrust (N) = {terms or '0'}  (u in {c.unit})")
    return out


def format_vehicle(v: Vehicle) -> str:
    """Every parameter of ``v`` with its unit and provenance, then the derived metric and
    thruster matrix.  Estimates are marked ESTIMATED with the reasoning.

    Parameters
    ----------
    v : Vehicle
        The vehicle.

    Returns
    -------
    str
        The text, one parameter a line.
    """
    w = _Writer(v)
    title = f"Vehicle {v.name}"
    w.line(title)
    w.line("=" * len(title))
    if v.description:
        w.lines.extend(textwrap.wrap(v.description, width=_WIDTH))
    if v.source_file:
        w.line(f"file: {v.source_file}")
    n_est = sum(p.estimated for p in v.provenance.values())
    w.line(f"Units SI, body frame NED (x forward, y starboard, z down), docs/conventions.md. "
           f"{n_est} entries are ESTIMATED.")
    w.line("Each value is followed by [field path] and where it comes from; ESTIMATED marks an "
           "estimate and its reasoning, derived a value computed from others.")

    w.heading("Environment")
    w.param("density rho", _num(v.density), "kg/m^3", "environment.density")
    w.param("gravity g", _num(v.gravity), "m/s^2", "environment.gravity")

    w.heading("Rigid body")
    w.param("mass m", _num(v.mass), "kg", "rigid_body.mass")
    w.param("weight W", _num(v.weight), "N", "rigid_body.weight")
    w.param("buoyancy B", _num(v.buoyancy), "N", "rigid_body.buoyancy")
    w.param("displaced volume V = B/(rho g)", _num(v.displaced_volume), "m^3",
            "rigid_body.displaced_volume")
    net = v.weight - v.buoyancy
    state = ("positively buoyant (rises)" if net < 0 else
             "negatively buoyant (sinks)" if net > 0 else "neutral")
    w.param("W - B (derived)", _num(net), f"N, {state}")
    w.param("centre of gravity r_G", _vec(v.cg), "m", "rigid_body.cg")
    w.param("centre of buoyancy r_B", _vec(v.cb), "m", "rigid_body.cb")
    w.param("inertia J about the CG", "", "kg m^2")
    w.lines.extend(_matrix(v.inertia))
    w.prov("rigid_body.inertia")

    w.heading("Added mass M_A")
    w.param("M_A (6x6, rows/cols surge..yaw)", "", "kg | kg m | kg m^2 by block")
    w.lines.extend(_matrix(v.added_mass, AXIS_NAMES, AXIS_NAMES))
    w.prov("added_mass")

    w.heading("Damping")
    w.param("linear D_L (6x6), wrench -D_L xi", "",
            "N s/m | N s | N m s/rad by block")
    w.lines.extend(_matrix(v.linear_damping, AXIS_NAMES, AXIS_NAMES))
    w.prov("damping.linear")
    qd = v.quadratic_damping
    w.param("quadratic D_i, force D_i v_i |v_i|", _vec(qd.coefficients),
            "kg/m (surge, sway, heave), kg m^2 (roll, pitch, yaw)", "damping.quadratic")
    if qd.tables:
        w.line("  speed tables (they replace the coefficient above for their axis; "
               "held constant beyond the ends):")
    for axis, (s, d) in sorted(qd.tables.items()):
        rot = axis >= 3
        w.param(f"  {AXIS_NAMES[axis]} speed", _vec(s), "rad/s" if rot else "m/s")
        w.param(f"  {AXIS_NAMES[axis]} D", _vec(d), "kg m^2" if rot else "kg/m",
                f"damping.quadratic_table.{AXIS_NAMES[axis]}")
    w.param("quadratic D at zero speed", _vec(qd.at_zero_speed()), "(as above)")

    w.heading(f"Thrusters ({v.n_thrusters}, numbered from 1)")
    for k, t in enumerate(v.thrusters, start=1):
        w.line(f"  {k}. {t.name}")
        w.param("    position p", _vec(t.position), "m", f"thrusters.{t.name}.position")
        w.param("    direction d (unit)", _vec(t.direction), "",
                f"thrusters.{t.name}.direction")
        w.param("    min thrust", _num(t.min_thrust), "N", f"thrusters.{t.name}.min")
        w.param("    max thrust", _num(t.max_thrust), "N", f"thrusters.{t.name}.max")
        if t.command_map is not None:
            for text in _command_text(t.command_map):
                w.line("    " + text)
            w.prov(f"thrusters.{t.name}.command")

    w.heading("Derived")
    w.line("  kinetic-energy metric G = M_RB + M_A (seed Eqs. 2.43-2.48), "
           "M_RB = [[m I, -m hat(r_G)], [m hat(r_G), J_O]]:")
    w.lines.extend(_matrix(v.metric, AXIS_NAMES, AXIS_NAMES))
    eig = np.linalg.eigvalsh(v.metric)
    w.line(f"  eigenvalues of G: {_vec(eig)}")
    if v.n_thrusters:
        b = v.thruster_matrix
        w.line(f"  thruster matrix B (6 x {v.n_thrusters}), column k = (d_k, p_k x d_k), "
               f"rank {np.linalg.matrix_rank(b)}:")
        w.lines.extend(_matrix(np.round(b, 12), _WRENCH_ROWS, [t.name for t in v.thrusters]))
        lo, hi = v.thrust_limits
        w.line(f"  thrust limits min {_vec(lo)} N, max {_vec(hi)} N")

    rest = sorted(set(v.provenance) - w.shown)
    if rest:
        w.heading("Other provenance entries")
        for key in rest:
            w.prov(key)
    return "\n".join(w.lines) + "\n"
