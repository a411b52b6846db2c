"""The one display rule for numbers (geoauv._display, docs/conventions.md "Numbers people
read"): round-off below a unit's resolution is shown as 0 everywhere; JSON keeps full
precision but writes 0.0 for −0.0."""

from __future__ import annotations

import json

import numpy as np

from display_scan import below_resolution, page_text
from geoauv._display import direction, fmt, no_spread, resolution, shown
from geoauv.io import finite_json, json_text
from geoauv.report.html import fmt as html_fmt


def test_resolution_per_unit():
    assert resolution("m") == resolution("N") == resolution("N·m") == 1e-9
    assert resolution("°") == resolution("deg") == resolution("°/s") == 1e-6
    assert resolution(None) == resolution("N²·s") == 1e-9
    assert resolution("m (distance)") == 1e-9
    assert abs(resolution("rad") - np.radians(1e-6)) < 1e-20


def test_round_off_reads_zero():
    assert fmt(7.79e-15, "°") == "0°"
    assert fmt(1.73e-09, "°", 3) == "0°"
    assert fmt(3.81e-06, "°", 3) == "3.81e-06°"          # above 1e-6°: a value
    assert fmt(1.86e-07, "N", 3) == "1.86e-07 N"         # above 1e-9 N: a value
    assert fmt(5e-10, "N") == "0 N"
    assert fmt(-0.0, "m") == "0 m" and fmt(-1e-12) == "0"
    assert fmt([1.0, 2.503e-16, -1.427e-20]) == "[1, 0, 0]"
    assert html_fmt is fmt                                # one formatter
    assert shown(-1e-10, "m") == 0.0 and shown(0.5, "m") == 0.5
    assert list(shown([1e-7, 1e-5], "°")) == [0.0, 1e-5]


def test_direction_drops_round_off_components():
    assert list(direction([0, 0, 0, -1.381e-08, 1, 0])) == [0, 0, 0, 0, 1, 0]
    assert list(direction([1, 2.503e-16, -1.427e-20, 0, 0, 0.5])) == [1, 0, 0, 0, 0, 0.5]
    assert str(direction([-0.0, 1.0])[0]) == "0.0"      # no "-0"


def test_no_spread_says_so():
    x = 7.2e-15 + 1e-15 * np.random.default_rng(1).random(100)
    text = no_spread(x, "°")
    assert text == "no spread (all 100 within 1e-06° of 0°)"
    assert no_spread(np.array([0.1, 0.2]), "m") is None
    assert no_spread(np.full(3, 0.25), "m") == "no spread (all 3 within 1e-09 m of 0.25 m)"


def test_json_keeps_precision_but_no_negative_zero():
    doc = finite_json({"goal": [-0.0, 1.05e-31, np.float64(-0.0)], "x": np.array([-0.0])})
    text = json.dumps(doc)
    assert "-0.0" not in text and "1.05e-31" in text
    assert "-0.0" not in json_text({"a": -0.0})


def test_scanner_finds_round_off():
    assert below_resolution("final error 0.0234 m, 1.73e-09° (ok)")
    assert below_resolution("field (0, 0, 0, -1.381e-08, 1, 0)")          # a direction
    assert below_resolution("field [0, 0, 0, 0.02779, -0.9996, 0]") == []
    assert below_resolution("V = a·(1, 2.503e-16, -1.427e-20)")
    assert not below_resolution("T3 saturates 1e-06° tol 1e-09 at 0.5 s, x 3.665 m, v1 = 0")
    assert page_text('<p title="S1, 1e-12 N">a</p><script>1e-30</script>').count("1e-12") == 1


def test_json_rows_and_arrays_at_once_keep_the_rules():
    """finite_json converts a row of floats and a numeric array in one pass: the same
    rules as value by value (non-finite → None, −0.0 → 0.0, ints and bools kept)."""
    nan, inf = float("nan"), float("inf")
    row = [-0.0, nan, inf, -inf, 2.5, 1e-300]
    arr = np.array([[-0.0, nan], [inf, 3.0]])
    doc = finite_json({"row": row, "arr": arr, "ints": np.arange(3), "ok": np.array([True]),
                       "f32": np.array([-0.0, 0.5], dtype=np.float32)})
    assert doc["row"] == [0.0, None, None, None, 2.5, 1e-300]
    assert doc["arr"] == [[0.0, None], [None, 3.0]]
    assert doc["ints"] == [0, 1, 2] and doc["ok"] == [True] and doc["f32"] == [0.0, 0.5]
    assert "-0.0" not in json.dumps(doc)
    slow = finite_json({"row": [np.float64(v) for v in row]})
    assert slow["row"] == doc["row"]
