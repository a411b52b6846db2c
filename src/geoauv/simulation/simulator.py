"""The simulator: integrate the full nonlinear model from an initial pose and twist.

One entry point, :func:`simulate`, for one vehicle (fixed-step RKMK4 or adaptive
``solve_ivp``) and :func:`simulate_batch` for N vehicles at once (vectorised RKMK4:
one numpy call per stage for the whole batch).  Results are frozen dataclasses with a
``status``: divergence or NaN is detected at the step where it happens and reported,
never returned silently.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._validate import as_array, as_float
from ..dynamics.compiled import pack
from ..dynamics.equations import parameters_of
from ..dynamics.parameters import ModelParameters
from ..errors import InputError
from ..geometry.rotations import (
    euler_from_rotation,
    quaternion_from_rotation,
    rotation_from_quaternion,
)
from ..vehicle.model import Vehicle
from . import kernels
from .inputs import ControlInput, ThrusterLaw, as_control_input

__all__ = ["SimulationResult", "BatchSimulationResult", "simulate", "simulate_batch",
           "step_each", "time_grid"]

Array = NDArray[np.float64]

#: Largest |twist| component (m/s or rad/s) before a run is declared diverged.
DEFAULT_MAX_SPEED = 1.0e3

#: Adaptive methods: a step shorter than this (s) before the end of a segment is a
#: step-size collapse, reported as divergence.
DEFAULT_MIN_STEP = 1.0e-7

#: solve_ivp methods accepted by :func:`simulate`.
ADAPTIVE_METHODS = ("RK23", "RK45", "DOP853", "Radau", "BDF", "LSODA")

#: Floats of control wrenches prepared per call of the compiled stepping kernel.
_BLOCK_FLOATS = 1 << 20

_WHY = {kernels.NONFINITE: "NaN or infinite state"}


@dataclass(frozen=True)
class SimulationResult:
    """A simulated trajectory of one vehicle.

    t : (n,) s.  positions : (n, 3) earth frame (NED) m.  rotations : (n, 3, 3) body →
    earth.  twists : (n, 6) body (ν, Ω).  wrenches : (n, 6) control wrench applied at
    t (body, about O_B).  thrusts : (n, k) thruster forces, or None when the input was
    a wrench.  status : "success" or "diverged" (:data:`geoauv.errors.STATUSES`);
    ``ok`` is status == "success" (``success`` is the same, kept as an alias); message
    says what happened and when.  method : "rkmk4" or the solve_ivp method name.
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
    def ok(self) -> bool:
        """Whether the run reached its end (status "success")."""
        return self.status == "success"

    @property
    def success(self) -> bool:
        """Alias of :attr:`ok`."""
        return self.ok

    @property
    def euler(self) -> Array:
        """(n, 3) ZYX Euler angles (φ, θ, ψ) in rad, for display only."""
        return euler_from_rotation(self.rotations)

    @property
    def euler_deg(self) -> Array:
        """(n, 3) ZYX Euler angles (φ, θ, ψ) in degrees, for display only."""
        return np.degrees(self.euler)

    @property
    def final_rotation(self) -> Array:
        """(3, 3) the last recorded rotation, body → earth."""
        return self.rotations[-1]

    @property
    def final_position(self) -> Array:
        """(3,) the last recorded position, m (NED)."""
        return self.positions[-1]

    def summary(self) -> dict[str, Any]:
        """A JSON-friendly summary of the run.

        Returns
        -------
        dict
            status, ok, message, method, duration (s), samples, final_position (m),
            final_euler_deg, final_twist (m/s, rad/s), final_angular_velocity_deg_s,
            max_speed (m/s), max_angular_speed (rad/s), max_angular_speed_deg_s, and
            ``units``: the unit of each number.
        """
        e = self.euler_deg[-1]
        return {
            "status": self.status,
            "ok": self.ok,
            "message": self.message,
            "method": self.method,
            "duration": float(self.t[-1] - self.t[0]),
            "samples": int(self.t.size),
            "final_position": [float(x) for x in self.positions[-1]],
            "final_euler_deg": [float(x) for x in e],
            "final_twist": [float(x) for x in self.twists[-1]],
            "max_speed": float(np.max(np.linalg.norm(self.twists[:, :3], axis=1))),
            "max_angular_speed": float(np.max(np.linalg.norm(self.twists[:, 3:], axis=1))),
            "final_angular_velocity_deg_s": [float(x) for x in np.degrees(self.twists[-1, 3:])],
            "max_angular_speed_deg_s": float(np.degrees(
                np.max(np.linalg.norm(self.twists[:, 3:], axis=1)))),
            "units": {"duration": "s", "final_position": "m", "final_euler_deg": "deg",
                      "final_twist": "m/s ×3, rad/s ×3",
                      "final_angular_velocity_deg_s": "deg/s", "max_speed": "m/s",
                      "max_angular_speed": "rad/s", "max_angular_speed_deg_s": "deg/s"},
        }


@dataclass(frozen=True)
class BatchSimulationResult:
    """Trajectories of N vehicles: every array of :class:`SimulationResult` with a
    leading axis N (t is shared, (n,)); ``status`` (N,) per vehicle, "success" or
    "diverged", and ``ok`` (N,) bool (``success`` its alias)."""

    t: Array
    positions: Array
    rotations: Array
    twists: Array
    wrenches: Array
    status: NDArray[np.str_]
    message: str
    method: str
    max_tracking_deviation: Array | None = None
    saturated: NDArray[np.bool_] | None = None

    @property
    def ok(self) -> NDArray[np.bool_]:
        """(N,) whether each vehicle's run reached its end."""
        return self.status == "success"

    @property
    def success(self) -> NDArray[np.bool_]:
        """Alias of :attr:`ok`."""
        return self.ok

    def member(self, i: int) -> SimulationResult:
        """One vehicle's trajectory.

        Parameters
        ----------
        i : int
            The member's index in the batch.

        Returns
        -------
        SimulationResult
            Its trajectory (``thrusts`` None).
        """
        return SimulationResult(self.t, self.positions[i], self.rotations[i], self.twists[i],
                                self.wrenches[i], None, str(self.status[i]), self.message,
                                self.method)


def time_grid(t0: float, t1: float, dt: float, *extra: Array,
              breaks: Array | None = None) -> Array:
    """Uniform steps of at most dt from t0 to t1 with every ``extra`` time inserted and
    every ``breaks`` time kept exactly.

    Parameters
    ----------
    t0, t1 : float
        Start and end, s.
    dt : float
        Largest step, s.
    *extra : arrays
        Times to put on the grid (those outside [t0, t1] are dropped); a time closer
        than 1e-12 · max(1, |t1|) to another grid point is merged with it.
    breaks : array, optional
        Switching times of the input (those strictly inside (t0, t1) are used): each is a
        grid point exactly, never merged or moved by a rounding rule (a uniform or
        ``extra`` point closer than the tolerance to one gives way to it), so that a
        step never straddles a switch.

    Returns
    -------
    (n,) ndarray
        Increasing times from t0 to t1.
    """
    n = max(1, int(np.ceil((t1 - t0) / dt - 1e-9)))
    tol = 1e-12 * max(1.0, abs(t1))
    pts = [np.linspace(t0, t1, n + 1)]
    pts += [np.asarray(e, dtype=float).reshape(-1) for e in extra]
    soft = np.unique(np.concatenate(pts))
    soft = soft[(soft > t0) & (soft < t1)]
    hard = np.zeros(0) if breaks is None else np.asarray(breaks, dtype=float).reshape(-1)
    hard = np.unique(np.concatenate([[t0, t1], hard[(hard > t0) & (hard < t1)]]))
    if soft.size:
        # soft points near a hard one give way to it ...
        i = np.clip(np.searchsorted(hard, soft), 1, hard.size - 1)
        near = np.minimum(np.abs(soft - hard[i - 1]), np.abs(hard[i] - soft))
        soft = soft[near > tol]
    if soft.size > 1:
        # ... and near each other are merged (the first kept)
        soft = soft[np.concatenate([[True], np.diff(soft) > tol])]
    return np.unique(np.concatenate([hard, soft]))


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


def _check_times(duration: float, dt: float, record_dt: float | None
                 ) -> tuple[float, float, float]:
    """Validated (duration, dt, record_dt), record_dt defaulting to dt."""
    duration = as_float(duration, "duration", minimum=0.0, strict_minimum=True)
    dt = as_float(dt, "dt", minimum=0.0, strict_minimum=True)
    record_dt = dt if record_dt is None else as_float(record_dt, "record_dt", minimum=0.0,
                                                      strict_minimum=True)
    return duration, dt, record_dt


def _control_between(control: ControlInput | Any, t0: float, t1: float
                     ) -> tuple[ControlInput, Array]:
    """The control as a :class:`ControlInput` and its breakpoints strictly inside
    (t0, t1)."""
    ctl = as_control_input(control)
    return ctl, ctl.breakpoints[(ctl.breakpoints > t0) & (ctl.breakpoints < t1)]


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
    min_step: float = DEFAULT_MIN_STEP,
    progress: Callable[[float], None] | None = None,
) -> SimulationResult:
    """Simulate one vehicle for ``duration`` seconds.

    Parameters
    ----------
    vehicle : Vehicle or ModelParameters
        The vehicle, or single (unbatched) parameters.
    duration : float
        s, > 0.
    control : ControlInput, Callable, array or None
        A ControlInput (see :mod:`geoauv.simulation.inputs`), a callable t → wrench (6,),
        a constant wrench (6,), or None (no control).  A ControlInput's optional
        ``feedback`` (t, R, b, ξ) → (6,) is added to its wrench at every evaluation of the
        dynamics (state feedback, e.g. :mod:`geoauv.mission.tracking`).
    initial_pose : tuple, optional
        (R (3, 3) body → earth, b (3,) m); default identity at the origin.
    initial_twist : (6,) array, optional
        Body twist; default rest.
    method : str
        "rkmk4" (fixed step dt, order 4 on SE(3)) or a ``solve_ivp`` method name
        ("RK45", "DOP853", "Radau", …) for adaptive integration with unit quaternions.
    dt : float
        Fixed step, s (rkmk4); also the default recording interval.
    record_dt : float, optional
        Recording interval, s (default dt); the inputs' breakpoints are recorded too.
    rtol, atol : float
        Tolerances of the adaptive methods.
    max_speed : float
        A run whose twist exceeds this (m/s or rad/s) is reported "diverged".
    t0 : float
        Time at the start, s (the control is read from t0 to t0 + duration).
    min_step : float
        Adaptive methods only: an accepted step shorter than this (s) before the end of a
        segment is a step-size collapse, reported "diverged".
    progress : callable, optional
        Called with the simulated time reached (s, from ``t0``) as the run goes: after
        every block of fixed steps (open loop), every hundredth of the steps (with state
        feedback) or every accepted adaptive step; it never changes the result.

    Returns
    -------
    SimulationResult
        The recorded trajectory, status "success" or "diverged".  Every method stops at
        the first non-finite state (or, adaptive, derivative), twist above ``max_speed``
        or step-size collapse, with status "diverged", a message saying which and when,
        and the trajectory up to the last good record.  The fixed-step method runs the
        loop of :func:`simulate_batch` on a batch of one.

    Raises
    ------
    InputError
        Batched parameters, a bad time, method, pose or control.
    """
    params = parameters_of(vehicle)
    if params.batch_shape:
        raise InputError("vehicle: expected unbatched parameters, found a batch "
                         f"of {params.batch_shape[0]}; use simulate_batch")
    duration, dt, record_dt = _check_times(duration, dt, record_dt)
    if not (isinstance(method, str) and (method == "rkmk4" or method in ADAPTIVE_METHODS)):
        raise InputError(f"method: expected 'rkmk4' or one of {', '.join(ADAPTIVE_METHODS)}, "
                         f"found {method!r}")
    t1 = t0 + duration
    ctl, inner_breaks = _control_between(control, t0, t1)
    records = time_grid(t0, t1, record_dt, breaks=inner_breaks)
    feedback = _as_batch_feedback(ctl.feedback)
    status, message = "success", f"integrated {duration:g} s"

    if method == "rkmk4":
        grid, rec_index, run = _fixed_step(params, ctl, feedback, 1, t0, t1, dt, records,
                                           inner_breaks, initial_pose, initial_twist,
                                           max_speed, progress)
        out_r, out_b, out_x = run.rotations[0], run.positions[0], run.twists[0]
        last = records.size - 1
        if run.code[0] != kernels.OK:
            i = int(run.bad_step[0])
            why = _WHY.get(int(run.code[0]), f"twist exceeded {max_speed:g}")
            status, message = "diverged", f"{why} at t = {grid[i + 1]:.6g} s"
            last = int(np.searchsorted(rec_index, i, side="right")) - 1
    else:
        rot, pos, xi = _initial_state(initial_pose, initial_twist, ())
        out_r, out_b, out_x, last, bad = _adaptive(
            params, ctl, method, records, inner_breaks, t0, t1, rot, pos, xi, rtol, atol,
            max_speed, min_step, progress)
        if bad:
            status, message = "diverged", bad
    keep = slice(0, last + 1)
    t = records[keep]
    wrenches = _recorded_wrenches(ctl, feedback, t, out_r[None, keep], out_b[None, keep],
                                  out_x[None, keep])[0]
    thrusts = ctl.thrusts(t)
    return SimulationResult(t, out_b[keep], out_r[keep], out_x[keep], wrenches, thrusts,
                            status, message, method)


Feedback = Callable[[float, Array, Array, Array], Any]


def _as_batch_feedback(feedback: Feedback | None) -> Feedback | None:
    """A one-vehicle state feedback ((3, 3), (3,), (6,) → (6,)) as the feedback of a
    batch of one ((1, 3, 3), (1, 3), (1, 6) → (1, 6))."""
    if feedback is None:
        return None

    def batch_of_one(t: float, rot: Array, pos: Array, xi: Array) -> Array:
        return np.asarray(feedback(t, rot[0], pos[0], xi[0]), dtype=float).reshape(1, 6)

    return batch_of_one


def _fixed_step(params: ModelParameters, ctl: ControlInput, feedback: Feedback | None,
                nb: int, t0: float, t1: float, dt: float, records: Array,
                inner_breaks: Array, initial_pose: tuple[Any, Any] | None,
                initial_twist: Any, max_speed: float,
                progress: Callable[[float], None] | None = None
                ) -> tuple[Array, NDArray[np.intp], _Run]:
    """The fixed-step RKMK4 run of ``nb`` vehicles shared by :func:`simulate` (nb = 1)
    and :func:`simulate_batch`: the step grid (every record time and breakpoint on it),
    the grid index of each record, and the run."""
    rot, pos, xi = _initial_state(initial_pose, initial_twist, (nb,))
    grid = time_grid(t0, t1, dt, records, breaks=inner_breaks)
    rec_index = _nearest_index(grid, records)
    return grid, rec_index, _rkmk4(params, ctl, feedback, grid, rec_index, rot, pos, xi,
                                   max_speed, progress)


def _recorded_wrenches(ctl: ControlInput, feedback: Feedback | None, t: Array, rot: Array,
                       pos: Array, xi: Array) -> Array:
    """The control wrench applied at the record times t (n,) to N recorded states
    (rot (N, n, 3, 3), pos (N, n, 3), xi (N, n, 6)): ``ctl`` plus the state feedback,
    (N, n, 6)."""
    nb = rot.shape[0]
    w_rec = ctl.wrenches(t).reshape(t.size, -1, 6)
    if w_rec.shape[1] != nb:
        w_rec = np.broadcast_to(w_rec, (t.size, nb, 6)).copy()
    wrenches = np.swapaxes(w_rec, 0, 1)
    at_times = getattr(ctl.feedback, "at_times", None)
    if feedback is not None and at_times is not None and nb == 1:
        # a feedback that evaluates many times at once (one vehicle's tracking law): all
        # record times in one call instead of one Python call per record time
        wrenches = wrenches + np.asarray(at_times(t, rot[0], pos[0], xi[0]),
                                         dtype=float)[None]
    elif feedback is not None:
        fb = np.array([feedback(ti, rot[:, j], pos[:, j], xi[:, j]) for j, ti in enumerate(t)],
                      dtype=float).reshape(t.size, -1, 6)
        wrenches = wrenches + np.swapaxes(np.broadcast_to(fb, (t.size, nb, 6)), 0, 1)
    return wrenches


@dataclass
class _Run:
    rotations: Array
    positions: Array
    twists: Array
    code: NDArray[np.int64]
    bad_step: NDArray[np.int64]
    deviation: Array | None = None
    saturated: NDArray[np.bool_] | None = None


def _stage_times(grid: Array) -> Array:
    """(steps, 3): the times at which step i reads the input — its start, middle and end,
    the end as the left limit (inputs jump only at step boundaries, so a step ending at a
    breakpoint sees the value it started with)."""
    a, b = grid[:-1], grid[1:]
    h = b - a
    right = np.nextafter(b, a)
    return np.stack([np.minimum(a, right), np.minimum(a + 0.5 * h, right),
                     np.minimum(a + h, right)], axis=1)


def _wrench_rows(w: Array, nb: int, where: str) -> Array:
    w = np.asarray(w, dtype=float)
    if w.shape[-1:] != (6,) or w.ndim > 2 or (w.ndim == 2 and w.shape[0] not in (1, nb)):
        raise InputError(f"control: expected a wrench of shape (6,) or ({nb}, 6) {where}, "
                         f"found {w.shape}")
    return w.reshape(-1, 6)


def _c(a: Any, dtype: Any = np.float64) -> Any:
    """A C-contiguous, writable array (one type per argument of the compiled kernel)."""
    return np.require(a, dtype, ["C", "W"])


def _members(m: int, nb: int, what: str) -> NDArray[np.int64]:
    """Each of nb vehicles' column of a table with m columns (1: shared)."""
    if m == 1:
        return np.zeros(nb, dtype=np.int64)
    if m != nb:
        raise InputError(f"control: expected {what} for 1 or {nb} vehicles, found {m}")
    return np.arange(nb, dtype=np.int64)


def hold_rows(times: Array, t: Array) -> NDArray[np.int64]:
    """Index of the sample-and-hold row active at each t (row k on [t_k, t_{k+1})).

    Parameters
    ----------
    times : (m,) array
        The rows' start times, s, increasing.
    t : (k,) array
        Times, s.

    Returns
    -------
    (k,) ndarray of int64
        The rows, clamped to 0 … m − 1.
    """
    k = np.searchsorted(times, t, side="right") - 1
    return _c(np.clip(k, 0, len(times) - 1), np.int64)


def nearest_rows(times: Array, t: Array) -> NDArray[np.int64]:
    """Index of the tabulated time nearest to each t, the earlier one on a tie (the row a
    tabulated reference, ``geoauv.mission.tracking.Reference.at``, reads).

    Parameters
    ----------
    times : (m,) array
        The table's times, increasing, s.
    t : array
        Times, s.

    Returns
    -------
    int64 ndarray
        Rows of the table, the shape of ``t``.
    """
    times = np.asarray(times, dtype=float)
    t = np.asarray(t, dtype=float)
    i = np.searchsorted(times, t)
    i = np.minimum(i, times.size - 1)
    back = (i > 0) & (np.abs(times[np.maximum(i - 1, 0)] - t) <= np.abs(times[i] - t))
    return _c(np.where(back, i - 1, i), np.int64)


class _Kernel:
    """The arguments of :func:`kernels.fly_block` for one run, unused ones as empty
    arrays of their fixed types (so that the kernel is compiled once)."""

    def __init__(self, params: ModelParameters, nb: int, grid: Array, max_speed: float,
                 rec_index: NDArray[Any]) -> None:
        rows, tx, ty, tn, flags = pack(params)
        self.model = (rows, _members(rows.shape[0], nb, "parameters"), tx, ty, tn, flags)
        self.grid = grid
        self.goff = np.zeros(nb, dtype=np.int64)
        self.max_speed = float(max_speed)
        n_rec = rec_index.size
        self.out = (np.empty((nb, n_rec, 3, 3)), np.empty((nb, n_rec, 3)),
                    np.empty((nb, n_rec, 6)))
        steps = grid.size - 1
        self.rec_slot = np.full(steps, -1, dtype=np.int64)
        self.rec_slot[rec_index[1:] - 1] = np.arange(1, n_rec)
        self.code = np.zeros(nb, dtype=np.int64)
        self.bad_step = np.full(nb, -1, dtype=np.int64)
        self.dev = np.zeros(nb)
        self.sat = np.zeros(nb, dtype=np.bool_)
        e1, e2, e3 = np.zeros(0), np.zeros((0, 0)), np.zeros((0, 0, 0))
        ei = np.zeros((0, 3), dtype=np.int64)
        # thrusters: B, limits, gain, deadband, each vehicle's row of them
        self.thrusters = (e2, e1, e1, e2, e2, np.zeros(nb, dtype=np.int64))
        # feedback: reference table and rows, gains and rows, allocation
        self.feedback = (e3, e2, e2, ei, e3, e3, ei, e2)

    def run(self, rot: Array, pos: Array, xi: Array, s0: int, nsteps: int, forces: Array,
            frow: NDArray[np.int64], fmem: NDArray[np.int64], options: int) -> None:
        out_r, out_b, out_x = self.out
        kernels.fly_block(*self.model, rot, pos, xi, self.code, self.bad_step, self.grid,
                          int(s0), self.goff, int(nsteps), _c(forces), frow, fmem,
                          *self.thrusters, *self.feedback, int(options), self.max_speed,
                          self.rec_slot[s0:s0 + nsteps], out_r, out_b, out_x, self.dev,
                          self.sat)

    def use_law(self, law: ThrusterLaw, nb: int, stage_t: Array) -> tuple[Array, Any, int]:
        """Set the thruster and feedback arguments of ``law``; returns the forces table
        (k, M, n), each vehicle's column and the options."""
        b = _c(law.thruster_matrix)
        n = b.shape[1]
        forces = np.asarray(law.forces, dtype=float)
        if forces.ndim == 2:
            forces = forces[:, None, :]
        fmem = _members(forces.shape[1], nb, "thruster forces")

        gain = (np.ones((1, n)) if law.gain is None
                else np.asarray(law.gain, dtype=float).reshape(-1, n))
        dead = (np.zeros((1, n)) if law.deadband is None
                else np.asarray(law.deadband, dtype=float).reshape(-1, n))
        q = max(gain.shape[0], dead.shape[0])
        gain, dead = _c(np.broadcast_to(gain, (q, n))), _c(np.broadcast_to(dead, (q, n)))
        gmem = _members(q, nb, "thruster gains and deadbands")
        self.thrusters = (b, _c(np.broadcast_to(law.lower, (n,))),
                          _c(np.broadcast_to(law.upper, (n,))), gain, dead, gmem)
        options = 0
        ref = law.reference
        if ref is not None and (law.allocation is not None or law.track_deviation):
            refi = nearest_rows(ref.times, stage_t)
            kp = np.zeros((1, 6, 6)) if law.kp is None else np.asarray(law.kp, dtype=float)
            kd = np.zeros((1, 6, 6)) if law.kd is None else np.asarray(law.kd, dtype=float)
            kp, kd = kp.reshape(-1, 6, 6), kd.reshape(-1, 6, 6)
            kidx = (np.zeros(stage_t.shape, dtype=np.int64) if law.gain_times is None
                    else hold_rows(np.asarray(law.gain_times, dtype=float), stage_t))
            alloc = (np.zeros((n, 6)) if law.allocation is None
                     else np.asarray(law.allocation, dtype=float))
            self.feedback = (_c(ref.rotations), _c(ref.positions), _c(ref.twists), refi,
                             _c(kp), _c(kd), kidx, _c(alloc))
            options |= (kernels.LAW if law.allocation is not None else 0) | (
                kernels.DEVIATION if law.track_deviation else 0)
        return forces, fmem, options


def _rkmk4(params: ModelParameters, ctl: ControlInput, feedback: Feedback | None, grid: Array,
           rec_index: NDArray[Any], rot: Array, pos: Array, xi: Array, max_speed: float,
           progress: Callable[[float], None] | None = None) -> _Run:
    """Fixed-step RKMK4 of N vehicles (rot (N, 3, 3), pos (N, 3), xi (N, 6), modified in
    place) over ``grid``, recording at grid indices ``rec_index``.

    The compiled :func:`kernels.fly_block` over blocks of steps: with a
    :class:`ThrusterLaw` (``ctl.law``) it evaluates the thrusters (and the feedback) itself;
    otherwise, open loop, the wrench of every stage of a block is evaluated first.  A
    feedback given only as a Python callable (t, R (N, 3, 3), b (N, 3), ξ (N, 6)) → (N, 6)
    is called between the same compiled stages, one step at a time, until every vehicle
    has diverged (the later records keep the frozen states).
    """
    nb = rot.shape[0]
    steps = grid.size - 1
    stage_t = _stage_times(grid)
    run = _Kernel(params, nb, grid, max_speed, rec_index)
    out_r, out_b, out_x = run.out
    out_r[:, 0], out_b[:, 0], out_x[:, 0] = rot, pos, xi
    law = ctl.law
    if law is not None and feedback is not None and law.allocation is None:
        # a law of the open-loop thrusters only (thruster_input's) beside a Python
        # feedback added later (e.g. dataclasses.replace): the law is not the whole
        # control, so the stages call the feedback from Python
        law = None
    if law is not None:
        forces, fmem, options = run.use_law(law, nb, stage_t)
        times = np.asarray(law.times, dtype=float)
        block = max(1, min(steps, _BLOCK_FLOATS // 3))
        if progress is not None:
            block = max(1, min(block, -(-steps // 100)))  # progress a hundred times at most
        for s0 in range(0, steps, block):
            ts = stage_t[s0:s0 + block]
            run.run(rot, pos, xi, s0, ts.shape[0], forces, hold_rows(times, ts), fmem,
                    options)
            if progress is not None:
                progress(float(grid[min(s0 + block, steps)] - grid[0]))
        return _Run(out_r, out_b, out_x, run.code, run.bad_step,
                    run.dev if options & kernels.DEVIATION else None,
                    run.sat if options & kernels.LAW else None)
    if feedback is None:
        first = _wrench_rows(ctl.wrench(float(stage_t[0, 0])), nb, "at the start")
        m = first.shape[0]
        fmem = _members(m, nb, "wrenches")
        block = max(1, min(steps, _BLOCK_FLOATS // (18 * m)))
        for s0 in range(0, steps, block):
            ts = stage_t[s0:s0 + block]
            w = ctl.wrenches(ts.reshape(-1))
            if w.shape[1:] not in ((6,), (m, 6)):
                raise InputError(f"control: expected wrenches of shape (6,) or ({m}, 6), "
                                 f"found {w.shape[1:]}")
            w = np.broadcast_to(w.reshape((ts.size, -1, 6)), (ts.size, m, 6))
            frow = np.arange(ts.size, dtype=np.int64).reshape(ts.shape)
            run.run(rot, pos, xi, s0, ts.shape[0], w, frow, fmem, kernels.DIRECT)
            if progress is not None:
                progress(float(grid[min(s0 + block, steps)] - grid[0]))
        return _Run(out_r, out_b, out_x, run.code, run.bad_step)
    rows, pidx, tx, ty, tn, flags = run.model
    rec_slot, code, bad_step = run.rec_slot, run.code, run.bad_step
    kt = np.empty((nb, 4, 6))
    kx = np.empty((nb, 4, 6))
    th = np.empty((nb, 6))
    rs = np.empty((nb, 3, 3))
    bs = np.empty((nb, 3))
    xs = np.empty((nb, 6))
    every = max(1, steps // 100)            # progress a hundred times at most
    for i in range(steps):
        h = grid[i + 1] - grid[i]
        for st in range(4):
            kernels.stages_state(st, h, rot, pos, xi, kt, kx, th, rs, bs, xs)
            tc = float(stage_t[i, 0 if st == 0 else (1 if st < 3 else 2)])
            w = np.asarray(ctl.wrench(tc), dtype=float) + feedback(tc, rs, bs, xs)
            w = _c(np.broadcast_to(w, (nb, 6)))
            kernels.stages_slope(st, rows, pidx, tx, ty, tn, flags, th, rs, xs, w, kt, kx)
        kernels.stages_finish(h, rot, pos, xi, kt, kx, th, code, bad_step, i, max_speed)
        if progress is not None and (i + 1) % every == 0:
            progress(float(grid[i + 1] - grid[0]))
        k = rec_slot[i]
        if k >= 0:
            out_r[:, k], out_b[:, k], out_x[:, k] = rot, pos, xi
        if code[0] != kernels.OK and not np.any(code == kernels.OK):
            later = rec_slot[i + 1:]
            later = later[later >= 0]
            out_r[:, later], out_b[:, later], out_x[:, later] = (
                rot[:, None], pos[:, None], xi[:, None])
            break
    return _Run(out_r, out_b, out_x, code, bad_step)


class _Diverged(Exception):
    pass


def _adaptive(params: ModelParameters, ctl: ControlInput, method: str, records: Array,
              inner_breaks: Array, t0: float, t1: float, rot: Array, pos: Array, xi: Array,
              rtol: float, atol: float, max_speed: float, min_step: float,
              progress: Callable[[float], None] | None = None
              ) -> tuple[Array, Array, Array, int, str]:
    """One vehicle with a scipy ``OdeSolver`` on (b, q, ξ), segment by segment between
    the inputs' breakpoints, the right-hand side compiled (:func:`kernels.quat_rhs`).

    Stepped as ``solve_ivp`` does (same solver, same dense output at the record times),
    checking every accepted step: a NaN/inf state or derivative, a twist component above
    ``max_speed`` or a step shorter than ``min_step`` ends the run as diverged.
    Returns the records, the index of the last one filled and the divergence message.
    """
    import scipy.integrate as si

    solver_class = getattr(si, method)
    rows, tx, ty, tn, flags = pack(params)
    p = rows[0]
    fb = ctl.feedback
    n = records.size
    out_r = np.empty((n, 3, 3))
    out_b = np.empty((n, 3))
    out_x = np.empty((n, 6))
    out_r[0], out_b[0], out_x[0] = rot, pos, xi
    y = np.concatenate([pos, quaternion_from_rotation(rot), xi])
    edges = np.concatenate([[t0], inner_breaks, [t1]])
    k = 1
    for a, b_ in zip(edges[:-1], edges[1:], strict=True):
        right = float(np.nextafter(b_, a))

        def rhs(t: float, yy: Array, right: float = right) -> Array:
            tc = min(t, right)
            w = np.asarray(ctl.wrench(tc), dtype=float)
            yy = np.ascontiguousarray(yy, dtype=np.float64)
            if fb is not None:
                r = np.empty((3, 3))
                kernels.quat_rotation(yy, r)
                w = w + fb(tc, r, yy[0:3], yy[7:13])
            out = np.empty(13)
            if not kernels.quat_rhs(p, tx, ty, tn, flags, yy,
                                    np.ascontiguousarray(w, dtype=np.float64), out):
                raise _Diverged(f"NaN or infinite state or derivative at t = {t:.6g} s")
            return out

        want = records[(records > a) & (records <= b_ + 1e-12)]
        done = 0
        try:
            with np.errstate(over="ignore", invalid="ignore"):
                solver = solver_class(rhs, float(a), y, float(b_), rtol=rtol, atol=atol)
                while solver.status == "running":
                    try:
                        solver.step()
                    except (ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
                        # e.g. an implicit method's Jacobian overflowing to inf
                        raise _Diverged(f"the solver failed ({exc}) at t = "
                                        f"{solver.t:.6g} s") from None
                    if solver.status == "failed":
                        raise _Diverged(f"{solver.message} at t = {solver.t:.6g} s")
                    yt = solver.y
                    if not np.all(np.isfinite(yt)):
                        raise _Diverged(f"NaN or infinite state at t = {solver.t:.6g} s")
                    if np.max(np.abs(yt[7:])) > max_speed:
                        raise _Diverged(f"twist exceeded {max_speed:g} at t = "
                                        f"{solver.t:.6g} s")
                    if (solver.status == "running" and solver.step_size < min_step
                            and b_ - solver.t > min_step):
                        raise _Diverged(f"step size collapsed to {solver.step_size:.3g} s "
                                        f"at t = {solver.t:.6g} s")
                    if progress is not None:
                        progress(float(solver.t) - t0)
                    upto = int(np.searchsorted(want, solver.t, side="right"))
                    if upto > done:
                        ys = np.atleast_2d(solver.dense_output()(want[done:upto]).T)
                        for row in ys:
                            q = row[3:7] / np.linalg.norm(row[3:7])
                            out_b[k], out_r[k], out_x[k] = (row[0:3], rotation_from_quaternion(q),
                                                            row[7:])
                            k += 1
                        done = upto
        except _Diverged as exc:
            return out_r, out_b, out_x, k - 1, str(exc)
        y = solver.y.copy()
        y[3:7] /= np.linalg.norm(y[3:7])
    return out_r, out_b, out_x, k - 1, ""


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

    Parameters
    ----------
    params : ModelParameters
        Batched parameters (leading axis N), e.g. from ``ModelParameters.stack`` or
        ``ModelParameters.batched``.
    duration : float
        s, > 0.
    control : ControlInput, Callable, array or None
        ControlInput or callable t → (N, 6) or (6,) wrench (shared).  A ControlInput's
        ``feedback`` (t, R (N, 3, 3), b (N, 3), ξ (N, 6)) → (N, 6) is added at every stage
        (closed-loop batches).
    initial_pose, initial_twist : optional
        As in :func:`simulate`, broadcast to (N, …).
    dt : float
        Step, s; also the default recording interval.
    record_dt : float, optional
        Recording interval, s (default dt).
    record : str
        "all" (every record_dt) or "final" (only the initial and final states, what a
        Monte-Carlo study needs, with memory independent of the duration).
    max_speed : float
        A vehicle whose twist exceeds this (m/s or rad/s) is "diverged".
    t0 : float
        Time at the start, s.

    Returns
    -------
    BatchSimulationResult
        The trajectories.  A vehicle that diverges is frozen at its last finite state and
        marked "diverged"; the others go on.

    Raises
    ------
    InputError
        Unbatched parameters, a bad time, record mode, pose or control.
    """
    if not params.batch_shape:
        raise InputError("params: expected batched parameters (leading axis N), "
                         "found a single model; use simulate or params.batched(n)")
    nb = params.batch_shape[0]
    duration, dt, record_dt = _check_times(duration, dt, record_dt)
    if record not in ("all", "final"):
        raise InputError(f"record: expected 'all' or 'final', found {record!r}")
    t1 = t0 + duration
    ctl, inner_breaks = _control_between(control, t0, t1)
    records = (np.array([t0, t1]) if record == "final"
               else time_grid(t0, t1, record_dt, breaks=inner_breaks))
    feedback = ctl.feedback
    grid, _, run = _fixed_step(params, ctl, feedback, nb, t0, t1, dt, records, inner_breaks,
                               initial_pose, initial_twist, max_speed)
    alive = run.code == kernels.OK
    status = np.where(alive, "success", "diverged")
    bad = int((~alive).sum())
    first = int(run.bad_step[~alive].min()) if bad else 0
    message = (f"integrated {duration:g} s for {nb} vehicles" if bad == 0 else
               f"{bad} of {nb} vehicles diverged (first at t = {grid[first + 1]:.6g} s)")
    wrenches = _recorded_wrenches(ctl, feedback, records, run.rotations, run.positions,
                                  run.twists)
    return BatchSimulationResult(records, run.positions, run.rotations, run.twists, wrenches,
                                 status, message, "rkmk4", run.deviation, run.saturated)


def step_each(params: ModelParameters, grid: Array, steps: Any, rotations: Array,
              positions: Array, twists: Array, wrenches: Array
              ) -> tuple[Array, Array, Array, NDArray[np.bool_]]:
    """One fixed RKMK4 step for each of many states, each with its own step of ``grid``
    and its own wrench held over it, in one call of the compiled loop (what a
    linearisation along a trajectory needs: every step, every perturbed direction).

    Parameters
    ----------
    params : ModelParameters
        One model (unbatched), shared by all states.
    grid : (K + 1,) array
        Step times, s.
    steps : (N,) int array
        State i takes the step grid[steps[i]] → grid[steps[i] + 1].
    rotations, positions, twists : arrays
        The states (N, 3, 3), (N, 3), (N, 6) at the start of their steps.
    wrenches : (N, 6) array
        Each state's wrench, held over its step.

    Returns
    -------
    tuple
        (R (N, 3, 3), b (N, 3), ξ (N, 6)) at the end of each step and ok (N,) (False:
        the step diverged, the state is the start's).
    """
    if params.batch_shape:
        raise InputError("params: expected one model, found a batch")
    g = _c(np.asarray(grid, dtype=float))
    k = _c(np.asarray(steps), np.int64).reshape(-1)
    nb = k.size
    if nb and (k.min() < 0 or k.max() > g.size - 2):
        raise InputError(f"steps: expected indices 0 … {g.size - 2}, found {k.min()} … "
                         f"{k.max()}")
    rot = _c(np.array(rotations, dtype=float).reshape(nb, 3, 3))
    pos = _c(np.array(positions, dtype=float).reshape(nb, 3))
    xi = _c(np.array(twists, dtype=float).reshape(nb, 6))
    forces = _c(np.asarray(wrenches, dtype=float).reshape(1, nb, 6))
    run = _Kernel(params, nb, g, DEFAULT_MAX_SPEED, np.zeros(1, dtype=np.int64))
    run.goff = k
    run.run(rot, pos, xi, 0, 1, forces, np.zeros((1, 3), dtype=np.int64),
            np.arange(nb, dtype=np.int64), kernels.DIRECT)
    return rot, pos, xi, run.code == kernels.OK
