"""Shared test helpers: vehicles built directly (independent of the TOML loader)."""

from __future__ import annotations

import numpy as np
import pytest

from geoauv.vehicle.model import QuadraticDamping, Thruster, Vehicle


def make_vehicle(
    *,
    mass: float = 20.0,
    inertia=(1.0, 1.5, 2.0),
    cg=(0.0, 0.0, 0.0),
    cb=(0.0, 0.0, 0.0),
    weight: float | None = None,
    buoyancy: float | None = None,
    added_mass=(5.0, 8.0, 12.0, 0.2, 0.4, 0.3),
    linear=(0.0,) * 6,
    quadratic=(0.0,) * 6,
    tables=None,
    thrusters=(),
    gravity: float = 9.81,
    name: str = "test",
) -> Vehicle:
    inertia = np.asarray(inertia, dtype=float)
    inertia = np.diag(inertia) if inertia.ndim == 1 else inertia
    added = np.asarray(added_mass, dtype=float)
    added = np.diag(added) if added.ndim == 1 else added
    lin = np.asarray(linear, dtype=float)
    lin = np.diag(lin) if lin.ndim == 1 else lin
    w = mass * gravity if weight is None else weight
    b = w if buoyancy is None else buoyancy
    return Vehicle(
        name=name, mass=mass, inertia=inertia, cg=np.asarray(cg, float),
        cb=np.asarray(cb, float), density=1000.0, gravity=gravity, weight=w, buoyancy=b,
        added_mass=added, linear_damping=lin,
        quadratic_damping=QuadraticDamping(np.asarray(quadratic, float), tables or {}),
        thrusters=tuple(thrusters),
    )


def random_spd(rng: np.random.Generator, n: int = 6, scale: float = 1.0) -> np.ndarray:
    a = rng.normal(size=(n, n))
    return scale * (a @ a.T + n * np.eye(n))


def make_thruster(name, position, direction, lo=-10.0, hi=10.0) -> Thruster:
    d = np.asarray(direction, float)
    return Thruster(name, np.asarray(position, float), d / np.linalg.norm(d), lo, hi)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


@pytest.fixture(autouse=True, scope="session")
def _compile_notice_already_told():
    """In-process commands never print the one-time "compiling the simulation core once"
    line: whether the cache is cold when a test runs depends on the tests before it (a
    clean checkout compiles during the first ones). tests/test_startup.py checks the
    notice in fresh processes with an empty cache."""
    from geoauv import _jit

    _jit._ANNOUNCED.append(None)  # type: ignore[arg-type]
    yield
