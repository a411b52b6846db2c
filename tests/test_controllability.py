"""Controllability verdicts: the second-order test against dense sampling, full-rank
input sets, and the products' bookkeeping."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from geoauv import load_vehicle
from geoauv.analysis import controllability, input_set
from geoauv.analysis.controllable import _input_basis, _second_order_definite
from geoauv.geometry.connection import symmetric_product

from conftest import random_spd


def _dense_max_min_eig(metric, inputs, n=20000, seed=1):
    """max over λ ∈ ann(Y) on the unit sphere of λ_min(λ(⟨u : u⟩) on Y), by dense sampling:
    the definition, evaluated without the solver's shortcuts."""
    fields, _ = _input_basis(inputs, metric)
    ys = np.column_stack(fields)
    m = ys.shape[1]
    n_dirs = inputs.annihilator
    forms = np.array([[[0.5 * (metric @ col) @ symmetric_product(metric, ys[:, i], ys[:, j])
                        for j in range(m)] for i in range(m)] for col in n_dirs.T])
    lam = np.random.default_rng(seed).normal(size=(n, forms.shape[0]))
    lam /= np.linalg.norm(lam, axis=1)[:, None]
    return float(np.linalg.eigvalsh(np.tensordot(lam, forms, 1))[:, 0].max()) / float(
        np.abs(forms).max())


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(1, 3))
def test_second_order_definiteness_agrees_with_dense_sampling(seed, m):
    rng = np.random.default_rng(seed)
    metric = random_spd(rng)
    inputs = input_set(directions=rng.normal(size=(6, m)))
    dense = _dense_max_min_eig(metric, inputs)
    fields, _ = _input_basis(inputs, metric)
    flag = _second_order_definite(metric, fields, inputs)
    if dense > 1e-3:
        assert flag
    if not flag:
        assert dense < 1e-6


def test_full_rank_inputs_are_stlcc_with_every_bad_product_neutralised():
    v = load_vehicle("bluerov2-heavy")
    rep = controllability(v.metric, input_set(v, failed=[1]))
    assert rep.accessible and rep.stlcc_sufficient and not rep.second_order_definite
    assert rep.bad_products and all(b.neutralised for b in rep.bad_products)
    assert {b.degree for b in rep.bad_products} == {2, 4}


def test_a_single_coupled_input_is_second_order_definite():
    """One input field Y with ⟨Y : Y⟩ outside span Y: λ(⟨Y : Y⟩) is a nonzero 1×1 form."""
    rng = np.random.default_rng(4)
    metric = random_spd(rng)
    inputs = input_set(directions=np.array([[1.0, 0, 0, 0, 1.0, 0]]).T)
    rep = controllability(metric, inputs)
    assert rep.second_order_definite and rep.stlcc_verdict.startswith("no")
