"""Every single and double thruster failure of both presets: the analysis answers, every
component has points the planner can use, and the answer is complete by an independent
route (issue 19, item 1).

The independent route: points of the decoupling set are found directly, by
Levenberg–Marquardt on the decoupling condition itself (the steady-motion wrench outside
the input span, :meth:`DecouplingResult.residual`) over the whole input distribution —
no sign patterns, no quadric decomposition — and each must lie on a listed component.
"""

from __future__ import annotations

import functools
import itertools
import json

import numpy as np
import pytest

from geoauv import load_vehicle
from geoauv.analysis import decoupling_fields, input_set
from geoauv.analysis.decoupling import _pattern_allowed
from geoauv.geometry.connection import steady_motion_wrench
from geoauv.planning.planner import component_parametrisations, free_field_family

PRESETS = ("odin", "bluerov2-heavy")


def _cases() -> list[tuple[str, tuple[int, ...]]]:
    out = []
    for name in PRESETS:
        n = load_vehicle(name).n_thrusters
        out += [(name, ())] + [(name, (i,)) for i in range(1, n + 1)]
        out += [(name, f) for f in itertools.combinations(range(1, n + 1), 2)]
    return out


CASES = _cases()


@functools.cache
def _analysis(name: str, failed: tuple[int, ...]):
    v = load_vehicle(name)
    return decoupling_fields(v, input_set(v, failed=list(failed)))


def test_the_case_list_is_every_single_and_double_failure():
    assert len(CASES) == 2 * (1 + 8 + 28)


@pytest.mark.parametrize(("name", "failed"), CASES, ids=[f"{n}-{'+'.join(map(str, f)) or 'intact'}"
                                                         for n, f in CASES])
def test_every_component_has_deterministic_points_and_a_family(name, failed):
    res = _analysis(name, failed)
    assert res.components, "every preset keeps some kinematic motion"
    rng = np.random.default_rng(sum(failed) + 17)
    for comp in res.components:
        for v in [comp.witness] + [comp.sample(rng) for _ in range(6)]:
            assert abs(np.linalg.norm(v) - 1) < 1e-12
            assert res.is_decoupling(v, tol=1e-7), (comp.name, res.residual(v))
            assert comp.contains(v, tol=1e-7), comp.name
            if comp.signs is not None:
                assert _pattern_allowed(v, comp.signs), (comp.name, v)
    # the witness is a construction, not a draw: the same on every call
    again = decoupling_fields(load_vehicle(name), input_set(load_vehicle(name),
                                                            failed=list(failed)))
    assert [c.name for c in again.components] == [c.name for c in res.components]
    assert all(np.array_equal(a.witness, b.witness)
               for a, b in zip(again.components, res.components, strict=True))
    families = component_parametrisations(res, np.random.default_rng(0))
    assert families, "the planner gets at least one family"
    json.dumps(res.to_json())


def _decoupling_points(res, rng, starts: int) -> list[np.ndarray]:
    """Unit twists V of the input distribution (with D_L V in W) that satisfy the
    decoupling condition Nᵀ σ(V) = 0, σ(V) = G∇_V V + D∘V∘|V|, found by Gauss–Newton
    from random starts (finite-difference Jacobians, all evaluations batched)."""
    fam = free_field_family(res)
    assert fam is not None
    y, nt = fam.matrix, res.inputs.annihilator.T
    scale = float(np.abs(res.metric).max())

    def fun(hs):                                     # (k, m) -> (k, nc + 1)
        v = hs @ y.T
        sigma = steady_motion_wrench(res.metric, v, drag=res.drag)
        return np.hstack([sigma @ nt.T / scale, (np.sum(v * v, axis=1) - 1.0)[:, None]])

    m = y.shape[1]
    pts = []
    for _ in range(starts):
        h = rng.normal(size=m)
        h /= np.linalg.norm(y @ h)
        for _ in range(60):
            step = 1e-7
            f = fun(np.vstack([h, h + step * np.eye(m)]))
            r, jac = f[0], (f[1:] - f[0]).T / step
            if np.linalg.norm(r) < 1e-13:
                break
            h = h - np.linalg.lstsq(jac, r, rcond=None)[0]
        v = y @ h
        v = v / np.linalg.norm(v)
        if res.is_decoupling(v, tol=1e-9):
            pts.append(v)
    return pts


DRAG_CASES = [(n, f) for n, f in CASES if len(f) == 2]


@pytest.mark.slow
@pytest.mark.parametrize(("name", "failed"), DRAG_CASES,
                         ids=[f"{n}-{'+'.join(map(str, f))}" for n, f in DRAG_CASES])
def test_points_found_directly_lie_on_listed_components(name, failed):
    res = _analysis(name, failed)
    if res.inputs.annihilator.shape[1] == 0 or free_field_family(res) is None:
        pytest.skip("every field of the distribution is decoupling")
    pts = _decoupling_points(res, np.random.default_rng(len(failed) * 31 + failed[0]), 40)
    assert len(pts) >= 5, "the direct search finds points"
    for v in pts:
        on = [c.name for c in res.components if c.contains(v, tol=1e-6)]
        assert on, (f"missed: V = {np.round(v, 6)} is decoupling (residual "
                    f"{res.residual(v)}) but on no listed component")
