"""Exceptions raised by geoauv.

Every exception subclasses a built-in so that callers can catch it generically
(``except ValueError``) or precisely (``except VehicleError``).  Messages name the
field, what was expected and what was found, in one line; the CLI prints them as
they are and exits with code 2 (bad input) or 1 (infeasible).
"""

from __future__ import annotations

__all__ = [
    "GeoauvError",
    "InputError",
    "VehicleError",
    "MissionError",
    "ScheduleError",
    "SimulationError",
    "InfeasibleError",
    "NumericalError",
    "InternalError",
    "MissingDependencyError",
    "STATUSES",
]

#: The ``status`` of every result object (docs/conventions.md, "Results"): an outcome
#: that is not an exception.  ``ok`` is ``status == "success"``.
#:
#: * "success" — the request was met;
#: * "infeasible" — well-formed, but it cannot be met (no chain reaches the goal);
#: * "diverged" — the simulated state left the finite, bounded region (NaN/inf, a twist
#:   above ``max_speed``, an adaptive step-size collapse);
#: * "not_converged" — an iteration stopped before its tolerance;
#: * "missed" — a flown mission ended outside its tolerance (or saturated, surfaced,
#:   or missed the expected miss);
#: * "incomplete" — a run whose later stages failed (a figure, the report, or the
#:   planning itself raised): what was computed is written, and the verdict names
#:   what failed.
#:
#: The time-optimal solvers' results say "optimal" for success (their own pair,
#: "optimal" / "infeasible").
STATUSES = ("success", "infeasible", "diverged", "not_converged", "missed", "incomplete")


class GeoauvError(Exception):
    """Base class of every geoauv exception."""


class InputError(GeoauvError, ValueError):
    """A value passed to a public function is malformed (shape, finiteness, range)."""


class VehicleError(InputError):
    """A vehicle description is invalid; the message names the field."""


class MissionError(InputError):
    """A mission description is invalid; the message names the field."""


class ScheduleError(InputError):
    """A control or command schedule is malformed."""


class SimulationError(GeoauvError, RuntimeError):
    """A simulation could not be carried out (never raised for divergence: that is a status)."""


class InfeasibleError(GeoauvError, RuntimeError):
    """A request is well-formed but cannot be met (unreachable goal, unattainable wrench)."""


class NumericalError(GeoauvError, RuntimeError):
    """A numerical procedure found no answer where one should exist (e.g. no real point
    of a cone sampled within its budget); the input was well-formed."""


class InternalError(GeoauvError, RuntimeError):
    """A check of geoauv's own data or invariants failed: a bug in geoauv, to report."""


class MissingDependencyError(GeoauvError, ImportError):
    """An optional dependency needed for this feature is not installed."""

    def __init__(self, package: str, feature: str, extra: str | None) -> None:
        how = (f"pip install 'geoauv[{extra}]'" if extra else
               f"pip install {package.split('.')[0]} (a dependency of geoauv itself: the "
               "install is incomplete)")
        super().__init__(f"{feature} needs the package '{package}': install it with {how}")
        self.package = package
        self.extra = extra
