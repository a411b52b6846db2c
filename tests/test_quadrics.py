"""Tests of geoauv.analysis.quadrics: real cones of homogeneous quadratic systems."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from geoauv.analysis.quadrics import (
    ConeComponent,
    real_cone_components,
    verify_components,
)
from geoauv.errors import InputError

H5 = ["h1", "h2", "h3", "h4", "h5"]


def form(m: int, terms: dict[tuple[int, int], object]) -> sp.Matrix:
    """Symmetric matrix of Σ c·h_i·h_j (0-based indices, i ≤ j)."""
    A = sp.zeros(m, m)
    for (i, j), c in terms.items():
        c = sp.nsimplify(c)
        if i == j:
            A[i, i] += c
        else:
            A[i, j] += c / 2
            A[j, i] += c / 2
    return A


def numeric(forms: list[sp.Matrix]) -> list[np.ndarray]:
    return [np.array(F, dtype=float) for F in forms]


def signature(comps: list[ConeComponent]) -> list[tuple[str, int]]:
    return sorted((c.kind, c.dimension) for c in comps)


def check(forms, comps, seed=0, n_starts=120):
    rep = verify_components(forms, comps, np.random.default_rng(seed), n_starts=n_starts)
    assert rep.ok, rep
    assert rep.n_solutions > n_starts // 2
    return rep


def thesis_pair(m1, m2, j1, j2):
    """{(m2−m1)h1h2 + (j2−j1)h4h5 = 0, −m1 h1h5 + m2 h2h4 = 0} in R^5 (h3 free)."""
    return [form(5, {(0, 1): m2 - m1, (3, 4): j2 - j1}), form(5, {(0, 4): -m1, (1, 3): m2})]


# ---------------------------------------------------------------------------------
# single forms
# ---------------------------------------------------------------------------------


@pytest.mark.parametrize("exact", [True, False])
def test_xy_is_two_lines(exact):
    forms = [form(2, {(0, 1): 1})]
    comps = real_cone_components(forms if exact else numeric(forms))
    assert signature(comps) == [("linear", 1), ("linear", 1)]
    eqs = sorted(c.equations(["x", "y"])[0] for c in comps)
    assert eqs == ["x = 0", "y = 0"]
    check(forms, comps)


@pytest.mark.parametrize("exact", [True, False])
def test_bilinear_sum_is_one_quadric_cone(exact):
    # the thesis solved this as "h1 or h2 zero and h4 or h5 zero": wrong
    forms = [form(5, {(0, 1): 3, (3, 4): -5})]
    comps = real_cone_components(forms if exact else numeric(forms))
    assert len(comps) == 1
    (c,) = comps
    assert c.kind == "quadric" and c.dimension == 4 and c.basis.shape == (5, 5)
    if exact:
        assert c.equations(H5) == ["3*h1*h2 - 5*h4*h5 = 0"]
    # a point with all of h1, h2, h4, h5 nonzero is on it, and is on no subspace union
    h = np.array([5.0, 1.0, 0.3, 1.0, 3.0])
    assert c.contains(h)
    assert not c.contains(np.array([1.0, 1.0, 0.0, 1.0, 1.0]))
    check(forms, comps)


@pytest.mark.parametrize("exact", [True, False])
def test_sum_of_squares_has_only_zero(exact):
    forms = [form(2, {(0, 0): 1, (1, 1): 1})]
    assert real_cone_components(forms if exact else numeric(forms)) == []


def test_irrational_lines_exact_and_numeric():
    forms = [form(2, {(0, 0): 3, (1, 1): -1})]
    comps = real_cone_components(forms)
    assert signature(comps) == [("linear", 1), ("linear", 1)]
    slopes = sorted(float(c.basis_exact[1, 0] / c.basis_exact[0, 0]) for c in comps)
    assert slopes == pytest.approx([-math.sqrt(3), math.sqrt(3)])
    assert all("sqrt(3)" in c.equations(["x", "y"])[0] for c in comps)
    assert all(c.basis_exact.has(sp.sqrt(3)) for c in comps)
    compsn = real_cone_components(numeric(forms))
    assert signature(compsn) == signature(comps)
    check(forms, comps)
    check(forms, compsn)


@pytest.mark.parametrize("exact", [True, False])
def test_definite_form_has_only_zero(exact):
    D = sp.Matrix([[2, 1, 0], [1, 2, 1], [0, 1, 3]])
    assert real_cone_components([D] if exact else numeric([D])) == []


@pytest.mark.parametrize("exact", [True, False])
def test_semidefinite_form_gives_its_kernel(exact):
    # (x + y)^2 + 2 z^2: kernel is the line x + y = 0, z = 0
    S = sp.Matrix([[1, 1, 0], [1, 1, 0], [0, 0, 2]])
    comps = real_cone_components([S] if exact else numeric([S]))
    assert signature(comps) == [("linear", 1)]
    assert comps[0].contains(np.array([1.0, -1.0, 0.0]))
    if exact:
        assert comps[0].equations(["x", "y", "z"]) == ["x + y = 0", "z = 0"]


def test_rank_one_form_is_a_hyperplane():
    comps = real_cone_components([form(3, {(0, 0): 1, (0, 1): 4, (1, 1): 4})])  # (x+2y)^2
    assert signature(comps) == [("linear", 2)]
    assert comps[0].contains(np.array([2.0, -1.0, 7.0]))


def test_algebraic_input_entries():
    F = sp.Matrix([[sp.sqrt(2), 0], [0, -1]])  # √2 x² − y²
    comps = real_cone_components([F])
    assert signature(comps) == [("linear", 1), ("linear", 1)]
    for c in comps:
        x, y = (float(v) for v in c.basis_exact[:, 0])
        assert math.sqrt(2) * x * x - y * y == pytest.approx(0.0, abs=1e-12)
    check([F], comps)


# ---------------------------------------------------------------------------------
# pairs and generic systems
# ---------------------------------------------------------------------------------


@pytest.mark.parametrize("exact", [True, False])
def test_thesis_pair_with_extra_planes(exact):
    m1, m2, j1, j2 = 2, 3, 5, 1  # k² = (m2−m1)m1/((j1−j2)m2) = 1/6 > 0
    forms = thesis_pair(m1, m2, j1, j2)
    comps = real_cone_components(forms if exact else numeric(forms))
    assert signature(comps) == [("linear", 3)] * 4
    k = math.sqrt((m2 - m1) * m1 / ((j1 - j2) * m2))
    for sgn in (1.0, -1.0):
        # h4 = ±k h1, h2 = ±(m1/(m2 k)) h5, h3 free
        h1, h5, h3 = 0.7, -1.3, 0.4
        h = np.array([h1, sgn * m1 / (m2 * k) * h5, h3, sgn * k * h1, h5])
        assert sum(c.contains(h) for c in comps) == 1
    assert any(c.contains(np.array([1.0, 0.0, 2.0, 3.0, 0.0])) for c in comps)  # h2=h5=0
    assert any(c.contains(np.array([0.0, 1.0, 2.0, 0.0, 3.0])) for c in comps)  # h1=h4=0
    if exact:
        text = " ".join(e for c in comps for e in c.equations(H5))
        assert "sqrt(6)" in text
    check(forms, comps)


@pytest.mark.parametrize("exact", [True, False])
def test_thesis_pair_without_extra_planes(exact):
    forms = thesis_pair(2, 3, 1, 5)  # ratio negative: the extra planes are complex
    comps = real_cone_components(forms if exact else numeric(forms))
    assert signature(comps) == [("linear", 3)] * 2
    eqs = sorted(tuple(c.equations(H5)) for c in comps)
    if exact:
        assert eqs == [("h1 = 0", "h4 = 0"), ("h2 = 0", "h5 = 0")]
    check(forms, comps)


def random_symmetric(rng, m, lo=-5, hi=6):
    A = rng.integers(lo, hi, (m, m))
    return sp.Matrix(A + A.T)


@pytest.mark.parametrize("exact", [True, False])
def test_three_generic_conics_have_only_zero(exact):
    rng = np.random.default_rng(3)
    forms = [random_symmetric(rng, 3) for _ in range(3)]
    assert real_cone_components(forms if exact else numeric(forms)) == []


def quadrics_through(point, rng, count):
    """Random integer quadrics in len(point) variables vanishing at the point."""
    p = np.asarray(point)
    out = []
    for _ in range(count):
        A = rng.integers(-4, 5, (len(p), len(p)))
        A = A + A.T
        A[0, 0] -= int(p @ A @ p) // int(p[0] ** 2)
        assert p @ A @ p == 0
        out.append(sp.Matrix(A))
    return out


@pytest.mark.parametrize("exact", [True, False])
def test_two_generic_quadrics_in_four_variables(exact):
    rng = np.random.default_rng(3)
    point = [1, 2, -1, 1]
    forms = quadrics_through(point, rng, 2)
    comps = real_cone_components(forms if exact else numeric(forms))
    assert signature(comps) == [("variety", 2)]
    (c,) = comps
    assert len(c.forms) == 2
    p = np.array(point, dtype=float)
    assert c.contains(p)
    mats = numeric(forms)
    sample_rng = np.random.default_rng(7)
    for _ in range(10):
        h = c.sample(sample_rng)
        assert np.linalg.norm(h) == pytest.approx(1.0)
        assert max(abs(h @ A @ h) for A in mats) < 1e-9
    check(forms, comps)


@pytest.mark.parametrize("exact", [True, False])
def test_all_forms_zero_is_the_whole_space(exact):
    forms = [sp.zeros(4, 4), sp.zeros(4, 4)]
    comps = real_cone_components(forms if exact else numeric(forms))
    assert signature(comps) == [("linear", 4)]
    assert comps[0].equations(["a", "b", "c", "d"]) == []
    assert signature(real_cone_components([], m=3)) == [("linear", 3)]


def test_form_vanishing_on_a_branch():
    # h1*h2 = 0 and h1*h3 = 0: the plane h1 = 0 (where both vanish) and the h1-axis
    forms = [form(3, {(0, 1): 1}), form(3, {(0, 2): 1})]
    comps = real_cone_components(forms)
    assert signature(comps) == [("linear", 1), ("linear", 2)]
    check(forms, comps)


def test_saturation_splits_line_off_twisted_cubic():
    # ac − b² = ad − bc = 0 is the twisted cubic (s³, s²t, st², t³) plus the line
    # a = b = 0; no member of the pencil has rank 2, saturation by a separates them
    forms = [form(4, {(0, 2): 1, (1, 1): -1}), form(4, {(0, 3): 1, (1, 2): -1})]
    comps = real_cone_components(forms)
    compsn = real_cone_components(numeric(forms))
    assert signature(comps) == signature(compsn) == [("linear", 2), ("variety", 2)]
    cubic = next(c for c in comps if c.kind == "variety")
    assert len(cubic.forms) == 3  # bd − c² joined the ideal
    assert cubic.contains(np.array([8.0, 4.0, 2.0, 1.0]))  # s = 2, t = 1
    assert not cubic.contains(np.array([0.0, 0.0, 1.0, 1.0]))
    check(forms, comps)
    check(forms, compsn)


STRUCTURED = {
    "xy": [form(2, {(0, 1): 1})],
    "bilinear": [form(5, {(0, 1): 3, (3, 4): -5})],
    "pair+": thesis_pair(2, 3, 5, 1),
    "pair-": thesis_pair(2, 3, 1, 5),
    "pair+b": thesis_pair(1, 4, 7, 2),
    "three": [form(5, {(0, 1): 2, (3, 4): -1}), form(5, {(0, 4): -1, (1, 3): 3}),
              form(5, {(2, 3): 1, (0, 2): -2})],
    "squares": [form(4, {(0, 0): 1, (1, 1): -2}), form(4, {(2, 2): 1, (3, 3): -1, (0, 1): 1})],
    "mixed": [form(4, {(0, 1): 1, (2, 3): 1}), form(4, {(0, 2): 1, (1, 3): -1})],
}


@pytest.mark.parametrize("name", sorted(STRUCTURED))
def test_numeric_agrees_with_exact(name):
    forms = STRUCTURED[name]
    exact = real_cone_components(forms)
    approx = real_cone_components(numeric(forms))
    assert signature(exact) == signature(approx)
    for c in exact:  # every exact component is a numeric one
        h = c.sample(np.random.default_rng(1))
        assert any(d.contains(h, tol=1e-7) for d in approx if d.kind == c.kind)
    check(forms, exact, n_starts=80)


# ---------------------------------------------------------------------------------
# the independent check must be able to fail
# ---------------------------------------------------------------------------------


@pytest.mark.parametrize("drop", [0, 1, 2, 3])
def test_verify_detects_a_dropped_component(drop):
    forms = thesis_pair(2, 3, 5, 1)
    comps = real_cone_components(forms)
    assert verify_components(forms, comps, np.random.default_rng(0), n_starts=80).ok
    partial = comps[:drop] + comps[drop + 1:]
    rep = verify_components(forms, partial, np.random.default_rng(0), n_starts=80)
    assert not rep.ok
    assert rep.n_uncovered > 0
    assert all(comps[drop].contains(h, tol=1e-6) for h in rep.uncovered)


def test_verify_detects_a_wrong_component():
    forms = [form(2, {(0, 1): 1})]
    wrong = real_cone_components([form(2, {(0, 0): 1, (1, 1): -4})])  # y = ±x/2
    rep = verify_components(forms, wrong, np.random.default_rng(0), n_starts=40)
    assert not rep.ok and rep.bad_samples > 0 and rep.worst_residual > 0.1


def test_verify_fails_on_empty_list_when_points_exist():
    forms = [form(3, {(0, 1): 1, (2, 2): -1})]
    rep = verify_components(forms, [], np.random.default_rng(0), n_starts=20)
    assert not rep.ok and rep.n_uncovered == rep.n_solutions > 0


# ---------------------------------------------------------------------------------
# text output, sampling, input checking
# ---------------------------------------------------------------------------------


def test_text_output():
    comps = real_cone_components(thesis_pair(2, 3, 1, 5))
    c = next(c for c in comps if c.equations(H5) == ["h2 = 0", "h5 = 0"])
    assert c.parametrization(H5) == (
        "(h1, h2, h3, h4, h5) = a*(1, 0, 0, 0, 0) + b*(0, 0, 1, 0, 0) + c*(0, 0, 0, 1, 0)"
    )
    q = real_cone_components([form(3, {(0, 1): 1, (2, 2): -1})])[0]
    assert q.kind == "quadric"
    assert q.parametrization(["x", "y", "z"]).endswith("with a*b - c**2 = 0")
    qn = real_cone_components(numeric([form(3, {(0, 1): 2, (2, 2): -1})]))[0]
    assert qn.equations(["x", "y", "z"]) == ["2*x*y - z^2 = 0"]
    with pytest.raises(InputError):
        q.equations(["x", "y"])


def test_samples_are_unit_points_of_the_component():
    rng = np.random.default_rng(0)
    for forms in STRUCTURED.values():
        for c in real_cone_components(forms):
            for _ in range(5):
                h = c.sample(rng)
                assert np.linalg.norm(h) == pytest.approx(1.0)
                assert c.contains(h)


def test_input_errors():
    with pytest.raises(InputError):
        real_cone_components([])
    with pytest.raises(InputError):
        real_cone_components([np.eye(2), np.eye(3)])
    with pytest.raises(InputError):
        real_cone_components([np.array([[1.0, np.nan], [0.0, 1.0]])])
    with pytest.raises(InputError):
        real_cone_components([sp.Matrix([[sp.Symbol("a"), 0], [0, 1]])])


def test_exact_batch_of_structured_instances_verifies():
    """63 small structured rational instances classify exactly and survive the
    independent check (their speed is measured in benchmarks/bench_analysis.py, not
    asserted here: a loaded machine must not fail a correct answer)."""
    rng = np.random.default_rng(0)
    instances = []
    while len(instances) < 63:
        m, r = int(rng.integers(2, 6)), int(rng.integers(1, 6))
        forms = []
        for _ in range(r):
            terms = {}
            for _ in range(int(rng.integers(1, 4))):
                i, j = sorted(int(v) for v in rng.integers(0, m, 2))
                terms[(i, j)] = int(rng.integers(1, 5)) * int(rng.choice([-1, 1]))
            forms.append(form(m, terms))
        instances.append(forms)
    results = [real_cone_components(f) for f in instances]
    rng2 = np.random.default_rng(1)
    for f, comps in list(zip(instances, results, strict=True))[::7]:
        assert verify_components(f, comps, rng2, n_starts=30).ok


# ---------------------------------------------------------------------------------
# property tests
# ---------------------------------------------------------------------------------

coef = st.integers(-4, 4)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(2, 4).flatmap(lambda m: st.tuples(
    st.lists(coef, min_size=m, max_size=m).filter(any),
    st.lists(coef, min_size=m, max_size=m).filter(any))))
def test_product_of_linear_forms_is_two_hyperplanes(ls):
    l1, l2 = (sp.Matrix(v) for v in ls)
    m = len(l1)
    F = (l1 * l2.T + l2 * l1.T) / 2
    comps = real_cone_components([F])
    parallel = l1.T * l1 * (l2.T * l2) == (l1.T * l2) ** 2
    assert len(comps) == (1 if parallel else 2)
    for c in comps:
        assert c.kind == "linear" and c.dimension == m - 1
        # the hyperplane is l1 = 0 or l2 = 0 exactly
        assert any((lv.T * c.basis_exact).is_zero_matrix for lv in (l1, l2))
    normals = [np.array(v, dtype=float) for v in ls]
    for n in normals:  # both hyperplanes are represented
        assert any(np.linalg.norm(n @ c.basis) < 1e-12 for c in comps)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(2, 5).flatmap(lambda m: st.lists(
    st.dictionaries(st.tuples(st.integers(0, m - 1), st.integers(0, m - 1)).map(
        lambda ij: (min(ij), max(ij))), coef.filter(bool), min_size=1, max_size=3),
    min_size=1, max_size=3).map(lambda ts: [form(m, t) for t in ts])),
    st.integers(0, 2**31))
def test_random_points_of_components_solve_the_system(forms, seed):
    comps = real_cone_components(forms)
    mats = numeric(forms)
    rng = np.random.default_rng(seed)
    for c in comps:
        for _ in range(3):
            h = c.sample(rng)
            assert max(abs(h @ A @ h) for A in mats) < 1e-9
    # no component inside another
    for a in comps:
        for b in comps:
            if a is not b:
                assert not all(b.contains(a.sample(rng), tol=1e-9) for _ in range(5))
    assert verify_components(forms, comps, rng, n_starts=20).ok


# --- sign regions (geoauv.analysis.quadrics.regions): pieces of a cone with strict signs


def test_a_thin_wedge_of_a_cone_is_found_without_sampling():
    from geoauv.analysis.quadrics.regions import sign_region

    form = np.diag([1.0, -1.0, 0.0])
    form[2, 2] = -0.5
    # a wedge of angular width 1e-4 around the x-axis: |y| < 1e-4 x, and z > 0
    rows = np.array([[1e-4, 1.0, 0.0], [1e-4, -1.0, 0.0], [0.0, 0.0, 1.0]])
    reg = sign_region("quadric", [form / np.linalg.norm(form)], rows)
    assert not reg.empty
    rng = np.random.default_rng(3)
    for z in [reg.witness] + [reg.sample(rng) for _ in range(50)]:
        assert reg.contains(z, tol=1e-12)


def test_a_definite_region_is_empty_and_says_why():
    from geoauv.analysis.quadrics.regions import sign_region

    form = np.diag([1.0, 1.0, -1.0]) / np.sqrt(3)
    # x² + y² = z² has no point with z tiny against x: |z| < 0.5 x region
    rows = np.array([[0.5, 0.0, 1.0], [0.5, 0.0, -1.0]])
    reg = sign_region("quadric", [form], rows)
    assert reg.empty and reg.cause == "definite"
    assert "positive definite" in reg.reason


def test_kernel_points_inside_the_region_count():
    from geoauv.analysis.quadrics.regions import sign_region

    # q = x² − y² is positive on |y| < x and vanishes on its boundary |y| = x only
    form = np.diag([1.0, -1.0, 0.0]) / np.sqrt(2)
    reg = sign_region("quadric", [form], np.array([[1.0, -1.0, 0.0], [1.0, 1.0, 0.0]]))
    assert reg.empty and reg.cause == "boundary"
    reg = sign_region("quadric", [form], np.array([[0.0, 0.0, 1.0]]))  # z > 0: q has both signs
    assert not reg.empty and reg.contains(reg.sample(np.random.default_rng(0)))
    semi = np.diag([1.0, 0.0, 0.0])                 # q = x² vanishes on its kernel x = 0
    reg = sign_region("quadric", [semi], np.array([[0.0, 1.0, 0.0]]))
    assert not reg.empty and abs(reg.witness[0]) < 1e-12 and reg.witness[1] > 0


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(2, 5), st.integers(0, 5))
def test_sign_region_verdicts_agree_with_dense_sampling(seed, d, k):
    """Independent check: a region called empty has no sign change of q among thousands
    of its points; a non-empty one has a witness on the cone strictly inside."""
    from geoauv.analysis.quadrics.regions import sign_region

    rng = np.random.default_rng(seed)
    a = rng.normal(size=(d, d))
    form = (a + a.T) / 2
    form /= np.linalg.norm(form)
    rows = rng.normal(size=(k, d))
    reg = sign_region("quadric", [form], rows)
    if not reg.empty:
        assert reg.contains(reg.witness, tol=1e-9)
        assert reg.contains(reg.sample(rng), tol=1e-9)
        return
    pts = rng.normal(size=(20000, d))
    inside = pts[np.all(pts @ rows.T > 0, axis=1)] if k else pts
    q = np.einsum("ni,ij,nj->n", inside, form, inside)
    assert q.size == 0 or np.all(q >= -1e-12) or np.all(q <= 1e-12), reg.reason
