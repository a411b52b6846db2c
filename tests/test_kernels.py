"""The compiled SE(3) kernels (geoauv.geometry.kernels) against the numpy functions of
geoauv.geometry.se3, which the geometry tests check against scipy's expm/logm."""

from __future__ import annotations

import numpy as np
import pytest

from geoauv.geometry import kernels
from geoauv.geometry.se3 import exp, log, right_jacobian_inv_se3, right_jacobian_se3
from geoauv.planning.motion import chain_pose


@pytest.mark.parametrize("angle", [0.0, 1e-9, 1e-4, 0.3, 1.0, 1.6, 2.5, 3.0, np.pi - 1e-6])
def test_kernels_equal_the_numpy_maps(angle):
    rng = np.random.default_rng(int(angle * 1000))
    for _ in range(20):
        x = rng.normal(size=6)
        n = np.linalg.norm(x[3:])
        x[3:] = x[3:] * (angle / n) if angle else 0.0
        r, b = np.empty((3, 3)), np.empty(3)
        kernels.exp_se3(x, r, b)
        r2, b2 = exp(x)
        np.testing.assert_allclose(r, r2, atol=2e-15)
        np.testing.assert_allclose(b, b2, atol=2e-15)
        out = np.empty(6)
        kernels.log_se3(r2, b2, out)
        np.testing.assert_allclose(out, log(r2, b2), atol=1e-12)
        j = np.empty((6, 6))
        kernels.jr_se3(x, j)
        np.testing.assert_allclose(j, right_jacobian_se3(x), atol=2e-15)
        kernels.jr_inv_se3(x, j)
        np.testing.assert_allclose(j, right_jacobian_inv_se3(x), atol=1e-13)


def test_chain_residual_and_its_jacobian():
    """The residual is the log of goal⁻¹ · the chain's end; the blocks are its exact
    derivative (checked by central differences)."""
    rng = np.random.default_rng(3)
    xis = rng.normal(scale=0.7, size=(4, 6))
    start = (exp(rng.normal(size=6))[0], rng.normal(size=3))
    goal = exp(rng.normal(size=6))
    r, blocks = np.empty(6), np.empty((4, 6, 6))
    kernels.chain_residual(xis, start[0], start[1], goal[0], goal[1], True, r, blocks)
    end = chain_pose(start[0], start[1], xis)
    gr, gb = goal[0].T @ end[0], goal[0].T @ (end[1] - goal[1])
    np.testing.assert_allclose(r, log(gr, gb), atol=1e-12)
    h = 1e-6
    for i in range(4):
        for a in range(6):
            up, down = xis.copy(), xis.copy()
            up[i, a] += h
            down[i, a] -= h
            ru, rd = np.empty(6), np.empty(6)
            kernels.chain_residual(up, start[0], start[1], goal[0], goal[1], False, ru, blocks)
            kernels.chain_residual(down, start[0], start[1], goal[0], goal[1], False, rd,
                                   blocks)
            fd = (ru - rd) / (2 * h)
            again = np.empty((4, 6, 6))
            kernels.chain_residual(xis, start[0], start[1], goal[0], goal[1], True, r, again)
            np.testing.assert_allclose(again[i][:, a], fd, atol=1e-7)


def test_chain_samples_walk_the_chain():
    rng = np.random.default_rng(5)
    xis = rng.normal(size=(2, 3, 6))
    start = (np.eye(3), np.array([0.0, 0.0, 2.0]))
    frac = np.array([0.5, 1.0])
    rots, poss = np.empty((2, 6, 3, 3)), np.empty((2, 6, 3))
    kernels.chain_samples(start[0], start[1], xis, frac, rots, poss)
    for v in range(2):
        for i in range(3):
            for j, f in enumerate(frac):
                steps = [*xis[v, :i], f * xis[v, i]]
                r, b = chain_pose(start[0], start[1], steps)
                np.testing.assert_allclose(rots[v, 2 * i + j], r, atol=1e-13)
                np.testing.assert_allclose(poss[v, 2 * i + j], b, atol=1e-13)
