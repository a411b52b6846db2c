"""Long work, announced and bounded before it starts.

A simulation's cost is known before it runs: its integration steps (duration / dt), its
recorded samples (duration / record step) and, for a mission, the flights it may make.
The helpers here turn those counts into the memory they need — refused above
:data:`MAX_MEMORY` with a message giving the estimate — and into an estimated time, said
to the user when it is more than :data:`ANNOUNCE_AFTER` seconds.  The time is only
shown, never used to decide anything (the same input gives the same output on any
machine): the rates below are this machine's, measured by the benchmarks, and the text
says "about".
"""

from __future__ import annotations

from collections.abc import Callable

from ._validate import size_text
from .errors import InputError

__all__ = ["ADAPTIVE_RECORDS_PER_SECOND", "ANNOUNCE_AFTER", "BATCH_STEPS_PER_SECOND",
           "FLIGHT_STEPS_PER_SECOND", "MAX_MEMORY", "STEPS_PER_SECOND", "announce",
           "check_memory", "duration_text", "flight_bytes", "share_printer",
           "simulation_bytes"]

#: bytes: the most memory one simulation, flight or study may be estimated to need
#: (2 GiB; more is refused before the work, with the estimate).
MAX_MEMORY = 2 * 2**30
#: s: estimated work longer than this is announced, with its size and time.
ANNOUNCE_AFTER = 5.0
#: fixed RKMK4 steps per second of one vehicle, compiled (benchmarks/bench_dynamics.py:
#: about 2 µs per step on the shared 2-core machine).
STEPS_PER_SECOND = 400_000
#: vehicle-steps per second of the vectorised batch (Monte-Carlo; about 0.6 µs each).
BATCH_STEPS_PER_SECOND = 1_500_000
#: steps per second of a whole mission flight: the simulation, the planned motion at every
#: step and the comparison (measured: 0.5 M steps of ODIN in about 3 CPU-s).
FLIGHT_STEPS_PER_SECOND = 150_000
#: recorded samples per second of an adaptive (solve_ivp) simulation, whose steps are not
#: known before it runs (each record is evaluated in Python: about 0.1 ms).
ADAPTIVE_RECORDS_PER_SECOND = 10_000


def duration_text(seconds: float) -> str:
    """A time for a person: "about 40 s", "about 3.2 min", "about 1.5 h".

    Parameters
    ----------
    seconds : the estimate.

    Returns
    -------
    str
        The text.
    """
    if seconds < 90:
        return f"about {seconds:.2g} s"
    if seconds < 5400:
        return f"about {seconds / 60:.2g} min"
    return f"about {seconds / 3600:.2g} h"


def simulation_bytes(steps: float, records: float, n_thrusters: int) -> float:
    """Estimated memory of one simulation: the step grid and its stage times (5 numbers a
    step) and, per recorded sample, the pose, twist, wrench and thrusts twice over (the
    result and the tables made from it).

    Parameters
    ----------
    steps : integration steps.
    records : recorded samples.
    n_thrusters : thrusters recorded.

    Returns
    -------
    float
        Bytes.
    """
    return 8.0 * (5 * steps + 2 * (24 + n_thrusters) * records)


def flight_bytes(steps: float, n_thrusters: int) -> float:
    """Estimated memory of one mission flight of ``steps`` steps (recorded at every step,
    with the planned motion beside it): 8 × (48 + 4 n) bytes a step, measured on ODIN
    (n = 8: 640 B; 0.5 M steps took 310 MB).

    Parameters
    ----------
    steps : integration steps of the flight.
    n_thrusters : the vehicle's thrusters.

    Returns
    -------
    float
        Bytes.
    """
    return 8.0 * (48 + 4 * n_thrusters) * steps


def check_memory(estimate: float, field: str, what: str, hint: str,
                 error: type[InputError] = InputError) -> None:
    """Refuse work estimated to need more than :data:`MAX_MEMORY`.

    Parameters
    ----------
    estimate : bytes.
    field : the field or option named in the message.
    what : the work, e.g. "a flight of 1e+08 steps of 0.01 s".
    hint : what to change, e.g. "raise simulation.dt".
    error : the exception class raised.

    Raises
    ------
    InputError
        "FIELD: expected work within 2 GiB of memory, found WHAT (about N GiB); HINT".
    """
    if estimate > MAX_MEMORY:
        raise error(f"{field}: expected work within {size_text(MAX_MEMORY)} of memory, found "
                    f"{what} (about {size_text(estimate)}); {hint}")


def announce(say: Callable[[str], None] | None, what: str, seconds: float) -> None:
    """Say ``what`` with its estimated time when that is over :data:`ANNOUNCE_AFTER`.

    Parameters
    ----------
    say : the progress callback (None: say nothing).
    what : the work, e.g. "simulating 1e+06 s (1e+08 steps)".
    seconds : its estimated time.
    """
    if say is not None and seconds > ANNOUNCE_AFTER:
        say(f"{what}: {duration_text(seconds)} on this machine")


def share_printer(say: Callable[[str], None] | None, label: str, total: float,
                  unit: str = "s") -> Callable[[float], None] | None:
    """The progress callback of a long loop: ``say("LABEL: 40 % (…)")`` each time another
    tenth of ``total`` is done.

    Parameters
    ----------
    say : the line printer (None: no progress).
    label : what is being done.
    total : the amount the loop reaches at its end.
    unit : the amount's unit.

    Returns
    -------
    callable or None
        ``callback(done)``; None without ``say``.
    """
    if say is None or not total > 0:
        return None
    shown = [0]

    def callback(done: float) -> None:
        tenth = min(10, int(10 * done / total))
        if tenth > shown[0]:
            shown[0] = tenth
            say(f"{label}: {10 * tenth} % ({done:.4g} of {total:.4g} {unit})")

    return callback
