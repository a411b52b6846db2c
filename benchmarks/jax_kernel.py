"""JAX peer of the batch kernel: geoauv's RKMK4 scheme and model written for JAX, jit-compiled
and vmapped over vehicles (CPU, float64).

What a careful JAX user would write: a pure function of one vehicle's state, the steps in
``lax.fori_loop``, ``jax.vmap`` over the batch and ``jax.jit`` around it, 64-bit floats
(the benchmark compares results to 1e-12 with geoauv's kernel).  The model is the one of
``hand_kernel`` (no current, constant quadratic drag, gravity and buoyancy with CG ≠ CB).
Optional: the benchmark skips it when JAX is not installed (``pip install jax jaxlib``).
"""

from __future__ import annotations

import numpy as np


def available() -> bool:
    """Whether JAX can be imported."""
    try:
        import jax  # noqa: F401
    except ImportError:
        return False
    return True


def run_jax(vehicle, n: int, nsteps: int, h: float, wrench, xi0):
    """A callable that runs the JAX kernel on n vehicles from the identity at the origin
    with twist xi0 under the constant wrench, and returns the final (rot, pos, xi) as
    numpy arrays (compiled on the first call)."""
    import jax
    import jax.numpy as jnp
    from jax import lax

    from geoauv.dynamics import ModelParameters

    jax.config.update("jax_enable_x64", True)
    p = ModelParameters.from_vehicle(vehicle)
    g = jnp.asarray(p.metric)
    gi = jnp.asarray(p.metric_inv)
    dl = jnp.asarray(p.linear_damping)
    dq = jnp.asarray(p.quadratic)
    wg, bb = float(p.weight), float(p.buoyancy)
    rg, rb = jnp.asarray(p.cg, dtype=float), jnp.asarray(p.cb, dtype=float)
    w = jnp.asarray(wrench, dtype=float)

    def accel(r, x):
        mu = g @ x
        nu, om, pp, pi = x[:3], x[3:], mu[:3], mu[3:]
        coad = jnp.concatenate([jnp.cross(pp, om), jnp.cross(pp, nu) + jnp.cross(pi, om)])
        d = dl @ x + dq * x * jnp.abs(x)
        down = r[2]
        rest = jnp.concatenate([(wg - bb) * down,
                                jnp.cross(rg, wg * down) - jnp.cross(rb, bb * down)])
        return gi @ (coad - d + rest + w)

    def coeffs(th2):
        th = jnp.sqrt(th2)
        small = th2 < 1e-6
        ts = jnp.where(small, 1.0, th)
        a = jnp.where(small, 1.0 - th2 / 6.0 + th2 * th2 / 120.0, jnp.sin(ts) / ts)
        hs = jnp.sin(0.5 * ts) / ts
        b = jnp.where(small, 0.5 - th2 / 24.0 + th2 * th2 / 720.0, 2.0 * hs * hs)
        c = jnp.where(small, 1.0 / 6.0 - th2 / 120.0 + th2 * th2 / 5040.0,
                      (ts - jnp.sin(ts)) / (ts * ts * ts))
        return a, b, c

    def hat(v):
        return jnp.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])

    def advance(r, b, t):
        nu, om = t[:3], t[3:]
        sq = om @ om
        a, c1, c2 = coeffs(sq)
        wh = hat(om)
        e = jnp.eye(3) + a * wh + c1 * (wh @ wh)
        o = jnp.cross(om, nu)
        d = nu + c1 * o + c2 * jnp.cross(om, o)
        return r @ e, b + r @ d

    def bracket(a, y):
        return jnp.concatenate([jnp.cross(a[3:], y[:3]) - jnp.cross(y[3:], a[:3]),
                                jnp.cross(a[3:], y[3:])])

    def dexpinv(t, x):
        b1 = bracket(t, x)
        return x + 0.5 * b1 + bracket(t, b1) / 12.0

    def step(_, state):
        r, b, x = state
        k1x = accel(r, x)
        k1t = x
        t2 = 0.5 * h * k1t
        r2, b2 = advance(r, b, t2)
        x2 = x + 0.5 * h * k1x
        k2x = accel(r2, x2)
        k2t = dexpinv(t2, x2)
        t3 = 0.5 * h * k2t
        r3, b3 = advance(r, b, t3)
        x3 = x + 0.5 * h * k2x
        k3x = accel(r3, x3)
        k3t = dexpinv(t3, x3)
        t4 = h * k3t
        r4, b4 = advance(r, b, t4)
        x4 = x + h * k3x
        k4x = accel(r4, x4)
        k4t = dexpinv(t4, x4)
        th = h / 6.0 * (k1t + 2.0 * k2t + 2.0 * k3t + k4t)
        xn = x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
        rn, bn = advance(r, b, th)
        return rn, bn, xn

    def one(r, b, x):
        return lax.fori_loop(0, nsteps, step, (r, b, x))

    run = jax.jit(jax.vmap(one))
    r0 = jnp.broadcast_to(jnp.eye(3), (n, 3, 3))
    b0 = jnp.zeros((n, 3))
    x0 = jnp.broadcast_to(jnp.asarray(xi0, dtype=float), (n, 6))

    def go():
        out = run(r0, b0, x0)
        out = jax.block_until_ready(out)
        return tuple(np.asarray(a) for a in out)

    return go
