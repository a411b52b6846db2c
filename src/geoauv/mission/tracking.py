"""Feed-forward + feedback tracking of a planned motion on SE(3) (LQR or PD gains).

The plan gives a reference pose g_ref(t) = (R_ref, b_ref), body twist ξ_ref(t) and the
feed-forward thruster forces u_ff(t) (the exported sample-and-hold schedule).  The
controller adds feedback on the pose error and the velocity error:

    e  = log(g_ref⁻¹ g)                       (body frame, m and rad; se3.log_error)
    w_fb = − K_p e − K_d (ξ − ξ_ref)
    u  = clip(u_ff(t) + A Π_W w_fb, limits)

where Π_W is the orthogonal projection onto the span W of the mission's inputs (the part
of the wrench the inputs cannot give is dropped) and A = B_w⁺ is the minimum-norm
allocation on the working thrusters (zero on the others).  Since u_ff is itself the
(minimum-norm, when nothing saturates) allocation of the planned wrench w_ff, u is the
minimum-norm allocation of the projected total w_ff + Π_W w_fb, clipped to the limits.

Gains, by default: the finite-horizon LQR along the reference (:mod:`geoauv.mission.lqr`),
K_p(t) and K_d(t) held on the integrator's steps — they weigh the final pose error and so
correct, through the plan's geometry, errors no input pushes on directly (ODIN's surge,
corrected by heave while it is pitched).  Law "pd": every axis a critically damped
second-order system of bandwidth ω (rad/s) with the vehicle's metric G = M_RB + M_A as
inertia, K_p = G ω², K_d = 2 G ω (default ω = 0.5 rad/s).  Everything is vectorised
over a batch (R (N, 3, 3), b (N, 3), ξ (N, 6)) and also works for one vehicle (R (3, 3),
b (3,), ξ (6,)).

The reference is either computed on demand from the plan (:func:`plan_reference`, exact at
any time, memoised — for single runs with any integrator) or tabulated once at the times
the fixed-step integrator visits (:func:`tabulated_reference`, picklable arrays — for
Monte-Carlo chunks sent to other processes).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..actuation.allocation import allocation_matrix
from ..errors import InputError
from ..geometry import kernels
from ..geometry.se3 import log_error
from ..simulation.inputs import ControlInput, ThrusterLaw
from ..simulation.simulator import hold_rows, nearest_rows, time_grid
from .schedule import planned_motion

__all__ = ["DEFAULT_BANDWIDTH", "FEEDBACK_LAWS", "Reference", "TrackingController",
           "tracking_gains",
           "plan_reference", "tabulated_reference", "flown_reference", "integrator_times",
           "hold_index",
           "feedback_input"]

Array = NDArray[np.float64]

#: rad/s: default closed-loop bandwidth of every axis.
DEFAULT_BANDWIDTH = 0.5

#: The feedback laws of :meth:`TrackingController.for_mission`.
FEEDBACK_LAWS = ("lqr", "pd")


def tracking_gains(metric: Any, bandwidth: float = DEFAULT_BANDWIDTH) -> tuple[Array, Array]:
    """(K_p, K_d) = (G ω², 2 G ω): critically damped second order, bandwidth ω, per axis.

    Parameters
    ----------
    metric : (6, 6) array
        G.
    bandwidth : float
        ω, rad/s, > 0.

    Returns
    -------
    tuple of (6, 6) ndarray
        (K_p, K_d).
    """
    g = np.asarray(metric, dtype=float)
    w = float(bandwidth)
    if not w > 0:
        raise InputError(f"bandwidth: expected a positive number (rad/s), found {bandwidth}")
    return g * w * w, 2.0 * g * w


def hold_index(times: Array, t: float) -> int:
    """Index of the sample-and-hold step active at t (value k holds on [t_k, t_k+1)).

    Parameters
    ----------
    times : (k,) array
        Step starts, s.
    t : float
        Time, s.

    Returns
    -------
    int
        k, clamped to 0 … len(times) − 1.
    """
    k = int(np.searchsorted(times, t, side="right")) - 1
    return min(max(k, 0), len(times) - 1)


def reference_rows(reference: Any, t: Array) -> tuple[Array, Array, Array]:
    """A reference at many times: read from its table at once when it has one
    (:class:`Reference`), else one ``at`` per time.

    Parameters
    ----------
    reference : object
        Has ``at(t)`` → (R (3, 3), b (3,), ξ (6,)), and ``index`` when tabulated.
    t : (k,) array
        Times, s.

    Returns
    -------
    tuple of ndarray
        (R (k, 3, 3), b (k, 3), ξ (k, 6)).
    """
    if hasattr(reference, "index"):
        i = reference.index(t)
        return reference.rotations[i], reference.positions[i], reference.twists[i]
    refs = [reference.at(float(x)) for x in t]
    return (np.stack([r[0] for r in refs]), np.stack([r[1] for r in refs]),
            np.stack([r[2] for r in refs]))


@dataclass(frozen=True)
class Reference:
    """Tabulated reference: times (m,), rotations (m, 3, 3), positions (m, 3), twists
    (m, 6).  :meth:`at` returns the entry nearest to t (exact at the tabulated times)."""

    times: Array
    rotations: Array
    positions: Array
    twists: Array

    def at(self, t: float) -> tuple[Array, Array, Array]:
        """The tabulated entry nearest to t (exact at the tabulated times).

        Parameters
        ----------
        t : float
            Time, s.

        Returns
        -------
        tuple
            (R (3, 3), b (3,), ξ (6,)).
        """
        i = int(self.index(np.array([float(t)]))[0])
        return self.rotations[i], self.positions[i], self.twists[i]

    def index(self, times: Array) -> NDArray[np.int64]:
        """The row :meth:`at` reads for each time (the nearest, the earlier on a tie).

        Parameters
        ----------
        times : (k,) array
            Times, s.

        Returns
        -------
        (k,) int ndarray
            Rows of the table.
        """
        return nearest_rows(self.times, times)


class _PlanReference:
    """Reference sampled from the plan on demand, memoised by time."""

    def __init__(self, plan: Any) -> None:
        self.plan = plan
        self._cache: dict[float, tuple[Array, Array, Array]] = {}

    def at(self, t: float) -> tuple[Array, Array, Array]:
        hit = self._cache.get(t)
        if hit is None:
            m = planned_motion(self.plan, np.array([t]))
            hit = (m.rotations[0], m.positions[0], m.twists[0])
            if len(self._cache) > 100_000:
                self._cache.clear()
            self._cache[t] = hit
        return hit


def plan_reference(plan: Any) -> Any:
    """A reference computed from ``plan`` at any time (after its end: rest at the end).

    Parameters
    ----------
    plan : Plan
        The plan.

    Returns
    -------
    object
        Has ``at(t)`` → (R, b, ξ), memoised by time.
    """
    return _PlanReference(plan)


def integrator_times(duration: float, dt: float, breakpoints: Array, t0: float = 0.0
                     ) -> tuple[Array, Array]:
    """The fixed-step grid :func:`simulate_batch` (record "final") uses for these breakpoints,
    and every time its RKMK4 stages evaluate (grid points and step midpoints).

    Parameters
    ----------
    duration : float
        s.
    dt : float
        Step, s.
    breakpoints : (k,) array
        The input's breakpoints, s.
    t0 : float
        Start, s.

    Returns
    -------
    tuple of ndarray
        (grid, stage times).
    """
    t1 = t0 + duration
    inner = breakpoints[(breakpoints > t0) & (breakpoints < t1)]
    grid = time_grid(t0, t1, dt, breaks=inner)
    mid = 0.5 * (grid[:-1] + grid[1:])
    return grid, np.unique(np.concatenate([grid, mid]))


def tabulated_reference(plan: Any, times: Array) -> Reference:
    """The plan's reference at ``times`` (see :func:`integrator_times`).

    Parameters
    ----------
    plan : Plan
        The plan.
    times : (m,) array
        s.

    Returns
    -------
    Reference
        The table.
    """
    m = planned_motion(plan, np.asarray(times, dtype=float))
    return Reference(np.asarray(times, dtype=float), m.rotations, m.positions, m.twists)


def flown_reference(mission: Any, plan: Any, schedule: Any, dt: float, times: Array
                    ) -> Reference:
    """The reference of a plan whose chain was refined against its flown execution: the
    nominal open-loop flight of its schedule (which ends at the goal), not its kinematic
    chain (which ends off the goal by the drift the refinement absorbs).

    Flown once with the fixed step ``dt``; ``times`` between its samples (the RKMK4 stage
    midpoints) are reached by a first-order step along the recorded twist.

    Parameters
    ----------
    mission : Mission
        The loaded mission.
    plan : Plan
        The plan.
    schedule : MissionSchedule
        The schedule flown.
    dt : float
        Fixed step, s.
    times : (m,) array
        s (see :func:`integrator_times`).

    Returns
    -------
    Reference
        The table.
    """
    from ..geometry.so3 import exp_so3
    from ..simulation import simulate, thruster_input

    v = mission.vehicle
    sim = simulate(v, schedule.duration, thruster_input(v.thruster_matrix, schedule.forces,
                                                        schedule.t, limits=v.thrust_limits),
                   initial_pose=plan.start, dt=dt, method="rkmk4")
    tt = np.asarray(times, dtype=float)
    k = np.clip(np.searchsorted(sim.t, tt + 1e-12, side="right") - 1, 0, sim.t.size - 1)
    h = tt - sim.t[k]
    tw = sim.twists[k]
    rot = sim.rotations[k] @ exp_so3(tw[:, 3:] * h[:, None])
    pos = sim.positions[k] + np.einsum("nij,nj->ni", sim.rotations[k], tw[:, :3]) * h[:, None]
    k1 = np.minimum(k + 1, sim.t.size - 1)
    span = np.where(k1 > k, sim.t[k1] - sim.t[k], 1.0)
    twist = tw + (sim.twists[k1] - tw) * (h / span)[:, None]
    return Reference(tt, rot, pos, twist)


@dataclass(frozen=True)
class TrackingController:
    """u(t, g, ξ) = clip(u_ff(t) + A Π_W (− K_p e − K_d (ξ − ξ_ref)), limits).

    reference : object with ``at(t) → (R_ref, b_ref, ξ_ref)``.  times, forces : the
    feed-forward schedule (k,), (k, n).  allocation : (n, 6) matrix A Π_W.  kp, kd :
    (6, 6), or (K, 6, 6) held on the steps of ``gain_times`` (K,) (time-varying gains,
    :mod:`geoauv.mission.lqr`).  lower, upper : (n,) limits.  bandwidth : rad/s (for
    reports).
    """

    reference: Any
    times: Array
    forces: Array
    allocation: Array
    kp: Array
    kd: Array
    lower: Array
    upper: Array
    bandwidth: float = DEFAULT_BANDWIDTH
    gain_times: Array | None = None

    @classmethod
    def build(cls, *, reference: Any, times: Array, forces: Array, thruster_matrix: Array,
              span_basis: Array, working: Any, limits: tuple[Array, Array], metric: Array,
              bandwidth: float = DEFAULT_BANDWIDTH) -> TrackingController:
        """The controller from its parts.

        Parameters
        ----------
        reference : object
            Has ``at(t)`` → (R, b, ξ) (:class:`Reference` or :func:`plan_reference`).
        times : (k,) array
            Step starts of the feed-forward schedule, s.
        forces : (k, n) array
            Feed-forward thruster forces, N.
        thruster_matrix : (6, n) array
            B.
        span_basis : (6, m) array
            Orthonormal basis of the input span (the feedback wrench is projected on it).
        working : sequence of int or None
            Indices of the working thrusters (None: all).
        limits : tuple of arrays
            (min (n,), max (n,)) thrust, N.
        metric : (6, 6) array
            G, for the gains (:func:`tracking_gains`).
        bandwidth : float
            rad/s.

        Returns
        -------
        TrackingController
            The controller.
        """
        b = np.asarray(thruster_matrix, dtype=float)
        idx = None if working is None else [int(k) for k in working]
        basis = np.asarray(span_basis, dtype=float)
        proj = basis @ basis.T
        # the allocator's minimum-norm map (method "pinv") on the working thrusters
        alloc = allocation_matrix(b, working=idx) @ proj
        kp, kd = tracking_gains(metric, bandwidth)
        lo, hi = (np.asarray(x, dtype=float) for x in limits)
        return cls(reference, np.asarray(times, dtype=float), np.asarray(forces, dtype=float),
                   alloc, kp, kd, lo, hi, float(bandwidth))

    @classmethod
    def for_mission(cls, mission: Any, schedule: Any, reference: Any,
                    bandwidth: float = DEFAULT_BANDWIDTH, *, law: str = "lqr",
                    dt: float | None = None) -> TrackingController:
        """Controller of a mission around its :class:`~geoauv.mission.schedule.MissionSchedule`,
        on the thrusters the schedule uses (for an axis-based input set, those whose wrench
        lies in its span).

        ``law`` "lqr" (default): the finite-horizon LQR gains along the reference
        (:mod:`geoauv.mission.lqr`; they correct what the inputs reach only through the
        plan's geometry, such as ODIN's surge while pitched), computed on the fixed-step
        grid of ``dt`` (default the mission's ``simulation.dt``); "pd": constant PD gains
        of ``bandwidth`` on every axis (:func:`tracking_gains`).

        Parameters
        ----------
        mission : Mission
            The loaded mission.
        schedule : MissionSchedule
            The feed-forward schedule.
        reference : object
            Has ``at(t)`` → (R, b, ξ).
        bandwidth : float
            rad/s (law "pd").
        law : str
            "lqr" or "pd".
        dt : float, optional
            s, the grid of the LQR gains.

        Returns
        -------
        TrackingController
            The controller.

        Raises
        ------
        InputError
            An unknown law.
        """
        if law not in FEEDBACK_LAWS:
            raise InputError(f"feedback law: expected one of {FEEDBACK_LAWS}, found {law!r}")
        v = mission.vehicle
        ctl = cls.build(reference=reference, times=schedule.t, forces=schedule.forces,
                        thruster_matrix=v.thruster_matrix, span_basis=mission.inputs.basis,
                        working=mission.inputs.working_thrusters(v.thruster_matrix),
                        limits=v.thrust_limits,
                        metric=v.metric, bandwidth=bandwidth)
        if law == "pd":
            return ctl
        from .lqr import schedule_gains

        step = float(mission.simulation.dt if dt is None else dt)
        times, kp, kd = schedule_gains(mission, schedule, reference, step)
        return replace(ctl, kp=kp, kd=kd, gain_times=times)

    @property
    def law(self) -> str:
        """"lqr" when the gains vary in time (:mod:`geoauv.mission.lqr`), else "pd"."""
        return "lqr" if self.gain_times is not None else "pd"

    def thruster_law(self, thruster_matrix: Array, *, gain: Array | None = None,
                     deadband: Array | None = None, track_deviation: bool = False
                     ) -> ThrusterLaw | None:
        """This controller as a :class:`~geoauv.simulation.inputs.ThrusterLaw`, which the
        fixed-step simulators evaluate inside their compiled loop, or None when the
        reference is not tabulated (:func:`plan_reference`).

        Parameters
        ----------
        thruster_matrix : (6, n) array
            B.
        gain, deadband : (n,) or (N, n) arrays, optional
            The thrusters' gains and deadbands (default 1 and 0; Monte-Carlo studies).
        track_deviation : bool
            Also report the largest |b − b_ref| at the step starts.

        Returns
        -------
        ThrusterLaw or None
            The law.
        """
        if not isinstance(self.reference, Reference):
            return None
        return ThrusterLaw(self.times, self.forces, np.asarray(thruster_matrix, dtype=float),
                           self.lower, self.upper, gain=gain, deadband=deadband,
                           allocation=self.allocation, reference=self.reference,
                           kp=self.kp, kd=self.kd, gain_times=self.gain_times,
                           track_deviation=track_deviation)

    def feedback_wrench(self, t: float, rotation: Array, position: Array, twist: Array
                        ) -> Array:
        """w_fb = − K_p e − K_d (ξ − ξ_ref).

        Parameters
        ----------
        t : float
            Time, s.
        rotation : (…, 3, 3) array
            R.
        position : (…, 3) array
            b, m.
        twist : (…, 6) array
            ξ.

        Returns
        -------
        (…, 6) ndarray
            The feedback wrench, e the SE(3) log error against the reference.
        """
        r_ref, b_ref, x_ref = self.reference.at(t)
        if np.ndim(rotation) == 2:
            # one vehicle (called at every integrator stage): the compiled log
            e = np.empty(6)
            kernels.log_se3(np.ascontiguousarray(r_ref.T @ rotation),
                            np.ascontiguousarray(r_ref.T @ (position - b_ref)), e)
        else:
            e = log_error(r_ref, b_ref, rotation, position)
        kp, kd = self.kp, self.kd
        if self.gain_times is not None:
            j = hold_index(self.gain_times, t)
            kp, kd = kp[j], kd[j]
        return -(e @ kp.T) - ((twist - x_ref) @ kd.T)

    def commands_at(self, t: Array, rotation: Array, position: Array, twist: Array
                    ) -> Array:
        """:meth:`command` of one vehicle at many times at once (what a flight records).

        Parameters
        ----------
        t : (k,) array
            Times, s.
        rotation, position, twist : (k, 3, 3), (k, 3), (k, 6) arrays
            The vehicle's state at those times.

        Returns
        -------
        (k, n) ndarray
            Forces within the limits, N (equal to :meth:`command` at each time, to
            rounding: the SE(3) log is taken in one vectorised call).
        """
        tt = np.asarray(t, dtype=float)
        r_ref, b_ref, x_ref = reference_rows(self.reference, tt)
        e = log_error(r_ref, b_ref, rotation, position)
        dx = np.asarray(twist, dtype=float) - x_ref
        if self.gain_times is None:
            w = -(e @ self.kp.T) - (dx @ self.kd.T)
        else:
            j = hold_rows(self.gain_times, tt)
            w = -np.einsum("kij,kj->ki", self.kp[j], e) - np.einsum("kij,kj->ki",
                                                                     self.kd[j], dx)
        u_ff = self.forces[hold_rows(self.times, tt)]
        return np.clip(u_ff + w @ self.allocation.T, self.lower, self.upper)

    def command(self, t: float, rotation: Array, position: Array, twist: Array) -> Array:
        """Commanded thruster forces: feed-forward plus the allocated feedback wrench.

        Parameters
        ----------
        t : float
            Time, s.
        rotation : (…, 3, 3) array
            R.
        position : (…, 3) array
            b, m.
        twist : (…, 6) array
            ξ.

        Returns
        -------
        (…, n) ndarray
            Forces within the limits, N.
        """
        u_ff = self.forces[hold_index(self.times, t)]
        w = self.feedback_wrench(t, rotation, position, twist)
        return np.clip(u_ff + w @ self.allocation.T, self.lower, self.upper)


def feedback_input(controller: TrackingController, thruster_matrix: Array,
                   shape: tuple[int, ...] = ()) -> ControlInput:
    """ControlInput whose whole wrench comes from the controller: wrench(t) = 0 and
    feedback(t, R, b, ξ) = B u(t, g, ξ).

    Parameters
    ----------
    controller : TrackingController
        The controller.
    thruster_matrix : (6, n) array
        B.
    shape : tuple of int
        The batch shape (() for one vehicle).

    Returns
    -------
    ControlInput
        The input; its breakpoints are the feed-forward schedule's steps.
    """
    b = np.asarray(thruster_matrix, dtype=float)
    zero = np.zeros(shape + (6,))

    def fb(t: float, rotation: Array, position: Array, twist: Array) -> Array:
        return controller.command(t, rotation, position, twist) @ b.T

    def many(t: Array, rotation: Array, position: Array, twist: Array) -> Array:
        return controller.commands_at(t, rotation, position, twist) @ b.T

    if not shape:      # one vehicle: its recorded wrenches at all record times at once
        fb.at_times = many  # type: ignore[attr-defined]

    nothing: Callable[[float], Array] = lambda t: zero  # noqa: E731
    return ControlInput(nothing, controller.times[1:].copy(),
                        description=f"feed-forward + SE(3) {controller.law.upper()} feedback",
                        feedback=fb, law=controller.thruster_law(b))
