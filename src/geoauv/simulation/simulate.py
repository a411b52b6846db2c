"""The simulator: integrate the full nonlinear model from an initial pose and twist.

One entry point, :func:`simulate`, for one vehicle (fixed-step RKMK4 or adaptive
``solve_ivp``) and :func:`simulate_batch` for N vehicles at once (vectorised RKMK4:
one numpy call per stage for the whole batch).  Results are frozen dataclasses with a
``status``: divergence or NaN is detected at the step where it happens and reported,
never returned silently.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

from .._validate import as_array, as_float
from ..dynamics.equations import acceleration_unchecked, parameters_of
from ..dynamics.parameters import ModelParameters
from ..errors import InputError
from ..geometry.rotations import (
    euler_from_rotation,
    quaternion_from_rotation,
    rotation_from_quaternion,
)
from ..vehicle.model import Vehicle
from .inputs import ControlInput, as_control_input
from .integrators import Dynamics, quaternion_rhs, rkmk4_step

__all__ = ["SimulationResult", "BatchSimulationResult", "simulate", "simulate_batch",
           "time_grid"]

Array = NDArray[np.float64]

#: Largest |twist| component (m/s or rad/s) before a run is declared diverged.
DEFAULT_MAX_SPEED = 1.0e3


@dataclass(frozen=True)
class SimulationResult:
    """A simulated trajectory of one vehicle.

    t : (n,) s.  positions : (n, 3) earth frame (NED) m.  rotations : (n, 3, 3) body →
    earth.  twists : (n, 6) body (ν, Ω).  wrenches : (n, 6) control wrench applied at
    t (body, about O_B).  thrusts : (n, k) thruster forces, or None when the input was
    a wrench.  status : "success", "diverged" or "failed"; message says what happened
    and when.  method : "rkmk4" or the solve_ivp method name.
    """

    t: Array
    positions: Array
    rotations: Array
    twists: Array
    wrenches: Array
    thrusts: Array | None
    status: str
    message: str
    method: str

    @property
    def success(self) -> bool:
        return self.status == "success"

    @property
    def euler(self) -> Array:
        """(n, 3) ZYX Euler angles (φ, θ, ψ) in rad, for display only."""
        return euler_from_rotation(self.rotations)

    @property
    def euler_deg(self) -> Array:
        return np.degrees(self.euler)

    @property
    def final_rotation(self) -> Array:
        return self.rotations[-1]

    @property
    def final_position(self) -> Array:
        return self.positions[-1]

    def summary(self) -> dict[str, Any]:
        """A JSON-friendly summary of the run."""
        e = self.euler_deg[-1]
        return {
            "status": self.status,
            "message": self.message,
            "method": self.method,
            "duration": float(self.t[-1] - self.t[0]),
            "samples": int(self.t.size),
            "final_position": [float(x) for x in self.positions[-1]],
            "final_euler_deg": [float(x) for x in e],
            "final_twist": [float(x) for x in self.twists[-1]],
            "max_speed": float(np.max(np.linalg.norm(self.twists[:, :3], axis=1))),
            "max_angular_speed": float(np.max(np.linalg.norm(self.twists[:, 3:], axis=1))),
        }


@dataclass(frozen=True)
class BatchSimulationResult:
    """Trajectories of N vehicles: every array of :class:`SimulationResult` with a
    leading axis N (t is shared, (n,)); ``status`` (N,) per vehicle."""

    t: Array
    positions: Array
    rotations: Array
    twists: Array
    wrenches: Array
    status: NDArray[np.str_]
    message: str
    method: str

    @property
    def success(self) -> NDArray[np.bool_]:
        return self.status == "success"

    def member(self, i: int) -> SimulationResult:
        """The i-th vehicle's trajectory as a :class:`SimulationResult`."""
        return SimulationResult(self.t, self.positions[i], self.rotations[i], self.twists[i],
                                self.wrenches[i], None, str(self.status[i]), self.message,
                                self.method)


def time_grid(t0: float, t1: float, dt: float, *extra: Array) -> Array:
    """Uniform steps of at most dt from t0 to t1 with every ``extra`` time inserted."""
    n = max(1, int(np.ceil((t1 - t0) / dt - 1e-9)))
    pts = [np.linspace(t0, t1, n + 1)]
    pts += [np.asarray(e, dtype=float) for e in extra]
    grid = np.unique(np.concatenate(pts))
    grid = grid[(grid >= t0) & (grid <= t1)]
    keep = np.concatenate([[True], np.diff(grid) > 1e-12 * max(1.0, abs(t1))])
    grid = grid[keep]
    grid[-1] = t1
    return grid


def _nearest_index(grid: Array, times: Array) -> NDArray[np.intp]:
    """Index of the grid point nearest to each time (the grid contains every time up to
    the de-duplication tolerance of :func:`time_grid`)."""
    idx = np.clip(np.searchsorted(grid, times), 1, grid.size - 1)
    left_closer = np.abs(grid[idx - 1] - times) <= np.abs(grid[idx] - times)
    return np.where(left_closer, idx - 1, idx)


def _initial_state(initial_pose: Any, initial_twist: Any, batch: tuple[int, ...]
                   ) -> tuple[Array, Array, Array]:
    if initial_pose is None:
        rot = np.broadcast_to(np.eye(3), batch + (3, 3)).copy()
        pos = np.zeros(batch + (3,))
    else:
        r, b = initial_pose
        rot = np.broadcast_to(
            as_array(r, "initial_pose.rotation", (*([None] * (np.ndim(r) - 2)), 3, 3)),
            batch + (3, 3)).copy()
        pos = np.broadcast_to(
            as_array(b, "initial_pose.position", (*([None] * (np.ndim(b) - 1)), 3)),
            batch + (3,)).copy()
        err = np.abs(np.einsum("...ji,...jk->...ik", rot, rot) - np.eye(3)).max()
        if err > 1e-6:
            raise InputError(
                f"initial_pose.rotation: expected an orthonormal matrix, found error {err:.2e}")
    xi = np.zeros(batch + (6,)) if initial_twist is None else np.broadcast_to(
        as_array(initial_twist, "initial_twist", (*([None] * (np.ndim(initial_twist) - 1)), 6)),
        batch + (6,)).copy()
    return rot, pos, xi


def _check_times(duration: float, dt: float) -> tuple[float, float]:
    duration = as_float(duration, "duration", minimum=0.0, strict_minimum=True)
    dt = as_float(dt, "dt", minimum=0.0, strict_minimum=True)
    return duration, dt


def simulate(
    vehicle: Vehicle | ModelParameters,
    duration: float,
    control: ControlInput | Any = None,
    *,
    initial_pose: tuple[Any, Any] | None = None,
    initial_twist: Any = None,
    method: str = "rkmk4",
    dt: float = 0.01,
    record_dt: float | None = None,
    rtol: float = 1e-9,
    atol: float = 1e-11,
    max_speed: float = DEFAULT_MAX_SPEED,
    t0: float = 0.0,
) -> SimulationResult:
    """Simulate one vehicle for ``duration`` seconds.

    Parameters
    ----------
    vehicle : Vehicle or single (unbatched) ModelParameters.
    duration : s, > 0.
    control : a ControlInput (see :mod:`geoauv.simulation.inputs`), a callable
        t → wrench (6,), a constant wrench (6,), or None (no control).  A ControlInput's
        optional ``feedback`` (t, R, b, ξ) → (6,) is added to its wrench at every
        evaluation of the dynamics (state feedback, e.g. :mod:`geoauv.mission.tracking`).
    initial_pose : (R (3, 3) body → earth, b (3,) m), default identity at the origin.
    initial_twist : (6,) body twist, default rest.
    method : "rkmk4" (fixed step dt, order 4 on SE(3)) or a ``solve_ivp`` method name
        ("RK45", "DOP853", "Radau", …) for adaptive integration with unit quaternions.
    dt : fixed step, s (rkmk4); also the default recording interval.
    record_dt : recording interval, s (default dt); inputs' breakpoints are recorded too.
    rtol, atol : tolerances of the adaptive methods.
    max_speed : a run whose twist exceeds this (m/s or rad/s) is reported "diverged".
    """
    params = parameters_of(vehicle)
    if params.batch_shape:
        raise InputError("vehicle: expected unbatched parameters, found a batch "
                         f"of {params.batch_shape[0]}; use simulate_batch")
    duration, dt = _check_times(duration, dt)
    record_dt = dt if record_dt is None else as_float(record_dt, "record_dt", minimum=0.0,
                                                      strict_minimum=True)
    ctl = as_control_input(control)
    t1 = t0 + duration
    inner_breaks = ctl.breakpoints[(ctl.breakpoints > t0) & (ctl.breakpoints < t1)]
    records = time_grid(t0, t1, record_dt, inner_breaks)
    rot, pos, xi = _initial_state(initial_pose, initial_twist, ())
    fb = ctl.feedback

    def f_on(a: float, b: float) -> Dynamics:
        # Inputs jump only at step boundaries; inside [a, b] use the left limit at b
        # so that a step ending at a breakpoint sees the value it started with.
        right = float(np.nextafter(b, a))

        def f(t: float, r: Array, p: Array, x: Array) -> Array:
            tc = min(t, right)
            w = ctl.wrench(tc)
            if fb is not None:
                w = w + fb(tc, r, p, x)
            return acceleration_unchecked(params, r, x, w)

        return f

    n = records.size
    out_r = np.empty((n, 3, 3))
    out_b = np.empty((n, 3))
    out_x = np.empty((n, 6))
    out_r[0], out_b[0], out_x[0] = rot, pos, xi
    status, message, last = "success", f"integrated {duration:g} s", n - 1

    if method == "rkmk4":
        grid = time_grid(t0, t1, dt, inner_breaks, records)
        rec_index = _nearest_index(grid, records)
        k = 1
        for i in range(grid.size - 1):
            h = grid[i + 1] - grid[i]
            rot, pos, xi = rkmk4_step(f_on(grid[i], grid[i + 1]), grid[i], h, rot, pos, xi)
            bad = _bad_state(rot, pos, xi, max_speed)
            if bad:
                status, message = "diverged", f"{bad} at t = {grid[i + 1]:.6g} s"
                last = k - 1
                break
            if k < n and i + 1 == rec_index[k]:
                out_r[k], out_b[k], out_x[k] = rot, pos, xi
                k += 1
    else:
        y = np.concatenate([pos, quaternion_from_rotation(rot), xi])
        edges = np.concatenate([[t0], inner_breaks, [t1]])
        k = 1
        for a, b_ in zip(edges[:-1], edges[1:], strict=True):
            want = records[(records > a) & (records <= b_ + 1e-12)]
            rhs = quaternion_rhs(f_on(a, b_))
            try:
                sol = solve_ivp(rhs, (a, b_), y, method=method, t_eval=want, rtol=rtol,
                                atol=atol)
            except ValueError as exc:  # unknown method name and the like
                raise InputError(f"method: expected 'rkmk4' or a solve_ivp method, "
                                 f"found {method!r} ({exc})") from None
            ys = sol.y.T
            for row in ys:
                q = row[3:7] / np.linalg.norm(row[3:7])
                out_b[k], out_r[k], out_x[k] = row[0:3], rotation_from_quaternion(q), row[7:]
                k += 1
            bad = "" if sol.success else sol.message
            if not bad and ys.size:
                bad = _bad_state(out_r[k - 1], out_b[k - 1], out_x[k - 1], max_speed)
            if bad:
                status, message, last = "diverged", f"{bad} before t = {b_:.6g} s", k - 1
                break
            y = sol.y[:, -1].copy()
            y[3:7] /= np.linalg.norm(y[3:7])
    keep = slice(0, last + 1)
    t = records[keep]
    wrenches = np.array([ctl.wrench(ti) for ti in t]).reshape(t.size, 6)
    if fb is not None:
        wrenches = wrenches + np.array(
            [fb(ti, out_r[i], out_b[i], out_x[i]) for i, ti in enumerate(t)]).reshape(t.size, 6)
    thrusts = None if ctl.thrust is None else np.array([ctl.thrust(ti) for ti in t])
    return SimulationResult(t, out_b[keep], out_r[keep], out_x[keep], wrenches, thrusts,
                            status, message, method)


def _bad_state(rot: Array, pos: Array, xi: Array, max_speed: float) -> str:
    if not (np.all(np.isfinite(xi)) and np.all(np.isfinite(pos)) and np.all(np.isfinite(rot))):
        return "NaN or infinite state"
    if np.max(np.abs(xi)) > max_speed:
        return f"twist exceeded {max_speed:g}"
    return ""


def simulate_batch(
    params: ModelParameters,
    duration: float,
    control: ControlInput | Any = None,
    *,
    initial_pose: tuple[Any, Any] | None = None,
    initial_twist: Any = None,
    dt: float = 0.01,
    record_dt: float | None = None,
    record: str = "all",
    max_speed: float = DEFAULT_MAX_SPEED,
    t0: float = 0.0,
) -> BatchSimulationResult:
    """Simulate N vehicles at once with the vectorised fixed-step RKMK4 scheme.

    params : batched ModelParameters (leading axis N), e.g. from
        ``ModelParameters.stack`` or ``ModelParameters.batched``.
    control : ControlInput or callable t → (N, 6) or (6,) wrench (shared).  A
        ControlInput's ``feedback`` (t, R (N, 3, 3), b (N, 3), ξ (N, 6)) → (N, 6) is added
        at every stage (closed-loop batches).
    initial_pose, initial_twist : as in :func:`simulate`, broadcast to (N, …).
    record : "all" (every record_dt) or "final" (only the initial and final states —
        what a Monte-Carlo study needs, with memory independent of the duration).
    A vehicle that diverges is frozen at its last finite state and marked "diverged";
    the others go on.
    """
    if not params.batch_shape:
        raise InputError("params: expected batched parameters (leading axis N), "
                         "found a single model; use simulate or params.batched(n)")
    nb = params.batch_shape[0]
    duration, dt = _check_times(duration, dt)
    if record not in ("all", "final"):
        raise InputError(f"record: expected 'all' or 'final', found {record!r}")
    record_dt = dt if record_dt is None else as_float(record_dt, "record_dt", minimum=0.0,
                                                      strict_minimum=True)
    ctl = as_control_input(control)
    t1 = t0 + duration
    inner_breaks = ctl.breakpoints[(ctl.breakpoints > t0) & (ctl.breakpoints < t1)]
    records = (np.array([t0, t1]) if record == "final"
               else time_grid(t0, t1, record_dt, inner_breaks))
    rot, pos, xi = _initial_state(initial_pose, initial_twist, (nb,))
    fb = ctl.feedback
    alive = np.ones(nb, dtype=bool)
    when = np.full(nb, np.nan)

    def f_on(a: float, b: float) -> Dynamics:
        right = float(np.nextafter(b, a))

        def f(t: float, r: Array, p: Array, x: Array) -> Array:
            tc = min(t, right)
            w = np.broadcast_to(ctl.wrench(tc), (nb, 6))
            if fb is not None:
                w = w + fb(tc, r, p, x)
            return acceleration_unchecked(params, r, x, w)

        return f

    n = records.size
    out_r = np.empty((nb, n, 3, 3))
    out_b = np.empty((nb, n, 3))
    out_x = np.empty((nb, n, 6))
    out_r[:, 0], out_b[:, 0], out_x[:, 0] = rot, pos, xi
    grid = time_grid(t0, t1, dt, inner_breaks, records)
    rec_index = _nearest_index(grid, records)
    k = 1
    with np.errstate(invalid="ignore", over="ignore"):
        for i in range(grid.size - 1):
            h = grid[i + 1] - grid[i]
            nr, nbp, nx = rkmk4_step(f_on(grid[i], grid[i + 1]), grid[i], h, rot, pos, xi)
            ok = (np.isfinite(nx).all(axis=1) & np.isfinite(nbp).all(axis=1)
                  & np.isfinite(nr).all(axis=(1, 2)) & (np.abs(nx).max(axis=1) <= max_speed))
            newly_bad = alive & ~ok
            when[newly_bad] = grid[i + 1]
            alive &= ok
            rot = np.where(alive[:, None, None], nr, rot)
            pos = np.where(alive[:, None], nbp, pos)
            xi = np.where(alive[:, None], nx, xi)
            if k < n and i + 1 == rec_index[k]:
                out_r[:, k], out_b[:, k], out_x[:, k] = rot, pos, xi
                k += 1
    status = np.where(alive, "success", "diverged")
    bad = int((~alive).sum())
    message = (f"integrated {duration:g} s for {nb} vehicles" if bad == 0 else
               f"{bad} of {nb} vehicles diverged (first at t = {np.nanmin(when):.6g} s)")
    wrenches = np.stack([np.broadcast_to(ctl.wrench(ti), (nb, 6)) for ti in records], axis=1)
    if fb is not None:
        wrenches = wrenches + np.stack(
            [np.broadcast_to(fb(ti, out_r[:, j], out_b[:, j], out_x[:, j]), (nb, 6))
             for j, ti in enumerate(records)], axis=1)
    return BatchSimulationResult(records, out_b, out_r, out_x, wrenches, status, message,
                                 "rkmk4")
