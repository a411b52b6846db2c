"""PNG figures of a mission run (matplotlib, Agg canvas; the only module importing it).

Every function draws on a :class:`matplotlib.figure.Figure` attached to an Agg canvas
(no pyplot, no global state of matplotlib's) and returns the PNG file as bytes, ready
for :class:`geoauv.report.html.Image`.  Units follow docs/conventions.md: N and N·m for
wrenches, m and degrees for poses, N for thrust; the earth frame is NED (z down), so
the 3D plot has its z axis inverted.

Drawing is most of what a report costs, and most of a figure's drawing is building axes
and their ticks, so the time plots keep their figure: the first call builds the axes,
labels and tick objects, later calls of the same kind remove what the previous call drew
and draw the new data on the same axes (:func:`_reused`).  The layouts are fixed
(``subplots_adjust`` with margins chosen per figure), not matplotlib's constrained
layout, which cost seconds per multi-panel figure; axes show few ticks (four to six).
Conventions shared by the time plots:

- planned and simulated (or requested and produced) are drawn on the same axes;
- the boundaries between the plan's motions are dotted vertical lines, numbered on top;
- an axis whose quantity does not move is given a fixed minimum span (1 cm, 0.1°,
  0.01 N), so floating-point noise is drawn as the flat line it is, and values below
  the display resolution (:mod:`geoauv._display`) are drawn as 0;
- angles are unwrapped (no jumps at ±180°).
"""

from __future__ import annotations

import io
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._optional import require
from ..errors import InputError
from .charts import (
    MIN_SPAN_ANGLE,
    MIN_SPAN_FORCE,
    MIN_SPAN_POSITION,
    POSE_LABELS,
    WRENCH_LABELS,
    checked_rows,
    evenly_spaced,
    signed_use,
    thruster_steps,
    unwrap_degrees,
)

__all__ = ["MIN_SPAN_ANGLE", "MIN_SPAN_FORCE", "MIN_SPAN_POSITION", "montecarlo_figure",
           "path3d_figure", "plain_text", "pose_figure", "thruster_figure",
           "thruster_layout_figure", "unwrap_degrees", "wrench_figure"]

Array = NDArray[np.float64]

_PLAN_STYLE = {"color": "tab:blue", "linestyle": "--", "linewidth": 1.4}
_SIM_STYLE = {"color": "tab:orange", "linestyle": "-", "linewidth": 1.2}
_SEG_STYLE = {"color": "0.45", "linestyle": ":", "linewidth": 0.9, "zorder": 0}
_MAX_POINTS = 800        # lines are thinned to about this many points (a panel is ~450 px)


@contextmanager
def plain_text() -> Iterator[None]:
    """Within this block the figures draw every text as it is written: a ``$`` in a
    vehicle's or a thruster's name is a dollar sign, never the start of a formula
    (matplotlib's mathtext refuses ``$x^$`` when the figure is drawn).

    Yields
    ------
    None
        Inside the block, text is not parsed as mathtext.
    """
    require("matplotlib", "report figures", None)
    import matplotlib

    with matplotlib.rc_context({"text.parse_math": False}):
        yield


def _figure(width: float, height: float) -> Any:
    require("matplotlib", "report figures", None)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=100)
    FigureCanvasAgg(fig)
    return fig


#: figures kept for reuse, by kind (see :func:`_reused`)
_POOL: dict[Any, tuple[Any, list[tuple[Any, set[int]]], set[int], set[int]]] = {}


def _reused(key: Any, build: Any) -> Any:
    """The figure of kind ``key``: built by ``build()`` on first use, afterwards the same
    figure with everything the previous call drew on it removed (its axes, labels and
    tick objects stay, which is most of a figure's cost) and autoscaling back on."""
    entry = _POOL.get(key)
    if entry is None:
        fig = build()
        base = [(ax, {id(a) for a in ax.get_children()}) for ax in fig.axes]
        _POOL[key] = (fig, base, {id(t) for t in fig.texts}, {id(g) for g in fig.legends})
        return fig
    fig, base, texts, legends = entry
    for ax, kept in base:
        for artist in ax.get_children():
            if id(artist) not in kept and not getattr(artist, "_geoauv_keep", False):
                artist.remove()
        ax.relim()
        ax.set_autoscale_on(True)
    for t in [t for t in fig.texts if id(t) not in texts]:
        t.remove()
    for g in [g for g in fig.legends if id(g) not in legends
              and not getattr(g, "_geoauv_keep", False)]:
        g.remove()
    return fig


def _legend(fig: Any, handles: dict[str, Any], **kw: Any) -> None:
    """One figure legend of ``handles`` (label → artist); a reused figure keeps the
    legend of its previous call when the labels are the same (a legend is costly to lay
    out, and it draws its own copies of the handles)."""
    labels = tuple(handles)
    old = getattr(fig, "_geoauv_legend", None)
    if old is not None and old[0] == labels:
        return
    if old is not None:
        old[1].remove()
    leg = fig.legend(list(handles.values()), list(labels), **kw)
    leg._geoauv_keep = True
    fig._geoauv_legend = (labels, leg)


def _few_ticks(ax: Any, x: int = 6, y: int = 4) -> None:
    """At most about ``x`` / ``y`` major ticks on the axes (fewer tick objects to draw)."""
    from matplotlib.ticker import MaxNLocator

    ax.xaxis.set_major_locator(MaxNLocator(nbins=x))
    ax.yaxis.set_major_locator(MaxNLocator(nbins=y))


def _png(fig: Any) -> bytes:
    """The figure as a 256-colour palette PNG (a quarter of the RGB file's size; line
    plots have few colours, so nothing visible is lost)."""
    from PIL import Image

    fig.canvas.draw()
    rgba = np.asarray(fig.canvas.buffer_rgba())
    img = Image.fromarray(np.ascontiguousarray(rgba[..., :3]))
    pal = img.quantize(colors=256, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE)
    buf = io.BytesIO()
    pal.save(buf, format="PNG", compress_level=6)
    return buf.getvalue()


def _shown(a: Array, unit: str) -> Array:
    """``a`` as plotted: values below the display resolution of ``unit`` are 0."""
    from .._display import shown

    return np.asarray(shown(a, unit), dtype=float)


def _thin(t: Array, *arrays: Array) -> tuple[Array, ...]:
    """Every k-th sample (first and last kept) so that a line has ≲ _MAX_POINTS points."""
    if t.shape[0] <= _MAX_POINTS:
        return (t, *arrays)
    idx = evenly_spaced(t.shape[0], _MAX_POINTS)
    return (t[idx], *(a[idx] for a in arrays))


def _fix_span(ax: Any, values: Sequence[Any], min_span: float) -> None:
    """Give ``ax`` a y range of at least ``min_span`` around still data (noise stays flat)."""
    vals = np.concatenate([np.ravel(np.asarray(v, dtype=float)) for v in values]) \
        if values else np.zeros(0)
    vals = vals[np.isfinite(vals)]
    if not vals.size:
        return
    lo, hi = float(vals.min()), float(vals.max())
    if hi - lo >= min_span:
        return
    c = 0.5 * (lo + hi)
    if abs(c) < 1e-3 * min_span:
        c = 0.0                               # round-off around zero: centre on zero
    ax.set_ylim(c - 0.5 * min_span, c + 0.5 * min_span)


def _segments(axes: Sequence[Any], bounds: Sequence[float] | None, top: Sequence[Any]) -> None:
    """Dotted lines at the motion boundaries; motion numbers above the ``top`` axes."""
    if bounds is None or len(bounds) < 2:
        return
    b = [float(x) for x in bounds]
    for ax in axes:
        for x in b:
            ax.axvline(x, **_SEG_STYLE)
    for ax in top:
        for k in range(len(b) - 1):
            ax.text(0.5 * (b[k] + b[k + 1]), 0.985, str(k + 1),
                    transform=ax.get_xaxis_transform(), ha="center", va="top", fontsize=7,
                    color="0.35")


def _style(ax: Any) -> None:
    ax.grid(True, alpha=0.3)
    ax.tick_params(labelsize=8)


def _six_panels(kind: str, labels: Sequence[str]) -> tuple[Any, Any]:
    """A 10 × 7 in figure with a 3 × 2 grid of axes sharing t (x, y, z | φ, θ, ψ or
    σ1..σ3 | σ4..σ6 down the columns), reused per ``kind``."""
    def build() -> Any:
        fig = _figure(10.0, 7.0)
        fig.subplots_adjust(left=0.085, right=0.985, top=0.87, bottom=0.075, hspace=0.22,
                            wspace=0.24)
        axes = fig.subplots(3, 2, sharex=True)
        for i, ax in enumerate(axes.T.ravel()):
            ax.set_ylabel(labels[i], fontsize=8)
            # fixed label places: matplotlib would measure every sibling's tick labels
            ax.yaxis.set_label_coords(-0.12, 0.5)
            ax.ticklabel_format(axis="y", useOffset=False, style="plain")
            _few_ticks(ax)
            _style(ax)
        for ax in axes[-1]:
            ax.set_xlabel("t (s)", fontsize=8)
            ax.xaxis.set_label_coords(0.5, -0.15)
        return fig

    fig = _reused(("six", kind), build)
    return fig, np.array(fig.axes).reshape(3, 2)


def _finish_six_panels(fig: Any, axes: Any, handles: dict[str, Any],
                       segments: Sequence[float] | None, title: str) -> bytes:
    """Motion boundaries, one legend and the title; the PNG."""
    _segments(axes.ravel(), segments, axes[0])
    _legend(fig, handles, loc="upper center", ncol=3, fontsize=8,
            bbox_to_anchor=(0.5, 0.955), frameon=False)
    fig.suptitle(title, fontsize=11, y=0.995)
    return _png(fig)


def wrench_figure(t: Any, planned_wrench: Any, applied_wrench: Any | None = None, *,
                  t_applied: Any = None, unattainable: Any = None,
                  segments: Sequence[float] | None = None, title: str | None = None) -> bytes:
    """The six wrench components σ1..σ6 against time (like the seed's Fig. 27).

    Parameters
    ----------
    t : (n,) s.
    planned_wrench : (n, 6) what the plan asks for (N, N·m), solid blue.
    applied_wrench : (m, 6) the wrench the thrusters actually give, drawn as steps
        (sample-and-hold); at ``t_applied`` when given, else at ``t``.
    t_applied : (m,) s, the times of ``applied_wrench``.
    unattainable : (n, 6) at ``t``, the part of the planned wrench outside the inputs'
        span (what the thrusters cannot give), dotted red.
    segments : the motion boundary times (s), drawn as dotted lines.
    title : the figure title (default a description).

    Returns
    -------
    bytes
        The PNG.
    """
    tt = np.asarray(t, dtype=float)
    wp = _shown(checked_rows(planned_wrench, 6, "planned_wrench"), "N")
    un = (None if unattainable is None
          else _shown(checked_rows(unattainable, 6, "unattainable"), "N"))
    fig, axes = _six_panels("wrench", WRENCH_LABELS)
    wa = ta = None
    if applied_wrench is not None:
        wa = _shown(checked_rows(applied_wrench, 6, "applied_wrench"), "N")
        ta = tt if t_applied is None else np.asarray(t_applied, dtype=float)
    tp, wpp, *rest = _thin(tt, wp, *([] if un is None else [un]))
    unp = rest[0] if rest else None
    handles: dict[str, Any] = {}
    for i in range(6):
        ax = axes[i % 3, i // 3]
        (handles["planned"],) = ax.plot(tp, wpp[:, i], color="tab:blue", linewidth=1.4)
        vals = [wp[:, i]]
        if wa is not None and ta is not None:
            (handles["produced by the thrusters"],) = ax.plot(
                ta, wa[:, i], color="tab:orange", linewidth=1.0, drawstyle="steps-post")
            vals.append(wa[:, i])
        if unp is not None:
            (handles["not producible by the inputs"],) = ax.plot(
                tp, unp[:, i], color="tab:red", linestyle=":", linewidth=1.3)
            vals.append(unp[:, i])
        _fix_span(ax, vals, MIN_SPAN_FORCE)
    return _finish_six_panels(
        fig, axes, handles, segments,
        title or "Control wrench (body frame); dotted lines: motion boundaries")


def pose_figure(t_plan: Any, plan_pose6: Any, t_sim: Any, sim_pose6: Any, *,
                segments: Sequence[float] | None = None, goal: Sequence[float] | None = None,
                title: str | None = None) -> bytes:
    """x, y, z (m) and φ, θ, ψ (deg) against time: planned dashed, simulated solid.

    Angles are unwrapped.

    Parameters
    ----------
    t_plan : (n,) s.
    plan_pose6 : (n, 6) the planned pose at ``t_plan``.
    t_sim : (m,) s.
    sim_pose6 : (m, 6) the simulated pose at ``t_sim``.
    segments : the motion boundary times (s), dotted lines.
    goal : the goal pose (x, y, z m, φ, θ, ψ deg), a star at the end time.
    title : the figure title (default a description).

    Returns
    -------
    bytes
        The PNG.
    """
    tp = np.asarray(t_plan, dtype=float)
    ts = np.asarray(t_sim, dtype=float)
    pp = checked_rows(plan_pose6, 6, "plan_pose6").copy()
    sp = checked_rows(sim_pose6, 6, "sim_pose6").copy()
    pp[:, 3:] = unwrap_degrees(pp[:, 3:])
    sp[:, 3:] = unwrap_degrees(sp[:, 3:])
    for a in (pp, sp):
        a[:, :3], a[:, 3:] = _shown(a[:, :3], "m"), _shown(a[:, 3:], "°")
    tp, pp = _thin(tp, pp)
    ts, sp = _thin(ts, sp)
    fig, axes = _six_panels("pose", POSE_LABELS)
    t_end = float(max(tp[-1] if tp.size else 0.0, ts[-1] if ts.size else 0.0))
    handles: dict[str, Any] = {}
    for i in range(6):
        ax = axes[i % 3, i // 3]
        (handles["planned"],) = ax.plot(tp, pp[:, i], **_PLAN_STYLE)
        (handles["simulated"],) = ax.plot(ts, sp[:, i], **_SIM_STYLE)
        vals = [pp[:, i], sp[:, i]]
        if goal is not None:
            g = float(goal[i])
            if i >= 3 and sp.size:               # the goal angle on the unwrapped branch
                g += 360.0 * round((sp[-1, i] - g) / 360.0)
            (handles["goal"],) = ax.plot([t_end], [g], marker="*", color="tab:green",
                                         markersize=10, linestyle="none", zorder=5)
            vals.append(np.array([g]))
        _fix_span(ax, vals, MIN_SPAN_POSITION if i < 3 else MIN_SPAN_ANGLE)
    return _finish_six_panels(
        fig, axes, handles, segments,
        title or "Pose (NED, ZYX Euler angles); dotted lines: motion boundaries")


def thruster_figure(t: Any, forces: Any, limits: Any, names: Sequence[str],
                    commands: Any = None, *, command_unit: str = "",
                    command_ranges: Sequence[tuple[float, float] | None] | None = None,
                    failed: Sequence[int] = (), segments: Sequence[float] | None = None,
                    t_end: float | None = None, title: str | None = None) -> bytes:
    """Thruster use against time, every thruster on the same axes: its thrust as a share
    of its limit (top), its thrust (N) with the limits (dashed red), and its command
    (bottom, when given).

    Thrusters with zero thrust throughout are listed as idle, not drawn; failed ones are
    listed (crossed) in the legend.

    Parameters
    ----------
    t : (n_t,) s, step start times.
    forces : (n_t, n) N, held until the next time (the last row until ``t_end`` when
        given; a last row starting at ``t_end`` holds for no time and is not drawn).
    limits : (min (n,), max (n,)) N; infinite bounds are not drawn.
    names : n thruster names.
    commands : optional (n_t, n) commands (V or normalised, NaN for a thruster without a
        map), drawn on a third axes.
    command_unit : the unit of ``commands``.
    command_ranges : per thruster, the command range (dashed red on the command axes),
        or None.
    failed : 0-based indices of failed thrusters.
    segments : the motion boundary times (s), dotted lines.
    t_end : s, the end of the last step.
    title : the figure title (default a description).

    Returns
    -------
    bytes
        The PNG.
    """
    tt, u, lo, hi, cmd = thruster_steps(t, forces, limits, names, commands, t_end)
    n = u.shape[1]
    if t_end is not None and tt.size and t_end > tt[-1]:
        # hold the last step to the end (steps-post draws a row until the next time)
        tt = np.append(tt, t_end)
        u = np.vstack([u, u[-1]])
        cmd = None if cmd is None else np.vstack([cmd, cmd[-1]])
    u = _shown(u, "N")
    bad = {int(k) for k in failed}
    idle = [k for k in range(n) if k not in bad and not np.any(u[:, k] != 0.0)]
    active = [k for k in range(n) if k not in bad and k not in idle]
    has_cmd = cmd is not None and any(np.any(np.isfinite(cmd[:, k])) for k in active)
    unit = command_unit or "command"

    def build() -> Any:
        fig = _figure(10.0, 6.4 if has_cmd else 4.8)
        fig.subplots_adjust(left=0.08, right=0.985, top=0.83 if has_cmd else 0.78,
                            bottom=0.08 if has_cmd else 0.1, hspace=0.12)
        axes = fig.subplots(3 if has_cmd else 2, 1, sharex=True,
                            gridspec_kw={"height_ratios": [1.0, 1.2, 1.0][:3 if has_cmd
                                                                           else 2]})
        for ax in axes:
            _style(ax)
            _few_ticks(ax, x=8, y=5)
        axes[0].set_ylabel("use of limit (%)", fontsize=8)
        axes[0].set_yticks([-100, -50, 0, 50, 100])
        axes[1].set_ylabel("thrust (N)", fontsize=8)
        axes[-1].set_xlabel("t (s)", fontsize=8)
        return fig

    fig = _reused(("thrusters", has_cmd), build)
    axes = fig.axes
    ax_use, ax_n = axes[0], axes[1]
    use = signed_use(u, lo, hi)
    colours = [f"C{k % 10}" for k in range(n)]
    handles, labels = [], []
    for k in active:
        (h,) = ax_n.plot(tt, u[:, k], drawstyle="steps-post", color=colours[k], linewidth=1.1)
        peak_n = float(np.max(np.abs(u[:, k])))
        text = f"{names[k]} (peak {_num(peak_n, 3)} N"
        if np.any(np.isfinite(use[:, k])):
            ax_use.plot(tt, use[:, k], drawstyle="steps-post", color=colours[k], linewidth=1.1)
            text += f", {float(np.nanmax(np.abs(use[:, k]))):.0f} %"
        handles.append(h)
        labels.append(text + ")")
        if has_cmd and cmd is not None and np.any(np.isfinite(cmd[:, k])):
            axes[2].plot(tt, cmd[:, k], drawstyle="steps-post", color=colours[k],
                         linewidth=1.0)
    for bound in (-100.0, 100.0):
        ax_use.axhline(bound, color="tab:red", linestyle="--", linewidth=0.9)
    shown_limits = sorted({float(x) for k in active for x in (lo[k], hi[k]) if np.isfinite(x)})
    for bound in shown_limits:
        ax_n.axhline(bound, color="tab:red", linestyle="--", linewidth=0.8)
    if has_cmd and command_ranges is not None:
        ranges = {float(b) for k in active for b in (command_ranges[k] or ())}
        for bound in sorted(ranges):
            axes[2].axhline(bound, color="tab:red", linestyle="--", linewidth=0.8)
    if has_cmd:
        axes[2].set_ylabel(f"command ({unit})", fontsize=8)
    ax_use.set_ylim(-115.0, 115.0)
    for k in sorted(bad):
        (h,) = ax_use.plot([], [], marker="x", color="tab:red", linestyle="none",
                           markersize=7)
        handles.append(h)
        labels.append(f"{names[k]} failed")
    if idle:
        (h,) = ax_use.plot([], [], linestyle="none")
        handles.append(h)
        labels.append("idle (0 N): " + ", ".join(names[k] for k in idle))
    fig.legend(handles, labels, fontsize=7, loc="upper center",
               bbox_to_anchor=(0.5, 0.955 if has_cmd else 0.94),
               ncol=min(4, max(1, len(labels))), frameon=False, handlelength=1.2,
               columnspacing=1.2)
    _segments(axes, segments, [ax_use])
    fig.suptitle(title or "Thrusters: thrust as a share of its limit (±100 % = at the limit), "
                 "thrust (N)" + (f" and command ({unit})" if has_cmd else ""),
                 fontsize=10, y=0.995)
    return _png(fig)


def _num(x: float, digits: int) -> str:
    from .._display import fmt

    return fmt(x, None, digits)


def path3d_figure(plan_positions: Any, sim_positions: Any, rotations: Any = None,
                  every: int = 50, *, goal: Sequence[float] | None = None,
                  surface: bool = True, axis_length: float | None = None,
                  title: str | None = None) -> bytes:
    """The path in 3D (NED, z axis pointing down): planned dashed blue, simulated orange,
    with the body axes (x red, y green, z blue) drawn every ``every`` samples of the
    simulated run.

    Parameters
    ----------
    plan_positions : (n, 3) m.
    sim_positions : (m, 3) m.
    rotations : (m, 3, 3) body → earth, matching ``sim_positions`` (None: no axes).
    every : draw the body axes every this many samples.
    goal : (3,) goal position (m), a green star.
    surface : draw the sea surface z = 0 (a light blue plane) when it is near the path
        (within twice the path's extent).
    axis_length : length of the drawn body axes (m), default 8 % of the path's extent.
    title : the figure title (default a description).

    Returns
    -------
    bytes
        The PNG.
    """
    pp = _shown(checked_rows(plan_positions, 3, "plan_positions"), "m")
    sp = _shown(checked_rows(sim_positions, 3, "sim_positions"), "m")

    def build() -> Any:
        fig = _figure(8.0, 7.0)
        ax = fig.add_axes((0.02, 0.0, 0.96, 0.88), projection="3d")
        ax.set_xlabel("x north (m)", fontsize=8)
        ax.set_ylabel("y east (m)", fontsize=8)
        ax.set_zlabel("z down (m)", fontsize=8)
        ax.tick_params(labelsize=7)
        return fig

    fig = _reused("path3d", build)
    ax = fig.axes[0]
    ip = np.arange(pp.shape[0])
    _, pth = _thin(ip.astype(float), pp)
    _, sth = _thin(np.arange(sp.shape[0], dtype=float), sp)
    ax.plot(pth[:, 0], pth[:, 1], pth[:, 2], label="planned", **_PLAN_STYLE)
    ax.plot(sth[:, 0], sth[:, 1], sth[:, 2], label="simulated", **_SIM_STYLE)
    ax.scatter(*pp[0], color="black", s=18, label="start")
    pts = [pp, sp]
    if goal is not None:
        g = np.asarray(goal, dtype=float)[:3]
        ax.scatter(*g, color="tab:green", marker="*", s=120, label="goal", depthshade=False)
        pts.append(g[None, :])
    both = np.vstack(pts)
    span = float(np.max(both.max(axis=0) - both.min(axis=0)))
    span = max(span, 0.2)
    centre = 0.5 * (both.max(axis=0) + both.min(axis=0))
    half = 0.55 * span
    z_lo, z_hi = centre[2] - half, centre[2] + half
    show_surface = surface and float(both[:, 2].min()) < 2.0 * span + 1e-9
    if show_surface:
        z_lo = min(z_lo, -0.05 * span)
        if z_hi - z_lo > 2 * half:               # keep the box cubic around the path
            half = 0.5 * (z_hi - z_lo)
        xs = np.linspace(centre[0] - half, centre[0] + half, 2)
        ys = np.linspace(centre[1] - half, centre[1] + half, 2)
        gx, gy = np.meshgrid(xs, ys)
        ax.plot_surface(gx, gy, np.zeros_like(gx), color="tab:cyan", alpha=0.18,
                        linewidth=0, shade=False)
        ax.text(centre[0] - half, centre[1] + half, 0.0, "sea surface z = 0", fontsize=8,
                color="tab:cyan")
    if rotations is not None:
        rot = np.asarray(rotations, dtype=float)
        if rot.shape != (sp.shape[0], 3, 3):
            raise InputError(f"rotations: expected shape ({sp.shape[0]}, 3, 3), "
                             f"found {rot.shape}")
        step = max(1, int(every))
        idx = np.unique(np.append(np.arange(0, sp.shape[0], step), sp.shape[0] - 1))
        length = 0.08 * span if axis_length is None else float(axis_length)
        for j, colour in enumerate(("tab:red", "tab:green", "tab:blue")):
            d = rot[idx, :, j] * length
            ax.quiver(sp[idx, 0], sp[idx, 1], sp[idx, 2], d[:, 0], d[:, 1], d[:, 2],
                      color=colour, linewidth=0.8, arrow_length_ratio=0.2)
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    z_top = min(z_lo, centre[2] - half)
    ax.set_zlim(z_top + 2 * half, z_top)               # z down: deeper is lower
    # the legend above the axes box, where it covers no axis, tick or title
    fig.legend(*ax.get_legend_handles_labels(), loc="upper center", ncol=4, fontsize=8,
               bbox_to_anchor=(0.5, 0.945), frameon=False)
    fig.suptitle(title or "Path (NED, z down); body axes x red, y green, z blue", fontsize=10,
                 y=0.985)
    return _png(fig)


def thruster_layout_figure(positions: Any, directions: Any, names: Sequence[str], *,
                           failed: Sequence[int] = (), hull: tuple[str, Sequence[float]] | None
                           = None, title: str | None = None) -> bytes:
    """Where the thrusters are and where they push, seen from above and from the side.

    Thrusters that coincide in a view (closer than 4 % of its width) share one label,
    a name per line; labels never overlap each other (each is moved up until it is clear).

    Parameters
    ----------
    positions : (n, 3) m, body frame (x forward, y starboard, z down).
    directions : (n, 3) unit vectors, body frame.
    names : n names.
    failed : 0-based indices, crossed out in red (and marked ✗ in their label).
    hull : ``("sphere", (radius,))`` or ``("box", (length, width, height))`` in m, the
        outline drawn around the body origin.
    title : the figure title (default a description).

    Returns
    -------
    bytes
        The PNG.
    """
    return _png(_layout_figure(positions, directions, names, failed=failed, hull=hull,
                               title=title))


def _clusters(points: Array, tol: float) -> list[list[int]]:
    """Indices of ``points`` (k, 2) grouped greedily: a point within ``tol`` of a group's
    first point joins it."""
    groups: list[list[int]] = []
    for k in range(points.shape[0]):
        for g in groups:
            if float(np.max(np.abs(points[g[0]] - points[k]))) <= tol:
                g.append(k)
                break
        else:
            groups.append([k])
    return groups


def _declutter(fig: Any, texts: Sequence[Any], *, max_rounds: int = 40) -> None:
    """Move texts up (in screen space) until no two overlap: each text, in order, is
    raised above every earlier one it overlaps."""
    if not texts:
        return
    renderer = fig.canvas.get_renderer()
    boxes: list[Any] = []
    for t in texts:
        for _ in range(max_rounds):
            bb = t.get_window_extent(renderer).expanded(1.0, 1.05)
            hit = next((b for b in boxes if bb.overlaps(b)), None)
            if hit is None:
                break
            x, y = t.get_position()
            ax = t.axes
            # shift by the overlap in pixels, converted to data units of this axis
            inv = ax.transData.inverted()
            _, y0 = inv.transform((0.0, 0.0))
            _, y1 = inv.transform((0.0, hit.y1 - bb.y0 + 1.0))
            t.set_position((x, y + (y1 - y0)))
        boxes.append(t.get_window_extent(renderer))


def _layout_figure(positions: Any, directions: Any, names: Sequence[str], *,
                   failed: Sequence[int] = (), hull: tuple[str, Sequence[float]] | None = None,
                   title: str | None = None) -> Any:
    """:func:`thruster_layout_figure`'s figure (for tests of its layout)."""
    from matplotlib.patches import Circle, Rectangle

    p = checked_rows(positions, 3, "positions")
    d = checked_rows(directions, 3, "directions")
    n = p.shape[0]
    if d.shape[0] != n or len(names) != n:
        raise InputError(f"directions, names: expected {n} of each, found {d.shape[0]} "
                         f"and {len(names)}")
    bad = {int(k) for k in failed}
    fig = _figure(10.0, 4.6)
    fig.subplots_adjust(left=0.07, right=0.985, top=0.86, bottom=0.12, wspace=0.22)
    ax_top, ax_side = fig.subplots(1, 2)
    extent = float(np.max(np.abs(p))) if n else 0.3
    if hull is not None:
        extent = max(extent, 0.5 * float(max(hull[1])) if hull[0] == "box" else float(hull[1][0]))
    extent = max(extent, 0.05)
    arrow = 0.3 * extent
    lim = 1.35 * extent
    # top view: forward (x) up, starboard (y) right; side view: forward right, down (z) down
    views = ((ax_top, 1, 0, "y starboard (m)", "x forward (m)", "from above"),
             (ax_side, 0, 2, "x forward (m)", "z down (m)", "from starboard"))
    texts = []
    for ax, a, b, xl, yl, name in views:
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_aspect("equal")
        if b == 2:
            ax.invert_yaxis()                   # z down
        if hull is not None:
            kind, dims = hull
            if kind == "sphere":
                ax.add_patch(Circle((0.0, 0.0), float(dims[0]), fill=True, color="0.9",
                                    ec="0.5", lw=1.0))
            else:
                w, h = float(dims[a]), float(dims[b])
                ax.add_patch(Rectangle((-w / 2, -h / 2), w, h, color="0.9", ec="0.5", lw=1.0))
        ax.plot([0], [0], marker="+", color="0.3", markersize=8)
        for k in range(n):
            x, y = p[k, a], p[k, b]
            colour = "0.6" if k in bad else f"C{k % 10}"
            ax.annotate("", xy=(x + arrow * d[k, a], y + arrow * d[k, b]), xytext=(x, y),
                        arrowprops={"arrowstyle": "->", "color": colour, "lw": 1.4})
            ax.plot([x], [y], marker="o", color=colour, markersize=5)
            if k in bad:
                ax.plot([x], [y], marker="x", color="tab:red", markersize=13, mew=2.2)
            # a thruster pushing along the line of sight is a dot: ring it
            if abs(d[k, a]) < 1e-9 and abs(d[k, b]) < 1e-9:
                ax.plot([x], [y], marker="o", mfc="none", color=colour, markersize=10)
        pts = np.column_stack([p[:, a], p[:, b]]) if n else np.zeros((0, 2))
        for group in _clusters(pts, 0.04 * 2 * lim):
            x, y = (float(c) for c in pts[group].mean(axis=0))
            label = "\n".join(names[k] + (" ✗" if k in bad else "") for k in group)
            right = x >= -0.02 * lim
            texts.append(ax.annotate(
                label, (x, y), xytext=(6 if right else -6, 4), textcoords="offset points",
                fontsize=7, ha="left" if right else "right", va="bottom", linespacing=1.1,
                color="tab:red" if all(k in bad for k in group) else "0.15"))
        ax.set_xlabel(xl, fontsize=8)
        ax.set_ylabel(yl, fontsize=8)
        ax.set_title(name, fontsize=9)
        _style(ax)
    fig.suptitle(title or "Thruster layout: arrows show the direction of positive thrust "
                 "(circle: vertical), body frame", fontsize=10)
    if bad:
        fig.text(0.5, 0.015, "✗ failed (crossed out in red)", ha="center", fontsize=8,
                 color="tab:red")
    _declutter(fig, texts)
    return fig


def _draw_unit(column: str) -> str:
    """The unit of a Monte-Carlo draw column ("current_x" → "m/s", "added_mass" →
    "relative, 0.1 = +10 %")."""
    from ..study.perturbations import PARAMETERS

    base = max((k for k in PARAMETERS if column == k or column.startswith(k + "_")),
               key=len, default=None)
    if base is None:
        return ""
    unit = PARAMETERS[base][1]
    return "relative, 0.1 = +10 %" if unit == "relative" else "°" if unit == "deg" else unit


def montecarlo_figure(table: Any, statistics: dict[str, Any], *,
                      feedback: bool = False) -> bytes:
    """Histograms of the final position and attitude errors (open loop, and feed-forward +
    feedback when present) and a scatter of the position error against the parameter
    that drives it most (Spearman rank correlation).

    Errors follow the display rule (:mod:`geoauv._display`): a set of samples that spans
    less than the resolution (1e-9 m, 1e-6°) is drawn as no spread and says so, instead
    of an axis at the round-off.

    Parameters
    ----------
    table : the study's table (column name → per-sample values).
    statistics : the study's statistics document (``sensitivity`` names the parameter).
    feedback : also draw the closed-loop errors.

    Returns
    -------
    bytes
        The PNG.
    """
    return _png(_montecarlo_fig(table, statistics, feedback=feedback))


def _montecarlo_fig(table: Any, statistics: dict[str, Any], *, feedback: bool = False) -> Any:
    """:func:`montecarlo_figure`'s figure (for tests of its layout)."""
    from .._display import fmt, no_spread, shown

    fig = _figure(11.0, 3.8)
    fig.subplots_adjust(left=0.06, right=0.985, top=0.86, bottom=0.17, wspace=0.3)
    axes = fig.subplots(1, 3)
    for ax, key, unit, what in ((axes[0], "position_error", "m", "position"),
                                (axes[1], "attitude_error", "°", "attitude")):
        series = [("open loop", "tab:orange", 0.7, np.asarray(table[key], dtype=float))]
        fb = f"feedback_{key}"
        if feedback and fb in table:
            series.append(("feed-forward + feedback", "tab:blue", 0.6,
                           np.asarray(table[fb], dtype=float)))
        shown_series = [(lab, col, alpha, shown(x[np.isfinite(x)], unit))
                        for lab, col, alpha, x in series]
        spread = np.concatenate([x for *_, x in shown_series])
        flat = [f"{lab}: " + str(no_spread(x, unit)).replace(" (", "\n(")
                for lab, _, _, x in shown_series if x.size and no_spread(x, unit)]
        if spread.size and no_spread(spread, unit):
            # nothing to draw but round-off: say so, no axis at 1e-15
            ax.text(0.5, 0.5, "\n\n".join(flat), ha="center", va="center", fontsize=8,
                    transform=ax.transAxes)
            ax.set_xticks([])
            ax.set_yticks([])
        else:
            bins = np.histogram_bin_edges(spread, bins=30) if spread.size else 10
            for lab, col, alpha, x in shown_series:
                ax.hist(x, bins=bins, color=col, alpha=alpha, label=lab)
            p95 = statistics.get(key, {}).get("p95")
            if p95 is not None:
                ax.axvline(float(shown(p95, unit)), color="tab:red", linestyle=":",
                           label=f"p95 {fmt(p95, unit, 3)}")
            ax.set_ylabel("samples", fontsize=8)
            ax.legend(fontsize=7)
            if flat:
                ax.text(0.02, 0.98, "\n".join(flat), ha="left", va="top", fontsize=7,
                        transform=ax.transAxes)
        ax.set_xlabel(f"final {what} error ({unit})", fontsize=8)
        ax.set_title(f"final {what} error", fontsize=9)
        ax.tick_params(labelsize=7)
    top = statistics.get("sensitivity", {}).get("most_influential")
    ax = axes[2]
    if top is not None and top in table:
        rho = statistics["sensitivity"]["rho"][top]
        unit = _draw_unit(top)
        ax.scatter(np.asarray(table[top], float),
                   shown(np.asarray(table["position_error"], float), "m"),
                   s=6, alpha=0.5, color="tab:orange")
        ax.set_xlabel(f"{top} ({unit})" if unit else top, fontsize=8)
        ax.set_ylabel("final position error (m)", fontsize=8)
        ax.set_title(f"most influential: {top}\n(Spearman ρ = {rho:+.2f} with the position "
                     "error)", fontsize=9)
        ax.tick_params(labelsize=7)
    else:
        ax.text(0.5, 0.5, "no perturbation drawn", ha="center", va="center")
        ax.set_axis_off()
    return fig
