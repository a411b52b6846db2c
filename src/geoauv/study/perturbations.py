"""Parameter perturbations of a Monte-Carlo study: distributions, draws, application.

A perturbation is a named parameter with a distribution, written ``NAME=DIST`` on the
command line (``--perturb added_mass=normal(0,0.1)``) or as ``NAME = "DIST"`` in the
mission's ``[montecarlo.perturb]`` table (schema: docs/montecarlo.md).  Distributions:
``normal(mean, std)``, ``uniform(low, high)`` and ``constant(value)``.

Parameters (:data:`PARAMETERS`; "relative" means the nominal value is multiplied by
1 + draw):

===================  ========  =========  ==============================================
name                 size      unit       effect
===================  ========  =========  ==============================================
added_mass           1         relative   M_A ← (1 + d) M_A (metric inverse recomputed)
drag                 1         relative   every quadratic drag coefficient (tables and
                                          constants) ← (1 + d) × nominal
buoyancy             1         N          B ← B + d
cb_z                 1         m          z of the centre of buoyancy ← z + d
thruster_gain        n         relative   thruster k gives (1 + d_k) × its command
thruster_deadband    n         N          thruster k gives 0 when |thrust| < d_k
current              3         m/s        steady current (earth frame, NED) ← d
initial_position     3         m          start position ← start + d (earth frame)
initial_attitude     3         deg        start attitude ← R0 · R_zyx(d) (roll, pitch,
                                          yaw about the body axes)
===================  ========  =========  ==============================================

Draws are generated up-front for all N samples by :func:`draw` from
``numpy.random.default_rng(seed)``, one parameter after the other in the order of
:data:`PARAMETERS` (whatever order they were declared in), each as an (N, size) array.
A study split into chunks therefore uses exactly the same numbers for sample i whatever
the chunk size or the machine that runs the chunk.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._validate import did_you_mean
from ..dynamics.parameters import ModelParameters
from ..errors import InputError
from ..geometry.rotations import rotation_from_euler

__all__ = ["PARAMETERS", "Distribution", "Draws", "Perturbation", "PerturbedBatch",
           "parse_distribution", "parse_perturbation", "perturbations_from",
           "draw", "apply", "column_names"]

Array = NDArray[np.float64]

#: name → (size or "n" for one value per thruster, unit, relative?)
PARAMETERS: dict[str, tuple[int | str, str, bool]] = {
    "added_mass": (1, "relative", True),
    "drag": (1, "relative", True),
    "buoyancy": (1, "N", False),
    "cb_z": (1, "m", False),
    "thruster_gain": ("n", "relative", True),
    "thruster_deadband": ("n", "N", False),
    "current": (3, "m/s", False),
    "initial_position": (3, "m", False),
    "initial_attitude": (3, "deg", False),
}

_SUFFIX = {"current": ("x", "y", "z"), "initial_position": ("x", "y", "z"),
           "initial_attitude": ("roll", "pitch", "yaw")}
_DIST_ARGS = {"normal": 2, "uniform": 2, "constant": 1}
_DIST_RE = re.compile(r"^\s*([a-z_]+)\s*\(([^()]*)\)\s*$")


@dataclass(frozen=True)
class Distribution:
    """``kind`` "normal" (args mean, std), "uniform" (low, high) or "constant" (value)."""

    kind: str
    args: tuple[float, ...]

    def sample(self, rng: np.random.Generator, shape: tuple[int, ...]) -> Array:
        """Draws of this law.

        Parameters
        ----------
        rng : numpy.random.Generator
            The generator drawn from.
        shape : tuple of int
            Shape of the result.

        Returns
        -------
        ndarray
            The draws.
        """
        if self.kind == "normal":
            return rng.normal(self.args[0], self.args[1], size=shape)
        if self.kind == "uniform":
            return rng.uniform(self.args[0], self.args[1], size=shape)
        return np.full(shape, self.args[0])

    @property
    def is_zero(self) -> bool:
        """True when every draw is exactly 0 (no perturbation)."""
        if self.kind == "normal":
            return self.args == (0.0, 0.0)
        if self.kind == "uniform":
            return self.args == (0.0, 0.0)
        return self.args[0] == 0.0

    def __str__(self) -> str:
        return f"{self.kind}({', '.join(f'{a:g}' for a in self.args)})"


@dataclass(frozen=True)
class Perturbation:
    """One perturbed parameter: ``name`` (a key of :data:`PARAMETERS`) and its law."""

    name: str
    distribution: Distribution

    def __str__(self) -> str:
        return f"{self.name}={self.distribution}"


def parse_distribution(text: Any, where: str = "distribution") -> Distribution:
    """A distribution from its text.

    Parameters
    ----------
    text : str or float
        ``"normal(0, 0.1)"``, ``"uniform(-0.2, 0.2)"``, ``"constant(0.1)"`` or a bare
        number (constant).
    where : str
        Names the field in error messages.

    Returns
    -------
    Distribution
        The law.

    Raises
    ------
    InputError
        Any other text.
    """
    if isinstance(text, int | float) and not isinstance(text, bool):
        value = float(text)
        if not math.isfinite(value):
            raise InputError(f"{where}: expected a finite number, found {text!r}")
        return Distribution("constant", (value,))
    if not isinstance(text, str):
        raise InputError(f"{where}: expected a string such as 'normal(0, 0.1)', "
                         f"found {type(text).__name__}")
    m = _DIST_RE.match(text)
    if m is None:
        raise InputError(f"{where}: expected normal(mean, std), uniform(low, high) or "
                         f"constant(value), found {text!r}")
    kind, body = m.group(1), m.group(2)
    if kind not in _DIST_ARGS:
        raise InputError(f"{where}: expected one of {', '.join(_DIST_ARGS)}, found {kind!r}")
    try:
        args = tuple(float(x) for x in body.split(",")) if body.strip() else ()
    except ValueError:
        raise InputError(f"{where}: expected numbers in {kind}(…), found {text!r}") from None
    if len(args) != _DIST_ARGS[kind]:
        raise InputError(f"{where}: {kind} takes {_DIST_ARGS[kind]} number(s), "
                         f"found {len(args)} in {text!r}")
    if not all(math.isfinite(a) for a in args):
        raise InputError(f"{where}: expected finite numbers, found {text!r}")
    if kind == "normal" and args[1] < 0:
        raise InputError(f"{where}: normal std must be >= 0, found {args[1]:g}")
    if kind == "uniform" and args[1] < args[0]:
        raise InputError(f"{where}: uniform needs low <= high, found {text!r}")
    return Distribution(kind, args)


def _check_name(name: str, where: str) -> str:
    name = name.strip()
    if name not in PARAMETERS:
        raise InputError(f"{where}: expected a parameter among {', '.join(PARAMETERS)}, "
                         f"found {name!r}{did_you_mean(name, PARAMETERS)}")
    return name


def parse_perturbation(text: str) -> Perturbation:
    """A perturbation from ``"NAME=DIST"`` (the CLI's ``--perturb``).

    Parameters
    ----------
    text : str
        NAME a key of :data:`PARAMETERS`, DIST as :func:`parse_distribution` reads it.

    Returns
    -------
    Perturbation
        The perturbation.
    """
    if not isinstance(text, str) or "=" not in text:
        raise InputError(f"--perturb: expected NAME=DIST such as added_mass=normal(0,0.1), "
                         f"found {text!r}")
    name, dist = text.split("=", 1)
    name = _check_name(name, "--perturb")
    return Perturbation(name, parse_distribution(dist, f"--perturb {name}"))


def perturbations_from(table: Mapping[str, Any] | None = None,
                       overrides: Iterable[str | Perturbation] = ()) -> tuple[Perturbation, ...]:
    """Perturbations of a ``[montecarlo.perturb]`` table, then ``NAME=DIST`` overrides (a
    later entry for the same name wins), in the canonical order of PARAMETERS.

    Parameters
    ----------
    table : mapping, optional
        Name → distribution text.
    overrides : iterable of str or Perturbation
        Further perturbations.

    Returns
    -------
    tuple of Perturbation
        One per perturbed parameter.
    """
    chosen: dict[str, Perturbation] = {}
    for name, value in (table or {}).items():
        key = _check_name(str(name), "montecarlo.perturb")
        chosen[key] = Perturbation(key, parse_distribution(value, f"montecarlo.perturb.{key}"))
    for item in overrides:
        p = item if isinstance(item, Perturbation) else parse_perturbation(item)
        chosen[p.name] = p
    return tuple(chosen[k] for k in PARAMETERS if k in chosen)


def _size(name: str, n_thrusters: int) -> int:
    size = PARAMETERS[name][0]
    return n_thrusters if size == "n" else int(size)


def column_names(name: str, n_thrusters: int, thruster_names: Iterable[str] | None = None
                 ) -> list[str]:
    """Table column(s) of a parameter: ``drag``; ``current_x`` …; ``thruster_gain_1`` …

    Parameters
    ----------
    name : str
        The parameter (a key of :data:`PARAMETERS`).
    n_thrusters : int
        The vehicle's thruster count (for per-thruster parameters).
    thruster_names : iterable of str, optional
        Labels of the thrusters (default their numbers from 1).

    Returns
    -------
    list of str
        The column names.
    """
    size = _size(name, n_thrusters)
    if size == 1:
        return [name]
    if name in _SUFFIX:
        return [f"{name}_{s}" for s in _SUFFIX[name]]
    labels = list(thruster_names) if thruster_names is not None else []
    if len(labels) != size:
        labels = [str(k + 1) for k in range(size)]
    return [f"{name}_{k}" for k in labels]


@dataclass(frozen=True)
class Draws:
    """The draws of a study: ``values[name]`` is (N, size) for each perturbed parameter."""

    n_samples: int
    n_thrusters: int
    seed: int
    perturbations: tuple[Perturbation, ...]
    values: dict[str, Array]

    def take(self, start: int, stop: int) -> Draws:
        """A chunk of the draws.

        Parameters
        ----------
        start, stop : int
            Samples start … stop − 1.

        Returns
        -------
        Draws
            Those samples.
        """
        return replace(self, n_samples=stop - start,
                       values={k: v[start:stop] for k, v in self.values.items()})

    def columns(self, thruster_names: Iterable[str] | None = None) -> dict[str, Array]:
        """One (N,) column per scalar draw, named by :func:`column_names`.

        Parameters
        ----------
        thruster_names : iterable of str, optional
            Labels of the thrusters.

        Returns
        -------
        dict
            Column name → (N,) values.
        """
        names = list(thruster_names) if thruster_names is not None else None
        out: dict[str, Array] = {}
        for name, v in self.values.items():
            for j, col in enumerate(column_names(name, self.n_thrusters, names)):
                out[col] = v[:, j]
        return out


def draw(perturbations: Iterable[Perturbation], n_samples: int, n_thrusters: int,
         seed: int = 0) -> Draws:
    """All draws, up-front, in the canonical order (see the module docstring).

    Parameters
    ----------
    perturbations : iterable of Perturbation
        What is perturbed.
    n_samples : int
        N, ≥ 1.
    n_thrusters : int
        The vehicle's thruster count.
    seed : int
        Seed of ``numpy.random.default_rng``.

    Returns
    -------
    Draws
        The draws; a chunk of them does not depend on the chunking.
    """
    if int(n_samples) < 1:
        raise InputError(f"samples: expected a positive integer, found {n_samples}")
    chosen = {p.name: p for p in perturbations}
    rng = np.random.default_rng(seed)
    values: dict[str, Array] = {}
    for name in PARAMETERS:
        if name in chosen:
            values[name] = chosen[name].distribution.sample(
                rng, (int(n_samples), _size(name, n_thrusters)))
    ordered = tuple(chosen[k] for k in PARAMETERS if k in chosen)
    return Draws(int(n_samples), int(n_thrusters), int(seed), ordered, values)


@dataclass(frozen=True)
class PerturbedBatch:
    """What a chunk of samples simulates.

    params : batched ModelParameters (N members).  gain : (N, n) thruster gains.
    deadband : (N, n) N.  initial_rotation : (N, 3, 3).  initial_position : (N, 3) m.
    """

    params: ModelParameters
    gain: Array
    deadband: Array
    initial_rotation: Array
    initial_position: Array

    @property
    def current(self) -> Array:
        """(N, 3) water current of each member, earth frame, m/s."""
        return np.broadcast_to(self.params.current, (self.gain.shape[0], 3))


def apply(params: ModelParameters, draws: Draws, start: tuple[Any, Any]) -> PerturbedBatch:
    """Perturb a single model with ``draws``.

    Parameters that are not perturbed stay shared (unbatched) in the result, so an
    unperturbed batch runs the nominal model exactly.

    Parameters
    ----------
    params : ModelParameters
        The nominal, unbatched model.
    draws : Draws
        The draws of the chunk.
    start : tuple
        The nominal initial pose (R (3, 3), b (3,)).

    Returns
    -------
    PerturbedBatch
        What the chunk simulates.
    """
    if params.batch_shape:
        raise InputError("params: expected a single (unbatched) model")
    n = draws.n_samples
    nt = params.thruster_matrix.shape[-1]
    if draws.n_thrusters != nt:
        raise InputError(f"draws: made for {draws.n_thrusters} thrusters, the model has {nt}")
    v = draws.values
    p = params.batched(n)
    fields: dict[str, Any] = {}
    if "added_mass" in v:
        fields["added_mass"] = (1.0 + v["added_mass"][:, 0, None, None]) * params.added_mass
    if "drag" in v:
        scale = 1.0 + v["drag"][:, 0:1]
        fields["drag_scale"] = scale * params.drag_scale
        fields["quadratic"] = scale * params.quadratic
    if "buoyancy" in v:
        fields["buoyancy"] = float(params.buoyancy) + v["buoyancy"][:, 0]
    if "cb_z" in v:
        cb = np.tile(params.cb, (n, 1))
        cb[:, 2] += v["cb_z"][:, 0]
        fields["cb"] = cb
    if "current" in v:
        fields["current"] = params.current + v["current"]
    if fields:
        p = p.with_batched(**fields)
    gain = 1.0 + v["thruster_gain"] if "thruster_gain" in v else np.ones((n, nt))
    deadband = v["thruster_deadband"] if "thruster_deadband" in v else np.zeros((n, nt))
    r0 = np.asarray(start[0], dtype=float)
    b0 = np.asarray(start[1], dtype=float)
    pos = b0 + v["initial_position"] if "initial_position" in v else np.tile(b0, (n, 1))
    if "initial_attitude" in v:
        rot = r0 @ rotation_from_euler(np.radians(v["initial_attitude"]))
    else:
        rot = np.broadcast_to(r0, (n, 3, 3)).copy()
    return PerturbedBatch(p, np.asarray(gain, dtype=float), np.asarray(deadband, dtype=float),
                          rot, pos)
