"""PNG figures of a mission run (matplotlib, Agg canvas; the only module importing it).

Every function draws on a fresh :class:`matplotlib.figure.Figure` attached to an Agg
canvas (no pyplot, no global state) and returns the PNG file as bytes, ready for
:class:`geoauv.report.html.Image`.  Units follow docs/conventions.md: N and N·m for
wrenches, m and degrees for poses, N for thrust; the earth frame is NED (z down), so
the 3D plot has its z axis inverted.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._optional import require

__all__ = ["path3d_figure", "pose_figure", "thruster_figure", "wrench_figure"]

Array = NDArray[np.float64]

_WRENCH_LABELS = ("σ1 surge force (N)", "σ2 sway force (N)", "σ3 heave force (N)",
                  "σ4 roll moment (N·m)", "σ5 pitch moment (N·m)", "σ6 yaw moment (N·m)")
_POSE_LABELS = ("x north (m)", "y east (m)", "z down (m)", "φ roll (deg)", "θ pitch (deg)",
                "ψ yaw (deg)")
_PLAN_STYLE = {"color": "tab:blue", "linestyle": "--", "linewidth": 1.4}
_SIM_STYLE = {"color": "tab:orange", "linestyle": "-", "linewidth": 1.2}


def _figure(width: float, height: float) -> Any:
    require("matplotlib", "report figures", "report")
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _png(fig: Any) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    return buf.getvalue()


def _rows(values: Any, width: int | None, name: str) -> Array:
    a = np.asarray(values, dtype=float)
    if a.ndim == 1 and width is not None and a.shape[0] == width:
        a = a[None, :]
    if a.ndim != 2 or (width is not None and a.shape[1] != width):
        raise ValueError(f"{name}: expected an array of shape (n, {width}), found {a.shape}")
    return a


def wrench_figure(t: Any, planned_wrench: Any, applied_wrench: Any | None = None, *,
                  t_applied: Any = None, title: str | None = None) -> bytes:
    """The six wrench components σ1..σ6 against time (like the seed's Fig. 27).

    t : (n,) s; planned_wrench : (n, 6) what the plan asks for (N, N·m), solid.
    applied_wrench : (m, 6) the wrench the thrusters actually give, drawn as steps
        (sample-and-hold); at ``t_applied`` (m,) when given, else at ``t``.
    """
    tt = np.asarray(t, dtype=float)
    wp = _rows(planned_wrench, 6, "planned_wrench")
    fig = _figure(10.0, 7.0)
    axes = fig.subplots(3, 2, sharex=True)
    wa = ta = None
    if applied_wrench is not None:
        wa = _rows(applied_wrench, 6, "applied_wrench")
        ta = tt if t_applied is None else np.asarray(t_applied, dtype=float)
    for i in range(6):
        ax = axes[i % 3, i // 3]
        ax.plot(tt, wp[:, i], color="tab:blue", linewidth=1.4, label="planned")
        if wa is not None and ta is not None:
            ax.plot(ta, wa[:, i], color="tab:orange", linewidth=1.0, drawstyle="steps-post",
                    label="applied")
        vals = wp[:, i] if wa is None else np.concatenate([wp[:, i], wa[:, i]])
        if vals.size and float(np.ptp(vals)) < 1e-9 and float(np.max(np.abs(vals))) < 1e-9:
            ax.set_ylim(-1.0, 1.0)          # numerically zero: do not magnify round-off
        ax.set_ylabel(_WRENCH_LABELS[i], fontsize=8)
        ax.grid(True, alpha=0.3)
        ax.tick_params(labelsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("t (s)")
    axes[0, 0].legend(fontsize=8, loc="best")
    fig.suptitle(title or "Control wrench (body frame)", fontsize=11)
    return _png(fig)


def pose_figure(t_plan: Any, plan_pose6: Any, t_sim: Any, sim_pose6: Any, *,
                title: str | None = None) -> bytes:
    """x, y, z (m) and φ, θ, ψ (deg) against time: planned dashed, simulated solid.

    plan_pose6 : (n, 6) at t_plan (n,); sim_pose6 : (m, 6) at t_sim (m,).
    """
    tp = np.asarray(t_plan, dtype=float)
    ts = np.asarray(t_sim, dtype=float)
    pp = _rows(plan_pose6, 6, "plan_pose6")
    sp = _rows(sim_pose6, 6, "sim_pose6")
    fig = _figure(10.0, 7.0)
    axes = fig.subplots(3, 2, sharex=True)
    for i in range(6):
        ax = axes[i % 3, i // 3]
        ax.plot(tp, pp[:, i], label="planned", **_PLAN_STYLE)
        ax.plot(ts, sp[:, i], label="simulated", **_SIM_STYLE)
        ax.set_ylabel(_POSE_LABELS[i], fontsize=8)
        ax.grid(True, alpha=0.3)
        ax.tick_params(labelsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("t (s)")
    axes[0, 0].legend(fontsize=8, loc="best")
    fig.suptitle(title or "Pose: planned (dashed) and simulated (solid)", fontsize=11)
    return _png(fig)


def thruster_figure(t: Any, forces: Any, limits: Any, names: Sequence[str],
                    commands: Any = None, *, command_unit: str = "",
                    command_ranges: Sequence[tuple[float, float] | None] | None = None,
                    title: str | None = None) -> bytes:
    """Per-thruster thrust (N, steps) with its limits (dashed red lines).

    t : (n_t,) s; forces : (n_t, n) N; limits : (min (n,), max (n,)) N, infinite
    bounds are not drawn; names : n thruster names; commands : optional (n_t, n)
    commands (V or normalised, NaN for a thruster without a map) on a second axis,
    whose limits are the thruster's ``command_ranges[k]`` when given (so that the ends
    of the command range line up with the thrust limits).
    """
    tt = np.asarray(t, dtype=float)
    u = _rows(forces, None, "forces")
    n = u.shape[1]
    if len(names) != n:
        raise ValueError(f"names: expected {n} names, found {len(names)}")
    lo, hi = (np.broadcast_to(np.asarray(x, dtype=float), (n,)) for x in limits)
    cmd = None if commands is None else _rows(commands, n, "commands")
    cols = 2 if n > 1 else 1
    rows = int(np.ceil(n / cols))
    fig = _figure(10.0, max(2.6, 1.9 * rows + 0.8))
    axes = np.atleast_1d(fig.subplots(rows, cols, sharex=True, squeeze=False)).ravel()
    for k in range(n):
        ax = axes[k]
        ax.plot(tt, u[:, k], drawstyle="steps-post", color="tab:green", linewidth=1.2,
                label="thrust")
        for bound in (lo[k], hi[k]):
            if np.isfinite(bound):
                ax.axhline(bound, color="tab:red", linestyle="--", linewidth=0.9)
        if np.isfinite(lo[k]) and np.isfinite(hi[k]) and hi[k] > lo[k]:
            pad = 0.06 * (hi[k] - lo[k])
            ax.set_ylim(min(lo[k], np.nanmin(u[:, k])) - pad,
                        max(hi[k], np.nanmax(u[:, k])) + pad)
        ax.set_title(f"{k + 1}: {names[k]}", fontsize=9)
        ax.set_ylabel("N", fontsize=8)
        ax.grid(True, alpha=0.3)
        ax.tick_params(labelsize=8)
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
    for ax in axes[n:]:
        ax.set_visible(False)
    for ax in axes[max(0, n - cols):n]:
        ax.set_xlabel("t (s)")
    fig.suptitle(title or "Thruster forces (limits dashed red)", fontsize=11)
    return _png(fig)


def path3d_figure(plan_positions: Any, sim_positions: Any, rotations: Any = None,
                  every: int = 50, *, title: str | None = None) -> bytes:
    """The path in 3D (NED, z axis pointing down): planned dashed blue, simulated
    orange, with the body axes (x red, y green, z blue) drawn every ``every`` samples
    of the simulated run (``rotations`` (m, 3, 3) body → earth, matching sim_positions).
    """
    pp = _rows(plan_positions, 3, "plan_positions")
    sp = _rows(sim_positions, 3, "sim_positions")
    fig = _figure(8.0, 7.0)
    ax = fig.add_subplot(projection="3d")
    ax.plot(pp[:, 0], pp[:, 1], pp[:, 2], label="planned", **_PLAN_STYLE)
    ax.plot(sp[:, 0], sp[:, 1], sp[:, 2], label="simulated", **_SIM_STYLE)
    ax.scatter(*pp[0], color="black", s=18, label="start")
    ax.scatter(*pp[-1], color="tab:blue", marker="x", s=30, label="planned end")
    both = np.vstack([pp, sp])
    span = float(np.max(both.max(axis=0) - both.min(axis=0)))
    span = span if span > 1e-9 else 1.0
    if rotations is not None:
        rot = np.asarray(rotations, dtype=float)
        if rot.shape != (sp.shape[0], 3, 3):
            raise ValueError(f"rotations: expected shape ({sp.shape[0]}, 3, 3), "
                             f"found {rot.shape}")
        step = max(1, int(every))
        idx = np.unique(np.append(np.arange(0, sp.shape[0], step), sp.shape[0] - 1))
        length = 0.08 * span
        for j, colour in enumerate(("tab:red", "tab:green", "tab:blue")):
            d = rot[idx, :, j] * length
            ax.quiver(sp[idx, 0], sp[idx, 1], sp[idx, 2], d[:, 0], d[:, 1], d[:, 2],
                      color=colour, linewidth=0.8, arrow_length_ratio=0.2)
    centre = 0.5 * (both.max(axis=0) + both.min(axis=0))
    half = 0.55 * span
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] + half, centre[2] - half)      # z down: deeper is lower
    ax.set_xlabel("x north (m)")
    ax.set_ylabel("y east (m)")
    ax.set_zlabel("z down (m)")
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title(title or "Path (NED); body axes x red, y green, z blue", fontsize=10)
    return _png(fig)


def montecarlo_figure(table: Any, statistics: dict[str, Any], *,
                      feedback: bool = False) -> bytes:
    """Histograms of the final position and attitude errors (open loop, and feed-forward +
    feedback when present) and a scatter of the position error against the parameter
    that drives it most (Spearman rank correlation).  Returns PNG bytes."""
    fig = _figure(11.0, 3.6)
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
