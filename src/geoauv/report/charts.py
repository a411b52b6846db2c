"""The time plots of a report page, drawn by the browser (``charts.js``, package data).

A report shows the pose, the control wrench and the thrusters against time.  Drawing
them as PNG files with matplotlib costs about 0.2 CPU-s each, most of a warm demo
(issue 20); the page instead carries the data, thinned to what a panel can show, and
``charts.js`` draws it on a canvas when the page is opened (with a cursor that reads the
values off).  The PNG files stay available (``--figures essential|all``,
:mod:`geoauv.report.figures`) for print and papers; both follow the same conventions:

- planned and simulated (or requested and produced) on the same axes, planned dashed
  blue, simulated or produced solid orange, what the inputs cannot give dotted red;
- the boundaries between the plan's motions dotted, numbered on top;
- a quantity that does not move is given a minimum span (1 cm, 0.1°, 0.01 N), and
  values below the display resolution (:mod:`geoauv._display`) are 0;
- angles unwrapped (no jumps at ±180°).

This module builds the data object ``charts.js`` reads (its format is at the top of
``charts.js``); it needs numpy only.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._display import shown
from ..errors import InputError

__all__ = ["MAX_POINTS", "MIN_SPAN_ANGLE", "MIN_SPAN_FORCE", "MIN_SPAN_POSITION", "POSE_LABELS",
           "WRENCH_LABELS", "ChartSet", "checked_rows", "evenly_spaced", "pose_chart",
           "signed_use", "thruster_chart", "thruster_steps", "unwrap_degrees", "wrench_chart"]

Array = NDArray[np.float64]

#: smallest y span drawn for a position (m), an angle (deg) and a force or moment (N, N·m)
MIN_SPAN_POSITION = 0.01
MIN_SPAN_ANGLE = 0.1
MIN_SPAN_FORCE = 0.01

#: the panels' labels (the PNG figures use the same)
WRENCH_LABELS = ("σ1 surge force (N)", "σ2 sway force (N)", "σ3 heave force (N)",
                 "σ4 roll moment (N·m)", "σ5 pitch moment (N·m)", "σ6 yaw moment (N·m)")
POSE_LABELS = ("x north (m)", "y east (m)", "z down (m)", "φ roll (°)", "θ pitch (°)",
               "ψ yaw (°)")

#: a series is thinned to about this many points (a panel is 400–1,000 px wide)
MAX_POINTS = 600

PLANNED = "#1f6fd1"
SIMULATED = "#ee7d11"
GOAL = "#1a9850"
LIMIT = "#d62728"
#: matplotlib's "tab10" colours, so that a thruster has the same colour as on the PNG
THRUSTER_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b",
                    "#e377c2", "#7f7f7f", "#bcbd22", "#17becf")


def unwrap_degrees(angles: Any) -> Array:
    """Angles (deg) along the first axis without jumps of 360° (e.g. yaw through ±180°).

    Parameters
    ----------
    angles : (n,) or (n, k) angles in degrees.

    Returns
    -------
    numpy.ndarray
        The unwrapped angles, same shape.
    """
    a = np.asarray(angles, dtype=float)
    return np.degrees(np.unwrap(np.radians(a), axis=0))


def signed_use(u: Any, lo: Any, hi: Any) -> Array:
    """Thrust as a signed percentage of the limit on its side (±100 % = at the limit;
    NaN where that side has no finite limit).

    Parameters
    ----------
    u : (n_t, n) thrust (N).
    lo, hi : (n,) the lower and upper limits (N).

    Returns
    -------
    numpy.ndarray
        (n_t, n) percent.
    """
    u = np.asarray(u, dtype=float)
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        pos = np.where(np.isfinite(hi) & (hi > 0), 100.0 * u / hi, np.nan)
        neg = np.where(np.isfinite(lo) & (lo < 0), 100.0 * u / np.abs(lo), np.nan)
    return np.where(u >= 0, pos, neg)


def evenly_spaced(n: int, limit: int) -> NDArray[np.intp]:
    """Indices of every k-th of ``n`` samples, first and last kept, k the smallest that
    leaves at most about ``limit`` (all of them when ``n <= limit``).

    Parameters
    ----------
    n : the number of samples.
    limit : about how many to keep.

    Returns
    -------
    numpy.ndarray
        The kept indices, increasing.
    """
    if n <= limit:
        return np.arange(n)
    return np.unique(np.append(np.arange(0, n, int(np.ceil(n / limit))), n - 1))


def _steps(t: Array, values: Array, limit: int) -> NDArray[np.intp]:
    """The rows of a piecewise-constant ``values`` (held from ``t[i]`` to ``t[i + 1]``)
    where some column changes, first and last kept; thinned evenly beyond ``limit``."""
    n = t.shape[0]
    if n == 0:
        return np.arange(0)
    change = np.ones(n, dtype=bool)
    if n > 1:
        change[1:] = np.any(values[1:] != values[:-1], axis=1)
        change[-1] = True
    idx = np.flatnonzero(change)
    return idx[evenly_spaced(idx.size, limit)]


def checked_rows(values: Any, width: int | None, name: str) -> Array:
    """``values`` as an (n, width) float array (one row of width accepted as n = 1).

    Parameters
    ----------
    values : the array.
    width : the number of columns (None: any).
    name : the argument's name, for the error.

    Returns
    -------
    numpy.ndarray
        The array.

    Raises
    ------
    InputError
        Another shape.
    """
    a = np.asarray(values, dtype=float)
    if a.ndim == 1 and width is not None and a.shape[0] == width:
        a = a[None, :]
    if a.ndim != 2 or (width is not None and a.shape[1] != width):
        raise InputError(f"{name}: expected an array of shape (n, {width}), found {a.shape}")
    return a


def _times(t: Any, name: str) -> Array:
    a = np.asarray(t, dtype=float)
    if a.ndim != 1:
        raise InputError(f"{name}: expected a vector of times (s), found shape {a.shape}")
    return a


def _column(a: Array, digits: int = 6) -> Array:
    """One series for the JSON, rounded (NaN and infinities are written as null, a gap:
    :func:`geoauv.report.html.embed_json` converts the array as a whole)."""
    return np.round(np.asarray(a, dtype=float), digits)


def _legend(name: str, colour: str, *, dash: Sequence[float] = (), step: bool = False,
            marker: str | None = None) -> dict[str, Any]:
    return {"name": name, "colour": colour, "dash": list(dash), "step": step,
            "marker": marker}


class ChartSet:
    """The charts of one page and the time vectors they share (the data object of
    ``charts.js``)."""

    def __init__(self) -> None:
        self.times: dict[str, Array] = {}
        self.charts: list[dict[str, Any]] = []

    def time(self, t: Array) -> str:
        """Add a time vector the charts' series refer to by name.

        Parameters
        ----------
        t : (n,) s (rounded to 0.1 ms).

        Returns
        -------
        str
            Its name in ``times``.
        """
        name = f"t{len(self.times)}"
        self.times[name] = np.round(np.asarray(t, dtype=float), 4)
        return name

    def add(self, chart: dict[str, Any]) -> int:
        """Add a chart.

        Parameters
        ----------
        chart : the chart's data (the format at the top of ``charts.js``).

        Returns
        -------
        int
            Its index (the ``data-chart`` of its place in the page).
        """
        self.charts.append(chart)
        return len(self.charts) - 1

    def to_json(self) -> dict[str, Any]:
        """The data object.

        Returns
        -------
        dict
            ``{"times": ..., "charts": [...]}``.
        """
        return {"times": self.times, "charts": self.charts}


def _chart(title: str, columns: int, t_end: float, segments: Sequence[float] | None,
           legend: list[dict[str, Any]], panels: list[dict[str, Any]],
           notes: Sequence[str] = ()) -> dict[str, Any]:
    seg = [float(x) for x in segments] if segments is not None and len(segments) >= 2 else None
    return {"title": title, "columns": columns, "t_end": float(t_end), "segments": seg,
            "legend": legend, "notes": list(notes), "panels": panels}


def _panel(label: str, unit: str, min_span: float, series: list[dict[str, Any]], *,
           points: Sequence[dict[str, Any]] = (), rules: Sequence[dict[str, Any]] = (),
           range_: Sequence[float] | None = None) -> dict[str, Any]:
    return {"label": label, "unit": unit, "min_span": float(min_span),
            "range": None if range_ is None else [float(x) for x in range_],
            "series": series, "points": list(points), "rules": list(rules)}


def pose_chart(charts: ChartSet, t_plan: Any, plan_pose6: Any, t_sim: Any, sim_pose6: Any,
               *, segments: Sequence[float] | None = None,
               goal: Sequence[float] | None = None) -> int:
    """Add the pose chart: x, y, z (m) and φ, θ, ψ (°) against time, planned dashed,
    simulated solid, the goal a star at the end.

    Parameters
    ----------
    charts : the page's charts.
    t_plan : (n,) s.
    plan_pose6 : (n, 6) the planned pose (m, °).
    t_sim : (m,) s.
    sim_pose6 : (m, 6) the simulated pose (m, °).
    segments : the motion boundary times (s).
    goal : the goal pose (x, y, z m, φ, θ, ψ °).

    Returns
    -------
    int
        The chart's index.
    """
    tp, ts = _times(t_plan, "t_plan"), _times(t_sim, "t_sim")
    pp = checked_rows(plan_pose6, 6, "plan_pose6").copy()
    sp = checked_rows(sim_pose6, 6, "sim_pose6").copy()
    if pp.shape[0] != tp.shape[0] or sp.shape[0] != ts.shape[0]:
        raise InputError("pose chart: expected one pose per time, found "
                         f"{pp.shape[0]} poses at {tp.shape[0]} and {sp.shape[0]} at "
                         f"{ts.shape[0]} times")
    for a in (pp, sp):
        a[:, 3:] = unwrap_degrees(a[:, 3:])
        a[:, :3], a[:, 3:] = shown(a[:, :3], "m"), shown(a[:, 3:], "°")
    ip, is_ = evenly_spaced(tp.size, MAX_POINTS), evenly_spaced(ts.size, MAX_POINTS)
    kp, ks = charts.time(tp[ip]), charts.time(ts[is_])
    t_end = float(max(tp[-1] if tp.size else 0.0, ts[-1] if ts.size else 0.0))
    legend = [_legend("planned", PLANNED, dash=(6, 4)), _legend("simulated", SIMULATED)]
    if goal is not None:
        legend.append(_legend("goal", GOAL, marker="star"))
    panels = []
    for i in range(6):
        points = []
        if goal is not None:
            g = float(goal[i])
            if i >= 3 and sp.size:               # the goal angle on the unwrapped branch
                g += 360.0 * round((sp[-1, i] - g) / 360.0)
            points.append({"k": 2, "t": t_end, "y": g})
        panels.append(_panel(POSE_LABELS[i], "m" if i < 3 else "°",
                             MIN_SPAN_POSITION if i < 3 else MIN_SPAN_ANGLE,
                             [{"k": 0, "t": kp, "y": _column(pp[ip, i])},
                              {"k": 1, "t": ks, "y": _column(sp[is_, i])}], points=points))
    return charts.add(_chart("Pose (NED, ZYX Euler angles)", 2, t_end, segments, legend,
                             panels))


def wrench_chart(charts: ChartSet, t: Any, planned_wrench: Any, applied_wrench: Any = None,
                 *, t_applied: Any = None, unattainable: Any = None,
                 segments: Sequence[float] | None = None) -> int:
    """Add the wrench chart: σ1..σ6 against time, planned, produced by the thrusters
    (steps) and the part the inputs cannot give.

    Parameters
    ----------
    charts : the page's charts.
    t : (n,) s.
    planned_wrench : (n, 6) N, N·m.
    applied_wrench : (m, 6) the wrench the thrusters give, held from each of
        ``t_applied`` (default ``t``) to the next.
    t_applied : (m,) s.
    unattainable : (n, 6) at ``t``, the part of the planned wrench the inputs cannot give.
    segments : the motion boundary times (s).

    Returns
    -------
    int
        The chart's index.
    """
    tt = _times(t, "t")
    wp = shown(checked_rows(planned_wrench, 6, "planned_wrench"), "N")
    if wp.shape[0] != tt.shape[0]:
        raise InputError(f"planned_wrench: expected {tt.shape[0]} rows (one per time), "
                         f"found {wp.shape[0]}")
    legend = [_legend("planned", PLANNED)]
    ip = evenly_spaced(tt.size, MAX_POINTS)
    kp = charts.time(tt[ip])
    columns: list[list[dict[str, Any]]] = [[{"k": 0, "t": kp, "y": _column(wp[ip, i])}]
                                           for i in range(6)]
    t_end = float(tt[-1]) if tt.size else 0.0
    if applied_wrench is not None:
        wa = shown(checked_rows(applied_wrench, 6, "applied_wrench"), "N")
        ta = tt if t_applied is None else _times(t_applied, "t_applied")
        if wa.shape[0] != ta.shape[0]:
            raise InputError(f"applied_wrench: expected {ta.shape[0]} rows (one per time), "
                             f"found {wa.shape[0]}")
        ia = _steps(ta, wa, MAX_POINTS)
        ka = charts.time(ta[ia])
        legend.append(_legend("produced by the thrusters", SIMULATED, step=True))
        for i in range(6):
            columns[i].append({"k": len(legend) - 1, "t": ka, "y": _column(wa[ia, i])})
        t_end = max(t_end, float(ta[-1]) if ta.size else 0.0)
    if unattainable is not None:
        un = shown(checked_rows(unattainable, 6, "unattainable"), "N")
        if un.shape[0] != tt.shape[0]:
            raise InputError(f"unattainable: expected {tt.shape[0]} rows (one per time), "
                             f"found {un.shape[0]}")
        legend.append(_legend("not producible by the inputs", LIMIT, dash=(1.5, 2.5)))
        for i in range(6):
            columns[i].append({"k": len(legend) - 1, "t": kp, "y": _column(un[ip, i])})
    panels = [_panel(WRENCH_LABELS[i], "N" if i < 3 else "N·m", MIN_SPAN_FORCE, columns[i])
              for i in range(6)]
    return charts.add(_chart("Control wrench (body frame)", 2, t_end, segments, legend,
                             panels))


def thruster_steps(t: Any, forces: Any, limits: Any, names: Sequence[str], commands: Any,
                   t_end: float | None) -> tuple[Array, Array, Array, Array, Array | None]:
    """The thruster plots' inputs checked: times, forces (n_t, n), the lower and upper
    limits (n,) and the commands, without a last row that starts at ``t_end`` (it holds
    for no time, and drawn it would drop every trace at the last instant).

    Parameters
    ----------
    t, forces, limits, names, commands, t_end : as :func:`thruster_chart`.

    Returns
    -------
    tuple
        ``(t, forces, lower, upper, commands or None)``.
    """
    tt = _times(t, "t")
    u = checked_rows(forces, None, "forces")
    n = u.shape[1]
    if len(names) != n:
        raise InputError(f"names: expected {n} names, found {len(names)}")
    if u.shape[0] != tt.shape[0]:
        raise InputError(f"forces: expected {tt.shape[0]} rows (one per time), found {u.shape[0]}")
    lo, hi = (np.broadcast_to(np.asarray(x, dtype=float), (n,)) for x in limits)
    cmd = None if commands is None else checked_rows(commands, n, "commands")
    if t_end is not None and tt.size > 1 and t_end <= tt[-1]:
        tt, u = tt[:-1], u[:-1]
        cmd = None if cmd is None else cmd[:-1]
    return tt, u, lo, hi, cmd


def thruster_chart(charts: ChartSet, t: Any, forces: Any, limits: Any, names: Sequence[str],
                   commands: Any = None, *, command_unit: str = "",
                   command_ranges: Sequence[tuple[float, float] | None] | None = None,
                   failed: Sequence[int] = (), segments: Sequence[float] | None = None,
                   t_end: float | None = None) -> int:
    """Add the thruster chart: every working, used thruster's thrust as a share of its
    limit, its thrust (N) with the limits and its command, against time (steps).

    Parameters
    ----------
    charts : the page's charts.
    t : (n_t,) s, step start times.
    forces : (n_t, n) N, each row held until the next time (the last until ``t_end``).
    limits : (min (n,), max (n,)) N; infinite bounds are not drawn.
    names : n thruster names.
    commands : optional (n_t, n) commands (NaN for a thruster without a map).
    command_unit : the unit of ``commands``.
    command_ranges : per thruster, the command range, or None.
    failed : 0-based indices of the failed thrusters (listed, not drawn).
    segments : the motion boundary times (s).
    t_end : s, the end of the last step.

    Returns
    -------
    int
        The chart's index.
    """
    tt, u, lo, hi, cmd = thruster_steps(t, forces, limits, names, commands, t_end)
    n = u.shape[1]
    end = float(t_end) if t_end is not None else (float(tt[-1]) if tt.size else 0.0)
    u = shown(u, "N")
    bad = {int(k) for k in failed}
    idle = [k for k in range(n) if k not in bad and not np.any(u[:, k] != 0.0)]
    active = [k for k in range(n) if k not in bad and k not in idle]
    use = signed_use(u, lo, hi)
    both = u if cmd is None else np.hstack([u, np.nan_to_num(cmd, nan=0.0)])
    idx = _steps(tt, both, MAX_POINTS)
    kt = charts.time(tt[idx])
    legend, use_s, thrust_s, cmd_s = [], [], [], []
    for k in active:
        text = f"{names[k]} (peak {float(np.max(np.abs(u[:, k]))):.3g} N"
        if np.any(np.isfinite(use[:, k])):
            text += f", {float(np.nanmax(np.abs(use[:, k]))):.0f} %"
        legend.append(_legend(text + ")", THRUSTER_COLOURS[k % len(THRUSTER_COLOURS)],
                              step=True))
        key = len(legend) - 1
        if np.any(np.isfinite(use[:, k])):
            use_s.append({"k": key, "t": kt, "y": _column(use[idx, k], 3)})
        thrust_s.append({"k": key, "t": kt, "y": _column(u[idx, k])})
        if cmd is not None and np.any(np.isfinite(cmd[:, k])):
            cmd_s.append({"k": key, "t": kt, "y": _column(cmd[idx, k])})
    limit_rules = [{"y": b, "colour": LIMIT} for b in
                   sorted({float(x) for k in active for x in (lo[k], hi[k]) if np.isfinite(x)})]
    panels = [_panel("use of limit (%; ±100 % = at the limit)", "%", 1.0, use_s,
                     rules=[{"y": -100.0, "colour": LIMIT}, {"y": 100.0, "colour": LIMIT}],
                     range_=(-115.0, 115.0)),
              _panel("thrust (N)", "N", MIN_SPAN_FORCE, thrust_s, rules=limit_rules)]
    if cmd_s:
        unit = command_unit or "command"
        ranges = sorted({float(b) for k in active
                         for b in ((command_ranges[k] or ()) if command_ranges else ())})
        panels.append(_panel(f"command ({unit})", unit, 0.0, cmd_s,
                             rules=[{"y": b, "colour": LIMIT} for b in ranges]))
    notes = [f"{names[k]} failed" for k in sorted(bad)]
    if idle:
        notes.append("idle (0 N): " + ", ".join(names[k] for k in idle))
    return charts.add(_chart("Thrusters", 1, end, segments, legend, panels, notes))
