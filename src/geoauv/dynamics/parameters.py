"""Numerical model parameters as arrays, for one vehicle or a batch of N.

:class:`ModelParameters` is what the dynamics functions actually consume.  It is built
from a :class:`~geoauv.vehicle.Vehicle` (the single source of the numbers) and can be
stacked or perturbed for Monte-Carlo studies without touching the vehicle
description.  Every array may carry a leading batch axis N; a single vehicle has none.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..vehicle.model import Vehicle
from .compiled import Packed, drag_many, flat, members, pack_rows

__all__ = ["ModelParameters"]

Array = NDArray[np.float64]


class _Derived:
    """What a :class:`ModelParameters` derives from its arrays: the metric and two flags
    (at construction) and the packed rows of the compiled model (on first use).

    A mutable holder owned by the frozen parameters, so that nothing is ever written
    into the frozen object; :func:`dataclasses.replace` builds a new, empty one.
    """

    __slots__ = ("metric", "has_current", "has_cg", "packed")

    def __init__(self) -> None:
        self.packed: Packed | None = None
        self.metric: Array
        self.has_current: bool
        self.has_cg: bool


@dataclass(frozen=True)
class ModelParameters:
    """Arrays of one model (no batch axis) or of N models (leading axis N).

    Shapes (single / batch):
      rigid_metric (6, 6) / (N, 6, 6)   M_RB about O_B (seed Eq. 2.43)
      added_mass   (6, 6) / (N, 6, 6)   M_A (seed Eq. 2.44)
      metric_inv   (6, 6) / (N, 6, 6)   (M_RB + M_A)⁻¹
      linear_damping (6, 6) / (N, 6, 6) D_L, N·s/m and N·m·s/rad
      quadratic    (6,) / (N, 6)        D_Q coefficients where no table applies
      drag_scale   (6,) / (N, 6)        factor applied to the table values
      weight, buoyancy () / (N,)        N
      cg, cb       (3,) / (N, 3)        m, relative to O_B
      current      (3,) / (N, 3)        steady water current, earth frame, m/s
      thruster_matrix (6, n) / (N, 6, n)

    ``drag_tables`` maps an axis 0..5 to (speeds, values) shared by the batch; for an
    axis with a table D_i = drag_scale_i · interp(|v_i|), otherwise D_i = quadratic_i.
    """

    rigid_metric: Array
    added_mass: Array
    metric_inv: Array
    linear_damping: Array
    quadratic: Array
    drag_scale: Array
    weight: Array
    buoyancy: Array
    cg: Array
    cb: Array
    current: Array
    thruster_matrix: Array
    drag_tables: dict[int, tuple[Array, Array]] = field(default_factory=dict)
    _derived: _Derived = field(default_factory=_Derived, init=False, repr=False,
                               compare=False)

    def __post_init__(self) -> None:
        derived = self._derived
        derived.metric = self.rigid_metric + self.added_mass
        derived.has_current = bool(np.any(self.current != 0.0))
        derived.has_cg = bool(np.any(self.cg != 0.0))

    @property
    def metric(self) -> Array:
        """G = M_RB + M_A, (6, 6) or (N, 6, 6)."""
        return self._derived.metric

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """() for one model, (N,) for a batch."""
        return self.weight.shape

    @property
    def has_current(self) -> bool:
        """Whether the water current is non-zero (for any batch member)."""
        return self._derived.has_current

    @property
    def has_cg_offset(self) -> bool:
        """Whether the CG is away from the body origin (for any batch member)."""
        return self._derived.has_cg

    @property
    def packed(self) -> Packed:
        """The parameters as the compiled model reads them: (rows, table speeds, table
        values, table sizes, flags), see :func:`geoauv.dynamics.compiled.pack_rows`;
        computed on first use and kept."""
        derived = self._derived
        if derived.packed is None:
            derived.packed = pack_rows(self)
        return derived.packed

    @classmethod
    def from_vehicle(cls, vehicle: Vehicle, current: Sequence[float] | Array | None = None
                     ) -> ModelParameters:
        """The parameters of a vehicle.

        Parameters
        ----------
        vehicle : Vehicle
            The vehicle (the single source of the numbers).
        current : (3,) array, optional
            Steady water current, earth frame, m/s (default none).

        Returns
        -------
        ModelParameters
            One model (no batch axis).
        """
        g = vehicle.metric
        cur = np.zeros(3) if current is None else np.asarray(current, dtype=float)
        return cls(
            rigid_metric=np.array(vehicle.rigid_body_metric, dtype=float),
            added_mass=np.array(vehicle.added_mass, dtype=float),
            metric_inv=np.asarray(np.linalg.inv(g), dtype=np.float64),
            linear_damping=np.array(vehicle.linear_damping, dtype=float),
            quadratic=np.array(vehicle.quadratic_damping.coefficients, dtype=float),
            drag_scale=np.ones(6),
            weight=np.asarray(float(vehicle.weight)),
            buoyancy=np.asarray(float(vehicle.buoyancy)),
            cg=np.array(vehicle.cg, dtype=float),
            cb=np.array(vehicle.cb, dtype=float),
            current=cur,
            thruster_matrix=np.array(vehicle.thruster_matrix, dtype=float),
            drag_tables={k: (np.asarray(s, float), np.asarray(d, float))
                         for k, (s, d) in vehicle.quadratic_damping.tables.items()},
        )

    def drag_coefficients(self, speed: Array) -> Array:
        """Quadratic drag coefficients at absolute per-axis speeds.

        D_i = drag_scale_i · table_i(|v_i|) on an axis with a speed table (linear
        interpolation, clamped at the ends), else quadratic_i; evaluated by the compiled
        model (:func:`geoauv.dynamics.compiled.drag_coefficient`).

        Parameters
        ----------
        speed : (…, 6) array
            Per-axis speeds (signs ignored).

        Returns
        -------
        (…, 6) ndarray
            The coefficients, broadcast with the batch.
        """
        speed = np.asarray(speed, dtype=float)
        rows, tx, ty, tn, _ = self.packed
        shape = np.broadcast_shapes(speed.shape[:-1], self.batch_shape)
        out = np.empty((int(np.prod(shape, dtype=int)), 6))
        drag_many(rows, members(self, shape), tx, ty, tn, flat(speed, shape, (6,)), out)
        return out.reshape(shape + (6,))

    def with_constant_drag(self, coefficients: Array) -> ModelParameters:
        """A copy whose quadratic drag is the given constants (tables dropped).

        This is how a planner evaluates drag "at the segment's mean speed" (seed §5.5.1).

        Parameters
        ----------
        coefficients : (6,) or (N, 6) array
            The quadratic drag coefficients.

        Returns
        -------
        ModelParameters
            The copy.
        """
        return replace(self, quadratic=np.asarray(coefficients, dtype=float), drag_tables={})

    def batched(self, n: int) -> ModelParameters:
        """The same model repeated n times along a new leading axis.

        Only the scalar fields get the batch axis; vectors and matrices stay shared
        (broadcast), which keeps the batch dynamics on fast unbatched matrix products.  Use
        :meth:`with_batched` to give a field per-member values.

        Parameters
        ----------
        n : int
            The batch size.

        Returns
        -------
        ModelParameters
            A batch of n.

        Raises
        ------
        InputError
            The parameters are already batched.
        """
        if self.batch_shape:
            raise InputError("batched: expected unbatched parameters, found a batch of "
                             f"{self.batch_shape[0]}")
        return replace(self, weight=np.full(n, float(self.weight)),
                       buoyancy=np.full(n, float(self.buoyancy)))

    def with_batched(self, **fields: Any) -> ModelParameters:
        """A copy with some fields replaced by per-member arrays (leading axis N).

        Replacing ``rigid_metric`` or ``added_mass`` recomputes ``metric_inv``.

        Parameters
        ----------
        **fields : arrays
            Field name → per-member values.

        Returns
        -------
        ModelParameters
            The copy.
        """
        changes: dict[str, Any] = {k: np.asarray(v, dtype=float) for k, v in fields.items()}
        out = replace(self, **changes)
        if "rigid_metric" in fields or "added_mass" in fields:
            inv = np.asarray(np.linalg.inv(out.rigid_metric + out.added_mass), dtype=np.float64)
            out = replace(out, metric_inv=inv)
        return out

    def is_shared(self, name: str) -> bool:
        """Whether a field has no batch axis (one value for every member).

        Parameters
        ----------
        name : str
            A field name.

        Returns
        -------
        bool
            True when the field has its single-model shape.
        """
        return np.ndim(getattr(self, name)) == _FIELD_NDIM[name]

    @staticmethod
    def stack(items: Sequence[ModelParameters]) -> ModelParameters:
        """Stack single models (sharing drag tables and thruster count) into a batch.

        Fields equal in every member stay shared (unbatched).

        Parameters
        ----------
        items : sequence of ModelParameters
            Single models, the first one's drag tables used for all.

        Returns
        -------
        ModelParameters
            A batch of len(items).

        Raises
        ------
        InputError
            No models given.
        """
        if not items:
            raise InputError("items: expected at least one ModelParameters, found none")
        first = items[0]
        kwargs: dict[str, Any] = {}
        for name in _ARRAY_FIELDS:
            values = [getattr(p, name) for p in items]
            same = all(np.array_equal(values[0], v) for v in values[1:])
            kwargs[name] = (values[0] if same and _FIELD_NDIM[name] > 0
                            else np.stack(values))
        return ModelParameters(**kwargs, drag_tables=first.drag_tables)

    def take(self, index: Any) -> ModelParameters:
        """Select batch members.

        Parameters
        ----------
        index : int, slice or array
            An index on the leading axis.

        Returns
        -------
        ModelParameters
            The selected member(s); shared fields stay shared.
        """
        changes: dict[str, Any] = {name: getattr(self, name)[index] for name in _ARRAY_FIELDS
                                   if not self.is_shared(name)}
        return replace(self, **changes)


_FIELD_NDIM = {
    "rigid_metric": 2, "added_mass": 2, "metric_inv": 2, "linear_damping": 2, "quadratic": 1,
    "drag_scale": 1, "weight": 0, "buoyancy": 0, "cg": 1, "cb": 1, "current": 1,
    "thruster_matrix": 2,
}
_ARRAY_FIELDS = tuple(_FIELD_NDIM)
