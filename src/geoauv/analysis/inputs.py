"""Input distributions: which body wrenches the available actuators can produce.

An :class:`InputSet` holds the available wrench directions (columns of the thruster
matrix of the working thrusters, or coordinate axes as in the seed).  The input vector
fields are the twists G⁻¹ w for those wrench directions w (seed §2.5: I⁻¹ = G♯ of the
input forces), so angled thrusters, a CG offset or cross terms in the added mass give
non-coordinate distributions.

Index base (docs/conventions.md): inside Python every axis and thruster index is
0-based (:attr:`InputSet.axes`, :attr:`InputSet.thrusters`,
:attr:`InputSet.coordinate_axes`).  Numbers the way the seed, the CLI and the files
write them — axes 1..6 (I3, I4, I5 = ``[3, 4, 5]``), thrusters 1..n — enter through
:func:`input_set` (and the functions that forward to it), which converts them once;
labels and names (``"axes {3,4,5}"``, ``"I3"``) keep the seed's 1-based numbering.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..vehicle.model import AXIS_NAMES, Vehicle

__all__ = ["InputSet", "input_set", "coordinate_input_sets", "RANK_TOL", "ATTITUDE_LEVER"]

Array = NDArray[np.float64]

#: Relative singular-value threshold for the rank of a set of wrench directions.
RANK_TOL = 1e-9

#: m per rad: how an angular acceleration is weighed against a linear one when the part
#: of a wrench the inputs cannot give is chosen (:meth:`InputSet.unattainable_projector`):
#: the default verdict tolerances' ratio, 0.1 m per 2°, so that one unit of miss in
#: position weighs as much as one in attitude.
ATTITUDE_LEVER = 0.1 / float(np.radians(2.0))


@dataclass(frozen=True)
class InputSet:
    """The wrench directions an under-actuated vehicle can still apply.

    Build one with :func:`input_set`.

    Parameters
    ----------
    directions : ndarray (6, k)
        Body wrench directions (N per unit input); columns may be linearly dependent
        (redundant thrusters).
    label : str
        Readable description, e.g. "axes {3,4,5}" or "failed thrusters {T3}" (the
        seed's 1-based numbering).
    axes : tuple of int or None
        0-based coordinate axes when the set is a coordinate set (seed I3, I4, I5 are
        ``(2, 3, 4)``), else None.
    thrusters : tuple of int or None
        0-based indices of the working thrusters when built from thrusters, else None.
    """

    directions: Array
    label: str
    axes: tuple[int, ...] | None = None
    thrusters: tuple[int, ...] | None = None

    def _split(self) -> tuple[Array, int]:
        """Left singular vectors of the directions and the rank of W: computed once per
        value of the directions (the planner and the controls ask for the basis and the
        annihilator thousands of times per mission), kept beside the fields."""
        key = self.directions.tobytes()
        kept = self.__dict__.get("_split_kept")
        if kept is not None and kept[0] == key:
            return kept[1], kept[2]
        u, s, _ = np.linalg.svd(self.directions, full_matrices=True)
        rank = int(np.sum(s > RANK_TOL * max(1.0, s[0])))
        object.__setattr__(self, "_split_kept", (key, u, rank))   # not a field
        return u, rank

    @property
    def basis(self) -> Array:
        """(6, m) orthonormal basis of the wrench span W (m = rank)."""
        if self.directions.shape[1] == 0:
            return np.zeros((6, 0))
        u, rank = self._split()
        return u[:, :rank].copy()

    @property
    def annihilator(self) -> Array:
        """(6, 6 − m) orthonormal basis of W⊥ (the wrenches no input can produce)."""
        if self.directions.shape[1] == 0:
            return np.eye(6)
        u, rank = self._split()
        return u[:, rank:].copy()

    @property
    def rank(self) -> int:
        """Dimension m of the wrench span W."""
        return self.basis.shape[1]

    @property
    def is_coordinate(self) -> bool:
        """True when W is spanned by coordinate axes (the seed's setting)."""
        b = self.basis
        support = np.abs(b).max(axis=1) > RANK_TOL
        return bool(np.linalg.matrix_rank(b[support]) == support.sum() == b.shape[1])

    @property
    def coordinate_axes(self) -> tuple[int, ...] | None:
        """The 0-based axes spanning W when :attr:`is_coordinate`, else None."""
        if self.axes is not None:
            return self.axes
        if not self.is_coordinate:
            return None
        support = np.abs(self.basis).max(axis=1) > RANK_TOL
        return tuple(int(i) for i in np.flatnonzero(support))

    def working_thrusters(self, thruster_matrix: Array) -> tuple[int, ...]:
        """0-based thrusters that may be used: the given ones, or — for an axis-based
        set — those whose wrench lies in W (ODIN's vertical thrusters for I3, I4, I5).

        Parameters
        ----------
        thruster_matrix : ndarray (6, n_thrusters)
            The vehicle's thruster matrix B.

        Returns
        -------
        tuple of int
            0-based thruster indices.
        """
        if self.thrusters is not None:
            return self.thrusters
        n = self.annihilator
        cols = np.asarray(thruster_matrix, dtype=float)
        return tuple(k for k in range(cols.shape[1])
                     if np.linalg.norm(n.T @ cols[:, k]) <= 1e-9 * max(
                         1.0, float(np.linalg.norm(cols[:, k]))))

    def input_fields(self, metric: Array) -> Array:
        """Input vector fields G⁻¹ w for the given directions (twists).

        Parameters
        ----------
        metric : ndarray (6, 6)
            Kinetic-energy metric G.

        Returns
        -------
        ndarray (6, k)
            One twist per direction.
        """
        return np.asarray(np.linalg.solve(metric, self.directions), dtype=np.float64)

    def residual(self, wrench: Array) -> Array:
        """The part of a wrench outside W (orthogonal projection onto W⊥).

        Parameters
        ----------
        wrench : ndarray (…, 6)
            Body wrenches.

        Returns
        -------
        ndarray (…, 6)
            Their components in W⊥.
        """
        n = self.annihilator
        return np.einsum("ij,...j->...i", n @ n.T, wrench)

    def unattainable_projector(self, metric: Array, lever: float = ATTITUDE_LEVER) -> Array:
        """The map P taking a wrench w to the part of it the inputs cannot give.

        Which part that is, is a choice: any w − B u (u an input) is left over when B u
        is given, and only its component along W⊥ is fixed.  The Euclidean projection
        onto W⊥ (:meth:`residual`) adds newtons to newton-metres; on a BlueROV2 Heavy
        without two horizontal thrusters it puts a dropped 0.43 N of surge into 0.11
        N·m of yaw, which spins the light vehicle at 0.18 rad/s² where the surge would
        have pushed it at 0.02 m/s².  Here the part left over is the one whose
        acceleration G⁻¹ w_out is smallest, an angular acceleration weighed by
        ``lever`` (m per rad) against a linear one:

            P = I − B (S G⁻¹ B)⁺ S G⁻¹,   S = diag(1, 1, 1, ℓ, ℓ, ℓ)

        (B an orthonormal basis of W).  P w − w lies in W, P vanishes on W, and P is
        the Euclidean projection onto W⊥ whenever G is diagonal and W is spanned by
        coordinate axes (the seed's cases, e.g. ODIN's I3, I4, I5, Eq. 5.46).

        Parameters
        ----------
        metric : ndarray (6, 6)
            Kinetic-energy metric G.
        lever : float
            ℓ, m per rad (default :data:`ATTITUDE_LEVER`).

        Returns
        -------
        ndarray (6, 6)
            P, applied as ``P @ w`` (or ``w @ P.T`` to rows).
        """
        basis = self.basis
        if basis.shape[1] == 0:
            return np.eye(6)
        weighted = np.diag([1.0, 1.0, 1.0, lever, lever, lever]) @ np.linalg.inv(
            np.asarray(metric, dtype=float))
        return np.asarray(np.eye(6) - basis @ np.linalg.pinv(weighted @ basis, rcond=1e-10)
                          @ weighted, dtype=np.float64)

    def contains(self, wrench: Array, tol: float = 1e-9) -> bool:
        """Whether a wrench lies in W.

        Parameters
        ----------
        wrench : array_like (6,)
            A body wrench.
        tol : float
            Relative tolerance on the part outside W.

        Returns
        -------
        bool
        """
        w = np.asarray(wrench, dtype=float)
        return bool(np.linalg.norm(self.residual(w)) <= tol * max(1.0, float(np.linalg.norm(w))))

    def missing_axes_text(self) -> str:
        """Readable description of W⊥.

        Returns
        -------
        str
            E.g. "surge, sway, yaw" for coordinate sets, signed combinations otherwise,
            "none" when every wrench is available.
        """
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
    """Build an input set from exactly one of ``axes``, ``thrusters``, ``failed``,
    ``directions``.

    This is the boundary where the seed's and the CLI's 1-based numbers become the
    0-based indices stored in :class:`InputSet`.

    Parameters
    ----------
    vehicle : Vehicle, optional
        Needed for ``thrusters`` and ``failed``.
    axes : sequence of int, optional
        Body axes numbered 1..6 as in the seed (its coordinate inputs I_a), e.g.
        [3, 4, 5]; stored 0-based.
    thrusters : sequence of int or str, optional
        The working thrusters (numbers 1..n or names).
    failed : sequence of int or str, optional
        The failed thrusters (numbers 1..n or names); the others work.
    directions : array_like (6, m), optional
        Wrench directions.

    Returns
    -------
    InputSet

    Raises
    ------
    InputError
        When not exactly one source is given or a number is out of range.
    """
    given = [x is not None for x in (axes, thrusters, failed, directions)]
    if sum(given) != 1:
        raise InputError("inputs: expected exactly one of axes, thrusters, failed or "
                         f"directions, found {sum(given)}")
    if axes is not None:
        ax = _one_based(list(axes), 6, "axes")
        zero_based = tuple(a - 1 for a in ax)
        return InputSet(np.eye(6)[:, list(zero_based)],
                        "axes {" + ",".join(map(str, ax)) + "}", axes=zero_based)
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
    """All non-empty subsets of the seed's axes {1..6} (63 of them).

    Parameters
    ----------
    max_size : int
        Largest subset size.

    Returns
    -------
    list of tuple of int
        The subsets, numbered 1..6 as :func:`input_set` (``axes=``) takes them.
    """
    from itertools import combinations

    return [c for k in range(1, max_size + 1) for c in combinations(range(1, 7), k)]
