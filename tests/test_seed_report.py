"""The seed comparison: claims transcribed for all 63 sets, verdicts, independent checks."""

from __future__ import annotations

import numpy as np
import pytest

from geoauv.errors import InputError
from geoauv.validation.seed_claims import (
    ALL_INPUT_SETS,
    SEED_CLAIMS,
    SEED_CLAIMS_SYMMETRIC,
    eq_5_45_heave_control,
)
from geoauv.validation.seed_report import (
    claims_for_metric,
    compare_with_seed,
    independent_check,
    notation_checks,
    render_markdown,
)

pytest.importorskip("sympy")

# metric (i) of docs/seed-comparison.md: kinetically unique, extra planes in {1,2,4,5}
G_I = np.diag([190.0, 196.0, 202.0, 5.0, 4.5, 4.75])
# metric (ii): every difference j_a - j_b reversed
G_II = np.diag([190.0, 196.0, 202.0, 4.5, 5.0, 4.75])
G_ODIN = np.diag([196.0, 196.0, 196.0, 4.7467, 4.7467, 4.7467])


@pytest.fixture(scope="module")
def comparisons():
    return {c.inputs: c for c in compare_with_seed(G_I, rng=np.random.default_rng(1),
                                                   n_samples=25)}


def test_seed_claims_cover_all_63_sets():
    assert len(ALL_INPUT_SETS) == 63
    for table in (SEED_CLAIMS, SEED_CLAIMS_SYMMETRIC):
        assert set(table) == set(ALL_INPUT_SETS)
        for s, claim in table.items():
            assert claim.families and claim.source
            for fam in claim.families + (claim.theorem_families or ()):
                assert fam and set(fam) <= set(s), (s, fam)
    # the two versions recorded where Theorem 5.2 and Appendix C disagree
    assert SEED_CLAIMS[(3, 4, 5)].families == ((3,), (4,), (5,))
    assert SEED_CLAIMS[(3, 4, 5)].theorem_families == ((3, 4, 5),)
    assert SEED_CLAIMS[(4, 5, 6)].families == ((4, 5, 6),)


def test_claims_for_metric_dispatch():
    assert claims_for_metric(G_I) is SEED_CLAIMS
    assert claims_for_metric(G_ODIN) is SEED_CLAIMS_SYMMETRIC
    with pytest.raises(InputError):
        claims_for_metric(np.diag([190.0, 190.0, 202.0, 5.0, 4.5, 4.75]))


def test_comparison_runs_for_all_63_sets(comparisons):
    assert set(comparisons) == set(ALL_INPUT_SETS)
    assert all(c.exact for c in comparisons.values())
    assert all("inconsistent" not in c.note for c in comparisons.values())
    assert comparisons[(1, 2, 3, 4, 5, 6)].agrees


def test_known_agreements(comparisons):
    pure = comparisons[(3, 4, 5)]
    assert pure.agrees and not pure.seed_too_much and not pure.seed_missing
    assert sorted(c.coordinate_support for c in pure.computed) == [(3,), (4,), (5,)]
    every = comparisons[(4, 5, 6)]
    assert every.agrees
    assert [c.coordinate_support for c in every.computed] == [(4, 5, 6)]
    # Theorem 5.2 Case 3.3's "every field" for {3,4,5} is refuted by sampling
    assert pure.theorem_agrees is False
    assert [f.family for f in pure.theorem_too_much] == [(3, 4, 5)]


def test_five_inputs_seed_misses_the_quadric(comparisons):
    c = comparisons[(1, 2, 3, 4, 5)]
    assert not c.agrees and not c.seed_too_much
    assert len(c.seed_missing) == 1
    (comp,) = c.computed
    assert comp.kind == "quadric" and comp.dimension == 4
    assert "12*v1*v2 - v4*v5 = 0" in comp.equations
    assert c.seed_missing[0].outside == c.seed_missing[0].samples
    # Theorem 5.2 Case 5.1 read literally also claims the three translations {1,2,3}
    assert (1, 2, 3) in [f.family for f in c.theorem_too_much]


def test_sign_dependent_planes(comparisons):
    assert not comparisons[(1, 2, 4, 5)].agrees
    assert comparisons[(2, 3, 5, 6)].agrees
    other = {c.inputs: c for c in compare_with_seed(
        G_II, rng=np.random.default_rng(2), n_samples=20,
        input_sets=[(1, 2, 4, 5), (2, 3, 5, 6)])}
    assert other[(1, 2, 4, 5)].agrees
    assert not other[(2, 3, 5, 6)].agrees
    assert len(other[(2, 3, 5, 6)].seed_missing) == 2


def test_independent_check_confirms_a_missed_field(comparisons):
    v = comparisons[(1, 2, 3, 4, 5)].seed_missing[0].example
    chk = independent_check(G_I, v, (1, 2, 3, 4, 5), dt=0.02)
    assert chk.decoupling
    assert chk.out_of_span_norm < 1e-9 * max(1.0, float(np.linalg.norm(chk.wrench)))
    assert np.linalg.norm(chk.wrench) > 1.0  # a genuine in-span wrench, not zero
    assert chk.status == "success"
    assert chk.max_position_error < 1e-6 and chk.max_rotation_error < 1e-6


def test_independent_check_refutes_a_wrongly_claimed_field(comparisons):
    v = comparisons[(3, 4, 5)].theorem_too_much[0].example
    chk = independent_check(G_I, v, (3, 4, 5), dt=0.02)
    assert not chk.decoupling
    assert chk.out_of_span_norm > 1.0  # N and N·m, for a unit twist
    assert chk.position_error + chk.rotation_error > 1e-2


def test_notation_checks_drag_sign_and_table_4_label():
    out = notation_checks(G_ODIN)
    assert out["connection_heave_coefficient"] == pytest.approx(115.0 / 196.0)
    assert out["inverse_dynamics_heave"] == pytest.approx(eq_5_45_heave_control(2.0))
    assert out["final_depth_plus"] == pytest.approx(2.5, abs=1e-6)
    assert abs(out["final_depth_minus"] - 2.5) > 0.5
    for row in notation_checks(G_I)["table_4"]:
        assert row["unit_basis"] == pytest.approx(row["printed"], rel=1e-12)
        assert abs(row["input_fields"]) < 0.1 * abs(row["printed"])


def test_render_markdown_side_by_side():
    rng = np.random.default_rng(3)
    sets = [(1, 2), (3, 4, 5), (1, 2, 3, 4, 5)]
    a = compare_with_seed(G_I, rng=rng, n_samples=5, input_sets=sets)
    b = compare_with_seed(G_II, rng=rng, n_samples=5, input_sets=sets)
    o = compare_with_seed(G_ODIN, rng=rng, n_samples=5, input_sets=sets)
    text = render_markdown([a, b], o, [("(i)", G_I), ("(ii)", G_II), ("ODIN", G_ODIN)])
    assert "| {3,4,5} | {3} ∪ {4} ∪ {5} |" in text
    assert "12·v1·v2 - v4·v5 = 0" in text and "12·v1·v2 + v4·v5 = 0" in text
    assert text.count("\n| {1,2,3,4,5}") == 2
    with pytest.raises(InputError):
        render_markdown([a, b], o, [("(i)", G_I)])
