"""Independent numerical verification of a decomposition (:func:`verify_components`)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...errors import InfeasibleError
from ...geometry.arithmetic import is_exact
from ._decomposition import ambient_dimension
from ._numeric_algebra import FloatArray
from ._sampling import solve_on_sphere
from .components import ConeComponent

__all__ = ["VerificationReport", "verify_components"]


def _covered(h: FloatArray, components: Sequence[ConeComponent], mats: Sequence[FloatArray],
             cover_tol: float, flat_tol: float) -> bool:
    """h lies on a component, or a path of numerical solutions joins it to one.

    Near a non-reduced component (e.g. a multiple line) the residual grows like a
    high power of the distance, so converged solutions can sit 1e-4 away from the
    set.  The path test repeatedly moves halfway towards the nearest point p of a
    component and re-solves; it reaches p only when the solutions near h are
    connected to the component, never when h lies on a separate piece of Z.
    """
    res = [c.residual(h) for c in components]
    if any(r <= cover_tol for r in res):
        return True
    for c, r in sorted(zip(components, res, strict=True), key=lambda cr: cr[1]):
        if r > 1e-2:
            break
        x = h
        for _ in range(60):
            z = c.orthonormal_basis.T @ x
            if c.kind != "linear":
                z, zres = solve_on_sphere(c.orthonormal_forms, z / np.linalg.norm(z))
                if zres > 1e-11:
                    break
            p = c.orthonormal_basis @ z
            p = p / np.linalg.norm(p)
            target = (x + p) / 2
            x, xres = solve_on_sphere(mats, target / np.linalg.norm(target))
            if xres > flat_tol:
                break
            if c.residual(x) <= cover_tol:
                return True
    return False


@dataclass(frozen=True)
class VerificationReport:
    """Outcome of :func:`verify_components`.

    n_starts: random starts of the solver; n_solutions: converged real solutions;
    n_uncovered / uncovered: solutions (unit vectors (m,)) on no component;
    n_samples / worst_residual: component samples checked and the largest relative
    residual max_k |hᵀ A_k h| / ‖A_k‖ among them; bad_samples: samples that failed.
    ``ok`` is True when every solution is covered and every sample solves.
    """

    n_starts: int
    n_solutions: int
    n_uncovered: int
    uncovered: tuple[FloatArray, ...]
    n_samples: int
    worst_residual: float
    bad_samples: int

    @property
    def ok(self) -> bool:
        """True when every solution is covered and every sample solves."""
        return self.n_uncovered == 0 and self.bad_samples == 0


def verify_components(
    forms: Sequence[Any],
    components: Sequence[ConeComponent],
    rng: np.random.Generator,
    n_starts: int = 200,
    *,
    m: int | None = None,
    n_samples: int = 10,
    solution_tol: float = 1e-12,
    cover_tol: float = 1e-6,
    sample_tol: float = 1e-8,
) -> VerificationReport:
    """Check a decomposition by a route that does not use it.

    Real solutions are found by minimising Σ_k (hᵀ A_k h)² + (|h|² − 1)² with
    Levenberg–Marquardt from ``n_starts`` random unit starts; points whose relative
    residual is ≤ ``solution_tol`` count as solutions and must lie on some component
    (``component.residual(h) ≤ cover_tol``, or joined to a nearby point of a
    component by a segment on which every relative residual stays ≤ 100 ×
    ``solution_tol``: near a non-reduced component, e.g. a multiple line, a residual
    of 1e-14 still allows solutions at distance 1e-4).  Then ``n_samples`` samples of every
    component must satisfy every equation (relative residual ≤ ``sample_tol``).

    Parameters
    ----------
    forms : sequence of (m, m) matrices
        The r symmetric forms (sympy or numpy), as for :func:`real_cone_components`.
    components : sequence of ConeComponent
        Its result (or any list to check).
    rng : numpy.random.Generator
        Source of the random starts and samples.
    n_starts : int
        Number of random starts of the solver.
    m : int, optional
        Number of variables, needed only when ``forms`` is empty.
    n_samples : int
        Samples checked per component.
    solution_tol : float
        Largest relative residual of a point counted as a solution.
    cover_tol : float
        Largest ``component.residual`` of a covered solution.
    sample_tol : float
        Largest relative residual of a valid sample.

    Returns
    -------
    VerificationReport
        Counts of solutions, uncovered solutions and failed samples (``ok`` when both
        are zero).
    """
    mm = ambient_dimension(forms, m)
    mats = []
    for F in forms:
        A = np.asarray(F.evalf() if is_exact(F) else F, dtype=float)
        A = (A + A.T) / 2
        n = float(np.linalg.norm(A))
        if n > 0:
            mats.append(A / n)
    uncovered: list[FloatArray] = []
    n_sol = 0
    for _ in range(n_starts):
        h0 = rng.standard_normal(mm)
        h0 /= np.linalg.norm(h0)
        if mats:
            h, res = solve_on_sphere(mats, h0)
        else:
            h, res = h0, 0.0
        if res > solution_tol:
            continue
        n_sol += 1
        if not _covered(h, components, mats, cover_tol, 100.0 * solution_tol):
            uncovered.append(h)
    worst = 0.0
    bad = 0
    count = 0
    for c in components:
        for _ in range(n_samples):
            try:
                h = c.sample(rng)
            except InfeasibleError:
                bad += 1
                continue
            count += 1
            r = max((abs(float(h @ A @ h)) for A in mats), default=0.0)
            worst = max(worst, r)
            if r > sample_tol:
                bad += 1
    return VerificationReport(n_starts, n_sol, len(uncovered), tuple(uncovered), count,
                              worst, bad)

