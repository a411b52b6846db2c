"""Exact decoupling analysis only on exact data; exact and numeric modes name the same
components; exact components have well-conditioned float bases (issue 24)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from geoauv import load_vehicle
from geoauv.analysis import decoupling_fields
from geoauv.cli import main
from geoauv.errors import InputError
from geoauv.geometry.arithmetic import exact_number

pytest.importorskip("sympy")

RATIONAL_BLUEROV2 = (Path(__file__).resolve().parents[1] / "examples" / "vehicles"
                     / "bluerov2-heavy-rational.toml")


def _hat(r):
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def coupled_metric(mass=90.0, r_g=(0.03, -0.02, 0.05), inertia=(5.0, 6.0, 7.0)):
    """The synthetic metric with full CG coupling, as exact short decimals."""
    rg = _hat(np.array(r_g))
    g = np.block([[mass * np.eye(3), -mass * rg], [mass * rg, np.diag(inertia) - mass * rg @ rg]])
    g = np.round(g, 9)
    return (g + g.T) / 2


def _without(vehicle, failed):
    return vehicle.thruster_matrix[:, [k for k in range(vehicle.n_thrusters)
                                       if k + 1 not in failed]]


def test_exact_number_reads_roundings_of_simple_numbers():
    import sympy

    assert exact_number(4.7467) == sympy.Rational(47467, 10000)
    assert exact_number(0.05399999999999999) == sympy.Rational(27, 500)
    assert exact_number(123.80224260958205) == sympy.Rational(121450, 981)  # 1214.5 N / 9.81
    assert exact_number(0.7071067811865475) == sympy.sqrt(2) / 2
    assert exact_number(0.7071067811865475, "rational") is None
    assert exact_number(1.0 / 3.0, "decimal") is None
    assert exact_number(0.1564063937755192) is None  # 0.156 m turned by 5.05 rad


def test_forced_exact_mode_refuses_float_data_it_would_misread():
    """The preset's positions are cos/sin values: read as decimals they break the
    structure (issue 24: 'exact' listed a spurious cone and missed fields)."""
    vehicle = load_vehicle("bluerov2-heavy")
    with pytest.raises(InputError, match="exact data") as info:
        decoupling_fields(vehicle, _without(vehicle, (1, 4)), exact=True)
    assert "\n" not in str(info.value)
    numeric = decoupling_fields(vehicle, _without(vehicle, (1, 4)))
    assert not numeric.exact  # the default stays numeric for these data


def test_cli_forced_exact_on_float_data_exits_2_with_one_line(capsys):
    code = main(["analyze", "bluerov2-heavy", "--failed", "1,5,6", "--exact", "yes"])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "exact data" in err and "T7" in err


def test_forced_exact_mode_reads_a_rational_layout_exactly():
    """Directions stored as roundings of (1, -1, 0)/sqrt 2: exact mode reads the exact
    layout and agrees with numeric mode."""
    vehicle = load_vehicle(str(RATIONAL_BLUEROV2))
    for failed in ((1, 4), (2, 3), (1, 2)):
        inputs = _without(vehicle, failed)
        exact = decoupling_fields(vehicle, inputs, exact=True)
        numeric = decoupling_fields(vehicle, inputs, exact=False)
        assert exact.exact
        assert (sorted((c.kind, c.dimension) for c in exact.components)
                == sorted((c.kind, c.dimension) for c in numeric.components)), failed


def odin_at_centre_of_buoyancy():
    """ODIN's metric with the body origin moved to the centre of buoyancy: G_B = Hᵀ G H,
    H = [[I, r̂_B], [0, I]] (ν_O = ν_B + r_B × ω)."""
    odin = load_vehicle("odin")
    h = np.eye(6)
    h[:3, 3:] = _hat(np.asarray(odin.cb))
    g = h.T @ odin.metric @ h
    return (g + g.T) / 2


def test_odin_at_the_centre_of_buoyancy_is_exact_data():
    g = odin_at_centre_of_buoyancy()
    assert g[0, 4] == pytest.approx(196 * 0.007) and g[3, 3] == pytest.approx(4.756304)
    exact = decoupling_fields(g, [1, 2, 4, 5])
    numeric = decoupling_fields(g, [1, 2, 4, 5], exact=False)
    assert exact.exact
    assert (sorted((c.kind, c.dimension) for c in exact.components)
            == sorted((c.kind, c.dimension) for c in numeric.components))


def test_exact_mode_splits_lines_conjugate_over_a_cubic_field(rng):
    """m = 90, r_G = (0.03, -0.02, 0.05), inputs {1,2,3}: three real lines, one
    'intersection of quadrics' before; now the same three lines as numeric mode."""
    g = coupled_metric()
    exact = decoupling_fields(g, [1, 2, 3])
    numeric = decoupling_fields(g, [1, 2, 3], exact=False)
    assert exact.exact
    assert [(c.kind, c.dimension) for c in exact.components] == [("linear", 1)] * 3
    assert len(numeric.components) == 3
    for c in exact.components:
        assert sum(n.contains(c.span[:, 0], tol=1e-9) for n in numeric.components) == 1
        for _ in range(5):
            assert exact.is_decoupling(c.sample(rng), tol=1e-12)
        assert c.cone.orbit is not None and c.cone.orbit.n_real == 3


@pytest.mark.parametrize("axes", [(2, 3, 4), (1, 2, 6)])
def test_exact_components_have_well_conditioned_float_bases(axes, rng):
    """Exact bases pivot by size: condition ~1.4 like numeric mode (1.4e4 before), so
    samples solve the equations to rounding."""
    g = coupled_metric()
    exact = decoupling_fields(g, list(axes))
    assert exact.exact and exact.components
    for c in exact.components:
        assert np.linalg.cond(c.to_twist) < 10.0
        for _ in range(5):
            assert exact.is_decoupling(c.sample(rng), tol=1e-13)
