"""Decoupling vector fields: completeness checks by independent routes."""

from __future__ import annotations

import numpy as np
import pytest

from geoauv import load_vehicle
from geoauv.analysis import decoupling_fields, input_set
from geoauv.dynamics import inverse_dynamics, restoring_wrench
from geoauv.planning import cubic

from conftest import make_vehicle

UNIQUE = np.diag([190.0, 196.0, 202.0, 4.5, 4.75, 5.0])


def _random_in_span(result, rng):
    y = np.linalg.solve(result.metric, result.inputs.basis)
    return y @ rng.normal(size=y.shape[1])


@pytest.mark.parametrize("axes", [(3, 4, 5), (1, 2, 3, 4, 5), (1, 2, 4, 5), (1, 5, 6), (2, 6)])
def test_samples_are_decoupling_and_off_component_points_are_not(axes, rng):
    res = decoupling_fields(UNIQUE, list(axes))
    for comp in res.components:
        for _ in range(20):
            v = comp.sample(rng)
            assert res.is_decoupling(v), (comp.name, v)
    hits = 0
    for _ in range(200):
        v = _random_in_span(res, rng)
        on = any(c.contains(v, tol=1e-7) for c in res.components)
        assert res.is_decoupling(v, tol=1e-7) == on
        hits += on
    if not res.every_field_decoupling:
        assert hits < 200


def test_exact_and_numeric_agree_on_the_63_coordinate_sets():
    from geoauv.analysis import coordinate_input_sets

    for axes in coordinate_input_sets():
        ex = decoupling_fields(UNIQUE, list(axes), exact=True)
        nu = decoupling_fields(UNIQUE, list(axes), exact=False)
        key = sorted((c.kind, c.dimension) for c in ex.components)
        assert key == sorted((c.kind, c.dimension) for c in nu.components), axes


def test_kinetically_non_unique_metric_changes_the_answer():
    """Corollary 5.2: equal translational masses make every translational field
    decoupling; a kinetically unique metric has only the pure ones."""
    sphere = np.diag([196.0, 196, 196, 4.7, 4.7, 4.7])
    assert decoupling_fields(sphere, [1, 2, 3]).every_field_decoupling
    unique = decoupling_fields(UNIQUE, [1, 2, 3])
    assert sorted(c.name for c in unique.components) == [
        "pure heave (X3)", "pure surge (X1)", "pure sway (X2)"]


def test_five_inputs_give_a_quadric_cone_not_seed_subspaces():
    res = decoupling_fields(UNIQUE, [1, 2, 3, 4, 5])
    assert [c.kind for c in res.components] == ["quadric"]
    assert res.components[0].dimension == 4
    # a point with all of h1, h2, h4, h5 nonzero: (m2 − m1) v1 v2 + (j2 − j1) v4 v5 = 0
    v = np.array([1.0, 1.0, 0.3, 1.0, -6.0 / 0.25, 0.0])
    assert res.is_decoupling(v)


def test_non_diagonal_metric_and_angled_thrusters(rng):
    """CG offset (m r̂_G cross terms) and BlueROV2 thrusters: numeric classification,
    every sample verified directly and by the dynamics."""
    v = make_vehicle(mass=13.5, inertia=(0.26, 0.23, 0.37), cg=(0.0, 0.0, 0.02),
                     added_mass=(6.36, 7.12, 18.68, 0.189, 0.135, 0.222))
    rov = load_vehicle("bluerov2-heavy")
    inputs = input_set(directions=rov.thruster_matrix[:, [0, 1, 4, 5, 6]])
    res = decoupling_fields(v, inputs, exact=False)
    assert res.components
    for comp in res.components:
        twist = comp.sample(rng)
        # constant-speed motion along V needs −ad_Vᵀ G V: it must lie in the input span
        w = inverse_dynamics(v, np.eye(3), twist, np.zeros(6))
        assert inputs.contains(w, tol=1e-7)


def test_rest_to_rest_motion_needs_only_input_wrenches(rng):
    """Simulate a motion along a sampled decoupling field with a cubic scaling."""
    from geoauv.planning import Segment, Trajectory, dynamic_controls
    from geoauv.simulation import simulate, wrench_function

    v = make_vehicle(mass=100.0, inertia=(4.0, 5.0, 6.0), added_mass=(80, 90, 100, 0, 0, 0),
                     quadratic=(50, 60, 70, 5, 6, 7))
    inputs = input_set(axes=[1, 2, 3, 4, 5])
    res = decoupling_fields(v, inputs)
    field = res.components[0].sample(rng)
    seg = Segment(field, 1.0, cubic(1.0, 6.0))
    traj = Trajectory(np.eye(3), np.zeros(3), (seg,))
    c = dynamic_controls(v, traj, inputs, sample_dt=0.05)
    assert c.max_unattainable < 1e-9 * max(1.0, np.abs(c.wrench).max())

    def w(t):
        return dynamic_controls(v, traj, inputs, t=np.array([t])).wrench[0]

    sim = simulate(v, 6.0, wrench_function(w), dt=0.02, record_dt=6.0)
    end = traj.end_pose()
    np.testing.assert_allclose(sim.positions[-1], end[1], atol=1e-6)
    np.testing.assert_allclose(sim.rotations[-1], end[0], atol=1e-6)


def test_bluerov2_without_vertical_thrusters_only_yaws(rng):
    """Independent route: minimise the decoupling residual over unit twists of Y.

    The classification says only pure yaw is decoupling (this test first caught the
    classifier dropping it).  Minimisers must converge to ±X6, and twists kept away
    from the yaw axis must have a clearly nonzero residual."""
    from scipy.optimize import minimize

    rov = load_vehicle("bluerov2-heavy")
    res = decoupling_fields(rov, input_set(rov, failed=[5, 6, 7, 8]))
    assert [c.name for c in res.components] == ["pure yaw (X6)"]
    y = np.linalg.solve(rov.metric, res.inputs.basis)

    def unit(h):
        v = y @ h
        return v / np.linalg.norm(v)

    def f(h):
        return sum(res.residual(unit(h)).values())

    for _ in range(8):
        r = minimize(f, rng.normal(size=y.shape[1]), method="Nelder-Mead",
                     options={"xatol": 1e-10, "fatol": 1e-14, "maxiter": 3000})
        if r.fun < 1e-8:
            assert abs(abs(unit(r.x)[5]) - 1) < 1e-4
    # off the yaw axis (|v6| ≤ 0.9) the residual stays away from zero
    def g(h):
        v = unit(h)
        return f(h) + 10 * max(0.0, abs(v[5]) - 0.9)

    best = min(minimize(g, rng.normal(size=y.shape[1]), method="Nelder-Mead").fun
               for _ in range(8))
    assert best > 1e-4


def test_input_sets_store_zero_based_indices():
    """One index base inside Python: the seed's I3, I4, I5 (``axes=[3, 4, 5]`` at the
    boundary) are stored as 0-based axes, like the working thrusters."""
    import geoauv

    odin = geoauv.load_vehicle("odin")
    iset = input_set(odin, axes=[3, 4, 5])
    assert iset.axes == (2, 3, 4) and iset.coordinate_axes == (2, 3, 4)
    assert iset.label == "axes {3,4,5}"
    working = iset.working_thrusters(odin.thruster_matrix)
    by_thrusters = input_set(odin, thrusters=[k + 1 for k in working])
    assert by_thrusters.thrusters == working
    assert by_thrusters.coordinate_axes == (2, 3, 4)
    np.testing.assert_array_equal(iset.directions, np.eye(6)[:, [2, 3, 4]])


# ---------------------------------------------------------------------------
# the part of a wrench the inputs cannot give (docs/planning.md)
# ---------------------------------------------------------------------------
def _metric(vehicle):
    from geoauv.dynamics import parameters_of
    return np.asarray(parameters_of(vehicle).metric, dtype=float)


@pytest.mark.parametrize("failed", [[1, 3], [1, 2], [2, 4], [5, 6], [5, 8], [2], []])
def test_unattainable_projector_leaves_the_fixed_component_and_vanishes_on_the_span(failed):
    rov = load_vehicle("bluerov2-heavy")
    inputs = input_set(rov, failed=failed) if failed else input_set(axes=[1, 2, 3, 4, 5, 6])
    p = inputs.unattainable_projector(_metric(rov))
    n = inputs.annihilator
    rng = np.random.default_rng(len(failed))
    for w in rng.normal(size=(20, 6)):
        out = p @ w
        # what is left differs from w by a wrench the inputs give ...
        np.testing.assert_allclose(n.T @ out, n.T @ w, atol=1e-12)
        # ... and nothing is left of a wrench they give
    np.testing.assert_allclose(p @ inputs.basis, 0.0, atol=1e-12)
    np.testing.assert_allclose(p @ p, p, atol=1e-12)


def test_unattainable_projector_is_the_euclidean_one_for_the_seeds_coordinate_sets():
    odin = load_vehicle("odin")
    for axes in ([3, 4, 5], [3, 4], [1, 3, 5], [6]):
        inputs = input_set(odin, axes=axes)
        n = inputs.annihilator
        np.testing.assert_allclose(inputs.unattainable_projector(_metric(odin)), n @ n.T,
                                   atol=1e-12)


def test_a_dropped_surge_is_not_turned_into_yaw():
    """BlueROV2 Heavy without T1 and T3 at 18° roll, 26° pitch: the Euclidean projection
    leaves 0.108 N·m of yaw (0.18 rad/s²); the chosen part is the 0.43 N of surge
    (0.022 m/s²) and (almost) no yaw."""
    from geoauv.dynamics import parameters_of
    from geoauv.geometry.rotations import euler_deg_to_rotation
    rov = load_vehicle("bluerov2-heavy")
    params = parameters_of(rov)
    inputs = input_set(rov, failed=[1, 3])
    comp = -restoring_wrench(params, euler_deg_to_rotation([18.0, 26.1, 123.2])[None])[0]
    g_inv = np.linalg.inv(_metric(rov))
    n = inputs.annihilator
    euclid = g_inv @ (n @ n.T @ comp)
    chosen = g_inv @ (inputs.unattainable_projector(_metric(rov)) @ comp)
    assert abs(euclid[5]) == pytest.approx(0.181, abs=2e-3)
    assert abs(chosen[5]) < 1e-3
    assert abs(chosen[0]) == pytest.approx(0.0216, abs=5e-4)
    assert np.abs(inputs.unattainable_projector(_metric(rov)) @ comp)[0] == pytest.approx(
        abs(comp[0]), rel=1e-2)


def test_the_time_optimal_profile_drops_what_the_controls_drop():
    """One rule for the dropped potential wrench: the zonotope the time-optimal and
    few-switch schedules are built on drops the same part as the controls (a BlueROV2
    time-optimal plan without T2 and T4 asked 30.41 N of a 30.4 N thruster when the
    profile dropped the Euclidean part instead)."""
    from geoauv.actuation import Zonotope
    rov = load_vehicle("bluerov2-heavy")
    inputs = input_set(rov, failed=[2, 4])
    zon = Zonotope.from_inputs(rov, inputs)
    w = np.random.default_rng(3).normal(size=(5, 6))
    np.testing.assert_allclose(zon.dropped_part(w),
                               w @ inputs.unattainable_projector(_metric(rov)).T, atol=1e-12)
    bare = Zonotope(zon.generators, zon.lo, zon.hi)
    np.testing.assert_allclose(bare.dropped_part(w), bare.out_of_span(w), atol=1e-12)


def test_input_set_basis_is_kept_per_value_of_its_directions():
    """The span's basis and annihilator are computed once per value of the directions:
    the same arrays as a fresh set's, copies the caller may change, and recomputed when
    the directions are changed in place."""
    from geoauv.analysis.inputs import InputSet

    v = load_vehicle("bluerov2-heavy")
    s = input_set(v, failed=[5, 6])
    first = s.annihilator
    first[:] = 0.0                                   # a copy: the set is unchanged
    fresh = InputSet(s.directions.copy(), s.label, thrusters=s.thrusters)
    assert np.array_equal(s.annihilator, fresh.annihilator)
    assert np.array_equal(s.basis, fresh.basis) and s.rank == fresh.rank == 5
    s.directions[:, :] = np.eye(6)[:, :s.directions.shape[1]]
    assert s.rank == s.directions.shape[1] and s.annihilator.shape == (6, 0)
    assert s == InputSet(s.directions, s.label, thrusters=s.thrusters)
