"""The self-contained HTML report and its 3D viewer (headless Chromium when present)."""

from __future__ import annotations

import json
import re
import struct
import zlib

import numpy as np
import pytest

from geoauv.geometry.rotations import quaternion_from_rotation, rotation_from_euler
from geoauv.report.browser import browser_unavailable_reason, check_page_in_chromium
from geoauv.report.html import (
    Image,
    KeyValue,
    Paragraph,
    Preformatted,
    Section,
    Table,
    Viewer,
    embed_json,
    fmt,
    render_index,
    render_report,
    viewer_data,
    write_html,
)


def tiny_png(w: int = 4, h: int = 3) -> bytes:
    """A valid RGB PNG made by hand (no plotting library needed)."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        return (struct.pack(">I", len(data)) + kind + data
                + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))
    raw = b"".join(b"\x00" + bytes([200, 80, 20]) * w for _ in range(h))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def synthetic_motion(n: int = 200) -> dict:
    """A descending helix (planned) and a perturbed copy (simulated), rotating attitude."""
    t = np.linspace(0.0, 20.0, n)
    s = 2 * np.pi * t / 10.0
    planned = np.stack([3 * np.sin(s), 3 * (1 - np.cos(s)), 1.0 + 0.15 * t], axis=1)
    roll, pitch, yaw = 0.2 * np.sin(s), -0.1 + 0.05 * np.cos(2 * s), s
    R = rotation_from_euler(roll, pitch, yaw)
    sim = planned + np.stack([0.1 * np.sin(3 * s), 0.08 * np.cos(2 * s), 0.05 * t / t[-1]], 1)
    R_sim = rotation_from_euler(roll + 0.05 * np.sin(5 * s), pitch, yaw - 0.03)
    data = viewer_data(
        planned=(t, planned, R), simulated=(t, sim, R_sim),
        start=(planned[0], R[0]), goal=(planned[-1], R[-1]),
        vehicle_name="ODIN </script><b>", vehicle_size=(0.9, 0.6, 0.5))
    assert np.allclose(data["planned"]["quaternions"], quaternion_from_rotation(R), atol=1e-6)
    return data


def build_page() -> str:
    sections = [
        Section("Mission <b>&amp; friends", [
            Paragraph("Dive to 4 m & turn; a < b > c."),
            KeyValue([("mass", 123.456789, "kg"), ("pitch", 10.0, "°"), ("name", "odin")],
                     caption="vehicle"),
        ]),
        Section("Plan", [
            Table(["segment", "duration [s]", "ok"], [[1, 2.5, True], [2, 1e-7, False]]),
            Preformatted("  x   y\n  1   2 </pre>"),
            Image(tiny_png(), alt="a tiny figure", caption="Figure 1: tiny"),
            Viewer("drag to rotate"),
        ]),
    ]
    return render_report(sections, synthetic_motion(), title="Report <test>")


def embedded_data(page: str) -> dict:
    m = re.search(r'<script type="application/json" id="geoauv-data">(.*?)</script>', page, re.S)
    assert m, "no data script"
    return json.loads(m.group(1))


def test_page_is_self_contained():
    page = build_page()
    assert page.startswith("<!DOCTYPE html>")
    assert not re.search(r"""(?:src|href|action)\s*=\s*["']?\s*(?:https?:)?//""", page, re.I)
    assert "url(" not in page.lower() or "url(data:" in page.lower()
    assert "@import" not in page
    # every script is inline: no src attribute on any script element
    scripts = re.findall(r"<script\b[^>]*>", page, re.I)
    assert len(scripts) == 2 and not any("src=" in s for s in scripts)
    assert "Content-Security-Policy" in page and "default-src &#x27;none&#x27;" in page
    assert 'src="data:image/png;base64,' in page
    assert page.count('id="geoauv-viewer"') == 1
    assert "geoauvViewer" in page                        # the viewer script is inline


def test_text_is_escaped():
    page = build_page()
    assert "Mission &lt;b&gt;&amp;amp; friends" in page
    assert "<b>&amp; friends" not in page and "<b>& friends" not in page
    assert "Dive to 4 m &amp; turn; a &lt; b &gt; c." in page
    assert "<title>Report &lt;test&gt;</title>" in page
    assert "1   2 &lt;/pre&gt;" in page
    assert "<td class=\"num\">123.5 kg</td>" in page and ">10°<" in page


def test_json_survives_script_close():
    page = build_page()
    # the only "</script" occurrences are the two real closing tags
    assert page.lower().count("</script") == 2
    data = embedded_data(page)
    assert data["vehicle"]["name"] == "ODIN </script><b>"
    assert len(data["planned"]["positions"]) == 200
    assert len(data["simulated"]["quaternions"][0]) == 4
    assert embed_json({"s": "a</script>&\u2028"}) == '{"s":"a\\u003c/script\\u003e\\u0026\\u2028"}'
    assert json.loads(embed_json({"x": [np.float64(np.nan), np.int64(3)]})) == {"x": [None, 3]}


def test_viewer_data_is_thinned_and_rounded():
    t = np.linspace(0.0, 100.0, 10001)
    pos = np.stack([t / 3, np.sin(t), np.full_like(t, 2.0)], axis=1)
    R = np.broadcast_to(np.eye(3), (t.size, 3, 3))
    data = viewer_data(simulated=(t, pos, R), max_samples=500)
    sim = data["simulated"]
    assert len(sim["t"]) <= 500 and sim["t"][0] == 0.0 and sim["t"][-1] == 100.0
    assert sim["positions"].shape == (len(sim["t"]), 3) and sim["quaternions"].shape[1] == 4
    assert "planned" not in data and data["vehicle"]["size"] is None
    assert len(embed_json(data)) < 60_000


def test_fmt():
    assert fmt(123.456789) == "123.5"
    assert fmt(123456.7) == "123457"
    assert fmt(2.5, "m") == "2.5 m"
    assert fmt(10.0, "°") == "10°"
    assert fmt(0.00123456) == "0.001235"
    assert fmt(1.2345e-7) == "1.235e-07"
    assert fmt(-0.0) == "0" and fmt(0) == "0"
    assert fmt(float("nan")) == "NaN" and fmt(float("-inf")) == "−∞"
    assert fmt(None, "m") == "—" and fmt(True) == "yes"
    assert fmt(np.array([1.0, 0.5])) == "[1, 0.5]"
    assert fmt(np.int64(7), digits=2) == "7"


def test_image_must_be_png():
    with pytest.raises(ValueError):
        render_report([Section("x", [Image(b"GIF89a", alt="no")])], None, title="t")


def test_report_without_viewer_has_no_script():
    page = render_report([Section("only", ["text"])], None, title="plain")
    assert "<script" not in page and "<p>text</p>" in page


def test_index_and_atomic_write(tmp_path):
    page = render_index([
        {"href": "odin dive/report.html", "title": "ODIN <dive>", "status": "reached", "ok": True},
        {"href": "rov/report.html", "status": "diverged at t = 3 s", "ok": False},
    ], title="Demo")
    assert 'href="odin%20dive/report.html"' in page and "ODIN &lt;dive&gt;" in page
    assert 'class="status fail"' in page
    with pytest.raises(ValueError):
        render_index([{"href": "https://example.org/x.html"}], title="bad")
    with pytest.raises(ValueError):
        render_index([{"href": "/abs/report.html"}], title="bad")
    out = write_html(tmp_path / "index.html", page)
    assert out.read_text(encoding="utf-8") == page
    assert [p.name for p in tmp_path.iterdir()] == ["index.html"]


@pytest.mark.browser
def test_viewer_renders_in_headless_chromium(tmp_path):
    reason = browser_unavailable_reason()
    if reason:
        pytest.skip(f"headless Chromium check unavailable: {reason}")
    path = write_html(tmp_path / "report.html", build_page())
    res = check_page_in_chromium(path, timeout=20)
    assert res.available, res.message
    assert res.console_errors == [], res.console_errors
    assert res.viewer_ready, res.message
    assert res.frames > res.frames_before_drag >= 1, res.message
    assert res.canvas_ink > 0.005, res.message
    assert res.time_advanced, res.message
    assert res.screenshot_png and res.screenshot_png.startswith(b"\x89PNG")
    assert res.ok, res.message


@pytest.fixture(scope="module")
def fast_demo(tmp_path_factory):
    """The demo's missions with a coarse integrator step, run into one folder."""
    from geoauv.report.demo import example_missions, run_demo

    base = tmp_path_factory.mktemp("demo")
    missions = []
    for src in example_missions():
        dst = base / src.name
        dst.write_text(src.read_text() + "\n[simulation]\ndt = 0.05\n")
        missions.append(dst)
    return run_demo(base / "out", missions=missions)


@pytest.mark.browser
def test_every_demo_page_renders_and_is_not_blank(fast_demo, tmp_path):
    """A full-height screenshot of the index and of every report: drawn (not blank), no
    console error, the 3D view ready, and shorter than the old 12,400 px pages."""
    from pathlib import Path

    from geoauv.report.browser import image_ink, screenshot_pages

    reason = browser_unavailable_reason()
    if reason:
        pytest.skip(f"headless Chromium check unavailable: {reason}")
    out = Path(fast_demo["out_dir"])
    pages = [out / "index.html"] + [out / s["folder"] / "report.html"
                                    for s in fast_demo["missions"]]
    shots = screenshot_pages(pages, timeout=40)
    assert len(shots) == len(pages)
    for page, shot in zip(pages, shots, strict=True):
        assert shot.png is not None and shot.png.startswith(b"\x89PNG"), (page, shot.message)
        assert shot.message == "", (page, shot.message)
        assert shot.console_errors == [], (page, shot.console_errors)
        assert shot.ink > 0.02, (page, shot.ink)          # text, tables and figures drawn
        (tmp_path / f"{page.parent.name}.png").write_bytes(shot.png)
        if page.name == "report.html":
            # issue 21: pages of 9.8-10.7k px, figures on the 7th screen; now the verdict
            # and the pose table are on the first screen (900 px), the figures start on
            # the first or second, and the reference sections are folded
            assert 3000 < shot.height < 8000, (page, shot.height)
            lay = shot.layout
            assert lay["verdict"][1] < 300 and lay["pose_table"][1] < 900, (page, lay)
            assert lay["first_figure"][0] < 1200, (page, lay)
            assert lay["charts"] == lay["charts_ready"] == 3, (page, lay)
            assert lay["details"] >= 3 and lay["open_details"] == 0, (page, lay)
    # a blank page really does measure as blank
    blank = write_html(tmp_path / "blank.html", render_report([], None, title=""))
    (shot,) = screenshot_pages([blank])
    assert shot.png is not None and image_ink(shot.png) < 0.01


def test_every_demo_folder_stays_under_1_5_mb(fast_demo):
    from pathlib import Path

    out = Path(fast_demo["out_dir"])
    for s in fast_demo["missions"]:
        folder = out / s["folder"]
        total = sum(p.stat().st_size for p in folder.iterdir())
        assert total < 1_500_000, (s["folder"], total)


def test_index_opens_with_totals_date_version_and_command(fast_demo):
    from pathlib import Path

    from geoauv._version import __version__

    page = (Path(fast_demo["out_dir"]) / "index.html").read_text()
    n = len(fast_demo["missions"])
    ok = sum(bool(s["ok"]) for s in fast_demo["missions"])
    head = page.split('<ul class="index">')[0]
    assert f"{ok}/{n} ok" in head and __version__ in head
    assert re.search(r"\d{4}-\d\d-\d\d \d\d:\d\d:\d\d", head)
    assert "geoauv demo --out " in head


def test_each_source_is_cited_once(fast_demo):
    """The BlueROV2 report cites von Benzon et al. once (it was in nearly every one of 28
    footnotes, the DOI 75 times): the notes refer to it as S1."""
    import html as h
    from pathlib import Path

    page = (Path(fast_demo["out_dir"]) / "bluerov2-return-home" / "report.html").read_text()
    visible = h.unescape(re.sub(r'title="[^"]*"', "", page))
    assert visible.count("doi:10.3390/jmse10121898") == 1
    assert visible.count("S1: von Benzon et al. 2022") == 1
    vehicle = visible.split("<h2>Vehicle</h2>")[1]
    assert "<details>" in page.split("<h2>Vehicle</h2>")[0][-40:]
    assert "S1, Table A1" in vehicle
