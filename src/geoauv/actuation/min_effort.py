"""Minimum-effort rest-to-rest scaling of a kinematic motion for a given duration.

The alternative objective to :func:`geoauv.actuation.timeopt.time_optimal`: with the
duration T fixed, find the scaling s(t) (s(0) = 0, s(T) = S, ṡ(0) = ṡ(T) = 0) that
minimises the thrust-squared integral

.. math::

    J = \\int_0^T \\sum_k u_k(t)^2\\,dt,\\qquad u(t) = B_w^{+}\\,w(s, \\dot s, \\ddot s),
    \\quad w = A(s)\\,\\ddot s + r(s, \\dot s),

where w is the path's wrench (the model's inverse dynamics, through
:class:`~geoauv.actuation.path_dynamics.PathDynamics`) and u its minimum-norm allocation
on the working thrusters.  The scaling is searched in the family

.. math::

    s(u) = S\\,(3u^2 - 2u^3) + S\\,u^2 (1 - u)^2 \\sum_{j=0}^{m-1} c_j\\,P_j(2u - 1),
    \\quad u = t/T,

(P_j Legendre polynomials), which meets the four boundary conditions for every c; the
coefficients come from nonlinear least squares on the integrand sampled at Gauss points
(scipy ``least_squares``), with a penalty that keeps ṡ ≥ 0.  The cubic (c = 0) is the
start, so the result is never worse than the seed's cubic.  Thrust limits are checked
and reported, not imposed (use the time-optimal scaling to find the shortest feasible T).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.polynomial import legendre
from numpy.typing import NDArray
from scipy.optimize import least_squares

from .._validate import as_float, as_int
from .allocation import allocation_matrix
from .path_dynamics import PathDynamics
from .zonotope import Zonotope

__all__ = ["MinEffortResult", "min_effort_scaling", "effort_of"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class MinEffortResult:
    """Outcome of :func:`min_effort_scaling`.

    duration : T (s).  coefficients : (m,) the c_j.  effort : J (N²·s) of the result.
    cubic_effort : J of the cubic scaling with the same T (the reference).
    max_violation : largest excess of a thruster force over its limits (N, 0 if none).
    s, ds, dds : callables t ↦ s(t), ṡ(t), s̈(t) (vectorised).
    """

    duration: float
    coefficients: Array
    effort: float
    cubic_effort: float
    max_violation: float
    length: float

    def _u(self, t: Array) -> Array:
        return np.clip(np.asarray(t, dtype=float) / self.duration, 0.0, 1.0)

    def s(self, t: Array) -> Array:
        """Path position s(t), vectorised (held outside [0, T]).

        Parameters
        ----------
        t : (…,) s.

        Returns
        -------
        (…,) array
        """
        return _shape(self._u(t), self.coefficients, self.length)[0]

    def ds(self, t: Array) -> Array:
        """ṡ(t), vectorised.

        Parameters
        ----------
        t : (…,) s.

        Returns
        -------
        (…,) array
        """
        return _shape(self._u(t), self.coefficients, self.length)[1] / self.duration

    def dds(self, t: Array) -> Array:
        """s̈(t), vectorised.

        Parameters
        ----------
        t : (…,) s.

        Returns
        -------
        (…,) array
        """
        return _shape(self._u(t), self.coefficients, self.length)[2] / self.duration**2


def _shape(u: Array, c: Array, length: float) -> tuple[Array, Array, Array]:
    """s, ds/du, d²s/du² of the family at u ∈ [0, 1]."""
    x = 2.0 * u - 1.0
    p = legendre.legval(x, c) if c.size else np.zeros_like(u)
    dp = 2.0 * legendre.legval(x, legendre.legder(c)) if c.size > 1 else np.zeros_like(u)
    ddp = 4.0 * legendre.legval(x, legendre.legder(c, 2)) if c.size > 2 else np.zeros_like(u)
    b = u**2 * (1 - u) ** 2
    db = 2 * u * (1 - u) ** 2 - 2 * u**2 * (1 - u)
    ddb = 2 * (1 - u) ** 2 - 8 * u * (1 - u) + 2 * u**2
    s = 3 * u**2 - 2 * u**3 + b * p
    ds = 6 * u - 6 * u**2 + db * p + b * dp
    dds = 6 - 12 * u + ddb * p + 2 * db * dp + b * ddp
    return length * s, length * ds, length * dds


def _forces(path: PathDynamics, pinv: Array, t: Array, c: Array, T: float) -> Array:
    """Minimum-norm forces (n_t, k) of the working thrusters along the member c: the
    allocator's method "pinv" (``pinv`` = :func:`allocation_matrix` of the zonotope's
    generators), i.e. the in-span part of the wrench."""
    u = t / T
    s, ds, dds = _shape(u, c, path.length)
    a, r = path.affine(s, ds / T)
    w = a * (dds / T**2)[:, None] + r
    return np.asarray(w @ pinv.T, dtype=np.float64)


def effort_of(path: PathDynamics, zon: Zonotope, T: float, c: Array | None = None,
              n: int = 64) -> float:
    """J (N²·s) of the family member c (default the cubic) by Gauss–Legendre quadrature.

    Parameters
    ----------
    path : the path's dynamics.
    zon : the working thrusters (generators and limits).
    T : duration, s.
    c : (m,) family coefficients; default none (the cubic).
    n : number of Gauss–Legendre points.

    Returns
    -------
    float
        J, N²·s.
    """
    return _effort(path, allocation_matrix(zon.generators), T,
                   np.zeros(0) if c is None else np.asarray(c, float), n)


def _effort(path: PathDynamics, pinv: Array, T: float, c: Array, n: int) -> float:
    x, wq = legendre.leggauss(n)
    t = 0.5 * T * (x + 1.0)
    f = _forces(path, pinv, t, c, T)
    return float(0.5 * T * np.sum(wq * np.sum(f * f, axis=1)))


def min_effort_scaling(path: PathDynamics, zonotope: Zonotope, duration: float, *,
                       n_coefficients: int = 6, n_quadrature: int = 64) -> MinEffortResult:
    """The minimum thrust-squared rest-to-rest scaling of ``path`` lasting ``duration`` s.

    Parameters
    ----------
    path : the path's dynamics (e.g. :class:`KinematicPath`).
    zonotope : the working thrusters (generators and limits).
    duration : T, s.
    n_coefficients : m, size of the search family.
    n_quadrature : Gauss–Legendre points of the effort integral (≥ 8).

    Returns
    -------
    MinEffortResult
        The coefficients, the effort and the cubic's effort, the largest excess over
        the limits.
    """
    T = as_float(duration, "duration", minimum=0.0, strict_minimum=True)
    m = as_int(n_coefficients, "n_coefficients", minimum=0, maximum=20)
    x, wq = legendre.leggauss(as_int(n_quadrature, "n_quadrature", minimum=8))
    t = 0.5 * T * (x + 1.0)
    sq = np.sqrt(0.5 * T * wq)
    u_dense = np.linspace(0.0, 1.0, 201)
    pinv = allocation_matrix(zonotope.generators)

    def residuals(c: Array) -> Array:
        f = _forces(path, pinv, t, c, T)
        ds = _shape(u_dense, c, path.length)[1]
        penalty = 1e3 * np.minimum(ds, 0.0) * np.sqrt(np.sum(f * f) + 1.0)
        return np.concatenate([(f * sq[:, None]).ravel(), penalty])

    c0 = np.zeros(m)
    cubic = _effort(path, pinv, T, c0, n_quadrature)
    best = c0
    if m:
        res = least_squares(residuals, c0, method="trf", x_scale=1.0, max_nfev=200)
        if np.all(_shape(u_dense, res.x, path.length)[1] >= -1e-9):
            best = res.x
    effort = _effort(path, pinv, T, best, n_quadrature)
    if effort > cubic:
        best, effort = c0, cubic
    f = _forces(path, pinv, np.linspace(0.0, T, 201), best, T)
    lo, hi = zonotope.lo, zonotope.hi
    viol = float(max(0.0, np.max(f - hi), np.max(lo - f)))
    return MinEffortResult(T, np.asarray(best, dtype=float), effort, cubic, viol, path.length)
