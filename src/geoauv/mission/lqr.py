"""Time-varying LQR gains for tracking a plan with the inputs it has.

A PD law on the input span (:mod:`geoauv.mission.tracking`) corrects only the errors the
inputs push on directly.  ODIN with its vertical thrusters cannot push in surge at all;
it moves in surge by heaving while pitched (the seed's pitch–heave mission), so a surge
error can be corrected only while the vehicle is tilted, through heave.  A PD law with
constant gains never does that; a finite-horizon LQR along the plan does, because it
weighs the *final* pose error and sees when each input moves which error.

The error state is x = (e, ν): e = log(g_ref⁻¹ g) (body, m and rad) and ν = ξ − ξ_ref
(m/s, rad/s), along the nominal flight of the schedule (the reference the controller
tracks).  On the integrator's grid t_k the one-step map x_k ↦ x_{k+1} of the full model
(the same fixed-step RKMK4 the flights use, feed-forward held) is linearised by finite
differences, every step and every direction in one call of the compiled stepping loop
(:func:`geoauv.simulation.simulator.step_each`):

    x_{k+1} ≈ Φ_k x_k + Γ_k δu_k,   δw = Q δu   (Q an orthonormal basis of the span W),

and the discrete Riccati recursion (:mod:`geoauv.mission.riccati`, compiled), from the
terminal weight S_N = Q_f,

    K_k = (R_k + Γ_kᵀ S_{k+1} Γ_k)⁻¹ Γ_kᵀ S_{k+1} Φ_k,
    S_k = Q_k + Φ_kᵀ S_{k+1} (Φ_k − Γ_k K_k),

gives the feedback δw_k = −Q K_k x_k, i.e. the PD form w_fb = −K_p(t) e − K_d(t) ν of
:class:`geoauv.mission.tracking.TrackingController` with K_p = Q K_k[:, :6] and
K_d = Q K_k[:, 6:] held on [t_k, t_{k+1}).

Weights (units chosen so that each is "one tolerance"): the final pose error in units of
``final_position`` (m) and ``final_attitude_deg``, the final velocity in ``final_speed``
(m/s, rad/s); along the way the pose in ``path_position`` / ``path_attitude_deg`` and the
velocity in ``path_speed``, per second of the plan; the feedback wrench in ``effort`` (N,
N·m), per second.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..dynamics.parameters import ModelParameters
from ..geometry.se3 import compose, log_error
from ..geometry.se3 import exp as se3_exp
from ..simulation import thruster_input
from ..simulation.simulator import step_each
from .riccati import riccati_gains
from .tracking import integrator_times, reference_rows

__all__ = ["LqrWeights", "lqr_gains", "schedule_gains"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class LqrWeights:
    """What one unit of cost is (module doc): final_position m, final_attitude_deg deg,
    final_speed m/s and rad/s; path_position m, path_attitude_deg deg, path_speed m/s and
    rad/s (per second); effort N and N·m (per second)."""

    final_position: float = 0.02
    final_attitude_deg: float = 0.5
    final_speed: float = 0.05
    path_position: float = 0.5
    path_attitude_deg: float = 10.0
    path_speed: float = 0.5
    effort: float = 2.0


def lqr_gains(params: ModelParameters, reference: Any, grid: Array, wrench_ff: Array,
              span_basis: Array, weights: LqrWeights = LqrWeights(),
              eps_state: float = 1e-5, eps_input: float = 1e-3
              ) -> tuple[Array, Array, Array]:
    """K_p(t), K_d(t) of the finite-horizon LQR along ``reference`` (module doc).

    Parameters
    ----------
    params : ModelParameters
        The nominal model (one vehicle).
    reference : object
        Has ``at(t)`` → (R (3, 3), b (3,), ξ (6,)) exact at the grid times.
    grid : (K + 1,) array
        Integrator grid, s, increasing.
    wrench_ff : (K, 6) array
        The feed-forward wrench held on [t_k, t_{k+1}), N and N·m.
    span_basis : (6, m) array
        Orthonormal basis Q of the input span.
    weights : LqrWeights
        The cost (module doc).
    eps_state, eps_input : float
        Finite-difference steps (state units; N and N·m).

    Returns
    -------
    tuple of ndarray
        (times (K,), K_p (K, 6, 6), K_d (K, 6, 6)).
    """
    t = np.asarray(grid, dtype=float)
    k_n = t.size - 1
    basis = np.asarray(span_basis, dtype=float)
    m = basis.shape[1]
    r_ref, b_ref, x_ref = reference_rows(reference, t)
    h = np.diff(t)
    # every step k, unperturbed (1) and perturbed along each state direction (12) and
    # each input (m), one RKMK4 step each: (K · n_dir) states in one batch
    n_dir = 1 + 12 + m
    d_state = np.zeros((n_dir, 12))
    d_state[1:13] = eps_state * np.eye(12)
    d_input = np.zeros((n_dir, m))
    d_input[13:] = eps_input * np.eye(m)
    ks = np.arange(k_n)
    rr = np.repeat(r_ref[:-1], n_dir, axis=0)
    bb = np.repeat(b_ref[:-1], n_dir, axis=0)
    dr, db = se3_exp(np.tile(d_state[:, :6], (k_n, 1)))
    r0, b0 = compose(rr, bb, dr, db)
    xi0 = np.repeat(x_ref[:-1], n_dir, axis=0) + np.tile(d_state[:, 6:], (k_n, 1))
    w0 = (np.repeat(np.asarray(wrench_ff, dtype=float), n_dir, axis=0)
          + np.tile(d_input @ basis.T, (k_n, 1)))
    r1, b1, xi1, _ = step_each(params, t, np.repeat(ks, n_dir), r0, b0, xi0, w0)
    ks1 = np.repeat(ks + 1, n_dir)
    e1 = log_error(r_ref[ks1], b_ref[ks1], r1, b1)
    x1 = np.concatenate([e1, xi1 - x_ref[ks1]], axis=1).reshape(k_n, n_dir, 12)
    base = x1[:, :1, :]
    phi = np.swapaxes((x1[:, 1:13, :] - base) / eps_state, 1, 2)
    gam = np.swapaxes((x1[:, 13:, :] - base) / eps_input, 1, 2)
    att = np.radians
    wf = weights
    qf = np.diag(np.concatenate([np.full(3, wf.final_position ** -2.0),
                                 np.full(3, att(wf.final_attitude_deg) ** -2.0),
                                 np.full(6, wf.final_speed ** -2.0)]))
    q_rate = np.diag(np.concatenate([np.full(3, wf.path_position ** -2.0),
                                     np.full(3, att(wf.path_attitude_deg) ** -2.0),
                                     np.full(6, wf.path_speed ** -2.0)]))
    r_rate = np.eye(m) * wf.effort ** -2.0
    gains = np.empty((k_n, m, 12))
    # the backward recursion (module doc), one compiled loop
    riccati_gains(np.ascontiguousarray(phi), np.ascontiguousarray(gam),
                  np.ascontiguousarray(h), qf, q_rate, r_rate, gains)
    kp = np.einsum("ij,kjl->kil", basis, gains[:, :, :6])
    kd = np.einsum("ij,kjl->kil", basis, gains[:, :, 6:])
    return t[:-1].copy(), kp, kd


def schedule_gains(mission: Any, schedule: Any, reference: Any, dt: float,
                   weights: LqrWeights = LqrWeights()) -> tuple[Array, Array, Array]:
    """The LQR gains of a mission's schedule on the fixed-step grid the flights use.

    Parameters
    ----------
    mission : Mission
        The loaded mission.
    schedule : MissionSchedule
        The feed-forward schedule (forces held on its steps).
    reference : object
        Has ``at(t)`` → (R, b, ξ) at the grid times
        (:func:`geoauv.mission.tracking.flown_reference` of a refined plan).
    dt : float
        The integrator step, s.
    weights : LqrWeights
        The cost.

    Returns
    -------
    tuple of ndarray
        (times (K,), K_p (K, 6, 6), K_d (K, 6, 6)), as :func:`lqr_gains`.
    """
    v = mission.vehicle
    grid, _ = integrator_times(schedule.duration, dt, schedule.t[1:])
    # the feed-forward wrench exactly as the flights apply it (held, clipped)
    ff = thruster_input(v.thruster_matrix, schedule.forces, schedule.t,
                        limits=v.thrust_limits).wrenches(grid[:-1])
    return lqr_gains(ModelParameters.from_vehicle(v), reference, grid, ff,
                     mission.inputs.basis, weights)
