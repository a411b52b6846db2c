"""How much stepping a control changes the flight: continuous vs piecewise-constant runs.

The seed flew its planned controls as steps on a time grid (seed §5.5, Tables 9 and
12).  :func:`geoauv.actuation.schedules.discretise` forms the steps;
:func:`discretisation_error` flies the continuous control and its steps on the full
simulator from the same initial state and compares the final poses;
:func:`choose_step` picks the largest step whose error stays under a bound (what
``step = "auto"`` does in a mission, :mod:`geoauv.mission.schedule`).  Both fly the
vehicle, so they sit above simulation, in the mission layer.

What is flown — the vehicle, the sampled wrench, the start, an optional goal and the
integrator — is one :class:`SampledFlight`; the continuous run of it is simulated once
and compared with every step tried.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._validate import as_array, as_float, fail
from ..actuation.schedules import STEP_MODES, check_samples, discretise, interpolate_rows
from ..errors import ScheduleError
from ..geometry.pose import Pose
from ..simulation import SimulationResult, piecewise_constant, simulate, wrench_function
from ..vehicle.model import Vehicle

__all__ = [
    "DEFAULT_STEP_CANDIDATES",
    "DiscretisationError",
    "SampledFlight",
    "StepChoice",
    "choose_step",
    "discretisation_error",
]

Array = NDArray[np.float64]

#: Candidate steps (s) tried by :func:`choose_step` unless others are given.
DEFAULT_STEP_CANDIDATES = (0.05, 0.1, 0.2, 0.25, 0.5, 1.0, 2.0, 5.0)


@dataclass(frozen=True)
class SampledFlight:
    """A sampled body wrench flown from a start, continuous or stepped.

    vehicle : the vehicle.
    times : (n_t,) s, strictly increasing; the run goes from times[0] to times[-1].
    wrench : (n_t, 6) body wrench samples (N, N·m), linear between samples in the
        continuous run (a ``wrench_function`` whose breakpoints are the sample times).
    initial_pose : (R (3, 3), b (3,) m), default identity at the origin.
    initial_twist : (6,) body twist, default rest.
    goal : optional goal pose (R (3, 3), b (3,) m); both runs are compared with it too.
    dt, method : simulator step (s) and method (:func:`geoauv.simulation.simulate`).
    """

    vehicle: Vehicle
    times: Array
    wrench: Array
    initial_pose: tuple[Any, Any] | None = None
    initial_twist: Any = None
    goal: tuple[Array, Array] | None = None
    dt: float = 0.01
    method: str = "rkmk4"

    def __post_init__(self) -> None:
        t, w = check_samples(self.times, self.wrench, "wrench")
        if w.ndim != 2 or w.shape[1] != 6:
            fail("wrench", f"an array of shape ({t.size}, 6)", f"shape {w.shape}",
                 ScheduleError)
        object.__setattr__(self, "times", t)
        object.__setattr__(self, "wrench", w)
        if self.goal is not None:
            goal = self.goal
            if not isinstance(goal, Sequence | tuple) or len(goal) != 2:
                fail("goal", "a pose (R (3, 3), b (3,))", goal)
            object.__setattr__(self, "goal", (as_array(goal[0], "goal.rotation", (3, 3)),
                                              as_array(goal[1], "goal.position", (3,))))

    @property
    def duration(self) -> float:
        """s, times[-1] − times[0]."""
        return float(self.times[-1] - self.times[0])

    def fly_continuous(self) -> SimulationResult:
        """The run with the wrench linear between the samples.

        Returns
        -------
        SimulationResult
        """
        t, w = self.times, self.wrench

        def fn(time: float) -> Array:
            return interpolate_rows(t, w, np.array([time]))[0]

        ctl = dataclasses.replace(wrench_function(fn), breakpoints=t[1:-1].copy(),
                                  description="continuous wrench (linear between samples)")
        return self._fly(ctl)

    def fly_stepped(self, grid_times: Array, step_values: Array) -> SimulationResult:
        """The run with the piecewise-constant steps (value j on [g_j, g_{j+1})).

        Parameters
        ----------
        grid_times : (m,) s, the interval starts.
        step_values : (m, 6) N, N·m, the wrench on each interval.

        Returns
        -------
        SimulationResult
        """
        return self._fly(piecewise_constant(grid_times, step_values))

    def _fly(self, control: Any) -> SimulationResult:
        return simulate(self.vehicle, self.duration, control, initial_pose=self.initial_pose,
                        initial_twist=self.initial_twist, dt=self.dt, method=self.method,
                        t0=float(self.times[0]))


@dataclass(frozen=True)
class DiscretisationError:
    """Final-pose difference between a continuous control and its steps.

    step : s.  mode : "mean" or "hold".
    position_error : m, ‖b_stepped − b_continuous‖ at the final time.
    attitude_error_deg : deg, rotation angle of R_continuousᵀ R_stepped.
    goal_position_error, goal_attitude_error_deg : (continuous, stepped) errors against
        the goal pose, or None without a goal.
    grid_times, step_values : the schedule simulated ((m,), (m, 6)).
    continuous, stepped : the two SimulationResults.
    Errors are inf when either simulation did not succeed.
    """

    step: float
    mode: str
    position_error: float
    attitude_error_deg: float
    goal_position_error: tuple[float, float] | None
    goal_attitude_error_deg: tuple[float, float] | None
    grid_times: Array
    step_values: Array
    continuous: Any
    stepped: Any

    def within(self, bound_position: float, bound_attitude_deg: float) -> bool:
        """Both errors at most the bounds.

        Parameters
        ----------
        bound_position : m.
        bound_attitude_deg : degrees.

        Returns
        -------
        bool
        """
        return bool(self.position_error <= bound_position
                    and self.attitude_error_deg <= bound_attitude_deg)

    def to_json(self) -> dict[str, Any]:
        """Summary (no trajectories) as a JSON-ready dict.

        Returns
        -------
        dict
        """
        def num(x: float) -> float | None:
            return float(x) if np.isfinite(x) else None

        out: dict[str, Any] = {
            "step": self.step,
            "mode": self.mode,
            "steps": int(self.grid_times.size),
            "position_error": num(self.position_error),
            "attitude_error_deg": num(self.attitude_error_deg),
            "continuous_status": self.continuous.status,
            "stepped_status": self.stepped.status,
        }
        if self.goal_position_error is not None and self.goal_attitude_error_deg is not None:
            out["goal"] = {
                "continuous": {"position_error": num(self.goal_position_error[0]),
                               "attitude_error_deg": num(self.goal_attitude_error_deg[0])},
                "stepped": {"position_error": num(self.goal_position_error[1]),
                            "attitude_error_deg": num(self.goal_attitude_error_deg[1])},
            }
        return out


def _check_mode(mode: str) -> str:
    if mode not in STEP_MODES:
        fail("mode", "'mean' or 'hold'", mode, ScheduleError)
    return mode


def _compare(flight: SampledFlight, step: float, mode: str, continuous: SimulationResult
             ) -> DiscretisationError:
    grid, values = discretise(flight.times, flight.wrench, step, mode)
    stepped = flight.fly_stepped(grid, values)
    inf = float("inf")
    if continuous.success and stepped.success:
        ref = Pose(continuous.rotations[-1], continuous.positions[-1])
        end = Pose(stepped.rotations[-1], stepped.positions[-1])
        pos, att = ref.position_error(end), ref.attitude_error_deg(end)
    else:
        pos, att = inf, inf
    gp: tuple[float, float] | None = None
    ga: tuple[float, float] | None = None
    if flight.goal is not None:
        goal = Pose(*flight.goal)
        ends = [Pose(r.rotations[-1], r.positions[-1]) if r.success else None
                for r in (continuous, stepped)]
        p = [inf if e is None else goal.position_error(e) for e in ends]
        a = [inf if e is None else goal.attitude_error_deg(e) for e in ends]
        gp, ga = (p[0], p[1]), (a[0], a[1])
    return DiscretisationError(step, mode, pos, att, gp, ga, grid, values, continuous, stepped)


def discretisation_error(flight: SampledFlight, step: float, mode: str = "mean"
                         ) -> DiscretisationError:
    """Simulate a sampled wrench and its piecewise-constant steps; compare final poses.

    Parameters
    ----------
    flight : what is flown (vehicle, wrench samples, start, goal, integrator).
    step : s, step of the schedule.
    mode : "mean" or "hold" (:func:`geoauv.actuation.schedules.discretise`).

    Returns
    -------
    DiscretisationError
        ``position_error`` (m) and ``attitude_error_deg`` (deg) stepped vs continuous,
        and the errors of each run against the goal.
    """
    step = as_float(step, "step", minimum=0.0, strict_minimum=True, error=ScheduleError)
    return _compare(flight, step, _check_mode(mode), flight.fly_continuous())


@dataclass(frozen=True)
class StepChoice:
    """Outcome of :func:`choose_step`.

    step : s, the largest candidate within both bounds, or None if none is.
    error : the :class:`DiscretisationError` of that step (None if none).
    candidates : the steps tried, ascending.  errors : one DiscretisationError each.
    bound_position : m.  bound_attitude_deg : deg.  mode : "mean" or "hold".
    status : "success" (a step meets the bounds) or "infeasible" (none does), with
    ``ok`` (docs/conventions.md); ``feasible`` is the older name of ``ok``.
    """

    step: float | None
    error: DiscretisationError | None
    candidates: tuple[float, ...]
    errors: tuple[DiscretisationError, ...]
    bound_position: float
    bound_attitude_deg: float
    mode: str

    @property
    def status(self) -> str:
        """"success" when some candidate meets both bounds, else "infeasible"."""
        return "success" if self.step is not None else "infeasible"

    @property
    def ok(self) -> bool:
        """Whether ``status`` is "success"."""
        return self.step is not None

    @property
    def feasible(self) -> bool:
        """Older name of :attr:`ok`."""
        return self.ok

    def to_json(self) -> dict[str, Any]:
        """JSON-ready dict: the step chosen, the bounds and every candidate's errors.

        Returns
        -------
        dict
        """
        return {
            "status": self.status,
            "step": self.step,
            "mode": self.mode,
            "bound_position": self.bound_position,
            "bound_attitude_deg": self.bound_attitude_deg,
            "candidates": [e.to_json() for e in self.errors],
        }


def choose_step(
    flight: SampledFlight,
    *,
    bound_position: float,
    bound_attitude_deg: float,
    candidates: Sequence[float] = DEFAULT_STEP_CANDIDATES,
    mode: str = "mean",
) -> StepChoice:
    """The largest candidate step whose simulated discretisation error is within bounds.

    Every candidate is simulated (the error need not grow monotonically with the step)
    against one simulation of the continuous control.

    Parameters
    ----------
    flight : what is flown (vehicle, wrench samples, start, goal, integrator).
    bound_position : m, largest ``position_error`` accepted.
    bound_attitude_deg : degrees, largest ``attitude_error_deg`` accepted.
    candidates : s, the steps tried.
    mode : "mean" or "hold" (:func:`geoauv.actuation.schedules.discretise`).

    Returns
    -------
    StepChoice
        ``step`` (s) or None when no candidate meets the bounds, with every
        candidate's errors.
    """
    bp = as_float(bound_position, "bound_position", minimum=0.0)
    ba = as_float(bound_attitude_deg, "bound_attitude_deg", minimum=0.0)
    _check_mode(mode)
    steps = sorted({as_float(c, "candidates", minimum=0.0, strict_minimum=True)
                    for c in candidates})
    if not steps:
        fail("candidates", "at least one step", list(candidates))
    cont = flight.fly_continuous()
    errors = tuple(_compare(flight, s, mode, cont) for s in steps)
    good = [e for e in errors if e.within(bp, ba)]
    best = good[-1] if good else None
    return StepChoice(None if best is None else best.step, best, tuple(steps), errors, bp, ba,
                      mode)
