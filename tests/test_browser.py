"""What a user opens, opened in a real Chromium (Debian's ``chromium``, driven by playwright's Python API).

A generated ``replay.html`` and one ``report.html`` per chapter load without a console error, their 3D canvas
is not blank (its pixels differ from the background) and the report lists every metric of metrics.json; the
live ``interact`` page answers a click on its Push button by moving the vehicle the way the push says.
Screenshots go to each test's output folder; with ``DRAKE_HRI_UPDATE_SCREENSHOTS=1`` they are also copied to
``docs/img/`` (the README's tour).
"""

from __future__ import annotations

import io
import json
import os
import pathlib
import shutil
import tempfile
import threading
import time

import numpy as np
import pytest

CHROMIUM = "/usr/bin/chromium"
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]
DOCS_IMG = pathlib.Path(__file__).resolve().parents[1] / "docs" / "img"
#: A canvas is blank when fewer than this fraction of its pixels differ from its corner's colour.
MIN_DRAWN_FRACTION = 0.01
#: The README's screenshots are taken at 1280 x 800; the checks alone run at a quarter of the pixels, since
#: Chromium draws WebGL in software here and every frame takes CPU from the simulation and the other tests.
UPDATE_SCREENSHOTS = os.environ.get("DRAKE_HRI_UPDATE_SCREENSHOTS") == "1"
VIEWPORT = {"width": 1280, "height": 800} if UPDATE_SCREENSHOTS else {"width": 640, "height": 400}
#: For the same reason the pages draw at most 10 frames a second (Meshcat's render loop asks for 60).
THROTTLE_FRAMES = "" if UPDATE_SCREENSHOTS else """
    const raf = window.requestAnimationFrame.bind(window);
    window.requestAnimationFrame = (callback) => setTimeout(() => raf(callback), 100);
"""

#: One report per chapter (run briefly): scenario -> --set overrides.
CHAPTER_REPORTS = {
    "ch2_hover_constant_wind": "{duration_s: 3.0}",
    "ch3_push_hover": "{duration_s: 5.0}",
    "ch4_astc_nominal": "{duration_s: 2.0, analysis: {transient_s: 0.5}}",
    "ch5_reorient_hover": "{duration_s: 2.0}",
    "ch6_hri_fully_actuated": "{duration_s: 2.0}",
}


@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright
    assert os.path.exists(CHROMIUM), f"{CHROMIUM} missing: apt-get install -y chromium"
    profile = tempfile.mkdtemp(prefix="drake_hri_chromium_")
    with sync_playwright() as p:
        context = p.chromium.launch_persistent_context(profile, executable_path=CHROMIUM, args=FLAGS,
                                                       headless=True, viewport=VIEWPORT)
        context.add_init_script(THROTTLE_FRAMES)
        yield context
        context.close()
    shutil.rmtree(profile, ignore_errors=True)


@pytest.fixture
def open_page(browser):
    """``open_page(url)``: (page, console errors) in the module's browser; the page is closed after the test
    (an open replay page keeps drawing WebGL in software, taking CPU from the tests after it)."""
    pages = []

    def open_(url):
        page, errors = _open(browser, url)
        pages.append(page)
        return page, errors
    yield open_
    for page in pages:
        page.close()


def _open(browser, url):
    """(page, console errors): every console message of type error and every uncaught exception."""
    page = browser.new_page()
    errors = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(f"uncaught: {e}"))
    page.goto(url)
    return page, errors


def _drawn_fraction(png: bytes) -> float:
    from PIL import Image
    pixels = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=int)
    background = pixels[0, 0]
    return float(np.mean(np.any(np.abs(pixels - background) > 8, axis=2)))


def _canvas_drawn(canvas, path: pathlib.Path, timeout_s: float = 60.0) -> float:
    """The drawn fraction of ``canvas`` once it is drawn (screenshots every 0.25 s until it is, or until
    ``timeout_s``: the last one's fraction, saved to ``path``)."""
    canvas.wait_for(state="visible", timeout=timeout_s * 1000)
    deadline = time.monotonic() + timeout_s
    while True:
        drawn = _drawn_fraction(canvas.screenshot(path=str(path)))
        if drawn > MIN_DRAWN_FRACTION or time.monotonic() > deadline:
            return drawn
        canvas.page.wait_for_timeout(250)


def _keep(path: pathlib.Path, name: str) -> None:
    if UPDATE_SCREENSHOTS:
        DOCS_IMG.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(path, DOCS_IMG / name)


def test_hover_replay_renders(open_page, tmp_path):
    from drake_hri import scenarios
    scenarios.run("hover", tmp_path, overrides_yaml="{duration_s: 2.0}", progress=False)
    page, errors = open_page((tmp_path / "replay.html").as_uri())
    drawn = _canvas_drawn(page.locator("canvas").first, tmp_path / "hover_replay.png")
    page.screenshot(path=str(tmp_path / "hover_replay_page.png"))
    assert errors == []
    assert drawn > MIN_DRAWN_FRACTION
    _keep(tmp_path / "hover_replay_page.png", "hover_replay.png")


@pytest.mark.parametrize("name", sorted(CHAPTER_REPORTS))
def test_chapter_report_renders_and_lists_every_metric(open_page, tmp_path, name):
    from drake_hri import scenarios
    from drake_hri.report import write_report
    result = scenarios.run(name, tmp_path, overrides_yaml=CHAPTER_REPORTS[name], progress=False)
    write_report(result, tmp_path)
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    page, errors = open_page((tmp_path / "report.html").as_uri())
    for key in metrics:
        row = page.locator(f'[id="metric-{key}"]')
        assert row.count() == 1, key
        assert row.locator("code").inner_text() == key
    assert page.locator("#metrics tr").count() == len(metrics) + 1
    assert page.locator("#metrics td.thesis").count() == len(metrics)   # the thesis' value, or an empty cell
    page.frame_locator("iframe").locator("canvas").first.wait_for(state="visible", timeout=60_000)
    drawn = _canvas_drawn(page.locator("iframe"), tmp_path / "replay_canvas.png")  # the embedded replay
    page.screenshot(path=str(tmp_path / f"{name}_report.png"))   # the top: description, metrics
    _keep(tmp_path / f"{name}_report.png", f"{name}_report.png")
    assert errors == []
    assert drawn > MIN_DRAWN_FRACTION


def _press_push_in_browser(url, shots: pathlib.Path, result: dict) -> None:
    """A person at the page: opens it, clicks Push, holds 2.5 s, clicks again (its own Chromium: playwright's
    sync API belongs to the thread that started it, Meshcat's to the main thread that simulates)."""
    from playwright.sync_api import sync_playwright
    from drake_hri.interact import PUSH
    profile = tempfile.mkdtemp(prefix="drake_hri_chromium_")
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch_persistent_context(profile, executable_path=CHROMIUM, args=FLAGS,
                                                           headless=True, viewport=VIEWPORT)
            browser.add_init_script(THROTTLE_FRAMES)
            page, errors = _open(browser, url)
            canvas = page.locator("canvas").first
            canvas.wait_for(state="visible", timeout=60_000)
            opener = page.get_by_text("Open Controls", exact=True)
            if opener.count() and opener.is_visible():
                opener.click()
            push = page.get_by_text(PUSH, exact=True)
            push.wait_for(state="visible", timeout=60_000)
            push.click()
            page.wait_for_timeout(2500)
            page.screenshot(path=str(shots / "interact.png"))
            push.click()
            page.wait_for_timeout(300)
            result["drawn"] = _drawn_fraction(canvas.screenshot())
            result["errors"] = errors
            browser.close()
    except Exception as e:  # noqa: BLE001 - reported by the test
        result["failure"] = e
    finally:
        shutil.rmtree(profile, ignore_errors=True)


def test_interact_page_answers_a_push(tmp_path):
    from drake_hri.interact import FORCE, POINT, PUSH, InteractiveSession
    from drake_hri.viz import StartMeshcat
    meshcat = StartMeshcat()
    session = InteractiveSession("quadrotor", meshcat=meshcat, realtime_rate=1.0)
    meshcat.SetSliderValue(POINT, 0.0)
    meshcat.SetSliderValue(FORCE, 5.0)   # the push
    result = {}
    person = threading.Thread(target=_press_push_in_browser, args=(meshcat.web_url(), tmp_path, result))
    person.start()
    at_click = {}
    while person.is_alive() and session.context.get_time() < 120.0:
        session.advance(0.05)     # the hand reads the button at its next update, within this chunk
        at_click.setdefault(meshcat.GetButtonClicks(PUSH), session.position())
    person.join()
    assert "failure" not in result, result.get("failure")
    assert meshcat.GetButtonClicks(PUSH) == 2
    moved = at_click[2] - at_click[1]
    assert moved[0] < -0.05, moved          # the push at s_1 (+x_B) towards the centre moves it along -x
    assert abs(moved[1]) < 0.2 * abs(moved[0]), moved
    assert result["errors"] == []
    assert result["drawn"] > MIN_DRAWN_FRACTION
    _keep(tmp_path / "interact.png", "interact.png")
