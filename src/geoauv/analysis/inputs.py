"""Input distributions: which body wrenches the available actuators can produce.

An :class:`InputSet` holds the available wrench directions (columns of the thruster
matrix of the working thrusters, or coordinate axes as in the seed).  The input vector
fields are the twists G⁻¹ w for those wrench directions w (seed §2.5: I⁻¹ = G♯ of the
input forces), so angled thrusters, a CG offset or cross terms in the added mass give
non-coordinate distributions.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..vehicle.model import AXIS_NAMES, Vehicle

__all__ = ["InputSet", "input_set", "coordinate_input_sets", "RANK_TOL"]

Array = NDArray[np.float64]

#: Relative singular-value threshold for the rank of a set of wrench directions.
RANK_TOL = 1e-9


@dataclass(frozen=True)
class InputSet:
    """The wrench directions an under-actuated vehicle can still apply.

    directions : (6, k) body wrench directions (N per unit input), columns may be
        linearly dependent (redundant thrusters).
    label : readable description, e.g. "axes {3,4,5}" or "failed thrusters {T3}".
    axes : the 1-based coordinate axes when the set is a coordinate set, else None.
    thrusters : 0-based indices of the working thrusters when built from thrusters.
    """

    directions: Array
    label: str
    axes: tuple[int, ...] | None = None
    thrusters: tuple[int, ...] | None = None

    @property
    def basis(self) -> Array:
        """(6, m) orthonormal basis of the wrench span W (m = rank)."""
        if self.directions.shape[1] == 0:
            return np.zeros((6, 0))
        u, s, _ = np.linalg.svd(self.directions, full_matrices=True)
        rank = int(np.sum(s > RANK_TOL * max(1.0, s[0])))
        return u[:, :rank]

    @property
    def annihilator(self) -> Array:
        """(6, 6 − m) orthonormal basis of W⊥ (the wrenches no input can produce)."""
        if self.directions.shape[1] == 0:
            return np.eye(6)
        u, s, _ = np.linalg.svd(self.directions, full_matrices=True)
        rank = int(np.sum(s > RANK_TOL * max(1.0, s[0])))
        return u[:, rank:]

    @property
    def rank(self) -> int:
        return self.basis.shape[1]

    @property
    def is_coordinate(self) -> bool:
        """True when W is spanned by coordinate axes (the seed's setting)."""
        b = self.basis
        support = np.abs(b).max(axis=1) > RANK_TOL
        return bool(np.linalg.matrix_rank(b[support]) == support.sum() == b.shape[1])

    @property
    def coordinate_axes(self) -> tuple[int, ...] | None:
        """The 1-based axes spanning W when :attr:`is_coordinate`, else None."""
        if self.axes is not None:
            return self.axes
        if not self.is_coordinate:
            return None
        support = np.abs(self.basis).max(axis=1) > RANK_TOL
        return tuple(int(i) + 1 for i in np.flatnonzero(support))

    def working_thrusters(self, thruster_matrix: Array) -> tuple[int, ...]:
        """0-based thrusters that may be used: the given ones, or — for an axis-based
        set — those whose wrench lies in W (ODIN's vertical thrusters for axes 3, 4, 5)."""
        if self.thrusters is not None:
            return self.thrusters
        n = self.annihilator
        cols = np.asarray(thruster_matrix, dtype=float)
        return tuple(k for k in range(cols.shape[1])
                     if np.linalg.norm(n.T @ cols[:, k]) <= 1e-9 * max(
                         1.0, float(np.linalg.norm(cols[:, k]))))

    def input_fields(self, metric: Array) -> Array:
        """(6, k) input vector fields G⁻¹ w for the given directions (twists)."""
        return np.asarray(np.linalg.solve(metric, self.directions), dtype=np.float64)

    def residual(self, wrench: Array) -> Array:
        """The part of a wrench (…, 6) outside W (orthogonal projection), (…, 6)."""
        n = self.annihilator
        return np.einsum("ij,...j->...i", n @ n.T, wrench)

    def contains(self, wrench: Array, tol: float = 1e-9) -> bool:
        """Whether a wrench lies in W (relative tolerance)."""
        w = np.asarray(wrench, dtype=float)
        return bool(np.linalg.norm(self.residual(w)) <= tol * max(1.0, float(np.linalg.norm(w))))

    def missing_axes_text(self) -> str:
        """Readable description of W⊥, e.g. "surge, sway, yaw" for coordinate sets."""
        n = self.annihilator
        if n.shape[1] == 0:
            return "none"
        names = []
        for col in n.T:
            big = np.flatnonzero(np.abs(col) > 1e-6)
            if big.size == 1:
                names.append(AXIS_NAMES[int(big[0])])
            else:
                names.append("(" + ", ".join(f"{col[i]:+.3g} {AXIS_NAMES[i]}" for i in big) + ")")
        return ", ".join(names)


def _one_based(values: Sequence[int], upper: int, field: str) -> tuple[int, ...]:
    out = []
    for v in values:
        if isinstance(v, bool) or not isinstance(v, int | np.integer):
            raise InputError(f"{field}: expected 1-based integers, found {v!r}")
        if not 1 <= int(v) <= upper:
            raise InputError(f"{field}: expected numbers in 1..{upper}, found {v}")
        out.append(int(v))
    if len(set(out)) != len(out):
        raise InputError(f"{field}: expected distinct numbers, found {list(values)}")
    return tuple(sorted(out))


def input_set(
    vehicle: Vehicle | None = None,
    *,
    axes: Sequence[int] | None = None,
    thrusters: Sequence[int | str] | None = None,
    failed: Sequence[int | str] | None = None,
    directions: Any = None,
) -> InputSet:
    """Build an input set from exactly one of:

    axes : 1-based body axes (the seed's coordinate inputs), e.g. [3, 4, 5].
    thrusters : the working thrusters (1-based numbers or names).
    failed : the failed thrusters (1-based numbers or names); the others work.
    directions : a (6, m) array of wrench directions.
    """
    given = [x is not None for x in (axes, thrusters, failed, directions)]
    if sum(given) != 1:
        raise InputError("inputs: expected exactly one of axes, thrusters, failed or "
                         f"directions, found {sum(given)}")
    if axes is not None:
        ax = _one_based(list(axes), 6, "axes")
        return InputSet(np.eye(6)[:, [a - 1 for a in ax]], "axes {" + ",".join(map(str, ax)) + "}",
                        axes=ax)
    if directions is not None:
        d = np.asarray(directions, dtype=float)
        if d.ndim != 2 or d.shape[0] != 6 or not np.all(np.isfinite(d)):
            raise InputError(f"directions: expected a finite (6, m) array, found shape {d.shape}")
        return InputSet(d, f"{d.shape[1]} wrench directions")
    if vehicle is None:
        raise InputError("inputs: thrusters or failed need a vehicle")
    n = vehicle.n_thrusters
    field = "thrusters" if thrusters is not None else "failed"
    chosen = thrusters if thrusters is not None else failed
    assert chosen is not None
    idx = []
    for item in chosen:
        if isinstance(item, str) and item.isdigit():
            item = int(item)
        if isinstance(item, int | np.integer) and not isinstance(item, bool):
            if not 1 <= int(item) <= n:
                raise InputError(f"{field}: expected thruster numbers in 1..{n}, found {item}")
            idx.append(int(item) - 1)
        elif isinstance(item, str):
            idx.append(vehicle.thruster_index(item))
        else:
            raise InputError(f"{field}: expected thruster numbers or names, found {item!r}")
    if len(set(idx)) != len(idx):
        raise InputError(f"{field}: expected distinct thrusters, found {list(chosen)}")
    working = sorted(idx) if thrusters is not None else [k for k in range(n) if k not in idx]
    names = [vehicle.thrusters[k].name for k in (sorted(idx))]
    label = ("thrusters {" if thrusters is not None else "failed thrusters {") + ",".join(
        names) + "}"
    return InputSet(vehicle.thruster_matrix[:, working], label, thrusters=tuple(working))


def coordinate_input_sets(max_size: int = 6) -> list[tuple[int, ...]]:
    """All 63 non-empty subsets of the axes {1..6} (sizes up to ``max_size``)."""
    from itertools import combinations

    return [c for k in range(1, max_size + 1) for c in combinations(range(1, 7), k)]
