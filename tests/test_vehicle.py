"""Vehicle files, presets and derived quantities (docs/vehicle-format.md)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from geoauv.errors import VehicleError
from geoauv.vehicle import (
    Provenance,
    Vehicle,
    format_vehicle,
    list_presets,
    load_vehicle,
    vehicle_from_dict,
    vehicle_to_json,
)
from geoauv.vehicle.schema import preset_path

# --------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------
SECTIONS = {
    "vehicle": 'name = "test"',
    "environment": "density = 1000.0\ngravity = 9.81",
    "rigid_body": "mass = 10.0\ninertia = [1.0, 1.2, 1.4]\ncb = [0.0, 0.0, -0.01]\n"
                  "buoyancy = 99.0",
    "added_mass": "diagonal = [1.0, 2.0, 3.0, 0.1, 0.2, 0.3]",
    "damping": "linear = [1.0, 1.0, 1.0, 0.1, 0.1, 0.1]\n"
               "quadratic = [10.0, 10.0, 10.0, 1.0, 1.0, 1.0]",
}
THRUSTER = (
    '[[thrusters]]\nname = "A"\nposition = [0.1, 0.2, 0.0]\ndirection = [1.0, 0.0, 0.0]\n'
    "min = -10.0\nmax = 10.0\n"
)


def render(overrides: dict[str, str | None] | None = None, thrusters: str = THRUSTER,
           extra: str = "") -> str:
    """A vehicle file from the valid sections above; ``None`` drops a section."""
    sections: dict[str, str | None] = dict(SECTIONS)
    sections.update(overrides or {})
    parts = [f"[{k}]\n{v}\n" for k, v in sections.items() if v is not None]
    return "\n".join(parts) + "\n" + thrusters + "\n" + extra


def write(tmp_path: Path, text: str, name: str = "snippet.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def hat(w: np.ndarray) -> np.ndarray:
    """Skew matrix typed out here, independent of geoauv.geometry."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


# --------------------------------------------------------------------------------------
# presets
# --------------------------------------------------------------------------------------
def test_presets_listed() -> None:
    names = {p["name"] for p in list_presets()}
    assert {"odin", "bluerov2-heavy"} <= names
    for p in list_presets():
        assert Path(p["file"]).is_file()
        assert p["description"]
        assert preset_path(p["name"]) == Path(p["file"])


@pytest.mark.parametrize("name", ["odin", "bluerov2-heavy"])
def test_presets_load(name: str) -> None:
    v = load_vehicle(name)
    assert isinstance(v, Vehicle)
    assert v.name == name
    assert v.n_thrusters == 8
    assert np.linalg.matrix_rank(v.thruster_matrix) == 6
    assert np.all(np.linalg.eigvalsh(v.metric) > 0)
    # by path too
    w = load_vehicle(preset_path(name))
    assert np.array_equal(w.metric, v.metric)


def test_unknown_preset() -> None:
    with pytest.raises(VehicleError, match="odin"):
        load_vehicle("odn")


def test_odin_seed_values() -> None:
    v = load_vehicle("odin")
    assert abs(v.metric[2, 2] - 196.0) < 1e-9  # seed Eq. 5.45
    assert abs((v.weight - v.buoyancy) - (-1.3)) < 1e-9  # seed Eq. 5.46
    assert v.buoyancy == 1215.8
    assert v.density == 997.0 and v.gravity == 9.81
    assert np.allclose(v.cb, [0.0, 0.0, -0.007]) and np.all(v.cg == 0)
    assert abs(v.cb[2] * v.buoyancy - (-0.007 * 1215.8)) < 1e-12
    qd = v.quadratic_damping
    assert qd.at_speed(np.array([0, 0, 0.3125, 0, 0, 0]))[2] == 115.0
    assert qd.at_speed(np.array([0, 0, 0, 0, 0.105, 0]))[4] == 37.2
    # body origin at the CG: M_RB block diagonal, no coupling
    assert np.all(v.metric[:3, 3:] == 0)


def test_odin_thruster_geometry() -> None:
    b = load_vehicle("odin").thruster_matrix
    horizontal, vertical = b[:, :4], b[:, 4:]
    # vertical thrusters: heave, roll, pitch only and all three of them (seed §5.5.1)
    assert np.allclose(vertical[[0, 1, 5]], 0.0, atol=1e-12)
    assert np.linalg.matrix_rank(vertical[[2, 3, 4]]) == 3
    # horizontal thrusters: surge, sway, yaw only and all three of them
    assert np.allclose(horizontal[[2, 3, 4]], 0.0, atol=1e-12)
    assert np.linalg.matrix_rank(horizontal[[0, 1, 5]]) == 3


def test_odin_thrust_limits_at_3_volts() -> None:
    for t in load_vehicle("odin").thrusters:
        c = t.command_map
        assert c is not None and c.kind == "table" and c.unit == "V"
        assert c.command_range == (-3.0, 3.0)
        assert np.interp(-3.0, c.command, c.thrust) == t.min_thrust
        assert np.interp(3.0, c.command, c.thrust) == t.max_thrust


def test_odin_estimates_have_reasons() -> None:
    v = load_vehicle("odin")
    estimated = {k: p for k, p in v.provenance.items() if p.estimated}
    assert estimated  # the excerpt lacks most parameters
    for key in ("rigid_body.inertia", "added_mass.diagonal", "damping.quadratic",
                "thrusters.T1.position", "thrusters.T5.direction", "thrusters.T3.max",
                "thrusters.T8.command"):
        assert key in estimated, key
    for key, p in estimated.items():
        assert p.how.strip(), key
    for key, p in v.provenance.items():
        if p.derived:
            assert p.how.strip(), key
        if not (p.derived or p.estimated):
            assert p.source.strip(), key


def test_bluerov2_thruster_matrix_matches_table() -> None:
    # /work/shared/data/bluerov2-heavy.md, typed in as the independent check (3 decimals)
    table = np.array([
        [0.707, 0.707, -0.707, -0.707, 0, 0, 0, 0],
        [-0.707, 0.707, -0.707, 0.707, 0, 0, 0, 0],
        [0, 0, 0, 0, -1, -1, -1, -1],
        [0.060, -0.060, 0.060, -0.060, -0.218, 0.218, -0.218, 0.218],
        [0.060, 0.060, -0.060, -0.060, 0.120, 0.120, -0.121, -0.120],
        [-0.189, 0.189, 0.189, -0.189, 0, 0, 0, 0],
    ])
    b = load_vehicle("bluerov2-heavy").thruster_matrix
    assert b.shape == (6, 8)
    assert np.max(np.abs(b - table)) <= 0.0005 + 1e-12


def test_bluerov2_values() -> None:
    v = load_vehicle("bluerov2-heavy")
    assert v.mass == 13.5 and v.gravity == 9.82 and v.density == 1000.0
    assert math.isclose(v.displaced_volume, 0.0134, rel_tol=1e-12)
    assert math.isclose(v.buoyancy, 1000 * 9.82 * 0.0134, rel_tol=1e-12)
    assert np.allclose(np.diag(v.inertia), [0.26, 0.23, 0.37])
    assert np.allclose(np.diag(v.added_mass), [6.36, 7.12, 18.68, 0.189, 0.135, 0.222])
    assert np.allclose(np.diag(v.linear_damping), [13.7, 0, 33.0, 0, 0.8, 0])
    assert np.allclose(v.quadratic_damping.coefficients, [141, 217, 190, 1.19, 0.47, 1.5])
    assert np.allclose(v.cb, [0, 0, -0.01])
    for t in v.thrusters:
        c = t.command_map
        assert c is not None and c.kind == "polynomial" and c.unit == "normalised"
        poly = np.polynomial.Polynomial(c.coefficients)
        assert math.isclose(t.min_thrust, poly(-1.0), abs_tol=1e-9)
        assert math.isclose(t.max_thrust, poly(1.0), abs_tol=1e-9)
        assert math.isclose(t.max_thrust, 30.4, abs_tol=1e-9)
        # the printed polynomial is not monotonic on [-1, 1]; the range is its monotonic part
        u = np.linspace(*c.command_range, 2001)
        assert np.all(np.diff(poly(u)) >= 0)
        assert np.any(np.diff(poly(np.linspace(0.97, 1.0, 101))) < 0)
        lo, hi = poly(np.array(c.command_range))
        assert lo <= t.min_thrust and hi >= t.max_thrust


# --------------------------------------------------------------------------------------
# the metric
# --------------------------------------------------------------------------------------
OFFSET_CG = {
    "vehicle": {"name": "offset"},
    "rigid_body": {
        "mass": 20.0,
        "inertia": [[2.0, 0.1, -0.05], [0.1, 2.5, 0.2], [-0.05, 0.2, 3.0]],
        "cg": [0.03, -0.02, 0.05],
        "cb": [0.0, 0.0, -0.02],
        "buoyancy": 200.0,
    },
    "added_mass": {"diagonal": [5.0, 6.0, 7.0, 0.3, 0.4, 0.5]},
}


def test_metric_is_rigid_body_plus_added_mass() -> None:
    for v in (load_vehicle("odin"), load_vehicle("bluerov2-heavy"),
              vehicle_from_dict(OFFSET_CG, source="offset")):
        m = v.mass
        rg = hat(v.cg)
        m_rb = np.block([[m * np.eye(3), -m * rg], [m * rg, v.inertia - m * rg @ rg]])
        assert np.allclose(v.metric, m_rb + v.added_mass, atol=1e-12)
        assert np.allclose(v.metric, v.metric.T)


def test_metric_cross_terms_with_offset_cg() -> None:
    v = vehicle_from_dict(OFFSET_CG, source="offset")
    r = np.array([0.03, -0.02, 0.05])
    assert np.allclose(v.metric[:3, 3:], -20.0 * hat(r))
    assert np.allclose(v.metric[3:, :3], 20.0 * hat(r))
    assert np.abs(v.metric[:3, 3:]).max() > 0.5


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-3.0, 3.0, allow_nan=False), min_size=6, max_size=6))
def test_kinetic_energy_direct(xi_list: list[float]) -> None:
    v = vehicle_from_dict(OFFSET_CG, source="offset")
    xi = np.array(xi_list)
    nu, om = xi[:3], xi[3:]
    m = 20.0
    r_g = np.array([0.03, -0.02, 0.05])
    j_cg = np.array(OFFSET_CG["rigid_body"]["inertia"])  # type: ignore[index]
    vel_cg = nu + np.cross(om, r_g)
    t_rigid = 0.5 * m * vel_cg @ vel_cg + 0.5 * om @ j_cg @ om
    t_fluid = 0.5 * xi @ np.diag([5.0, 6.0, 7.0, 0.3, 0.4, 0.5]) @ xi
    assert math.isclose(0.5 * xi @ v.metric @ xi, t_rigid + t_fluid, rel_tol=1e-10,
                        abs_tol=1e-10)
    assert math.isclose(0.5 * xi @ v.rigid_body_metric @ xi, t_rigid, rel_tol=1e-10,
                        abs_tol=1e-10)


# --------------------------------------------------------------------------------------
# base files
# --------------------------------------------------------------------------------------
def _compare(a: Vehicle, b: Vehicle) -> set[str]:
    """Names of the fields that differ (arrays compared exactly)."""
    out = set()
    for field in ("mass", "cg", "cb", "inertia", "density", "gravity", "weight",
                  "buoyancy", "added_mass", "linear_damping", "description"):
        if not np.array_equal(getattr(a, field), getattr(b, field)):
            out.add(field)
    if not np.array_equal(a.quadratic_damping.coefficients, b.quadratic_damping.coefficients):
        out.add("quadratic_damping")
    qa, qb = a.quadratic_damping.tables, b.quadratic_damping.tables
    if qa.keys() != qb.keys() or any(
        not (np.array_equal(qa[k][0], qb[k][0]) and np.array_equal(qa[k][1], qb[k][1]))
        for k in qa
    ):
        out.add("quadratic_damping.tables")
    if [t.name for t in a.thrusters] != [t.name for t in b.thrusters]:
        out.add("thrusters")
    else:
        for ta, tb in zip(a.thrusters, b.thrusters, strict=True):
            for f in ("position", "direction", "min_thrust", "max_thrust"):
                if not np.array_equal(getattr(ta, f), getattr(tb, f)):
                    out.add(f"{ta.name}.{f}")
            if ta.command_map != tb.command_map:
                out.add(f"{ta.name}.command_map")
    for key in set(a.provenance) | set(b.provenance):
        if a.provenance.get(key) != b.provenance.get(key):
            out.add(f"provenance:{key}")
    return out


def test_base_override_changes_only_that_value(tmp_path: Path) -> None:
    odin = load_vehicle("odin")
    text = ('[vehicle]\nname = "my-odin"\nbase = "odin"\n\n'
            '[rigid_body]\ninertia = { value = [5.0, 5.0, 5.5], source = "my measurement" }\n')
    mine = load_vehicle(write(tmp_path, text, "my-odin.toml"))
    assert mine.name == "my-odin"
    assert np.array_equal(mine.inertia, np.diag([5.0, 5.0, 5.5]))
    assert _compare(odin, mine) == {"inertia", "provenance:rigid_body.inertia"}
    assert mine.provenance["rigid_body.inertia"] == Provenance(source="my measurement")


def test_base_override_one_thruster_value(tmp_path: Path) -> None:
    odin = load_vehicle("odin")
    text = ('[vehicle]\nname = "odin-t3"\nbase = "odin"\n\n'
            '[[thrusters]]\nname = "T3"\nmax = 15.0\n')
    mine = load_vehicle(write(tmp_path, text))
    assert mine.thrusters[2].max_thrust == 15.0
    # a bare value carries no provenance: the base's note on T3.max no longer applies
    assert _compare(odin, mine) == {"T3.max_thrust", "provenance:thrusters.T3.max"}


def test_base_remove_and_add_thrusters(tmp_path: Path) -> None:
    text = ('[vehicle]\nname = "odin-7"\nbase = "odin"\n\n'
            '[[thrusters]]\nname = "T2"\nremove = true\n\n'
            '[[thrusters]]\nname = "X1"\nposition = [0.0, 0.0, 0.3]\ndirection = [0, 2, 0]\n'
            'min = -5.0\nmax = 8.0\n')
    v = load_vehicle(write(tmp_path, text))
    assert [t.name for t in v.thrusters] == ["T1", "T3", "T4", "T5", "T6", "T7", "T8", "X1"]
    assert np.array_equal(v.thrusters[-1].direction, [0.0, 1.0, 0.0])
    assert "normalised" in v.provenance["thrusters.X1.direction"].how


def test_base_exclusive_alternatives(tmp_path: Path) -> None:
    text = ('[vehicle]\nname = "odin-v"\nbase = "odin"\n\n'
            '[rigid_body]\ndisplaced_volume = 0.125\n\n'
            '[added_mass]\nmatrix = ' + str(np.eye(6).tolist()) + "\n")
    v = load_vehicle(write(tmp_path, text))
    assert math.isclose(v.buoyancy, 997 * 9.81 * 0.125)
    assert np.array_equal(v.added_mass, np.eye(6))


def test_base_from_dict_and_relative_file(tmp_path: Path) -> None:
    write(tmp_path, render(), "parent.toml")
    child = '[vehicle]\nname = "child"\nbase = "parent.toml"\n\n[rigid_body]\nmass = 11.0\n'
    v = load_vehicle(write(tmp_path, child, "child.toml"))
    assert v.mass == 11.0 and v.buoyancy == 99.0
    v2 = vehicle_from_dict({"vehicle": {"name": "d", "base": "bluerov2-heavy"},
                            "environment": {"density": 1025.0}}, source="dict")
    assert math.isclose(v2.buoyancy, 1025 * 9.82 * 0.0134)


# --------------------------------------------------------------------------------------
# units and conversions
# --------------------------------------------------------------------------------------
def test_units_accepted_and_converted(tmp_path: Path) -> None:
    text = render(
        {
            "rigid_body": 'mass = { value = 10000.0, unit = "g" }\n'
                          'inertia = { value = [1.0, 1.2, 1.4], unit = "kg·m²" }\n'
                          'cb = { value = [0.0, 0.0, -10.0], unit = "mm" }\n'
                          'displaced_volume = { value = 10.0, unit = "L" }',
            "damping": "[damping.quadratic_table.yaw]\n"
                       'speed = { value = [0.0, 90.0], unit = "deg/s" }\n'
                       'coefficient = { value = [1.0, 2.0], unit = "kg m^2" }',
        },
        thrusters=THRUSTER.replace("position = [0.1, 0.2, 0.0]",
                                   'position = { value = [10.0, 20.0, 0.0], unit = "cm" }'),
    )
    v = load_vehicle(write(tmp_path, text))
    assert math.isclose(v.mass, 10.0)
    assert np.allclose(v.cb, [0, 0, -0.01])
    assert math.isclose(v.buoyancy, 1000 * 9.81 * 0.01)
    assert np.allclose(v.thrusters[0].position, [0.1, 0.2, 0.0])
    assert np.allclose(v.quadratic_damping.tables[5][0], [0.0, np.pi / 2])
    assert math.isclose(v.quadratic_damping.at_speed(np.array([0, 0, 0, 0, 0, np.pi / 4]))[5],
                        1.5)


def test_defaults_recorded(tmp_path: Path) -> None:
    text = render({"environment": None, "added_mass": None, "damping": None})
    v = load_vehicle(write(tmp_path, text))
    assert v.density == 1000.0 and v.gravity == 9.81
    assert np.all(v.added_mass == 0) and np.all(v.linear_damping == 0)
    assert v.provenance["environment.density"].estimated
    assert "default" in v.provenance["environment.density"].how
    assert math.isclose(v.weight, 10.0 * 9.81)
    assert v.provenance["rigid_body.weight"].derived


def test_polynomial_and_deadband_accepted(tmp_path: Path) -> None:
    thr = THRUSTER + ('\n[thrusters.command]\nkind = "polynomial"\nunit = "normalised"\n'
                      "coefficients = [0.0, 10.0, 0.0, 2.0]\nrange = [-1.0, 1.0]\n"
                      "deadband = [-0.05, 0.05]\n")
    v = load_vehicle(write(tmp_path, render(thrusters=thr)))
    c = v.thrusters[0].command_map
    assert c is not None and c.coefficients == (0.0, 10.0, 0.0, 2.0)
    assert c.deadband == (-0.05, 0.05) and c.command_range == (-1.0, 1.0)


# --------------------------------------------------------------------------------------
# invalid files: every one names the field (and the file)
# --------------------------------------------------------------------------------------
def _thr(**kw: str) -> str:
    text = THRUSTER
    for key, value in kw.items():
        text = "\n".join(value if line.startswith(f"{key} =") else line
                         for line in text.splitlines()) + "\n"
    return text


CMD_TABLE = ('\n[thrusters.command]\nkind = "table"\nunit = "V"\n'
             "command = [-3.0, 0.0, 3.0]\nthrust = [-10.0, 0.0, 10.0]\n")

INVALID: list[tuple[str, dict[str, object], str]] = [
    ("unknown top key", {"extra": "[rigid_bdy]\nmass = 1.0\n"}, "did you mean 'rigid_body'"),
    ("unknown key", {"rigid_body": SECTIONS["rigid_body"] + "\nmas = 3.0"},
     "rigid_body.mas"),
    ("unknown key suggestion", {"rigid_body": SECTIONS["rigid_body"] + "\nmas = 3.0"},
     "did you mean 'mass'"),
    ("unknown key in value table",
     {"rigid_body": SECTIONS["rigid_body"].replace(
         "mass = 10.0", 'mass = { value = 10.0, sorce = "x" }')}, "rigid_body.mass.sorce"),
    ("unknown vehicle key", {"vehicle": 'name = "t"\nbsae = "odin"'}, "vehicle.bsae"),
    ("unknown thruster key", {"thrusters": THRUSTER + "maxx = 3.0\n"}, "thrusters.A.maxx"),
    ("provenance table not needed", {"extra": '[provenance]\nmass = "x"\n'}, "provenance"),
    ("mass wrong type", {"rigid_body": SECTIONS["rigid_body"].replace(
        "mass = 10.0", 'mass = "ten"')}, "rigid_body.mass"),
    ("mass bool", {"rigid_body": SECTIONS["rigid_body"].replace(
        "mass = 10.0", "mass = true")}, "rigid_body.mass"),
    ("cb wrong type", {"rigid_body": SECTIONS["rigid_body"].replace(
        "cb = [0.0, 0.0, -0.01]", 'cb = ["a", 0.0, 0.0]')}, "rigid_body.cb"),
    ("cb wrong shape", {"rigid_body": SECTIONS["rigid_body"].replace(
        "cb = [0.0, 0.0, -0.01]", "cb = [0.0, 0.0]")}, "rigid_body.cb"),
    ("section not a table", {"extra": "", "damping": None, "_top": "damping = 3\n"},
     "damping"),
    ("mass nan", {"rigid_body": SECTIONS["rigid_body"].replace(
        "mass = 10.0", "mass = nan")}, "rigid_body.mass"),
    ("inertia inf", {"rigid_body": SECTIONS["rigid_body"].replace(
        "[1.0, 1.2, 1.4]", "[1.0, inf, 1.4]")}, "rigid_body.inertia"),
    ("density nan", {"environment": "density = nan"}, "environment.density"),
    ("density negative", {"environment": "density = -1000.0"}, "environment.density"),
    ("mass negative", {"rigid_body": SECTIONS["rigid_body"].replace(
        "mass = 10.0", "mass = -10.0")}, "rigid_body.mass"),
    ("mass zero", {"rigid_body": SECTIONS["rigid_body"].replace(
        "mass = 10.0", "mass = 0.0")}, "rigid_body.mass"),
    ("inertia not positive definite", {"rigid_body": SECTIONS["rigid_body"].replace(
        "[1.0, 1.2, 1.4]", "[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]")},
     "rigid_body.inertia"),
    ("inertia not symmetric", {"rigid_body": SECTIONS["rigid_body"].replace(
        "[1.0, 1.2, 1.4]", "[[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]")},
     "rigid_body.inertia"),
    ("inertia triangle inequality", {"rigid_body": SECTIONS["rigid_body"].replace(
        "[1.0, 1.2, 1.4]", "[1.0, 1.0, 5.0]")}, "rigid_body.inertia"),
    ("inertia zero", {"rigid_body": SECTIONS["rigid_body"].replace(
        "[1.0, 1.2, 1.4]", "[0.0, 1.0, 1.0]")}, "rigid_body.inertia"),
    ("added mass not psd", {"added_mass": "matrix = " + str(
        np.diag([1.0, 1.0, 1.0, 1.0, 1.0, -1.0]).tolist())},
     "added_mass.matrix"),
    ("added mass not symmetric", {"added_mass": "matrix = " + str(
        (np.eye(6) + np.triu(np.ones((6, 6)), 1) * 0.1).tolist())}, "added_mass.matrix"),
    ("added mass negative diagonal", {"added_mass": "diagonal = [1.0, -2.0, 3.0, 0, 0, 0]"},
     "added_mass.diagonal"),
    ("added mass wrong length", {"added_mass": "diagonal = [1.0, 2.0, 3.0]"},
     "added_mass.diagonal"),
    ("added mass both", {"added_mass": "diagonal = [1.0, 1, 1, 1, 1, 1]\nmatrix = "
                         + str(np.eye(6).tolist())}, "added_mass.matrix"),
    ("linear damping not dissipative", {"damping": "linear = " + str(
        np.diag([1.0, 1, 1, 1, 1, -1]).tolist())}, "damping.linear"),
    ("linear damping negative", {"damping": "linear = [1.0, 1, 1, 1, 1, -0.5]"},
     "damping.linear"),
    ("quadratic negative", {"damping": "quadratic = [1.0, 1, 1, 1, 1, -0.5]"},
     "damping.quadratic"),
    ("quadratic table speeds not increasing", {"damping": (
        "[damping.quadratic_table.heave]\nspeed = [0.0, 0.5, 0.5]\ncoefficient = [1.0, 2, 3]")},
     "damping.quadratic_table.heave.speed"),
    ("quadratic table negative speed", {"damping": (
        "[damping.quadratic_table.heave]\nspeed = [-0.1, 0.5]\ncoefficient = [1.0, 2]")},
     "damping.quadratic_table.heave.speed"),
    ("quadratic table negative coefficient", {"damping": (
        "[damping.quadratic_table.roll]\nspeed = [0.1, 0.5]\ncoefficient = [1.0, -2]")},
     "damping.quadratic_table.roll.coefficient"),
    ("quadratic table lengths", {"damping": (
        "[damping.quadratic_table.heave]\nspeed = [0.1, 0.5]\ncoefficient = [1.0]")},
     "damping.quadratic_table.heave.coefficient"),
    ("quadratic table unknown axis", {"damping": (
        "[damping.quadratic_table.heav]\nspeed = [0.1]\ncoefficient = [1.0]")},
     "did you mean 'heave'"),
    ("quadratic table wrong unit", {"damping": (
        "[damping.quadratic_table.heave]\n"
        'speed = { value = [0.1], unit = "rad/s" }\ncoefficient = [1.0]')},
     "damping.quadratic_table.heave.speed.unit"),
    ("min > max", {"thrusters": _thr(min="min = 12.0")}, "thrusters.A.min"),
    ("zero direction", {"thrusters": _thr(direction="direction = [0.0, 0.0, 0.0]")},
     "thrusters.A.direction"),
    ("duplicate thruster", {"thrusters": THRUSTER + "\n" + THRUSTER}, "thrusters.A.name"),
    ("missing thruster position", {"thrusters": _thr(position="")}, "thrusters.A.position"),
    ("table commands not increasing", {"thrusters": THRUSTER + CMD_TABLE.replace(
        "[-3.0, 0.0, 3.0]", "[-3.0, 0.0, 0.0]")}, "thrusters.A.command.command"),
    ("table thrust decreasing", {"thrusters": THRUSTER + CMD_TABLE.replace(
        "[-10.0, 0.0, 10.0]", "[-10.0, 1.0, 0.5]")}, "thrusters.A.command.thrust"),
    ("table lengths", {"thrusters": THRUSTER + CMD_TABLE.replace(
        "[-10.0, 0.0, 10.0]", "[-10.0, 10.0]")}, "thrusters.A.command.thrust"),
    ("limit beyond the command map", {"thrusters": _thr(max="max = 50.0") + CMD_TABLE},
     "thrusters.A.max"),
    ("polynomial not monotonic", {"thrusters": _thr(min="min = -30.4", max="max = 30.4") + (
        '\n[thrusters.command]\nkind = "polynomial"\nunit = "normalised"\n'
        "coefficients = [0.0, 8.9, 0.0, 176.0, 0.0, -404.1, 0.0, 389.9, 0.0, -140.3]\n"
        "range = [-1.0, 1.0]\n")}, "thrusters.A.command.coefficients"),
    ("polynomial decreasing", {"thrusters": _thr(min="min = -1.0", max="max = 1.0") + (
        '\n[thrusters.command]\nkind = "polynomial"\nunit = "V"\n'
        "coefficients = [0.0, -10.0]\nrange = [-1.0, 1.0]\n")},
     "thrusters.A.command.coefficients"),
    ("polynomial without range", {"thrusters": THRUSTER + (
        '\n[thrusters.command]\nkind = "polynomial"\nunit = "V"\n'
        "coefficients = [0.0, 10.0]\n")}, "thrusters.A.command.range"),
    ("command kind", {"thrusters": THRUSTER + CMD_TABLE.replace('"table"', '"spline"')},
     "thrusters.A.command.kind"),
    ("command unit", {"thrusters": THRUSTER + CMD_TABLE.replace('"V"', '"PWM"')},
     "thrusters.A.command.unit"),
    ("deadband without zero", {"thrusters": THRUSTER + CMD_TABLE + "deadband = [0.1, 0.2]\n"},
     "thrusters.A.command.deadband"),
    ("mass wrong unit", {"rigid_body": SECTIONS["rigid_body"].replace(
        "mass = 10.0", 'mass = { value = 10.0, unit = "lb" }')}, "rigid_body.mass.unit"),
    ("position wrong unit", {"thrusters": _thr(
        position='position = { value = [1.0, 2.0, 0.0], unit = "in" }')},
     "thrusters.A.position.unit"),
    ("direction with unit", {"thrusters": _thr(
        direction='direction = { value = [1.0, 0.0, 0.0], unit = "m" }')},
     "thrusters.A.direction.unit"),
    ("added mass with a plain unit", {"added_mass": (
        'diagonal = { value = [1.0, 1, 1, 1, 1, 1], unit = "kg" }')}, "added_mass.diagonal.unit"),
    ("missing mass", {"rigid_body": SECTIONS["rigid_body"].replace("mass = 10.0", "")},
     "rigid_body.mass"),
    ("missing inertia", {"rigid_body": SECTIONS["rigid_body"].replace(
        "inertia = [1.0, 1.2, 1.4]", "")}, "rigid_body.inertia"),
    ("missing cb", {"rigid_body": SECTIONS["rigid_body"].replace(
        "cb = [0.0, 0.0, -0.01]", "")}, "rigid_body.cb"),
    ("missing buoyancy", {"rigid_body": SECTIONS["rigid_body"].replace(
        "buoyancy = 99.0", "")}, "rigid_body.buoyancy"),
    ("buoyancy and volume", {"rigid_body": SECTIONS["rigid_body"]
                             + "\ndisplaced_volume = 0.01"}, "rigid_body.buoyancy"),
    ("weight inconsistent with mass", {"rigid_body": SECTIONS["rigid_body"]
                                       + "\nweight = 10.0"}, "rigid_body.weight"),
    ("missing rigid body", {"rigid_body": None}, "rigid_body"),
    ("missing name", {"vehicle": 'description = "x"'}, "vehicle.name"),
    ("missing vehicle table", {"vehicle": None}, "vehicle"),
    ("estimated without how", {"rigid_body": SECTIONS["rigid_body"].replace(
        "mass = 10.0", "mass = { value = 10.0, estimated = true }")}, "rigid_body.mass.how"),
    ("value table without value", {"rigid_body": SECTIONS["rigid_body"].replace(
        "mass = 10.0", 'mass = { source = "x" }')}, "rigid_body.mass.value"),
    ("remove without base", {"thrusters": THRUSTER + "remove = true\n"}, "thrusters.A.remove"),
    ("unknown base", {"vehicle": 'name = "t"\nbase = "odim"'}, "vehicle.base"),
    ("remove unknown thruster from base", {
        "vehicle": 'name = "t"\nbase = "odin"',
        "thrusters": '[[thrusters]]\nname = "T9"\nremove = true\n'}, "thrusters.T9.remove"),
]


@pytest.mark.parametrize(("case", "changes", "field"), INVALID, ids=[c[0] for c in INVALID])
def test_invalid_file_names_the_field(tmp_path: Path, case: str, changes: dict[str, object],
                                      field: str) -> None:
    changes = dict(changes)
    extra = str(changes.pop("extra", ""))
    top = str(changes.pop("_top", ""))
    thrusters = str(changes.pop("thrusters", THRUSTER))
    text = top + render(changes, thrusters=thrusters, extra=extra)  # type: ignore[arg-type]
    path = write(tmp_path, text, "bad-vehicle.toml")
    with pytest.raises(VehicleError) as info:
        load_vehicle(path)
    message = str(info.value)
    assert field in message, message
    assert "bad-vehicle.toml" in message, message
    assert "expected" in message and "found" in message, message
    assert "\n" not in message


def test_invalid_toml_syntax_names_file(tmp_path: Path) -> None:
    path = write(tmp_path, "[vehicle\nname = 1\n", "broken.toml")
    with pytest.raises(VehicleError, match="broken.toml"):
        load_vehicle(path)


def test_missing_file() -> None:
    with pytest.raises(VehicleError, match="no-such-file.toml"):
        load_vehicle("no-such-file.toml")


def test_valid_snippet_loads(tmp_path: Path) -> None:
    v = load_vehicle(write(tmp_path, render()))
    assert v.name == "test" and v.n_thrusters == 1


def test_from_dict_error_names_source() -> None:
    with pytest.raises(VehicleError, match=r"^my-source: rigid_body\.mass: expected"):
        vehicle_from_dict({"vehicle": {"name": "x"}, "rigid_body": {"mass": -1.0}},
                          source="my-source")


# --------------------------------------------------------------------------------------
# describe
# --------------------------------------------------------------------------------------
REQUIRED_JSON = ("name", "mass", "weight", "buoyancy", "cg", "cb", "metric", "linear_damping",
                 "quadratic_damping", "thrusters", "thruster_matrix", "inertia", "added_mass",
                 "density", "gravity", "displaced_volume", "quadratic_damping_tables",
                 "provenance")


@pytest.mark.parametrize("name", ["odin", "bluerov2-heavy"])
def test_vehicle_to_json(name: str) -> None:
    v = load_vehicle(name)
    data = vehicle_to_json(v)
    back = json.loads(json.dumps(data))
    for key in REQUIRED_JSON:
        assert key in back, key
    assert np.array(back["metric"]).shape == (6, 6)
    assert np.array(back["linear_damping"]).shape == (6, 6)
    assert len(back["quadratic_damping"]) == 6
    assert np.array(back["thruster_matrix"]).shape == (6, 8)
    assert np.allclose(back["metric"], v.metric)
    for t in back["thrusters"]:
        assert {"name", "position", "direction", "min", "max", "command"} <= set(t)
    assert set(back["provenance"]) == set(v.provenance)
    assert all(isinstance(x, str) and x for x in back["provenance"].values())


@pytest.mark.parametrize("name", ["odin", "bluerov2-heavy"])
def test_format_vehicle_mentions_every_provenance_entry(name: str) -> None:
    v = load_vehicle(name)
    text = format_vehicle(v)
    flat = " ".join(text.split())
    for key, p in v.provenance.items():
        assert f"[{key}]" in text, key
        assert " ".join(p.text().split()) in flat, key
    assert "metric" in text and "thruster matrix" in text
    for unit in ("kg", "kg/m^3", "m/s^2", "N", "kg m^2"):
        assert unit in text
    if name == "odin":
        assert "ESTIMATED" in text


def test_documented_full_example_loads(tmp_path: Path) -> None:
    doc = Path(__file__).resolve().parents[1] / "docs" / "vehicle-format.md"
    text = doc.read_text()
    block = text.split("## Full example", 1)[1].split("```toml", 1)[1].split("```", 1)[0]
    v = load_vehicle(write(tmp_path, block, "example.toml"))
    assert v.name == "example-rov" and v.n_thrusters == 6
    assert math.isclose(v.mass, 14.2) and np.allclose(v.cg, [0, 0, 0.02])
    assert math.isclose(v.buoyancy, 1025 * 9.81 * 0.014)
    assert np.allclose(v.thrusters[0].direction, [2 ** -0.5, 2 ** -0.5, 0])
    assert "normalised" in v.provenance["thrusters.FL.direction"].how
    assert math.isclose(v.quadratic_damping.tables[5][0][1], np.pi / 6)


def test_thruster_power_model_is_read_and_checked(tmp_path):
    from geoauv.errors import VehicleError
    from geoauv.vehicle import load_vehicle

    good = tmp_path / "p.toml"
    good.write_text('[vehicle]\nname = "p"\nbase = "bluerov2-heavy"\n'
                    '[[thrusters]]\nname = "T1"\npower = [0.0, 2.0, 0.3]\n')
    v = load_vehicle(good)
    assert v.thrusters[0].power == (0.0, 2.0, 0.3) and v.thrusters[1].power == ()
    bad = tmp_path / "q.toml"
    bad.write_text(good.read_text().replace("[0.0, 2.0, 0.3]", "[0.0, -2.0]"))
    with pytest.raises(VehicleError, match="power"):
        load_vehicle(bad)
