"""Compiled stepping core: the RKMK4 scheme on SE(3) × R⁶ and the adaptive path's RHS.

The scheme (Runge–Kutta–Munthe-Kaas of order 4, see :mod:`.integrators`) is written
once, as four stages of one vehicle:

* :func:`stage_state` — the state at which stage s evaluates the dynamics:
  g_s = g · exp(c_s h k_{s−1}^θ), ξ_s = ξ + c_s h k_{s−1}^ξ (c = 0, ½, ½, 1);
* :func:`stage_slope` — k_s^ξ = ξ̇(g_s, ξ_s), k_s^θ = dexp⁻¹_{−θ_s}(ξ_s);
* :func:`finish` — g · exp(h/6 Σ b_s k_s^θ), ξ + h/6 Σ b_s k_s^ξ (b = 1, 2, 2, 1).

:func:`fly_block` strings them together for N vehicles over many steps (parallel over
vehicles), the control of every stage given in advance (an open-loop wrench) or
evaluated inside the loop (thrusters with an optional tracking law: the schedule, the
feedback, the thrusters' gains, deadbands and limits).  A run whose state feedback is
only a Python callable calls the same stage functions through the batch wrappers
:func:`stages_state`, :func:`stages_slope` and :func:`stages_finish`.  The dynamics are
:func:`geoauv.dynamics.compiled.rhs_into`.

The functions are defined in :mod:`geoauv.dynamics.compiled`, beside the model: Numba
invalidates its on-disk cache per source file, so a kernel cached in this file would
keep running an outdated model after an edit of that one.
"""

from ..dynamics.compiled import (
    DEVIATION,
    DIRECT,
    LAW,
    NONFINITE,
    OK,
    TOO_FAST,
    advance,
    check,
    finish,
    fly_block,
    quat_rhs,
    quat_rotation,
    stage_scratch,
    stage_slope,
    stage_state,
    stages_finish,
    stages_slope,
    stages_state,
)

__all__ = [
    "OK",
    "NONFINITE",
    "TOO_FAST",
    "advance",
    "stage_scratch",
    "stage_state",
    "stage_slope",
    "finish",
    "check",
    "DIRECT",
    "LAW",
    "DEVIATION",
    "fly_block",
    "stages_state",
    "stages_slope",
    "stages_finish",
    "quat_rotation",
    "quat_rhs",
]
