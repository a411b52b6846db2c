"""The one dynamics model: analytic checks and independent cross-checks."""

from __future__ import annotations

import numpy as np
import pytest

from geoauv.dynamics import (
    ModelParameters,
    body_acceleration,
    coadjoint,
    inverse_dynamics,
    kinetic_energy,
    restoring_wrench,
)
from geoauv.errors import InputError
from geoauv.geometry.rotations import rotation_from_euler

from conftest import make_vehicle, random_spd


def seed_eq_2_35(W, B, rg, rb, phi, theta):
    """g(η) exactly as printed in the seed, Eq. 2.35 (independent of our code)."""
    xg, yg, zg = rg
    xb, yb, zb = rb
    s, c = np.sin, np.cos
    return np.array([
        (W - B) * s(theta),
        -(W - B) * c(theta) * s(phi),
        -(W - B) * c(theta) * c(phi),
        -(yg * W - yb * B) * c(theta) * c(phi) + (zg * W - zb * B) * c(theta) * s(phi),
        (zg * W - zb * B) * s(theta) + (xg * W - xb * B) * c(theta) * c(phi),
        -(xg * W - xb * B) * c(theta) * s(phi) - (yg * W - yb * B) * s(theta),
    ])


def test_restoring_matches_seed_eq_2_35_at_random_attitudes(rng):
    for _ in range(50):
        rg, rb = rng.normal(scale=0.05, size=3), rng.normal(scale=0.05, size=3)
        v = make_vehicle(cg=rg, cb=rb, weight=100.0 + rng.normal(), buoyancy=101.0)
        phi, theta, psi = rng.uniform(-np.pi, np.pi), rng.uniform(-1.5, 1.5), rng.uniform(-3, 3)
        r = rotation_from_euler(phi, theta, psi)
        got = restoring_wrench(ModelParameters.from_vehicle(v), r)
        np.testing.assert_allclose(got, -seed_eq_2_35(v.weight, v.buoyancy, rg, rb, phi, theta),
                                   atol=1e-12)


def test_coadjoint_is_kirchhoff_and_ad_transpose(rng):
    from geoauv.geometry.se3 import ad

    for _ in range(20):
        xi, mu = rng.normal(size=6), rng.normal(size=6)
        np.testing.assert_allclose(coadjoint(xi, mu), ad(xi).T @ mu, atol=1e-12)


def test_inverse_dynamics_inverts_body_acceleration(rng):
    v = make_vehicle(cg=(0.01, -0.02, 0.03), cb=(0.0, 0.01, -0.02), buoyancy=200.0,
                     added_mass=random_spd(rng, scale=0.5), linear=(1, 2, 3, 0.1, 0.2, 0.3),
                     quadratic=(10, 20, 30, 1, 2, 3))
    for _ in range(20):
        r = rotation_from_euler(*rng.uniform(-1, 1, size=3))
        xi, w = rng.normal(size=6), rng.normal(size=6) * 10
        acc = body_acceleration(v, r, xi, w)
        np.testing.assert_allclose(inverse_dynamics(v, r, xi, acc), w, atol=1e-9)


def test_levi_civita_acceleration_of_seed_eq_2_50():
    """Diagonal metric, no forces: ν̇ = −M⁻¹(Ω × Mν), Ω̇ = −J⁻¹(Ω × JΩ + ν × Mν)."""
    v = make_vehicle(mass=10.0, inertia=(1.0, 2.0, 3.0), added_mass=(1, 2, 3, 0.5, 0.5, 0.5))
    m = np.array([11.0, 12.0, 13.0])
    j = np.array([1.5, 2.5, 3.5])
    nu, om = np.array([0.3, -0.2, 0.1]), np.array([0.05, 0.2, -0.1])
    acc = body_acceleration(v, np.eye(3), np.concatenate([nu, om]), np.zeros(6))
    np.testing.assert_allclose(acc[:3], -np.cross(om, m * nu) / m, atol=1e-14)
    np.testing.assert_allclose(acc[3:], -(np.cross(om, j * om) + np.cross(nu, m * nu)) / j,
                               atol=1e-14)


def test_kinetic_energy_of_cg_offset_body_is_direct_sum(rng):
    rg = np.array([0.02, -0.03, 0.05])
    v = make_vehicle(mass=7.0, inertia=(0.3, 0.4, 0.5), cg=rg, added_mass=(0,) * 6)
    for _ in range(10):
        xi = rng.normal(size=6)
        nu, om = xi[:3], xi[3:]
        direct = 0.5 * 7.0 * np.sum((nu + np.cross(om, rg)) ** 2) + 0.5 * om @ np.diag(
            [0.3, 0.4, 0.5]) @ om
        assert kinetic_energy(v, xi) == pytest.approx(direct, rel=1e-12)


def test_power_balance_drag_dissipates(rng):
    """d/dt T = ξ·(w − D(ξ)) when W = B and CG = CB: the gyroscopic terms do no work."""
    v = make_vehicle(added_mass=random_spd(rng, scale=0.3), quadratic=(5, 6, 7, 1, 1, 1),
                     linear=(1, 1, 1, 0.1, 0.1, 0.1), cg=(0.01, 0.0, 0.02), cb=(0.01, 0.0, 0.02))
    for _ in range(20):
        xi = rng.normal(size=6)
        acc = body_acceleration(v, np.eye(3), xi, np.zeros(6))
        power = xi @ (v.metric @ acc)
        assert power <= 1e-12
        drag = v.linear_damping @ xi + v.quadratic_damping.coefficients * xi * np.abs(xi)
        assert power == pytest.approx(-xi @ drag, rel=1e-10, abs=1e-12)


def test_current_at_rest_in_water_is_equilibrium():
    v = make_vehicle(quadratic=(5, 6, 7, 1, 1, 1), linear=(1, 1, 1, 0.1, 0.1, 0.1))
    p = ModelParameters.from_vehicle(v, current=[0.3, -0.1, 0.05])
    r = rotation_from_euler(0.2, -0.3, 1.0)
    xi = np.concatenate([r.T @ np.array([0.3, -0.1, 0.05]), np.zeros(3)])
    np.testing.assert_allclose(body_acceleration(p, r, xi, np.zeros(6)), 0.0, atol=1e-12)


def test_batch_parameters_give_the_loop_result(rng):
    vs = [make_vehicle(mass=10 + k, buoyancy=100.0 + k, cb=(0, 0, -0.01 * k),
                       quadratic=(k, 1, 2, 0.1, 0.2, 0.3)) for k in range(5)]
    batch = ModelParameters.stack([ModelParameters.from_vehicle(v) for v in vs])
    rs = np.stack([rotation_from_euler(*rng.uniform(-1, 1, 3)) for _ in vs])
    xs, ws = rng.normal(size=(5, 6)), rng.normal(size=(5, 6))
    got = body_acceleration(batch, rs, xs, ws)
    for k, v in enumerate(vs):
        np.testing.assert_allclose(got[k], body_acceleration(v, rs[k], xs[k], ws[k]),
                                   atol=1e-12)


def test_bad_shapes_name_the_field():
    v = make_vehicle()
    with pytest.raises(InputError, match="twist"):
        body_acceleration(v, np.eye(3), np.zeros(5), np.zeros(6))
    with pytest.raises(InputError, match="wrench"):
        body_acceleration(v, np.eye(3), np.zeros(6), [np.nan] * 6)


def test_derived_state_is_cached_without_writing_into_frozen_objects():
    """The parameters of a vehicle are built once per live vehicle; the packed rows once
    per parameters object; nothing is written into either frozen object."""
    import dataclasses
    import gc
    import pickle

    from geoauv.dynamics import equations, parameters_of
    from geoauv.dynamics.compiled import pack

    v = make_vehicle(cb=(0, 0, -0.02))
    p = parameters_of(v)
    assert parameters_of(v) is p
    assert pack(p) is pack(p)
    assert not any(isinstance(x, ModelParameters) for x in vars(v).values())
    assert "_packed" not in vars(p)
    # a changed copy derives its own state
    q = dataclasses.replace(p, cb=np.zeros(3), current=np.array([0.1, 0.0, 0.0]))
    assert q.has_current and not p.has_current
    assert not np.array_equal(pack(q)[0], pack(p)[0])
    # the cache entry goes with its vehicle
    key = id(v)
    del v
    gc.collect()
    assert key not in equations._PARAMETERS
    # parameters survive a pickle round trip (worker processes), derived state included
    r = pickle.loads(pickle.dumps(q))
    assert r.has_current and np.array_equal(pack(r)[0], pack(q)[0])
