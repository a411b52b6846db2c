"""The direct method's CasADi model (geoauv.planning.direct) is geoauv's one model.

The direct trajectory optimisation (benchmarks/bench_direct.py and the polish of
geoauv.mission.polish share it) needs symbolic expressions, so it rebuilds the
equations of motion from geoauv's parameter arrays; this pins them to
geoauv.dynamics.body_acceleration (and the kinematics to ḃ = R ν, Ṙ = R Ω̂) at random
states and controls, so that neither can drift from the model it compares.
"""

from __future__ import annotations

import numpy as np
import pytest

casadi = pytest.importorskip("casadi")

from geoauv import load_vehicle  # noqa: E402
from geoauv.dynamics import body_acceleration  # noqa: E402
from geoauv.errors import InputError  # noqa: E402
from geoauv.geometry.rotations import rotation_from_quaternion  # noqa: E402
from geoauv.geometry.so3 import hat3  # noqa: E402
from geoauv.planning import direct  # noqa: E402


@pytest.mark.parametrize(("name", "working"), [
    ("odin", [4, 5, 6, 7]), ("odin", list(range(8))),
    ("bluerov2-heavy", list(range(8))), ("bluerov2-heavy", [0, 1, 3, 4, 6, 7])])
def test_casadi_rhs_is_geoauv_dynamics(name, working):
    vehicle = load_vehicle(name)
    f = direct.casadi_model(vehicle, working)
    lo, hi = vehicle.thrust_limits
    rng = np.random.default_rng(7)
    for _ in range(25):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        b = rng.uniform(-3, 3, size=3)
        xi = rng.normal(scale=0.8, size=6)
        u = rng.uniform(lo[working], hi[working])
        xdot = np.asarray(f(np.concatenate([b, q, xi]), u), dtype=float).ravel()
        r = rotation_from_quaternion(q)
        full = np.zeros(vehicle.n_thrusters)
        full[working] = u
        acc = body_acceleration(vehicle, r, xi, vehicle.thruster_matrix @ full)
        np.testing.assert_allclose(xdot[7:], acc, rtol=0, atol=1e-10)
        np.testing.assert_allclose(xdot[:3], r @ xi[:3], rtol=0, atol=1e-12)
        # q̇ = ½ q ⊗ (0, Ω) is Ṙ = R Ω̂ (derivative of R(q) along q̇)
        eps = 1e-7
        r_plus = rotation_from_quaternion(q + eps * xdot[3:7])
        r_minus = rotation_from_quaternion(q - eps * xdot[3:7])
        np.testing.assert_allclose((r_plus - r_minus) / (2 * eps), r @ hat3(xi[3:]),
                                   atol=1e-6)
    # the rotation of the (unnormalised) quaternion is geoauv's
    q = np.array([0.9, -0.2, 0.3, 0.1])
    r_ca = np.asarray(casadi.Function("r", [s := casadi.SX.sym("q", 4)],
                                      [direct.quat_rotation(s)])(2.0 * q), dtype=float)
    np.testing.assert_allclose(r_ca, rotation_from_quaternion(q), atol=1e-12)


def test_casadi_model_rejects_what_it_does_not_model():
    from dataclasses import replace

    from geoauv.dynamics.parameters import ModelParameters

    vehicle = load_vehicle("odin")
    p = ModelParameters.from_vehicle(vehicle)
    tabled = replace(p, drag_tables={2: (np.array([0.0, 1.0]), np.array([100.0, 120.0]))})
    with pytest.raises(InputError, match="constant"):
        direct.casadi_model(tabled, [4, 5, 6, 7])
    with pytest.raises(InputError, match="current"):
        direct.casadi_model(ModelParameters.from_vehicle(vehicle, current=[0.2, 0, 0]),
                            [4, 5, 6, 7])


def test_benchmark_uses_the_package_model():
    """benchmarks/bench_direct.py has no model of its own: it imports this one."""
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "benchmarks" / "bench_direct.py"
            ).read_text(encoding="utf-8")
    assert "from geoauv.planning.direct import" in text
    assert "def casadi_model" not in text and "ca.Opti(" not in text
