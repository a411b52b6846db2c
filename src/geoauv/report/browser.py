"""Open a report in headless Chromium and check that its 3D view works.

Used by the tests and by a ``--check`` mode. Needs the ``selenium`` package and
Debian's ``chromium`` and ``chromium-driver`` (``/usr/bin/chromium``,
``/usr/bin/chromedriver``); both paths are passed explicitly, so selenium-manager
never runs and nothing is downloaded. When something is missing the result says so
(``available=False``) instead of raising.

    python -m geoauv.report.browser report.html [--screenshot shot.png]
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import shutil
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..io import write_bytes

__all__ = ["BrowserCheck", "PageShot", "browser_unavailable_reason", "check_page_in_chromium",
           "image_ink", "main", "screenshot_pages"]

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"

CHROMIUM_FLAGS = (
    "--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
    "--no-first-run", "--disable-background-networking", "--disable-component-update",
    "--disable-sync", "--disable-quic", "--no-default-browser-check",
    "--force-device-scale-factor=1", "--hide-scrollbars",
)

# Fraction of sampled canvas pixels that differ from the most common colour.
_CANVAS_JS = """
const c = document.querySelector(arguments[0]);
if (!c || !c.width || !c.height) { return {found: false, fraction: 0, colours: 0}; }
const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
const counts = new Map(); let n = 0;
const step = Math.max(1, Math.floor(Math.sqrt(c.width * c.height / 40000)));
for (let y = 0; y < c.height; y += step) {
  for (let x = 0; x < c.width; x += step) {
    const i = 4 * (y * c.width + x);
    const k = (d[i] >> 3) + ',' + (d[i + 1] >> 3) + ',' + (d[i + 2] >> 3) + ',' + (d[i + 3] >> 3);
    counts.set(k, (counts.get(k) || 0) + 1); n++;
  }
}
let top = 0; for (const v of counts.values()) { top = Math.max(top, v); }
return {found: true, fraction: n ? 1 - top / n : 0, colours: counts.size,
        width: c.width, height: c.height};
"""


@dataclass
class BrowserCheck:
    """Outcome of :func:`check_page_in_chromium`.

    ``ok`` is true when the viewer reported ready, re-rendered after a mouse drag, drew
    a non-blank canvas, every chart of the page (``charts``) was drawn
    (``charts_ready``), the first one not blank and showing its values under the pointer
    (``chart_readout``), and the console had no SEVERE entries. ``available`` is false
    when selenium, chromium or chromedriver is missing (``message`` says which): the
    page was not checked, which callers (tests) treat as a skip, not a failure.
    """

    ok: bool
    console_errors: list[str]
    viewer_ready: bool
    frames: int
    screenshot_png: bytes | None
    message: str
    available: bool = True
    frames_before_drag: int = 0
    canvas_ink: float = 0.0          # fraction of canvas pixels not in the background colour
    time_advanced: bool | None = None
    console: list[str] = field(default_factory=list)
    charts: int = 0                  # the page's chart places
    charts_ready: int = 0            # the charts charts.js drew
    chart_ink: float = 0.0           # of the first chart's canvas
    chart_readout: str = ""          # the first chart's readout with the pointer on it

    @property
    def redrawn_on_drag(self) -> bool:
        """Whether the viewer drew new frames while the page was dragged."""
        return self.frames > self.frames_before_drag


def _chromium_options(chromium: str, window: tuple[int, int], profile: str) -> Any:
    """Headless Chromium options: the machine's flags, window size, a fresh profile and
    the browser console captured."""
    from selenium.webdriver.chrome.options import Options

    options = Options()
    options.binary_location = chromium
    for flag in CHROMIUM_FLAGS:
        options.add_argument(flag)
    options.add_argument(f"--window-size={window[0]},{window[1]}")
    options.add_argument(f"--user-data-dir={profile}")
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return options


def browser_unavailable_reason(chromium: str = CHROMIUM,
                               chromedriver: str = CHROMEDRIVER) -> str | None:
    """Why the headless check cannot run here, or ``None`` when it can.

    Parameters
    ----------
    chromium : the Chromium executable.
    chromedriver : the chromedriver executable.

    Returns
    -------
    str or None
        The reason (selenium, Chromium or chromedriver missing), None when all are there.
    """
    missing = []
    try:
        have_selenium = importlib.util.find_spec("selenium") is not None
    except (ImportError, ValueError):
        have_selenium = False
    if not have_selenium:
        missing.append("the selenium package (pip install selenium)")
    for exe, pkg in ((chromium, "chromium"), (chromedriver, "chromium-driver")):
        if not (os.path.isfile(exe) and os.access(exe, os.X_OK)):
            missing.append(f"{exe} (apt-get install {pkg})")
    return "missing " + ", ".join(missing) if missing else None


def _unavailable(message: str) -> BrowserCheck:
    return BrowserCheck(ok=False, console_errors=[], viewer_ready=False, frames=0,
                        screenshot_png=None, message=message, available=False)


def check_page_in_chromium(path: str | os.PathLike[str], timeout: float = 20, *,
                           chromium: str = CHROMIUM, chromedriver: str = CHROMEDRIVER,
                           window: tuple[int, int] = (1280, 1000),
                           playback: bool = True) -> BrowserCheck:
    """Load ``path`` (file://) in headless Chromium and check the 3D view.

    Waits for ``document.body.dataset.viewerReady``, drags the mouse across the canvas
    and checks that ``window.geoauvViewer.frames`` grows, samples the canvas pixels for
    ink, optionally presses play and checks that the time advances, collects SEVERE
    console entries. The screenshot shows the viewer in its default view, before any
    interaction (the page when there is no viewer). Never raises for a broken page:
    problems are in ``message``.

    Parameters
    ----------
    path : the report page.
    timeout : s, how long to wait for the page and the viewer.
    chromium : the Chromium executable.
    chromedriver : the chromedriver executable.
    window : the window size in pixels (width, height).
    playback : also press play and check that the time advances.

    Returns
    -------
    BrowserCheck
        ``available`` (could the check run), ``ok``, ``message`` and the screenshot.
    """
    reason = browser_unavailable_reason(chromium, chromedriver)
    if reason:
        return _unavailable(reason)
    page = Path(path).resolve()
    if not page.is_file():
        return BrowserCheck(ok=False, console_errors=[], viewer_ready=False, frames=0,
                            screenshot_png=None, message=f"no such file: {page}")

    from selenium import webdriver
    from selenium.common.exceptions import TimeoutException, WebDriverException
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait

    profile = tempfile.mkdtemp(prefix="geoauv-chromium-")
    options = _chromium_options(chromium, window, profile)
    driver = None
    problems: list[str] = []
    result = BrowserCheck(ok=False, console_errors=[], viewer_ready=False, frames=0,
                          screenshot_png=None, message="")
    try:
        driver = webdriver.Chrome(service=Service(executable_path=chromedriver),
                                  options=options)
        driver.set_page_load_timeout(timeout)
        driver.set_script_timeout(timeout)
        deadline = time.monotonic() + timeout
        driver.get(page.as_uri())

        def remaining() -> float:
            return max(0.5, deadline - time.monotonic())

        try:
            # ready, or a loaded page without a viewer (reported below, not waited for)
            WebDriverWait(driver, remaining(), poll_frequency=0.05).until(
                lambda d: d.execute_script(
                    "return !!document.body && (document.body.dataset.viewerReady === '1' "
                    "|| (document.readyState === 'complete' && "
                    "!document.getElementById('geoauv-viewer')))"))
            result.viewer_ready = bool(driver.execute_script(
                "return document.body.dataset.viewerReady === '1'"))
        except TimeoutException:
            problems.append("the viewer never reported ready")

        frames_js = "return window.geoauvViewer ? window.geoauvViewer.frames : 0"
        time_js = "return window.geoauvViewer ? window.geoauvViewer.time : null"
        canvases = driver.find_elements(By.CSS_SELECTOR, "#geoauv-viewer canvas")
        viewer = driver.find_elements(By.ID, "geoauv-viewer")
        result.frames = result.frames_before_drag = int(driver.execute_script(frames_js) or 0)
        if canvases:
            canvas = canvases[0]
            driver.execute_script("arguments[0].scrollIntoView({block: 'center'});", viewer[0])
            result.screenshot_png = viewer[0].screenshot_as_png   # the default view
            (ActionChains(driver).move_to_element(canvas).click_and_hold()
             .move_by_offset(40, 15).move_by_offset(40, 15).move_by_offset(30, -10)
             .release().perform())
            try:
                WebDriverWait(driver, min(3.0, remaining()), poll_frequency=0.05).until(
                    lambda d: int(d.execute_script(frames_js) or 0) > result.frames_before_drag)
            except TimeoutException:
                problems.append("the view did not re-render after a mouse drag")
            result.frames = int(driver.execute_script(frames_js) or 0)

            ink = driver.execute_script(_CANVAS_JS, "#geoauv-viewer canvas")
            result.canvas_ink = float(ink.get("fraction", 0.0))
            if not ink.get("found") or result.canvas_ink < 0.005 or ink.get("colours", 0) < 3:
                problems.append(f"the canvas looks blank (ink {result.canvas_ink:.4f})")

            play = driver.find_elements(By.CSS_SELECTOR, '[data-geoauv="play"]')
            if playback and play and play[0].is_enabled():
                t0 = driver.execute_script(time_js)
                play[0].click()
                try:
                    WebDriverWait(driver, min(3.0, remaining()), poll_frequency=0.05).until(
                        lambda d: (d.execute_script(time_js) or 0) > (t0 or 0))
                    result.time_advanced = True
                except TimeoutException:
                    result.time_advanced = False
                    problems.append("pressing play did not advance the time")
                play[0].click()                       # pause again for a stable screenshot
                result.frames = int(driver.execute_script(frames_js) or 0)
        else:
            problems.append("no viewer canvas on the page")
            result.screenshot_png = driver.get_screenshot_as_png()

        problems += _check_charts(driver, result, remaining)

        for entry in driver.get_log("browser"):
            text = f"{entry.get('level')}: {entry.get('message')}"
            result.console.append(text)
            if entry.get("level") == "SEVERE":
                result.console_errors.append(str(entry.get("message")))
        if result.console_errors:
            problems.append(f"{len(result.console_errors)} console error(s): "
                            + result.console_errors[0])
    except WebDriverException as err:
        problems.append(f"browser error: {str(err.msg or err).strip().splitlines()[0]}")
    except Exception as err:  # noqa: BLE001 - report, never raise
        problems.append(f"{type(err).__name__}: {err}")
    finally:
        _close(driver, profile)

    result.ok = not problems
    result.message = "; ".join(problems) if problems else (
        f"ok: {result.frames} frames, canvas ink {result.canvas_ink:.1%}")
    return result


def _check_charts(driver: Any, result: BrowserCheck, remaining: Any) -> list[str]:
    """The page's charts (``charts.js``): all drawn, the first not blank, and its readout
    showing values when the pointer is on its first panel.  Fills ``result``; the
    problems found."""
    from selenium.common.exceptions import TimeoutException
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait

    boxes = driver.find_elements(By.CSS_SELECTOR, ".geoauv-chart[data-chart]")
    result.charts = len(boxes)
    if not boxes:
        return []
    problems = []
    try:
        WebDriverWait(driver, min(5.0, remaining()), poll_frequency=0.05).until(
            lambda d: d.execute_script("return document.body.dataset.chartsReady !== undefined"))
    except TimeoutException:
        return ["the charts never reported ready"]
    result.charts_ready = int(driver.execute_script(
        "return Number(document.body.dataset.chartsReady) || 0"))
    if result.charts_ready != result.charts:
        problems.append(f"{result.charts_ready} of {result.charts} charts drawn")
    canvases = driver.find_elements(By.CSS_SELECTOR, ".geoauv-chart canvas")
    if not canvases:
        return [*problems, "no chart canvas on the page"]
    ink = driver.execute_script(_CANVAS_JS, ".geoauv-chart canvas")
    result.chart_ink = float(ink.get("fraction", 0.0))
    if not ink.get("found") or result.chart_ink < 0.005:
        problems.append(f"the first chart looks blank (ink {result.chart_ink:.4f})")
    canvas = canvases[0]
    driver.execute_script("arguments[0].scrollIntoView({block: 'center'});", canvas)
    width, height = driver.execute_script(
        "const r = arguments[0].getBoundingClientRect(); return [r.width, r.height];", canvas)
    # the pointer a third of the way along the first panel (top left of the grid)
    ActionChains(driver).move_to_element_with_offset(
        canvas, int(-width / 2 + 62 + width / 8), int(-height / 2 + 60)).perform()
    readout = driver.find_elements(By.CSS_SELECTOR, ".geoauv-chart-readout")
    result.chart_readout = readout[0].text if readout else ""
    if not result.chart_readout.startswith("t "):
        problems.append("pointing at a chart did not show its values "
                        f"({result.chart_readout!r})")
    return problems


def _close(driver: Any, profile: str | Path) -> None:
    """Quit ``driver`` (when one was started; a failing quit is ignored) and delete its
    profile folder."""
    if driver is not None:
        try:
            driver.quit()
        except Exception:  # noqa: BLE001
            pass
    shutil.rmtree(profile, ignore_errors=True)


@dataclass
class PageShot:
    """A whole page as Chromium draws it: ``png`` (full height), ``height`` (CSS px),
    ``ink`` (share of pixels not in the page's most common colour, see
    :func:`image_ink`), ``console_errors``, ``message`` (empty when all went well) and
    ``layout``: where the first screen's parts are, in CSS px from the top of the page
    (``verdict``, ``pose_table`` and ``first_figure`` as [top, bottom] or None),
    ``open_details`` / ``details``, how many folded sections are open / there are, and
    ``charts`` / ``charts_ready``, how many chart places there are / were drawn."""

    path: str
    png: bytes | None
    height: int
    ink: float
    console_errors: list[str]
    message: str = ""
    layout: dict[str, Any] = field(default_factory=dict)


#: where the parts of the first screen are (see :class:`PageShot`)
_LAYOUT_JS = """
const box = e => { if (!e) return null; const r = e.getBoundingClientRect();
  return [r.top + window.scrollY, r.bottom + window.scrollY]; };
const pose = [...document.querySelectorAll('table')].find(
  t => t.caption && t.caption.textContent.startsWith('Final pose'));
const details = [...document.querySelectorAll('details')];
return {verdict: box(document.querySelector('p.verdict')), pose_table: box(pose),
        first_figure: box(document.querySelector('figure img, .geoauv-chart canvas')),
        charts: document.querySelectorAll('.geoauv-chart[data-chart]').length,
        charts_ready: Number(document.body.dataset.chartsReady || 0),
        details: details.length, open_details: details.filter(d => d.open).length};
"""


def image_ink(png: bytes) -> float:
    """Share of a PNG's pixels that differ from its most common colour (0 = blank).

    Colours are compared at 5 bits per channel, on at most about 200,000 sampled pixels.
    Needs Pillow (installed with matplotlib).

    Parameters
    ----------
    png : the PNG bytes.

    Returns
    -------
    float
        The share, in [0, 1].
    """
    import io

    from PIL import Image

    img = Image.open(io.BytesIO(png)).convert("RGB")
    step = max(1, int((img.width * img.height / 200_000) ** 0.5))
    small = img.reduce(step) if step > 1 else img
    colours = small.quantize(colors=32, method=Image.Quantize.FASTOCTREE).getcolors(64) or []
    total = sum(c for c, _ in colours)
    return 1.0 - max(c for c, _ in colours) / total if total else 0.0


def screenshot_pages(paths: list[str | os.PathLike[str]], timeout: float = 30, *,
                     chromium: str = CHROMIUM, chromedriver: str = CHROMEDRIVER,
                     width: int = 1280) -> list[PageShot]:
    """Open each page (file://) in one headless Chromium and take a full-height screenshot
    once it has loaded (and its 3D view, if any, reported ready).

    Raises nothing: a missing browser gives shots with ``png=None`` and the reason in
    ``message``.

    Parameters
    ----------
    paths : the pages.
    timeout : s, how long to wait for each page.
    chromium : the Chromium executable.
    chromedriver : the chromedriver executable.
    width : the window width in pixels.

    Returns
    -------
    list of PageShot
        One per page, in order.
    """
    reason = browser_unavailable_reason(chromium, chromedriver)
    if reason:
        return [PageShot(str(p), None, 0, 0.0, [], reason) for p in paths]
    from selenium import webdriver
    from selenium.common.exceptions import TimeoutException
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.support.ui import WebDriverWait

    profile = tempfile.mkdtemp(prefix="geoauv-chromium-")
    options = _chromium_options(chromium, (width, 900), profile)
    shots: list[PageShot] = []
    driver = None
    try:
        driver = webdriver.Chrome(service=Service(executable_path=chromedriver),
                                  options=options)
        driver.set_page_load_timeout(timeout)
        for path in paths:
            page = Path(path).resolve()
            message = ""
            try:
                driver.get(page.as_uri())
                try:
                    WebDriverWait(driver, timeout, poll_frequency=0.05).until(
                        lambda d: d.execute_script(
                            "return document.readyState === 'complete' && "
                            "(!document.getElementById('geoauv-viewer') || "
                            "document.body.dataset.viewerReady === '1') && "
                            "(!document.getElementById('geoauv-charts') || "
                            "document.body.dataset.chartsReady !== undefined)"))
                except TimeoutException:
                    message = "the page (or its 3D view or charts) never finished loading"
                height = int(driver.execute_script(
                    "return Math.ceil(document.documentElement.scrollHeight)") or 0)
                shot = driver.execute_cdp_cmd("Page.captureScreenshot", {
                    "format": "png", "captureBeyondViewport": True,
                    "clip": {"x": 0, "y": 0, "width": width, "height": max(1, height),
                             "scale": 1}})
                import base64

                png = base64.b64decode(shot["data"])
                errors = [str(e.get("message")) for e in driver.get_log("browser")
                          if e.get("level") == "SEVERE"]
                layout = driver.execute_script(_LAYOUT_JS) or {}
                shots.append(PageShot(str(page), png, height, image_ink(png), errors, message,
                                      dict(layout)))
            except Exception as err:  # noqa: BLE001 - report, never raise
                shots.append(PageShot(str(page), None, 0, 0.0, [], f"{type(err).__name__}: {err}"))
    except Exception as err:  # noqa: BLE001
        done = {s.path for s in shots}
        shots += [PageShot(str(p), None, 0, 0.0, [], f"browser error: {err}") for p in paths
                  if str(Path(p).resolve()) not in done]
    finally:
        _close(driver, profile)
    return shots


def main(argv: list[str] | None = None) -> int:
    """``python -m geoauv.report.browser FILE``: exit 0 when the page passes.

    Parameters
    ----------
    argv : the command-line words (default ``sys.argv[1:]``).

    Returns
    -------
    int
        0 the page passes, 1 it does not, 2 the check cannot run here.
    """
    parser = argparse.ArgumentParser(prog="python -m geoauv.report.browser",
                                     description="check a geoauv report in headless Chromium")
    parser.add_argument("file")
    parser.add_argument("--screenshot", help="write the viewer screenshot (PNG) here")
    parser.add_argument("--timeout", type=float, default=20)
    args = parser.parse_args(argv)
    res = check_page_in_chromium(args.file, timeout=args.timeout)
    if args.screenshot and res.screenshot_png:
        write_bytes(args.screenshot, res.screenshot_png)
    print(res.message)
    if not res.available:
        return 2
    return 0 if res.ok else 1


if __name__ == "__main__":
    sys.exit(main())
