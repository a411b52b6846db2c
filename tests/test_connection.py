"""The affine connection: seed Table 4 entry by entry, and its defining properties."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from geoauv.dynamics import body_acceleration, inverse_dynamics
from geoauv.geometry.connection import (
    Metric,
    bracket,
    connection_table,
    covariant_derivative,
    geodesic_spray,
    modified_covariant_derivative,
    steady_motion_wrench,
    symmetric_product,
)

from conftest import make_vehicle, random_spd

sympy = pytest.importorskip("sympy")

m1, m2, m3, j1, j2, j3 = sympy.symbols("m1 m2 m3 j1 j2 j3", positive=True)
D = sympy.symbols("D1:7", positive=True)
X = [sympy.Matrix([1 if k == i else 0 for k in range(6)]) for i in range(6)]


def x(i):
    """Seed basis vector X_i (1-based)."""
    return X[i - 1]


# Seed Table 4, transcribed as printed: (i, j) = ∇̃_{X_i} X_j.
TABLE_4 = {
    (1, 1): D[0] / m1 * x(1), (1, 2): -(m1 - m2) * x(6) / (2 * j3),
    (1, 3): -(m3 - m1) * x(5) / (2 * j2), (1, 4): 0 * x(1),
    (1, 5): (m3 - m1) * x(3) / (2 * m3), (1, 6): (m1 - m2) * x(2) / (2 * m2),
    (2, 1): -(m1 - m2) * x(6) / (2 * j3), (2, 2): D[1] / m2 * x(2),
    (2, 3): (m3 - m2) * x(4) / (2 * j1), (2, 4): -(m3 - m2) * x(3) / (2 * m3),
    (2, 5): 0 * x(1), (2, 6): (m1 - m2) * x(1) / (2 * m1),
    (3, 1): -(m3 - m1) * x(5) / (2 * j2), (3, 2): (m3 - m2) * x(4) / (2 * j1),
    (3, 3): D[2] / m3 * x(3), (3, 4): -(m3 - m2) * x(2) / (2 * m2),
    (3, 5): (m3 - m1) * x(1) / (2 * m1), (3, 6): 0 * x(1),
    (4, 1): 0 * x(1), (4, 2): (m3 + m2) * x(3) / (2 * m3),
    (4, 3): -(m3 + m2) * x(2) / (2 * m2), (4, 4): D[3] / j1 * x(4),
    (4, 5): (j3 + j2 - j1) * x(6) / (2 * j3), (4, 6): -(j3 + j2 - j1) * x(5) / (2 * j2),
    (5, 1): -(m3 + m1) * x(3) / (2 * m3), (5, 2): 0 * x(1),
    (5, 3): (m3 + m1) * x(1) / (2 * m1), (5, 4): -(j3 - j2 + j1) * x(6) / (2 * j3),
    (5, 5): D[4] / j2 * x(5), (5, 6): (j3 - j2 + j1) * x(4) / (2 * j1),
    (6, 1): (m2 + m1) * x(2) / (2 * m2), (6, 2): -(m2 + m1) * x(1) / (2 * m1),
    (6, 3): 0 * x(1), (6, 4): -(j3 - j2 - j1) * x(5) / (2 * j2),
    (6, 5): (j3 - j2 - j1) * x(4) / (2 * j1), (6, 6): D[5] / j3 * x(6),
}


def test_table_4_all_36_entries_symbolically():
    g = sympy.diag(m1, m2, m3, j1, j2, j3)
    table = connection_table(g, drag=list(D))
    for (i, j), expected in TABLE_4.items():
        diff = sympy.simplify(table[i - 1][j - 1] - expected)
        assert diff == sympy.zeros(6, 1), f"Table 4 entry ({i}, {j}): {diff.T}"


def test_levi_civita_diagonal_is_zero_and_drag_sign_is_dissipative():
    """∇_{X_i} X_i = 0; the drag part of ∇̃ is +D_i/G_ii X_i (it opposes the motion)."""
    g = sympy.diag(m1, m2, m3, j1, j2, j3)
    lc = connection_table(g)
    for i in range(6):
        assert lc[i][i] == sympy.zeros(6, 1)
    mod = connection_table(g, drag=list(D))
    # geometric acceleration along X_i at unit speed is ∇̃ = +D_i/G_ii X_i, so the control
    # needed, G ∇̃, is +D_i (seed Eq. 5.45's +115 (τ')²), not −D_i as Eq. 2.85 prints.
    assert (g * mod[2][2])[2] == D[2]


def test_brackets_eqs_5_17_to_5_22_through_the_connection():
    """[X_i, X_j] = ∇_{X_i}X_j − ∇_{X_j}X_i (torsion-free) reproduces Eqs. 5.17–5.22."""
    g = sympy.diag(m1, m2, m3, j1, j2, j3)
    lc = connection_table(g)
    expected = {(1, 5): x(3), (1, 6): -x(2), (2, 4): -x(3), (2, 6): x(1), (3, 4): x(2),
                (3, 5): -x(1), (4, 5): x(6), (4, 6): -x(5), (5, 6): x(4)}
    for i in range(1, 7):
        for j in range(1, 7):
            want = expected.get((i, j), -expected[(j, i)] if (j, i) in expected else 0 * x(1))
            assert sympy.simplify(lc[i - 1][j - 1] - lc[j - 1][i - 1] - want) == sympy.zeros(6, 1)
            assert bracket(x(i), x(j)) == want


_vec = st.lists(st.floats(-2, 2, allow_nan=False), min_size=6, max_size=6).map(np.array)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10_000), a=_vec, b=_vec, c=_vec)
def test_torsion_free_and_metric_compatible_for_random_spd_metrics(seed, a, b, c):
    g = random_spd(np.random.default_rng(seed))
    # torsion free
    np.testing.assert_allclose(covariant_derivative(g, a, b) - covariant_derivative(g, b, a),
                               bracket(a, b), atol=1e-9)
    # metric compatible for left-invariant fields: 0 = G(∇_C A, B) + G(A, ∇_C B)
    lhs = covariant_derivative(g, c, a) @ g @ b + a @ g @ covariant_derivative(g, c, b)
    assert abs(lhs) < 1e-8 * (1 + np.abs(g).max() * np.linalg.norm(a) * np.linalg.norm(b)
                              * np.linalg.norm(c))


def test_numeric_equals_symbolic(rng):
    g = random_spd(rng)
    gq = sympy.Matrix(6, 6, [sympy.Rational(str(round(v, 6))) for v in g.ravel()])
    g = np.array(gq.tolist(), dtype=float)
    d = [1.5, 2.0, 0.5, 0.1, 0.2, 0.3]
    for _ in range(5):
        a, b = rng.integers(-3, 4, size=6), rng.integers(-3, 4, size=6)
        exact = modified_covariant_derivative(gq, [sympy.Rational(str(v)) for v in d],
                                              sympy.Matrix(a), sympy.Matrix(b))
        num = modified_covariant_derivative(g, d, a.astype(float), b.astype(float))
        np.testing.assert_allclose(np.array(exact, dtype=float).ravel(), num, rtol=1e-10,
                                   atol=1e-12)
        sym = symmetric_product(gq, sympy.Matrix(a), sympy.Matrix(b))
        np.testing.assert_allclose(np.array(sym, dtype=float).ravel(),
                                   symmetric_product(g, a.astype(float), b.astype(float)),
                                   rtol=1e-10, atol=1e-12)


def test_spray_is_the_dynamics_force_free_acceleration(rng):
    """One model: the connection's spray equals the simulator's dynamics (W = B, CG = CB)."""
    v = make_vehicle(added_mass=random_spd(rng, scale=0.3), cg=(0.02, 0.01, -0.03),
                     cb=(0.02, 0.01, -0.03), quadratic=(5, 6, 7, 1, 2, 3),
                     linear=(1, 2, 3, 0.1, 0.2, 0.3))
    for _ in range(10):
        xi = rng.normal(size=6)
        np.testing.assert_allclose(
            geodesic_spray(v.metric, xi, v.quadratic_damping.coefficients, v.linear_damping),
            body_acceleration(v, np.eye(3), xi, np.zeros(6)), atol=1e-10)


def test_geodesics_conserve_kinetic_energy_in_simulation(rng):
    from geoauv.dynamics import kinetic_energy
    from geoauv.simulation import simulate

    v = make_vehicle(added_mass=random_spd(rng, scale=0.3))
    xi0 = rng.normal(size=6) * 0.3
    res = simulate(v, 5.0, None, initial_twist=xi0, dt=0.005, record_dt=0.25)
    e = kinetic_energy(v, res.twists)
    assert np.abs(e - e[0]).max() < 1e-10 * e[0]
    # and along it the Levi-Civita acceleration vanishes: ξ̇ = −∇_ξ ξ
    for xi in res.twists:
        np.testing.assert_allclose(geodesic_spray(v.metric, xi),
                                   body_acceleration(v, np.eye(3), xi, np.zeros(6)), atol=1e-12)


def test_metric_wrapper_rejects_bad_shapes():
    with pytest.raises(ValueError, match="metric"):
        Metric(np.eye(5))


def test_steady_motion_wrench_is_the_models_constant_twist_wrench(rng):
    """One model: the wrench that holds a constant twist, from the connection, equals
    the dynamics' inverse dynamics at zero acceleration (W = B, CG = CB, D_L = 0)."""
    v = make_vehicle(added_mass=random_spd(rng, scale=0.3), cg=(0.02, 0.01, -0.03),
                     cb=(0.02, 0.01, -0.03))
    drag = np.array([5.0, 6.0, 7.0, 1.0, 2.0, 3.0])
    for _ in range(10):
        xi = rng.normal(size=6)
        np.testing.assert_allclose(
            steady_motion_wrench(v.metric, xi, drag=drag),
            inverse_dynamics(v, np.eye(3), xi, np.zeros(6), drag_coefficients=drag),
            atol=1e-10)
        # the polarised form is symmetric, and its diagonal with the twist's own signs
        # is the wrench itself
        other = rng.normal(size=6)
        np.testing.assert_allclose(steady_motion_wrench(v.metric, xi, other, drag=drag),
                                   steady_motion_wrench(v.metric, other, xi, drag=drag),
                                   atol=1e-12)
        np.testing.assert_allclose(
            steady_motion_wrench(v.metric, xi, xi, drag=drag, signs=np.sign(xi)),
            steady_motion_wrench(v.metric, xi, drag=drag), atol=1e-12)


def test_steady_motion_wrench_exact_equals_numeric(rng):
    g = random_spd(rng)
    gq = sympy.Matrix(6, 6, [sympy.Rational(str(round(v, 6))) for v in g.ravel()])
    g = np.array(gq.tolist(), dtype=float)
    a, b = rng.integers(-3, 4, size=6), rng.integers(-3, 4, size=6)
    exact = steady_motion_wrench(gq, sympy.Matrix(a), sympy.Matrix(b))
    np.testing.assert_allclose(np.array(exact, dtype=float).ravel(),
                               steady_motion_wrench(g, a.astype(float), b.astype(float)),
                               rtol=1e-10, atol=1e-12)


def test_one_bracket_for_both_arithmetics(rng):
    from geoauv.geometry import se3

    assert bracket is se3.bracket
    for _ in range(5):
        a, b = rng.integers(-3, 4, size=6), rng.integers(-3, 4, size=6)
        exact = se3.bracket(sympy.Matrix(a), sympy.Matrix(b))
        np.testing.assert_array_equal(np.array(exact, dtype=float).ravel(),
                                      se3.bracket(a, b))
        exact = se3.coadjoint(sympy.Matrix(a), sympy.Matrix(b))
        np.testing.assert_array_equal(np.array(exact, dtype=float).ravel(),
                                      se3.coadjoint(a, b))


def test_choose_exact_is_the_one_switch():
    from geoauv.geometry.arithmetic import choose_exact

    assert choose_exact(True, np.eye(2)) and not choose_exact(False, sympy.eye(2))
    assert not choose_exact(None, np.eye(2)) and choose_exact(None, sympy.eye(2))
    assert choose_exact("auto", np.array([196.0, 4.7467]))
    assert not choose_exact("auto", np.array([1.0 / 3.0]))
