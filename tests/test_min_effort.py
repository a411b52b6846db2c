"""Minimum-effort scaling for a given duration (alternative objective to time-optimal)."""

from __future__ import annotations

import numpy as np
import pytest

from geoauv import load_vehicle
from geoauv.actuation.min_effort import effort_of, min_effort_scaling
from geoauv.actuation.path_dynamics import KinematicPath
from geoauv.actuation.zonotope import Zonotope

from conftest import make_vehicle

HEAVE = np.array([0, 0, 1.0, 0, 0, 0])


def _odin_heave(vehicle):
    path = KinematicPath(vehicle, HEAVE, 2.5, np.eye(3), compensate_potential=False)
    zon = Zonotope.from_vehicle(vehicle, failed=[0, 1, 2, 3])
    return path, zon


def test_without_drag_the_cubic_is_optimal():
    """Min ∫ (m s̈)² dt with rest-to-rest ends: Euler–Lagrange gives s'''' = 0, the cubic."""
    odin = load_vehicle("odin")
    from dataclasses import replace

    from geoauv.vehicle.model import QuadraticDamping

    still = replace(odin, weight=odin.buoyancy, quadratic_damping=QuadraticDamping(np.zeros(6)))
    path, zon = _odin_heave(still)
    res = min_effort_scaling(path, zon, 8.0)
    assert res.effort == pytest.approx(res.cubic_effort, rel=1e-6)
    # analytic: forces 196·s̈/4 per vertical thruster, ∫ s̈² = 12 S² / T³
    expected = 4 * (196.0 / 4) ** 2 * 12 * 2.5**2 / 8.0**3
    assert res.cubic_effort == pytest.approx(expected, rel=1e-9)


def test_with_drag_effort_drops_and_boundary_conditions_hold():
    odin = load_vehicle("odin")
    path, zon = _odin_heave(odin)
    res = min_effort_scaling(path, zon, 8.0)
    assert res.effort < res.cubic_effort
    assert res.s(0.0) == pytest.approx(0.0, abs=1e-12)
    assert res.s(8.0) == pytest.approx(2.5, abs=1e-12)
    assert res.ds(0.0) == pytest.approx(0.0, abs=1e-12)
    assert res.ds(8.0) == pytest.approx(0.0, abs=1e-12)
    assert np.all(res.ds(np.linspace(0, 8, 101)) >= -1e-9)
    assert effort_of(path, zon, 8.0, res.coefficients) == pytest.approx(res.effort)


def test_rejects_bad_duration():
    v = make_vehicle()
    path = KinematicPath(v, HEAVE, 1.0, np.eye(3))
    zon = Zonotope(np.eye(6), -np.ones(6), np.ones(6))
    with pytest.raises(ValueError, match="duration"):
        min_effort_scaling(path, zon, -1.0)


def test_mission_segment_can_ask_for_min_effort(tmp_path):
    from geoauv.mission import load_mission, plan_mission

    m = tmp_path / "m.toml"
    m.write_text('[mission]\nname = "m"\nvehicle = "odin"\n[inputs]\naxes = [3, 4, 5]\n'
                 '[goal]\nposition = [0.0, 0.0, 2.5]\n[[segments]]\n'
                 'field = [0, 0, 1, 0, 0, 0]\ndisplacement = 2.5\nduration = 8.0\n'
                 'scaling = "min-effort"\n')
    p = plan_mission(load_mission(m))
    assert p.feasible and p.segments[0].scaling.kind == "min-effort"
    assert p.final_pose_error < 1e-9
