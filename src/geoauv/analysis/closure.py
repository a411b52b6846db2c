"""Subspace closures of left-invariant vector fields on SE(3).

For left-invariant fields (constant body twists) and a constant metric, Lie brackets
and symmetric products are again constant, so the involutive closure Lie(∞) and the
symmetric closure Sym(∞) of a set of fields are subspaces of se(3) ≅ R⁶, computed by
iterating the (bilinear) operation on a basis until the span stops growing.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

import numpy as np
from numpy.typing import NDArray

from ..geometry.connection import bracket, symmetric_product

__all__ = ["orthonormal_span", "lie_closure", "symmetric_closure", "accessibility_closure",
           "span_contains", "complement_text", "SPAN_TOL"]

Array = NDArray[np.float64]

#: Relative singular-value threshold deciding membership in a span.
SPAN_TOL = 1e-9


def orthonormal_span(vectors: Iterable[Array] | Array, tol: float = SPAN_TOL) -> Array:
    """Orthonormal basis of the span of the given twists.

    Parameters
    ----------
    vectors : ndarray (6, k) (columns) or iterable of (6,) arrays
        The twists.
    tol : float
        Relative singular-value threshold of the rank.

    Returns
    -------
    ndarray (6, r)
        Orthonormal columns spanning the same subspace (r = its dimension).
    """
    vs = np.asarray(list(vectors) if not isinstance(vectors, np.ndarray) else vectors.T,
                    dtype=float)
    if vs.size == 0:
        return np.zeros((6, 0))
    vs = vs.reshape(-1, 6)
    scale = np.linalg.norm(vs, axis=1, keepdims=True)
    vs = vs[scale[:, 0] > 0] / scale[scale[:, 0] > 0]
    if vs.size == 0:
        return np.zeros((6, 0))
    u, s, _ = np.linalg.svd(vs.T, full_matrices=False)
    return u[:, : int(np.sum(s > tol * max(1.0, s[0])))]


def span_contains(basis: Array, v: Array, tol: float = 1e-8) -> bool:
    """Whether a twist lies in the span of orthonormal columns.

    Parameters
    ----------
    basis : ndarray (6, r)
        Orthonormal columns.
    v : array_like (6,)
        The twist.
    tol : float
        Relative tolerance on the part of v outside the span.

    Returns
    -------
    bool
    """
    v = np.asarray(v, dtype=float)
    nv = np.linalg.norm(v)
    if nv == 0:
        return True
    r = v - basis @ (basis.T @ v)
    return bool(np.linalg.norm(r) <= tol * nv)


def _close(basis: Array, op: Callable[[Array, Array], Array], include_self: bool = True
           ) -> Array:
    """Grow span(basis) by op(a, b) of every pair of its vectors until nothing new comes
    (every pair of a round in one batched call of ``op``)."""
    current = basis
    while True:
        k = current.shape[1]
        if k == 0:
            return current
        i, j = np.triu_indices(k, 0 if include_self else 1)
        new = op(current[:, i].T, current[:, j].T) if i.size else np.zeros((0, 6))
        grown = orthonormal_span(np.hstack([current, np.asarray(new).reshape(-1, 6).T]))
        if grown.shape[1] == current.shape[1] or grown.shape[1] == 6:
            return grown
        current = grown


def lie_closure(vectors: Iterable[Array] | Array) -> Array:
    """Lie(∞): the smallest subalgebra of se(3) containing the twists.

    Parameters
    ----------
    vectors : ndarray (6, k) (columns) or iterable of (6,) arrays
        Left-invariant vector fields (constant body twists).

    Returns
    -------
    ndarray (6, r)
        Orthonormal basis of the involutive closure under the bracket (seed Eq. 5.10).
    """
    return _close(orthonormal_span(vectors), bracket, include_self=False)


def symmetric_closure(metric: Array, vectors: Iterable[Array] | Array) -> Array:
    """Sym(∞): the smallest subspace containing the twists and closed under ⟨X : Y⟩.

    Parameters
    ----------
    metric : ndarray (6, 6)
        Kinetic-energy metric G (its Levi-Civita connection gives ⟨X : Y⟩).
    vectors : ndarray (6, k) (columns) or iterable of (6,) arrays
        The input vector fields.

    Returns
    -------
    ndarray (6, r)
        Orthonormal basis of the symmetric closure.
    """
    return _close(orthonormal_span(vectors), lambda a, b: symmetric_product(metric, a, b))


def accessibility_closure(metric: Array, vectors: Iterable[Array] | Array) -> Array:
    """Lie(Sym(∞)(Y)): the distribution whose full rank means local configuration
    accessibility of the affine connection control system (Lewis & Murray 1997).

    Parameters
    ----------
    metric : ndarray (6, 6)
        Kinetic-energy metric G.
    vectors : ndarray (6, k) (columns) or iterable of (6,) arrays
        The input vector fields Y.

    Returns
    -------
    ndarray (6, r)
        Orthonormal basis; r = 6 means accessible.
    """
    return lie_closure(symmetric_closure(metric, vectors))


def complement_text(basis: Array, names: tuple[str, ...]) -> str:
    """Readable description of the directions of R⁶ the span of ``basis`` misses.

    Parameters
    ----------
    basis : ndarray (6, r)
        Orthonormal columns.
    names : tuple of 6 str
        Names of the coordinate axes (e.g. ``AXIS_NAMES``).

    Returns
    -------
    str
        "none", the missing axes' names, or signed combinations such as
        "(+1·surge -0.5·yaw)".
    """
    if basis.shape[1] >= 6:
        return "none"
    proj = np.eye(6) - basis @ basis.T
    u, s, _ = np.linalg.svd(proj)
    missing = u[:, : 6 - basis.shape[1]]
    # prefer coordinate axes when the complement is coordinate-aligned
    axes = [i for i in range(6) if np.linalg.norm(proj[:, i]) > 1 - 1e-9]
    if len(axes) == missing.shape[1]:
        return ", ".join(names[i] for i in axes)
    parts = []
    for col in missing.T:
        col = col / col[np.argmax(np.abs(col))]
        big = np.flatnonzero(np.abs(col) > 1e-6)
        parts.append("(" + " ".join(f"{col[i]:+.3g}·{names[i]}" for i in big) + ")")
    return ", ".join(parts)
