"""Independent reference for the time-optimal scaling: dynamic programming on a lattice.

:func:`brute_force_time_optimal` solves the problem of :mod:`geoauv.actuation.timeopt`
(fastest rest-to-rest s(t) with A(s) s̈ + r(s, ṡ) in the zonotope Z of the working
thrusters) with no Heun steps, no polynomial model and no switching-point logic: a
backward recursion of the controllable sets over a fine (s, ṡ²) lattice with the
admissibility tested at every lattice point, then the forward greedy sweep; first
order, constraints at the start of every step.  It uses only ``path.affine`` and
``Zonotope.interval``, so it checks the phase-plane solver independently.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from . import profile
from .path_dynamics import PathDynamics
from .zonotope import DEFAULT_TOL, Zonotope

__all__ = ["brute_force_time_optimal"]

Array = NDArray[np.float64]


def brute_force_time_optimal(
    path: PathDynamics,
    zonotope: Zonotope,
    n_s: int = 2000,
    n_v: int = 100,
    *,
    tol: float = DEFAULT_TOL,
    drop_unattainable_potential: bool = False,
    v_max: float | None = None,
    chunk: int = 4000,
) -> profile.TimeOptimalResult:
    """Independent reference: dynamic programming over an (s, z = ṡ²) lattice.

    With n_s steps of length h and constant s̈ = u_i on each, z_{i+1} = z_i + 2h u_i
    and the admissibility α(s_i, ṡ_i) ≤ u_i ≤ β(s_i, ṡ_i) is checked at the start of
    each step (first order).  The Bellman recursion of the minimum-time problem with
    a 0/∞ terminal cost reduces to the controllable sets K_i = [0, L_i]:

    .. math::

        L_N = 0, \\qquad
        L_i = \\max\\{z \\in \\mathcal F_i : z + 2h\\,\\alpha_i(z) \\le L_{i+1}\\},

    with 𝓕_i the admissible z at s_i — evaluated on n_v + 1 lattice values of z at
    every node (the MVC refined by bisection), the root between lattice values by
    linear interpolation.  The forward sweep then takes the largest admissible step,
    z_{i+1} = min(z_i + 2h β_i(z_i), L_{i+1}), β evaluated exactly.  No polynomial
    model, no Heun steps, no switching-point logic: it uses only ``path.affine`` and
    ``Zonotope.interval``.  The lattice top is a speed the motion provably cannot
    reach (X² ≥ 2 S max β over ṡ ≤ X) unless ``v_max`` is given.

    Parameters
    ----------
    path : a :class:`~geoauv.actuation.path_dynamics.PathDynamics`.
    zonotope : the attainable wrenches of the working thrusters.
    n_s : lattice steps in s (≥ 4).
    n_v : lattice values of z = ṡ² per node (≥ 4).
    tol : feasibility tolerance relative to the size of Z.
    drop_unattainable_potential : as in :func:`geoauv.actuation.timeopt.time_optimal`.
    v_max : top speed of the lattice (default: a bound the motion cannot reach).
    chunk : lattice points per batched model call (memory only).

    Returns
    -------
    TimeOptimalResult
        ``method`` "dynamic programming"; ``status`` "optimal" or "infeasible".
    """
    length = profile.check_problem(path, zonotope)
    if n_s < 4 or n_v < 4:
        raise InputError(f"n_s, n_v: expected integers >= 4, found {n_s}, {n_v}")
    s_nodes = np.linspace(0.0, length, n_s + 1)
    h = length / n_s
    tol_abs = float(tol) * zonotope.scale
    method = "dynamic programming"
    perp, unattainable, rel_a = profile.static_part(path, zonotope, s_nodes)

    def infeasible(why: str) -> profile.TimeOptimalResult:
        return profile.infeasible_result(why, method, unattainable, path, zonotope)

    why = profile.span_failure(zonotope, perp, unattainable, rel_a, tol_abs,
                               drop_unattainable_potential, s_nodes)
    if why:
        return infeasible(why)
    shift = profile.potential_shift(path, zonotope, drop_unattainable_potential)(s_nodes)

    def interval(idx: Any, x: Any) -> tuple[Array, Array]:
        flat_i = np.asarray(idx).ravel()
        flat_x = np.asarray(x, dtype=float).ravel()
        lo = np.empty(flat_x.size)
        hi = np.empty(flat_x.size)
        for k in range(0, flat_x.size, chunk):
            sl = slice(k, k + chunk)
            a, r = path.affine(s_nodes[flat_i[sl]], flat_x[sl])
            lo[sl], hi[sl] = zonotope.interval(a, r - shift[flat_i[sl]], tol_abs)
        return lo.reshape(np.shape(x)), hi.reshape(np.shape(x))

    nodes = np.arange(n_s + 1)
    if v_max is None:
        geo = np.concatenate([[0.0], 1e-4 * 2.0 ** np.arange(44)])
        lo_g, hi_g = interval(np.broadcast_to(nodes[:, None], (nodes.size, geo.size)),
                              np.broadcast_to(geo, (nodes.size, geo.size)))
        beta_ok = np.where(lo_g <= hi_g, hi_g, -np.inf)
        running = np.maximum.accumulate(np.max(beta_ok, axis=0))
        good = geo * geo >= 2.0 * length * np.maximum(running, 0.0)
        good[0] = False
        if not np.any(good):
            return infeasible("brute force: no speed bound found for the lattice (pass v_max)")
        top = 1.1 * float(geo[np.argmax(good)])
    else:
        top = float(v_max)
    zlat = np.linspace(0.0, top * top, n_v + 1)
    xlat = np.sqrt(zlat)
    grid_i = np.broadcast_to(nodes[:, None], (nodes.size, zlat.size))
    lo_l, hi_l = interval(grid_i, np.broadcast_to(xlat, grid_i.shape))
    feas = lo_l <= hi_l
    if not np.all(feas[:, 0]):
        where = s_nodes[~feas[:, 0]]
        return infeasible(f"no admissible wrench even at rest for s in [{where.min():.6g}, "
                          f"{where.max():.6g}]")
    first_bad = np.where(feas.all(axis=1), zlat.size, np.argmin(feas, axis=1))
    # refine the MVC between the last feasible and first infeasible lattice values
    ztop = np.full(nodes.size, zlat[-1])
    rows = nodes[first_bad < zlat.size]
    if rows.size:
        xl = xlat[first_bad[rows] - 1]
        xh = xlat[first_bad[rows]]
        for _ in range(50):
            mid = 0.5 * (xl + xh)
            lo_m, hi_m = interval(rows, mid)
            okm = lo_m <= hi_m
            xl = np.where(okm, mid, xl)
            xh = np.where(okm, xh, mid)
        ztop[rows] = xl * xl
    alpha_top, _ = interval(nodes, np.sqrt(ztop))

    lim = np.zeros(n_s + 1)
    on_mvc = np.zeros(n_s + 1, dtype=bool)
    for i in range(n_s - 1, -1, -1):
        m = int(first_bad[i])
        zz = np.concatenate([zlat[:m], [ztop[i]]]) if m < zlat.size else zlat
        aa = np.concatenate([lo_l[i, :m], [alpha_top[i]]]) if m < zlat.size else lo_l[i]
        g = zz + 2.0 * h * aa
        target = lim[i + 1]
        over = g > target
        if over[0]:
            return infeasible(f"brute force: the motion cannot be stopped at s = S "
                              f"(from s = {s_nodes[i]:.6g})")
        if not np.any(over):
            lim[i] = zz[-1]
            on_mvc[i] = m < zlat.size
            continue
        j = int(np.argmax(over))
        frac = (target - g[j - 1]) / (g[j] - g[j - 1])
        lim[i] = zz[j - 1] + frac * (zz[j] - zz[j - 1])
    z = np.zeros(n_s + 1)
    labels: list[str] = []
    for i in range(n_s):
        beta = float(interval(np.array([i]), np.array([math.sqrt(z[i])]))[1][0])
        cand = z[i] + 2.0 * h * beta
        if cand > lim[i + 1]:
            z[i + 1] = lim[i + 1]
            labels.append(profile.LIMIT if on_mvc[i] and on_mvc[i + 1] else profile.BRAKE)
        else:
            z[i + 1] = cand
            labels.append(profile.ACCELERATE)
        if z[i + 1] <= 0.0 and i + 1 < n_s:
            return infeasible(f"brute force: the speed drops to zero near s = "
                              f"{s_nodes[i + 1]:.6g}")
    try:
        scaling, switches, arcs, times = profile.assemble_profile(s_nodes, z, labels)
    except profile.ProfileInfeasible as exc:
        return infeasible(str(exc))
    shift_of = profile.potential_shift(path, zonotope, drop_unattainable_potential)
    excess = profile.wrench_excess(path, zonotope, s_nodes, z, shift_of)
    zmax = np.where(first_bad < zlat.size, ztop, np.inf)
    return profile.TimeOptimalResult(
        scaling.duration, "optimal",
        f"dynamic programming on {n_s} x {n_v} lattice: T = {scaling.duration:.6g} s",
        s_nodes, np.sqrt(z), np.sqrt(zmax), switches, arcs, times, scaling, method,
        unattainable, excess, None, 0.0, path, zonotope, drop_unattainable_potential)

