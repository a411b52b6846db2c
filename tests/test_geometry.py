"""Property tests of the SO(3)/SE(3) layer (geoauv.geometry), docs/conventions.md."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import expm, logm
from scipy.spatial.transform import Rotation

from geoauv import geometry as G
from geoauv.errors import InputError
from geoauv.geometry import rotations, se3, so3

SETTINGS = settings(max_examples=200, deadline=None)
MEDIUM = settings(max_examples=100, deadline=None)  # simple identities: fewer examples
FEW = settings(max_examples=50, deadline=None)


def close(actual: Any, desired: Any, atol: float = 1e-12, err_msg: str = "") -> None:
    """|actual - desired| <= atol elementwise (a cheap numpy.testing.assert_allclose)."""
    a = np.asarray(actual, dtype=float)
    d = np.asarray(desired, dtype=float)
    assert a.shape == np.broadcast_shapes(a.shape, d.shape), (err_msg, a.shape, d.shape)
    err = float(np.max(np.abs(a - d), initial=0.0))
    assert err <= atol, f"{err_msg} max abs error {err:.3g} > {atol:.3g}\n{a}\n{d}"


# ----------------------------------------------------------------------------------------
# Strategies
# ----------------------------------------------------------------------------------------

# Vectors come from a drawn seed (one draw per vector keeps the suite fast); angles,
# which carry the numerically delicate cases, are drawn by hypothesis directly.
seeds = st.integers(0, 2**32 - 1)
COORD_AXES = [np.eye(3)[k] * s for k in range(3) for s in (1.0, -1.0)]


def uniform_vec(n: int, scale: float = 3.0) -> st.SearchStrategy[np.ndarray]:
    return st.one_of(
        seeds.map(lambda s: np.random.default_rng(s).uniform(-scale, scale, n)),
        st.just(np.zeros(n)),
    )


vec3 = uniform_vec(3)
vec6 = uniform_vec(6)


def _unit(v: np.ndarray) -> np.ndarray:
    out: np.ndarray = v / np.linalg.norm(v)
    return out


def unit_axes() -> st.SearchStrategy[np.ndarray]:
    return st.one_of(
        seeds.map(lambda s: _unit(np.random.default_rng(s).normal(size=3))),
        st.sampled_from(COORD_AXES),
    )


def rotvec(angles: st.SearchStrategy[float]) -> st.SearchStrategy[np.ndarray]:
    return st.builds(lambda n, a: a * n, unit_axes(), angles)


tiny_angle = st.floats(1e-9, 1e-3)
near_pi = st.floats(np.pi - 1e-7, np.pi)
general_angle = st.floats(0.0, np.pi)
w_tiny = rotvec(tiny_angle)
w_near_pi = rotvec(near_pi)
w_general = rotvec(general_angle)
w_any = st.one_of(w_general, w_tiny, w_near_pi, vec3)


def twist(w: st.SearchStrategy[np.ndarray]) -> st.SearchStrategy[np.ndarray]:
    return st.builds(lambda v, om: np.concatenate([v, om]), vec3, w)


xi_any = twist(w_any)

quat = st.one_of(
    st.builds(lambda s, scale: scale * np.random.default_rng(s).normal(size=4), seeds,
              st.floats(1e-3, 1e3)),
    st.sampled_from(list(np.eye(4)) + list(-np.eye(4))),
    # rotations by (almost) exactly π: w ≈ 0
    st.builds(lambda n, w: np.r_[w, n], unit_axes(), st.floats(-1e-9, 1e-9)),
)
rotation = quat.map(G.rotation_from_quaternion)


def X(i: int) -> np.ndarray:
    """Seed basis X_i (1-based), docs/conventions.md."""
    return np.eye(6)[i - 1]


# ----------------------------------------------------------------------------------------
# hat / vee
# ----------------------------------------------------------------------------------------


@MEDIUM
@given(vec3, vec3)
def test_hat3_vee3(w: np.ndarray, v: np.ndarray) -> None:
    W = G.hat3(w)
    close(W, -W.T)
    close(W @ v, np.cross(w, v), atol=1e-14)
    close(G.vee3(W), w, atol=0)


@MEDIUM
@given(vec6)
def test_hat_vee(xi: np.ndarray) -> None:
    M = G.hat(xi)
    assert M.shape == (4, 4)
    close(M[3], 0.0)
    close(M[:3, 3], xi[:3])
    close(M[:3, :3], G.hat3(xi[3:]))
    close(G.vee(M), xi, atol=0)


def test_shape_errors() -> None:
    with pytest.raises(InputError):
        G.exp(np.zeros(5))
    with pytest.raises(InputError):
        G.log_so3(np.eye(4))
    with pytest.raises(ValueError):
        G.hat(np.zeros((2, 3)))


# ----------------------------------------------------------------------------------------
# Exponential maps against scipy.linalg.expm
# ----------------------------------------------------------------------------------------


@SETTINGS
@given(w_any)
def test_exp_so3_matches_expm(w: np.ndarray) -> None:
    R = G.exp_so3(w)
    close(R, expm(G.hat3(w)), atol=1e-13)
    close(R @ R.T, np.eye(3), atol=1e-14)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-13)


@SETTINGS
@given(xi_any)
def test_exp_se3_matches_expm(xi: np.ndarray) -> None:
    R, b = G.exp(xi)
    ref = expm(G.hat(xi))
    close(R, ref[:3, :3], atol=1e-13)
    close(b, ref[:3, 3], atol=1e-12)
    close(G.exp_matrix(xi), ref, atol=1e-12)


def test_exp_at_zero_and_tiny() -> None:
    R, b = G.exp(np.zeros(6))
    close(R, np.eye(3), atol=0)
    close(b, 0.0, atol=0)
    w = np.array([1e-12, -2e-12, 3e-12])
    close(G.exp_so3(w), np.eye(3) + G.hat3(w), atol=1e-22)
    xi = np.array([1.0, 2.0, 3.0, 1e-12, 0.0, 0.0])
    close(G.exp(xi)[1], xi[:3] + 0.5 * np.cross(xi[3:], xi[:3]), atol=1e-22)


# ----------------------------------------------------------------------------------------
# Logarithms
# ----------------------------------------------------------------------------------------


def _logm(M: np.ndarray) -> np.ndarray:
    # scipy's logm is needlessly slow (~15 ms) on the exact identity, and its norm
    # estimator emits harmless overflow warnings on some near-identity matrices.
    if np.array_equal(M, np.eye(len(M))):
        return np.zeros_like(M)
    with np.errstate(all="ignore"):
        out: np.ndarray = np.real(logm(M))
    return out


def _vee3_logm(R: np.ndarray) -> np.ndarray:
    return G.vee3(_logm(R))


def _vee_logm(M: np.ndarray) -> np.ndarray:
    return G.vee(_logm(M))


@MEDIUM
@given(st.one_of(rotvec(st.floats(0.0, np.pi - 0.1)), w_tiny))
def test_log_so3_matches_logm(w: np.ndarray) -> None:
    R = G.exp_so3(w)
    close(G.log_so3(R), _vee3_logm(R), atol=1e-11)
    close(G.log_so3(R), w, atol=1e-12)


@MEDIUM
@given(twist(st.one_of(rotvec(st.floats(0.0, np.pi - 0.1)), w_tiny)))
def test_log_se3_matches_logm(xi: np.ndarray) -> None:
    R, b = G.exp(xi)
    ref = _vee_logm(G.pose_matrix(R, b))
    close(G.log(R, b), ref, atol=1e-10)
    close(G.log(R, b), xi, atol=1e-11)


@SETTINGS
@given(rotvec(st.floats(0.0, np.pi - 1e-7)))
def test_log_exp_so3_recovers_w_up_to_near_pi(w: np.ndarray) -> None:
    close(G.log_so3(G.exp_so3(w)), w, atol=1e-9)


@SETTINGS
@given(st.one_of(rotation, w_any.map(G.exp_so3)), vec3)
def test_exp_log_roundtrip(R: np.ndarray, b: np.ndarray) -> None:
    w = G.log_so3(R)
    assert np.linalg.norm(w) <= np.pi + 1e-15
    close(G.exp_so3(w), R, atol=1e-13)
    R2, b2 = G.exp(G.log(R, b))
    close(R2, R, atol=1e-13)
    close(b2, b, atol=1e-12)


@SETTINGS
@given(unit_axes(), vec3)
def test_exp_log_exactly_pi(n: np.ndarray, b: np.ndarray) -> None:
    R = 2.0 * np.outer(n, n) - np.eye(3)  # rotation by exactly π about n
    w = G.log_so3(R)
    assert np.linalg.norm(w) == pytest.approx(np.pi, abs=1e-15)
    close(np.abs(w @ n), np.pi, atol=1e-13)
    close(G.exp_so3(w), R, atol=1e-14)
    R2, b2 = G.exp(G.log(R, b))
    close(R2, R, atol=1e-14)
    close(b2, b, atol=1e-12)


def test_log_special_matrices() -> None:
    close(G.log_so3(np.eye(3)), 0.0, atol=0)
    close(G.log(np.eye(3), np.array([1.0, 2.0, 3.0])), [1, 2, 3, 0, 0, 0], atol=0)
    for d in ([1, -1, -1], [-1, 1, -1], [-1, -1, 1]):
        R = np.diag(np.array(d, dtype=float))
        w = G.log_so3(R)
        close(np.abs(w), np.pi * (np.array(d) > 0), atol=1e-15)
        close(G.exp_so3(w), R, atol=1e-15)


# ----------------------------------------------------------------------------------------
# Brackets and adjoints
# ----------------------------------------------------------------------------------------


@MEDIUM
@given(vec6, vec6)
def test_ad_is_matrix_commutator(x: np.ndarray, y: np.ndarray) -> None:
    comm = G.hat(x) @ G.hat(y) - G.hat(y) @ G.hat(x)
    close(comm[3], 0.0)
    close(G.ad(x) @ y, G.vee(comm), atol=1e-12)
    close(G.bracket(x, y), G.ad(x) @ y, atol=1e-12)
    A = G.ad(x)
    close(A[:3, :3], G.hat3(x[3:]))
    close(A[:3, 3:], G.hat3(x[:3]))
    close(A[3:, 3:], G.hat3(x[3:]))
    close(A[3:, :3], 0.0)


# Seed Eqs. 5.17-5.22: (i, j) -> (sign, k) meaning [X_i, X_j] = sign * X_k.
BRACKET_TABLE = {
    (1, 5): (1, 3), (1, 6): (-1, 2),
    (2, 4): (-1, 3), (2, 6): (1, 1),
    (3, 4): (1, 2), (3, 5): (-1, 1),
    (4, 2): (1, 3), (4, 3): (-1, 2), (4, 5): (1, 6), (4, 6): (-1, 5),
    (5, 1): (-1, 3), (5, 3): (1, 1), (5, 4): (-1, 6), (5, 6): (1, 4),
    (6, 1): (1, 2), (6, 2): (-1, 1), (6, 4): (1, 5), (6, 5): (-1, 4),
}


@pytest.mark.parametrize("i", range(1, 7))
@pytest.mark.parametrize("j", range(1, 7))
def test_seed_bracket_table(i: int, j: int) -> None:
    expected = np.zeros(6)
    if (i, j) in BRACKET_TABLE:
        sign, k = BRACKET_TABLE[(i, j)]
        expected = sign * X(k)
    close(G.bracket(X(i), X(j)), expected, atol=0)
    close(G.ad(X(i)) @ X(j), expected, atol=0)


@MEDIUM
@given(rotation, vec3, vec6)
def test_Ad_conjugation(R: np.ndarray, b: np.ndarray, xi: np.ndarray) -> None:
    lhs = G.pose_matrix(R, b) @ G.hat(xi) @ G.pose_matrix(*G.inverse(R, b))
    close(G.hat(G.Ad(R, b) @ xi), lhs, atol=1e-12)


@MEDIUM
@given(rotation, vec3, vec6, vec6)
def test_Ad_is_bracket_homomorphism(R: np.ndarray, b: np.ndarray, x: np.ndarray,
                                    y: np.ndarray) -> None:
    A = G.Ad(R, b)
    close(A @ G.bracket(x, y), G.bracket(A @ x, A @ y), atol=1e-11)
    Ri, bi = G.inverse(R, b)
    close(G.Ad(Ri, bi) @ A, np.eye(6), atol=1e-13)


# ----------------------------------------------------------------------------------------
# Group operations
# ----------------------------------------------------------------------------------------


@MEDIUM
@given(rotation, vec3, rotation, vec3)
def test_compose_inverse(R1: np.ndarray, b1: np.ndarray, R2: np.ndarray,
                         b2: np.ndarray) -> None:
    R, b = G.compose(R1, b1, R2, b2)
    close(G.pose_matrix(R, b), G.pose_matrix(R1, b1) @ G.pose_matrix(R2, b2),
                    atol=1e-13)
    Ri, bi = G.inverse(R1, b1)
    close(G.pose_matrix(Ri, bi), np.linalg.inv(G.pose_matrix(R1, b1)), atol=1e-13)
    Re, be = G.compose(R1, b1, Ri, bi)
    close(Re, np.eye(3), atol=1e-14)
    close(be, 0.0, atol=1e-14)


@MEDIUM
@given(rotation, vec3, xi_any)
def test_log_error(R_goal: np.ndarray, b_goal: np.ndarray, xi: np.ndarray) -> None:
    close(G.log_error(R_goal, b_goal, R_goal, b_goal), 0.0, atol=1e-14)
    dR, db = G.exp(xi)
    R, b = G.compose(R_goal, b_goal, dR, db)
    err = G.log_error(R_goal, b_goal, R, b)
    # g = g_goal · exp(err)
    R2, b2 = G.compose(R_goal, b_goal, *G.exp(err))
    close(R2, R, atol=1e-12)
    close(b2, b, atol=1e-11)
    if np.linalg.norm(xi[3:]) < np.pi - 1e-6:
        close(err, xi, atol=1e-8)


def test_log_error_broadcast() -> None:
    rng = np.random.default_rng(1)
    xi = rng.normal(size=(10, 6))
    R, b = G.exp(xi)
    err = G.log_error(np.eye(3), np.zeros(3), R, b)
    assert err.shape == (10, 6)
    close(err, G.log(R, b), atol=1e-15)


# ----------------------------------------------------------------------------------------
# Jacobians
# ----------------------------------------------------------------------------------------


def _integral_of_expm(A: np.ndarray) -> np.ndarray:
    """∫_0^1 expm(s A) ds, as a block of one larger matrix exponential."""
    n = A.shape[0]
    big = np.zeros((2 * n, 2 * n))
    big[:n, :n] = A
    big[:n, n:] = np.eye(n)
    out: np.ndarray = expm(big)[:n, n:]
    return out


@MEDIUM
@given(w_any)
def test_so3_jacobians_series(w: np.ndarray) -> None:
    W = G.hat3(w)
    Jl = G.left_jacobian_so3(w)
    Jr = G.right_jacobian_so3(w)
    close(Jl, _integral_of_expm(W), atol=1e-13)
    close(Jr, _integral_of_expm(-W), atol=1e-13)
    close(Jr, G.left_jacobian_so3(-w), atol=0)
    close(G.left_jacobian_inv_so3(w) @ Jl, np.eye(3), atol=1e-12)
    close(G.right_jacobian_inv_so3(w) @ Jr, np.eye(3), atol=1e-12)
    # J_l(w) = R J_r(w)
    close(Jl, G.exp_so3(w) @ Jr, atol=1e-13)


@SETTINGS
@given(rotvec(st.floats(0.0, 3.0)), unit_axes())
def test_so3_jacobians_finite_difference(w: np.ndarray, d: np.ndarray) -> None:
    eps = 1e-6
    Rp, Rm = G.exp_so3(w + eps * d), G.exp_so3(w - eps * d)
    R = G.exp_so3(w)
    right = (G.log_so3(R.T @ Rp) - G.log_so3(R.T @ Rm)) / (2 * eps)
    left = (G.log_so3(Rp @ R.T) - G.log_so3(Rm @ R.T)) / (2 * eps)
    close(right, G.right_jacobian_so3(w) @ d, atol=1e-8)
    close(left, G.left_jacobian_so3(w) @ d, atol=1e-8)


@MEDIUM
@given(xi_any)
def test_se3_right_jacobian_series(xi: np.ndarray) -> None:
    Jr = G.right_jacobian_se3(xi)
    close(Jr, _integral_of_expm(-G.ad(xi)), atol=1e-12)
    close(G.right_jacobian_inv_se3(xi) @ Jr, np.eye(6), atol=1e-11)


@SETTINGS
@given(twist(st.one_of(rotvec(st.floats(0.0, 3.0)), w_tiny)), vec6)
def test_se3_right_jacobian_finite_difference(xi: np.ndarray, d: np.ndarray) -> None:
    eps = 1e-6
    Ri, bi = G.inverse(*G.exp(xi))

    def log_rel(x: np.ndarray) -> np.ndarray:
        return G.log(*G.compose(Ri, bi, *G.exp(x)))

    fd = (log_rel(xi + eps * d) - log_rel(xi - eps * d)) / (2 * eps)
    close(fd, G.right_jacobian_se3(xi) @ d, atol=1e-7)
    # the inverse maps a body perturbation back to the coordinate perturbation
    close(G.right_jacobian_inv_se3(xi) @ fd, d, atol=1e-6)


def test_jacobians_at_zero() -> None:
    close(G.right_jacobian_se3(np.zeros(6)), np.eye(6), atol=0)
    close(G.right_jacobian_inv_se3(np.zeros(6)), np.eye(6), atol=0)
    close(G.left_jacobian_inv_so3(np.zeros(3)), np.eye(3), atol=0)


# ----------------------------------------------------------------------------------------
# Projection
# ----------------------------------------------------------------------------------------


@MEDIUM
@given(rotation, st.floats(0.0, 1e-3), st.integers(0, 2**32 - 1))
def test_project_to_so3(R: np.ndarray, size: float, seed: int) -> None:
    close(G.project_to_so3(R), R, atol=1e-14)
    noisy = R + size * np.random.default_rng(seed).normal(size=(3, 3))
    P = G.project_to_so3(noisy)
    close(P @ P.T, np.eye(3), atol=1e-14)
    assert np.linalg.det(P) == pytest.approx(1.0, abs=1e-14)
    assert np.linalg.norm(P - R) <= 2.0 * np.linalg.norm(noisy - R) + 1e-14


def test_project_reflection() -> None:
    P = G.project_to_so3(np.diag([1.0, 1.0, -1.0]))
    assert np.linalg.det(P) == pytest.approx(1.0)
    close(P @ P.T, np.eye(3), atol=1e-15)


# ----------------------------------------------------------------------------------------
# Euler angles
# ----------------------------------------------------------------------------------------


def _eq_2_7(phi: float, theta: float, psi: float) -> np.ndarray:
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st_ = np.cos(theta), np.sin(theta)
    cp, sp = np.cos(psi), np.sin(psi)
    return np.array([
        [cp * ct, -sp * cf + cp * st_ * sf, sp * sf + cp * cf * st_],
        [sp * ct, cp * cf + sf * st_ * sp, -cp * sf + st_ * sp * cf],
        [-st_, ct * sf, ct * cf],
    ])


@pytest.mark.parametrize("angles", [
    (0.0, 0.0, 0.0), (0.1, 0.2, 0.3), (-0.7, 1.2, 2.9), (np.pi, -0.4, -np.pi / 2),
    (0.3, np.pi / 2, -1.0), (2.0, -1.5, 0.5),
])
def test_eq_2_7_elementwise(angles: tuple[float, float, float]) -> None:
    phi, theta, psi = angles
    R = G.rotation_from_euler(phi, theta, psi)
    ref = _eq_2_7(phi, theta, psi)
    for i in range(3):
        for j in range(3):
            assert R[i, j] == pytest.approx(ref[i, j], abs=1e-15)
    close(G.rotation_from_euler(np.array(angles)), R, atol=0)
    close(G.rotation_z(psi) @ G.rotation_y(theta) @ G.rotation_x(phi), R,
                    atol=1e-15)
    # agreement with scipy: intrinsic 'ZYX' with angles (ψ, θ, φ)
    close(Rotation.from_euler("ZYX", [psi, theta, phi]).as_matrix(), R,
                    atol=1e-15)


def test_elementary_rotations_are_active() -> None:
    e1, e2, e3 = np.eye(3)
    a = np.pi / 2
    close(G.rotation_z(a) @ e1, e2, atol=1e-15)  # yaw: north → east
    close(G.rotation_x(a) @ e2, e3, atol=1e-15)
    close(G.rotation_y(a) @ e3, e1, atol=1e-15)
    # positive pitch is nose up: the body x axis gets a negative z (up) component
    assert (G.rotation_y(0.1) @ e1)[2] < 0
    for f, k in ((G.rotation_x, 0), (G.rotation_y, 1), (G.rotation_z, 2)):
        close(f(0.7), G.exp_so3(0.7 * np.eye(3)[k]), atol=1e-15)


angle_pi = st.floats(-np.pi, np.pi)
angle_theta = st.floats(-np.pi / 2 + 1e-3, np.pi / 2 - 1e-3)


@SETTINGS
@given(angle_pi, angle_theta, angle_pi)
def test_euler_roundtrip(phi: float, theta: float, psi: float) -> None:
    R = G.rotation_from_euler(phi, theta, psi)
    ang = G.euler_from_rotation(R)
    close(G.rotation_from_euler(ang), R, atol=1e-14)
    # the angles themselves, modulo 2π for φ and ψ (±π are the same angle)
    diff = (ang - np.array([phi, theta, psi]) + np.pi) % (2 * np.pi) - np.pi
    close(np.minimum(np.abs(diff), 2 * np.pi - np.abs(diff)), 0.0, atol=1e-9)
    assert -np.pi < ang[0] <= np.pi and -np.pi < ang[2] <= np.pi
    deg = G.rotation_to_euler_deg(R)
    close(deg, np.degrees(ang), atol=0)
    close(G.euler_deg_to_rotation(*deg), R, atol=1e-14)
    close(G.euler_deg_to_rotation(deg), R, atol=1e-14)


@MEDIUM
@given(rotation)
def test_euler_of_any_rotation(R: np.ndarray) -> None:
    ang = G.euler_from_rotation(R)
    assert -np.pi / 2 <= ang[1] <= np.pi / 2
    assert -np.pi < ang[0] <= np.pi and -np.pi < ang[2] <= np.pi
    close(G.rotation_from_euler(ang), R, atol=1e-13)


@MEDIUM
@given(angle_pi, st.sampled_from([-np.pi / 2, np.pi / 2]), angle_pi,
       st.floats(-1e-13, 1e-13))
def test_euler_gimbal_lock(phi: float, theta: float, psi: float, tweak: float) -> None:
    R = G.rotation_from_euler(phi, theta + tweak, psi)
    ang = G.euler_from_rotation(R)
    assert ang[0] == 0.0
    assert abs(ang[1]) == pytest.approx(np.pi / 2, abs=1e-12)
    close(G.rotation_from_euler(ang), R, atol=1e-12)


def test_euler_bad_arguments() -> None:
    with pytest.raises(InputError):
        G.rotation_from_euler(0.1, 0.2)
    with pytest.raises(InputError):
        G.rotation_from_euler(np.zeros(2))


# ----------------------------------------------------------------------------------------
# Quaternions
# ----------------------------------------------------------------------------------------


@SETTINGS
@given(quat)
def test_quaternion_roundtrip_and_scipy(q: np.ndarray) -> None:
    qn = q / np.linalg.norm(q)
    R = G.rotation_from_quaternion(q)
    close(R @ R.T, np.eye(3), atol=1e-14)
    ref = Rotation.from_quat(np.r_[qn[1:], qn[0]])  # scipy is scalar last
    close(R, ref.as_matrix(), atol=1e-14)
    q2 = G.quaternion_from_rotation(R)
    assert q2[0] >= 0.0
    assert np.linalg.norm(q2) == pytest.approx(1.0, abs=1e-15)
    s = 1.0 if qn[0] >= 0 else -1.0
    if abs(qn[0]) > 1e-6:
        close(q2, s * qn, atol=1e-13)
    else:  # w ≈ 0: q and -q both have w ≈ 0
        assert min(np.linalg.norm(q2 - qn), np.linalg.norm(q2 + qn)) < 1e-12
    close(G.rotation_from_quaternion(q2), R, atol=1e-14)
    sq = ref.as_quat()
    sq = np.r_[sq[3], sq[:3]]
    assert min(np.linalg.norm(q2 - sq), np.linalg.norm(q2 + sq)) < 1e-13


@SETTINGS
@given(w_any)
def test_quaternion_from_rotation_near_pi_and_zero(w: np.ndarray) -> None:
    R = G.exp_so3(w)
    q = G.quaternion_from_rotation(R)
    assert q[0] >= 0.0
    close(G.rotation_from_quaternion(q), R, atol=1e-14)
    ref = Rotation.from_rotvec(w).as_quat()
    ref = np.r_[ref[3], ref[:3]]
    assert min(np.linalg.norm(q - ref), np.linalg.norm(q + ref)) < 1e-13


@MEDIUM
@given(quat, quat)
def test_quaternion_multiply(p: np.ndarray, q: np.ndarray) -> None:
    pq = G.quaternion_multiply(G.quaternion_normalize(p), G.quaternion_normalize(q))
    close(G.rotation_from_quaternion(pq),
                    G.rotation_from_quaternion(p) @ G.rotation_from_quaternion(q), atol=1e-14)
    assert np.linalg.norm(pq) == pytest.approx(1.0, abs=1e-14)


def test_quaternion_basics() -> None:
    close(G.rotation_from_quaternion([2.0, 0.0, 0.0, 0.0]), np.eye(3), atol=0)
    close(G.quaternion_from_rotation(np.eye(3)), [1, 0, 0, 0], atol=0)
    i, j, k = np.eye(4)[1:]
    close(G.quaternion_multiply(i, j), k)
    close(G.quaternion_multiply(j, i), -k)
    close(G.quaternion_normalize([0.0, 3.0, 0.0, 4.0]), [0, 0.6, 0, 0.8])
    with pytest.raises(InputError):
        G.rotation_from_quaternion(np.zeros(4))
    with pytest.raises(InputError):
        G.rotation_from_quaternion(np.array([[1.0, 0, 0, 0], [0, 0, 0, 0]]))
    with pytest.raises(InputError):
        G.quaternion_normalize(np.zeros(4))


# ----------------------------------------------------------------------------------------
# Batches
# ----------------------------------------------------------------------------------------


def _batch_data() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(7)
    xi = rng.normal(size=(5, 7, 6)) * 1.5
    xi[0, 0, 3:] = 0.0  # zero angle
    xi[0, 1, 3:] = 1e-7 * rng.normal(size=3)  # tiny angle
    xi[0, 2, 3:] = np.array([0.0, np.pi, 0.0])  # exactly π
    xi[0, 3, 3:] = (np.pi - 1e-8) * np.array([0.6, 0.0, 0.8])  # near π
    xi2 = rng.normal(size=(5, 7, 6))
    q = rng.normal(size=(5, 7, 4))
    ang = rng.uniform(-1.5, 1.5, size=(5, 7, 3))
    ang[1, 1, 1] = np.pi / 2
    return xi, xi2, q, ang


def _check_batch(f: Callable[..., Any], *args: np.ndarray) -> None:
    """f on (5, 7, ...) batches equals f applied element by element."""
    batched = f(*args)
    looped = [f(*(a[i, j] for a in args)) for i in range(5) for j in range(7)]
    parts = batched if isinstance(batched, tuple) else (batched,)
    for k, part in enumerate(parts):
        ref = np.array([it[k] if isinstance(batched, tuple) else it for it in looped])
        ref = ref.reshape((5, 7) + ref.shape[1:])
        assert part.shape == ref.shape, f.__name__
        close(part, ref, atol=1e-13, err_msg=f.__name__)


def test_batch_shapes_match_loop() -> None:
    xi, xi2, q, ang = _batch_data()
    R, b = G.exp(xi)
    assert R.shape == (5, 7, 3, 3) and b.shape == (5, 7, 3)
    w = xi[..., 3:]
    R2, b2 = G.exp(xi2)
    cases = [
        (G.hat3, (w,)), (G.vee3, (G.hat3(w),)),
        (G.exp_so3, (w,)), (G.log_so3, (R,)),
        (G.left_jacobian_so3, (w,)), (G.left_jacobian_inv_so3, (w,)),
        (G.right_jacobian_so3, (w,)), (G.right_jacobian_inv_so3, (w,)),
        (G.project_to_so3, (R + 1e-3 * xi2[..., :3, None],)),
        (G.hat, (xi,)), (G.vee, (G.hat(xi),)),
        (G.exp, (xi,)), (G.exp_matrix, (xi,)), (G.log, (R, b)),
        (G.ad, (xi,)), (G.bracket, (xi, xi2)), (G.Ad, (R, b)),
        (G.pose_matrix, (R, b)), (G.compose, (R, b, R2, b2)),
        (G.inverse, (R, b)), (G.log_error, (R, b, R2, b2)),
        (G.right_jacobian_se3, (xi,)), (G.right_jacobian_inv_se3, (xi,)),
        (G.rotation_from_euler, (ang,)), (G.euler_from_rotation, (R,)),
        (G.euler_deg_to_rotation, (np.degrees(ang),)),
        (G.rotation_to_euler_deg, (R,)),
        (G.quaternion_from_rotation, (R,)), (G.rotation_from_quaternion, (q,)),
        (G.quaternion_multiply, (q, q[::-1])), (G.quaternion_normalize, (q,)),
        (G.rotation_x, (ang[..., 0],)), (G.rotation_y, (ang[..., 1],)),
        (G.rotation_z, (ang[..., 2],)),
    ]
    for f, args in cases:
        _check_batch(f, *args)
    # three separate angle arrays broadcast like one (..., 3) array
    close(G.rotation_from_euler(ang[..., 0], ang[..., 1], ang[..., 2]),
                    G.rotation_from_euler(ang), atol=0)


def test_broadcasting_between_arguments() -> None:
    xi, xi2, _, _ = _batch_data()
    R, b = G.exp(xi)
    Rg, bg = G.exp(xi2[0, 0])
    err = G.log_error(Rg, bg, R, b)
    assert err.shape == (5, 7, 6)
    close(err[2, 3], G.log_error(Rg, bg, R[2, 3], b[2, 3]), atol=1e-14)
    assert G.bracket(xi, xi2[0, 0]).shape == (5, 7, 6)
    Rc, bc = G.compose(Rg, bg, R, b)
    assert Rc.shape == (5, 7, 3, 3) and bc.shape == (5, 7, 3)


@FEW
@given(st.integers(0, 2**32 - 1))
def test_large_batch_consistency(seed: int) -> None:
    rng = np.random.default_rng(seed)
    xi = rng.normal(size=(200, 6)) * 2.0
    R, b = G.exp(xi)
    R2, b2 = G.exp(G.log(R, b))
    close(R2, R, atol=1e-13)
    close(b2, b, atol=1e-12)
    close(G.rotation_from_quaternion(G.quaternion_from_rotation(R)), R, atol=1e-14)
    close(G.rotation_from_euler(G.euler_from_rotation(R)), R, atol=1e-13)


def test_modules_export_public_names() -> None:
    for mod in (so3, se3, rotations):
        for name in mod.__all__:
            assert getattr(G, name) is getattr(mod, name)


def test_rotation_angle_is_the_log_norm_and_robust_at_pi():
    from geoauv.geometry.so3 import exp_so3, rotation_angle

    rng = np.random.default_rng(3)
    for _ in range(50):
        w = rng.normal(size=3)
        w *= rng.uniform(0, np.pi) / np.linalg.norm(w)
        r0 = exp_so3(rng.normal(size=3))
        assert rotation_angle(r0, r0 @ exp_so3(w)) == pytest.approx(np.linalg.norm(w), abs=1e-9)
    flip = exp_so3(np.array([0.0, np.pi, 0.0]))
    assert rotation_angle(np.eye(3), flip) == pytest.approx(np.pi, abs=1e-12)
    batch = rotation_angle(np.eye(3), np.stack([np.eye(3), flip]))
    np.testing.assert_allclose(batch, [0.0, np.pi], atol=1e-12)
