"""PNG figures of a mission run (matplotlib, Agg canvas; the only module importing it).

Every function draws on a fresh :class:`matplotlib.figure.Figure` attached to an Agg
canvas (no pyplot, no global state) and returns the PNG file as bytes, ready for
:class:`geoauv.report.html.Image`.  Units follow docs/conventions.md: N and N·m for
wrenches, m and degrees for poses, N for thrust; the earth frame is NED (z down), so
the 3D plot has its z axis inverted.

The layouts are fixed (``subplots_adjust`` with margins chosen per figure), not
matplotlib's constrained layout, which cost seconds per multi-panel figure.  Conventions
shared by the time plots:

- planned and simulated (or requested and produced) are drawn on the same axes;
- the boundaries between the plan's motions are dotted vertical lines, numbered on top;
- an axis whose quantity does not move is given a fixed minimum span (1 cm, 0.1°,
  0.01 N), so floating-point noise is drawn as the flat line it is;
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

__all__ = ["MIN_SPAN_ANGLE", "MIN_SPAN_FORCE", "MIN_SPAN_POSITION", "montecarlo_figure",
           "path3d_figure", "plain_text", "pose_figure", "thruster_figure",
           "thruster_layout_figure", "unwrap_degrees", "wrench_figure"]

Array = NDArray[np.float64]

#: smallest y span drawn for a position (m), an angle (deg) and a force or moment (N, N·m)
MIN_SPAN_POSITION = 0.01
MIN_SPAN_ANGLE = 0.1
MIN_SPAN_FORCE = 0.01

_WRENCH_LABELS = ("σ1 surge force (N)", "σ2 sway force (N)", "σ3 heave force (N)",
                  "σ4 roll moment (N·m)", "σ5 pitch moment (N·m)", "σ6 yaw moment (N·m)")
_POSE_LABELS = ("x north (m)", "y east (m)", "z down (m)", "φ roll (deg)", "θ pitch (deg)",
                "ψ yaw (deg)")
_PLAN_STYLE = {"color": "tab:blue", "linestyle": "--", "linewidth": 1.4}
_SIM_STYLE = {"color": "tab:orange", "linestyle": "-", "linewidth": 1.2}
_SEG_STYLE = {"color": "0.45", "linestyle": ":", "linewidth": 0.9, "zorder": 0}
_MAX_POINTS = 1500       # lines are thinned to about this many points (PNG size, speed)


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
    require("matplotlib", "report figures", "report")
    import matplotlib

    with matplotlib.rc_context({"text.parse_math": False}):
        yield


def _figure(width: float, height: float) -> Any:
    require("matplotlib", "report figures", "report")
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=100)
    FigureCanvasAgg(fig)
    return fig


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


def _rows(values: Any, width: int | None, name: str) -> Array:
    a = np.asarray(values, dtype=float)
    if a.ndim == 1 and width is not None and a.shape[0] == width:
        a = a[None, :]
    if a.ndim != 2 or (width is not None and a.shape[1] != width):
        raise InputError(f"{name}: expected an array of shape (n, {width}), found {a.shape}")
    return a


def _thin(t: Array, *arrays: Array) -> tuple[Array, ...]:
    """Every k-th sample (first and last kept) so that a line has ≲ _MAX_POINTS points."""
    n = t.shape[0]
    if n <= _MAX_POINTS:
        return (t, *arrays)
    idx = np.unique(np.append(np.arange(0, n, int(np.ceil(n / _MAX_POINTS))), n - 1))
    return (t[idx], *(a[idx] for a in arrays))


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


def _fix_span(ax: Any, values: Sequence[Any], min_span: float) -> None:
    """Give ``ax`` a y range of at least ``min_span`` around still data (noise stays flat)."""
    vals = np.concatenate([np.ravel(np.asarray(v, dtype=float)) for v in values]) \
        if values else np.zeros(0)
    vals = vals[np.isfinite(vals)]
    ax.ticklabel_format(axis="y", useOffset=False, style="plain")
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


def _six_panels() -> tuple[Any, Any]:
    """A 10 × 7 in figure with a 3 × 2 grid of axes sharing t (x, y, z | φ, θ, ψ or
    σ1..σ3 | σ4..σ6 down the columns)."""
    fig = _figure(10.0, 7.0)
    fig.subplots_adjust(left=0.085, right=0.985, top=0.87, bottom=0.075, hspace=0.22,
                        wspace=0.24)
    return fig, fig.subplots(3, 2, sharex=True)


def _finish_six_panels(fig: Any, axes: Any, handles: dict[str, Any],
                       segments: Sequence[float] | None, title: str) -> bytes:
    """Motion boundaries, t labels on the bottom row, one legend and the title; the PNG."""
    _segments(axes.ravel(), segments, axes[0])
    for ax in axes[-1]:
        ax.set_xlabel("t (s)", fontsize=8)
    fig.legend(list(handles.values()), list(handles), loc="upper center", ncol=3, fontsize=8,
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
    wp = _rows(planned_wrench, 6, "planned_wrench")
    un = None if unattainable is None else _rows(unattainable, 6, "unattainable")
    fig, axes = _six_panels()
    wa = ta = None
    if applied_wrench is not None:
        wa = _rows(applied_wrench, 6, "applied_wrench")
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
        ax.set_ylabel(_WRENCH_LABELS[i], fontsize=8)
        _style(ax)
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
    pp = _rows(plan_pose6, 6, "plan_pose6").copy()
    sp = _rows(sim_pose6, 6, "sim_pose6").copy()
    pp[:, 3:] = unwrap_degrees(pp[:, 3:])
    sp[:, 3:] = unwrap_degrees(sp[:, 3:])
    tp, pp = _thin(tp, pp)
    ts, sp = _thin(ts, sp)
    fig, axes = _six_panels()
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
        ax.set_ylabel(_POSE_LABELS[i], fontsize=8)
        _style(ax)
    return _finish_six_panels(
        fig, axes, handles, segments,
        title or "Pose (NED, ZYX Euler angles); dotted lines: motion boundaries")


def _signed_use(u: Array, lo: Array, hi: Array) -> Array:
    """Thrust as a signed percentage of the limit on its side (±100 % = at the limit)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        pos = np.where(np.isfinite(hi) & (hi > 0), 100.0 * u / hi, np.nan)
        neg = np.where(np.isfinite(lo) & (lo < 0), 100.0 * u / np.abs(lo), np.nan)
    return np.where(u >= 0, pos, neg)


def thruster_figure(t: Any, forces: Any, limits: Any, names: Sequence[str],
                    commands: Any = None, *, command_unit: str = "",
                    command_ranges: Sequence[tuple[float, float] | None] | None = None,
                    failed: Sequence[int] = (), segments: Sequence[float] | None = None,
                    t_end: float | None = None, title: str | None = None) -> bytes:
    """Thruster use against time: each thruster's share of its limit, then the thrust
    (N, steps) of every thruster that works and is used, with its limits (dashed red).

    Thrusters with zero thrust throughout are listed as idle, not drawn.

    Parameters
    ----------
    t : (n_t,) s, step start times.
    forces : (n_t, n) N, held until the next time (the last row until ``t_end`` when
        given; a last row starting at ``t_end`` holds for no time and is not drawn).
    limits : (min (n,), max (n,)) N; infinite bounds are not drawn.
    names : n thruster names.
    commands : optional (n_t, n) commands (V or normalised, NaN for a thruster without a
        map) on a second axis.
    command_unit : the unit of ``commands``.
    command_ranges : per thruster, the command range drawn at the ends of the thrust
        limits (so that they line up), or None.
    failed : 0-based indices of failed thrusters, listed (crossed) in the legend and not
        drawn.
    segments : the motion boundary times (s), dotted lines.
    t_end : s, the end of the last step.
    title : the figure title (default a description).

    Returns
    -------
    bytes
        The PNG.
    """
    tt = np.asarray(t, dtype=float)
    u = _rows(forces, None, "forces")
    n = u.shape[1]
    if len(names) != n:
        raise InputError(f"names: expected {n} names, found {len(names)}")
    if u.shape[0] != tt.shape[0]:
        raise InputError(f"forces: expected {tt.shape[0]} rows (one per time), found {u.shape[0]}")
    lo, hi = (np.broadcast_to(np.asarray(x, dtype=float), (n,)) for x in limits)
    cmd = None if commands is None else _rows(commands, n, "commands")
    if t_end is not None and tt.size > 1 and t_end <= tt[-1]:
        # the last row holds for no time (it starts at the end): not drawn, so that the
        # traces do not drop to it at the last instant
        tt, u = tt[:-1], u[:-1]
        cmd = None if cmd is None else cmd[:-1]
    if t_end is not None and tt.size and t_end > tt[-1]:
        # hold the last step to the end (steps-post draws a row until the next time)
        tt = np.append(tt, t_end)
        u = np.vstack([u, u[-1]])
        cmd = None if cmd is None else np.vstack([cmd, cmd[-1]])
    bad = {int(k) for k in failed}
    idle = [k for k in range(n) if k not in bad and not np.any(np.abs(u[:, k]) > 1e-12)]
    active = [k for k in range(n) if k not in bad and k not in idle]
    cols = 2 if len(active) > 1 else 1
    rows = int(np.ceil(len(active) / cols))
    height = 2.6 + 1.75 * rows
    fig = _figure(10.0, height)
    top_in = 0.62 + 0.17 * int(np.ceil((len(active) + len(bad) + bool(idle)) / 4))
    use_h = 1.7                       # inches of the use-of-limit panel
    grid = fig.add_gridspec(1 + rows, cols, height_ratios=[use_h] + [1.45] * rows,
                            left=0.08, right=0.92, top=1 - top_in / height,
                            bottom=0.45 / height, hspace=0.55, wspace=0.32)
    ax_use = fig.add_subplot(grid[0, :])
    use = _signed_use(u, lo, hi)
    colours = [f"C{k % 10}" for k in range(n)]
    handles, labels = [], []
    for k in active:
        if np.any(np.isfinite(use[:, k])):
            (h,) = ax_use.plot(tt, use[:, k], drawstyle="steps-post", color=colours[k],
                               linewidth=1.1)
            peak = float(np.nanmax(np.abs(use[:, k])))
            handles.append(h)
            labels.append(f"{names[k]} (peak {peak:.0f} %)")
    for bound in (-100.0, 100.0):
        ax_use.axhline(bound, color="tab:red", linestyle="--", linewidth=0.9)
    for k in sorted(bad):
        (h,) = ax_use.plot([], [], marker="x", color="tab:red", linestyle="none",
                           markersize=7)
        handles.append(h)
        labels.append(f"{names[k]} failed")
    if idle:
        (h,) = ax_use.plot([], [], linestyle="none")
        handles.append(h)
        labels.append("idle (0 N): " + ", ".join(names[k] for k in idle))
    ax_use.set_ylim(-115.0, 115.0)
    ax_use.set_yticks([-100, -50, 0, 50, 100])
    ax_use.set_ylabel("use of limit (%)", fontsize=8)
    _style(ax_use)
    ax_use.legend(handles, labels, fontsize=7, loc="lower center", bbox_to_anchor=(0.5, 1.0),
                  ncol=min(4, max(1, len(labels))), frameon=False, handlelength=1.2,
                  columnspacing=1.2)
    panels = []
    for j, k in enumerate(active):
        ax = fig.add_subplot(grid[1 + j // cols, j % cols], sharex=ax_use)
        panels.append(ax)
        ax.plot(tt, u[:, k], drawstyle="steps-post", color=colours[k], linewidth=1.2)
        for bound in (lo[k], hi[k]):
            if np.isfinite(bound):
                ax.axhline(bound, color="tab:red", linestyle="--", linewidth=0.9)
        if np.isfinite(lo[k]) and np.isfinite(hi[k]) and hi[k] > lo[k]:
            pad = 0.06 * (hi[k] - lo[k])
            ax.set_ylim(min(lo[k], np.nanmin(u[:, k])) - pad,
                        max(hi[k], np.nanmax(u[:, k])) + pad)
        ax.set_title(f"{k + 1}: {names[k]}", fontsize=9, pad=3)
        ax.set_ylabel("thrust (N)", fontsize=8)
        _style(ax)
        if cmd is not None and np.any(np.isfinite(cmd[:, k])):
            ax2 = ax.twinx()
            ax2.plot(tt, cmd[:, k], drawstyle="steps-post", color="tab:gray",
                     linewidth=0.8, alpha=0.7)
            ax2.set_ylabel(command_unit or "command", fontsize=8, color="tab:gray")
            ax2.tick_params(labelsize=7, colors="tab:gray")
            rng = None if command_ranges is None else command_ranges[k]
            if rng is not None and rng[1] > rng[0]:
                y0, y1 = ax.get_ylim()
                # the same affine map as limits → command range
                if np.isfinite(lo[k]) and np.isfinite(hi[k]) and hi[k] > lo[k]:
                    a = (rng[1] - rng[0]) / (hi[k] - lo[k])
                    ax2.set_ylim(rng[0] + a * (y0 - lo[k]), rng[0] + a * (y1 - lo[k]))
    _segments([ax_use, *panels], segments, [ax_use])
    for ax in panels[max(0, len(panels) - cols):]:
        ax.set_xlabel("t (s)", fontsize=8)
    if not panels:
        ax_use.set_xlabel("t (s)", fontsize=8)
    for ax in panels[:max(0, len(panels) - cols)]:
        ax.tick_params(labelbottom=False)
    fig.suptitle(title or "Thrusters. Top: thrust as a share of its limit (±100 % = at the "
                 f"limit). Below: thrust (N), command ({command_unit or 'command'}, grey)",
                 fontsize=10, y=1 - 0.08 / height)
    return _png(fig)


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
    pp = _rows(plan_positions, 3, "plan_positions")
    sp = _rows(sim_positions, 3, "sim_positions")
    fig = _figure(8.0, 7.0)
    ax = fig.add_axes((0.02, 0.02, 0.96, 0.9), projection="3d")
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
    ax.set_xlabel("x north (m)", fontsize=8)
    ax.set_ylabel("y east (m)", fontsize=8)
    ax.set_zlabel("z down (m)", fontsize=8)
    ax.tick_params(labelsize=7)
    ax.legend(fontsize=8, loc="upper left")
    fig.suptitle(title or "Path (NED, z down); body axes x red, y green, z blue", fontsize=10,
                 y=0.97)
    return _png(fig)


def thruster_layout_figure(positions: Any, directions: Any, names: Sequence[str], *,
                           failed: Sequence[int] = (), hull: tuple[str, Sequence[float]] | None
                           = None, title: str | None = None) -> bytes:
    """Where the thrusters are and where they push, seen from above and from the side.

    Parameters
    ----------
    positions : (n, 3) m, body frame (x forward, y starboard, z down).
    directions : (n, 3) unit vectors, body frame.
    names : n names.
    failed : 0-based indices, crossed out in red.
    hull : ``("sphere", (radius,))`` or ``("box", (length, width, height))`` in m, the
        outline drawn around the body origin.
    title : the figure title (default a description).

    Returns
    -------
    bytes
        The PNG.
    """
    from matplotlib.patches import Circle, Rectangle

    p = _rows(positions, 3, "positions")
    d = _rows(directions, 3, "directions")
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
    # top view: forward (x) up, starboard (y) right; side view: forward right, down (z) down
    views = ((ax_top, 1, 0, "y starboard (m)", "x forward (m)", "from above"),
             (ax_side, 0, 2, "x forward (m)", "z down (m)", "from starboard"))
    for ax, a, b, xl, yl, name in views:
        if hull is not None:
            kind, dims = hull
            if kind == "sphere":
                ax.add_patch(Circle((0.0, 0.0), float(dims[0]), fill=True, color="0.9",
                                    ec="0.5", lw=1.0))
            else:
                w, h = float(dims[a]), float(dims[b])
                ax.add_patch(Rectangle((-w / 2, -h / 2), w, h, color="0.9", ec="0.5", lw=1.0))
        ax.plot([0], [0], marker="+", color="0.3", markersize=8)
        labels: dict[tuple[float, float], list[str]] = {}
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
            key = (round(float(x), 3), round(float(y), 3))
            labels.setdefault(key, []).append(names[k] + (" (failed)" if k in bad else ""))
        for (x, y), group in labels.items():
            ax.text(x, y, " " + ", ".join(group), fontsize=7, ha="left", va="bottom",
                    color="tab:red" if any("failed" in g for g in group) else "0.15")
        lim = 1.35 * extent
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_aspect("equal")
        if b == 2:
            ax.invert_yaxis()                   # z down
        ax.set_xlabel(xl, fontsize=8)
        ax.set_ylabel(yl, fontsize=8)
        ax.set_title(name, fontsize=9)
        _style(ax)
    fig.suptitle(title or "Thruster layout: arrows show the direction of positive thrust "
                 "(circle: vertical), body frame", fontsize=10)
    return _png(fig)


def montecarlo_figure(table: Any, statistics: dict[str, Any], *,
                      feedback: bool = False) -> bytes:
    """Histograms of the final position and attitude errors (open loop, and feed-forward +
    feedback when present) and a scatter of the position error against the parameter
    that drives it most (Spearman rank correlation).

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
    fig = _figure(11.0, 3.6)
    fig.subplots_adjust(left=0.06, right=0.99, top=0.9, bottom=0.16, wspace=0.28)
    axes = fig.subplots(1, 3)
    for ax, key, unit in ((axes[0], "position_error", "m"), (axes[1], "attitude_error", "deg")):
        x = np.asarray(table[key], dtype=float)
        x = x[np.isfinite(x)]
        label = "open loop"
        bins: Any
        if x.size and np.ptp(x) <= 1e-9 * max(1e-12, float(np.max(np.abs(x)))):
            # no spread (every sample the same error): one bin, and say so
            half = max(1e-12, 1e-3 * float(np.max(np.abs(x))))
            bins = np.array([x.min() - half, x.max() + half])
            label = f"open loop (no spread: {x.size} at {x[0]:.4g} {unit})"
        else:
            bins = np.histogram_bin_edges(x, bins=30) if x.size else 10
        ax.hist(x, bins=bins, color="tab:orange", alpha=0.7, label=label)
        fb = f"feedback_{key}"
        if feedback and fb in table:
            y = np.asarray(table[fb], dtype=float)
            ax.hist(y[np.isfinite(y)], bins=bins, color="tab:blue", alpha=0.6,
                    label="feed-forward + feedback")
        p95 = statistics.get(key, {}).get("p95")
        if p95 is not None:
            ax.axvline(p95, color="tab:red", linestyle=":", label=f"p95 {p95:.3g} {unit}")
        ax.set_xlabel(f"final {key.replace('_', ' ')} ({unit})")
        ax.set_ylabel("samples")
        ax.legend(fontsize=7)
    top = statistics.get("sensitivity", {}).get("most_influential")
    ax = axes[2]
    if top is not None and top in table:
        rho = statistics["sensitivity"]["rho"][top]
        ax.scatter(np.asarray(table[top], float), np.asarray(table["position_error"], float),
                   s=6, alpha=0.5, color="tab:orange")
        ax.set_xlabel(f"{top} (drawn perturbation)")
        ax.set_ylabel("final position error (m)")
        ax.set_title(f"most influential: {top} (Spearman ρ = {rho:+.2f})", fontsize=9)
    else:
        ax.text(0.5, 0.5, "no perturbation drawn", ha="center", va="center")
        ax.set_axis_off()
    return _png(fig)
