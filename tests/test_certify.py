"""The exact certificate of a decoupling classification (issue 24): it certifies
geoauv's answers, rejects an incomplete and a spurious one, and its JSON re-checks."""

from __future__ import annotations

import dataclasses
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from geoauv import load_vehicle
from geoauv.analysis import decoupling_fields
from geoauv.analysis.certify import certify
from geoauv.analysis.quadrics import ConeComponent
from geoauv.cli import main

sympy = pytest.importorskip("sympy")

RATIONAL_BLUEROV2 = (Path(__file__).resolve().parents[1] / "examples" / "vehicles"
                     / "bluerov2-heavy-rational.toml")


def _hat(r):
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def _odin_at_cb():
    odin = load_vehicle("odin")
    h = np.eye(6)
    h[:3, 3:] = _hat(np.asarray(odin.cb))
    g = h.T @ odin.metric @ h
    return (g + g.T) / 2


def _bogus_line(result):
    """A line of the input distribution that is not decoupling, dressed as a component."""
    c0 = result.components[0]
    m = c0.cone.ambient_dimension
    b = np.zeros((m, 1))
    b[0, 0] = b[1, 0] = 1.0
    cone = ConeComponent("linear", b, (), 1, True, sympy.Matrix(b.astype(int)))
    twist = c0.to_twist @ b
    return dataclasses.replace(c0, _cone=cone, span=twist / np.linalg.norm(twist),
                               name="bogus line")


@pytest.mark.parametrize("metric, axes", [("odin", [3, 4, 5]), ("odin", [1, 2, 4, 5]),
                                          ("cb", [1, 3, 4, 6]), ("cb", [2, 4, 6])])
def test_geoauvs_answers_are_certified(metric, axes):
    g = load_vehicle("odin") if metric == "odin" else _odin_at_cb()
    result = decoupling_fields(g, axes, certify=True)
    cert = result.certificate
    assert cert.status == "certified" and cert.sound and cert.complete, cert.reasons
    assert cert.summary().startswith("certified complete")


def test_the_certificate_rejects_an_answer_with_a_component_removed():
    result = decoupling_fields(load_vehicle("odin"), [3, 4, 5], certify=True)
    assert result.certificate.certified and len(result.components) == 2
    for k in range(2):
        cert = certify(result, result.components[:k] + result.components[k + 1:])
        assert cert.status == "not certified" and cert.sound and not cert.complete
        assert any("incomplete" in r for r in cert.reasons)


def test_the_certificate_rejects_a_spurious_component():
    result = decoupling_fields(load_vehicle("odin"), [3, 4, 5])
    bogus = _bogus_line(result)
    assert not result.is_decoupling(bogus.span[:, 0])
    cert = certify(result, [*result.components, bogus])
    assert cert.status == "not certified" and not cert.sound and cert.complete
    assert any("unsound" in r and "component 3 (bogus line)" in r for r in cert.reasons)


def test_drag_sign_patterns_are_certified_and_a_missing_piece_is_found():
    """BlueROV2 (rational layout) without T1, T2: drag acts outside the inputs on sway
    and yaw; nine sign patterns, each certified; without one component some pattern
    has real decoupling fields left over."""
    vehicle = load_vehicle(str(RATIONAL_BLUEROV2))
    inputs = vehicle.thruster_matrix[:, 2:]
    result = decoupling_fields(vehicle, inputs, certify=True)
    assert result.drag_relevant == (1, 5)
    assert result.certificate.certified, result.certificate.reasons
    assert len(result.certificate.patterns) == 9
    for k in range(len(result.components)):
        cert = certify(result, result.components[:k] + result.components[k + 1:])
        assert not cert.complete, k


def test_lines_of_a_conjugate_orbit_are_certified_together():
    from test_exact_mode import coupled_metric

    result = decoupling_fields(coupled_metric(), [1, 2, 3], certify=True)
    assert result.certificate.certified, result.certificate.reasons
    cert = certify(result, result.components[1:])
    assert not cert.complete and any("2 of its 3 real lines" in r for r in cert.reasons)


def test_the_json_certificate_re_checks_with_plain_sympy():
    """A third party's check of the soundness half, from the JSON alone: every generator
    of the decoupling ideal lies in each component's ideal (restricted generators are
    the stated combinations of the component's quadrics)."""
    result = decoupling_fields(_odin_at_cb(), [1, 3, 4, 6], certify=True)
    data = json.loads(json.dumps(result.to_json()))["certificate"]
    assert data["status"] == "certified"
    for pattern in data["patterns"]:
        gens = sympy.symbols(pattern["variables"])
        ideal = [sympy.sympify(p) for p in pattern["ideal"]]
        for comp in pattern["components"]:
            basis = sympy.groebner([sympy.sympify(p) for p in comp["ideal"]], *gens,
                                   order="grevlex", domain=sympy.QQ)
            for q in ideal:
                assert basis.reduce(q)[1] == 0
        assert pattern["completeness"]["step"] in ("split", "inside component", "unit ideal",
                                                   "only zero", "restrict")


def test_cli_certify(capsys):
    code = main(["analyze", "odin", "--axes", "1,2,4,5", "--certify", "--json"])
    out, err = capsys.readouterr()
    assert code == 0 and err == ""
    assert json.loads(out)["decoupling"]["certificate"]["status"] == "certified"
    code = main(["analyze", "odin", "--axes", "3,4,5", "--certify"])
    out, _ = capsys.readouterr()
    assert code == 0 and "certificate: certified complete" in out


def test_cli_certify_refuses_float_data_and_a_missing_extra(capsys, monkeypatch):
    code = main(["analyze", "bluerov2-heavy", "--failed", "1", "--certify"])
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and err.count("\n") == 1 and "exact data" in err
    code = main(["analyze", "odin", "--axes", "3,4,5", "--certify", "--exact", "no"])
    assert code == 2
    capsys.readouterr()
    monkeypatch.setitem(sys.modules, "sympy", None)
    code = main(["analyze", "odin", "--axes", "3,4,5", "--certify"])
    out, err = capsys.readouterr()
    assert code == 2 and "geoauv[exact]" in err and err.count("\n") == 1


def test_a_thin_orthant_piece_of_a_quadric_cone_is_kept():
    """With drag, a quadric cone counts where the drag-relevant speeds have the pattern's
    signs.  Rejection sampling of the cone missed this thin piece (BlueROV2 rational
    layout without T5, T6, pattern surge -, sway -, heave -, roll +, pitch -; found by
    the certificate, which listed it as decoupling fields on no component); the sign
    regions decide it by construction."""
    from geoauv.analysis.quadrics.regions import sign_region

    twist = np.array([[-3.4147702876771144, 0.0, 0.68699012451696007, 0.0],
                      [469.35454046082810, -0.25617618531408681, -197.69082029436129, 0.0],
                      [1.0, 0, 0, 0], [0, 1.0, 0, 0], [0, 0, 1.0, 0], [0, 0, 0, 1.0]])
    form = np.array([
        [1.0, -6.1837358097063373e-02, -4.1638165499669583e-01, 4.3243667405937186e-02],
        [-6.1837358097063373e-02, 6.6924236876024287e-05, 2.6046011642371344e-02,
         -3.1119215145825463e-05],
        [-4.1638165499669583e-01, 2.6046011642371344e-02, 1.7453904424084254e-01,
         -1.8213986276777554e-02],
        [4.3243667405937186e-02, -3.1119215145825463e-05, -1.8213986276777554e-02, 0.0]])
    pattern = {0: -1, 1: -1, 2: -1, 3: 1, 4: -1}
    rows = np.array([s * twist[j] for j, s in pattern.items()])
    region = sign_region("quadric", (form / np.linalg.norm(form),), rows)
    assert not region.empty
    x = region.witness
    assert np.all(rows @ x > 0) and abs(x @ form @ x) <= 1e-9


def test_sign_on_cone_proves_a_sign_or_finds_a_zero():
    from geoauv.analysis._orthants import sign_on_cone
    from geoauv.analysis.quadrics._backends import _ExactBackend

    qq = sympy.QQ
    exact = _ExactBackend()

    def rows(m):
        return [[qq(x) for x in row] for row in m]

    # x0² + x1² − x2² on {x2 > 0, x0 > 3 x2}: positive there
    form = rows([[1, 0, 0], [0, 1, 0], [0, 0, -1]])
    kind, pieces = sign_on_cone(qq, form, rows([[0, 0, 1], [1, 0, -3]]), exact)
    assert kind == "positive" and pieces
    # x0 x1 − x2² (x2 free: a lineality direction) on {x0 > 0, x1 > 0}: it takes both signs
    form = rows([[0, qq(1, 2), 0], [qq(1, 2), 0, 0], [0, 0, -1]])
    kind, point = sign_on_cone(qq, form, rows([[1, 0, 0], [0, 1, 0]]), exact)
    assert kind == "meets"
    x = np.array(point)
    assert x[0] > 0 and x[1] > 0 and abs(x[0] * x[1] - x[2] ** 2) < 1e-12 * (x @ x)


def test_a_quadric_met_only_far_along_the_orthants_lineality_space():
    """x0² + x1² + 2e-3 x1 x2 on {x0 > 0, x1 > 0} (x2 free): positive near x2 = 0, but
    linear along x2 with a nonzero slope, so it vanishes at x2 ≈ -1000 (x0² + x1²)/x1
    (the shape of a piece the certificate found near pure yaw, BlueROV2 without T5, T8)."""
    from geoauv.analysis.quadrics.regions import sign_region

    form = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 1e-3], [0.0, 1e-3, 0.0]])
    rows = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    region = sign_region("quadric", (form / np.linalg.norm(form),), rows)
    assert not region.empty
    x = region.witness
    assert np.all(rows @ x > 0) and abs(x @ form @ x) <= 1e-9
    assert sign_region("quadric", (np.eye(3) / np.sqrt(3),), rows).empty
