"""The page of `wyfiwyg watch` in a real browser: Debian's headless Chromium, driven by Selenium through
Debian's chromedriver (never a browser or driver Selenium would download). It loads the page, the test
edits the shot file, the page shows the new summary by itself; a broken edit shows its error and the old
plan stays. With CI=true a missing browser fails; elsewhere the test skips, saying what to install."""

from __future__ import annotations

import io
import os
import re
import shutil
import time
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import SHOTS_DIR
from tests.watch.test_watch import BROKEN
from tests.watch.test_watch_cli import WAIT_S, Watcher

CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")


def _needs(what: str) -> None:
    if os.environ.get("CI") == "true":
        pytest.fail(f"CI=true and {what}: .ci/run installs it (apt-get install chromium chromium-driver)")
    pytest.skip(f"{what} (apt-get install chromium chromium-driver; pip install selenium)")


@pytest.fixture
def browser(monkeypatch):
    missing = [str(p) for p in (CHROMIUM, CHROMEDRIVER) if not p.exists()]
    if missing:
        _needs(f"no {' or '.join(missing)}")
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        _needs("no selenium")
    monkeypatch.setenv("SE_OFFLINE", "true")  # Selenium Manager, should anything call it, downloads nothing
    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                "--window-size=1400,1000", "--no-first-run", "--disable-extensions"):
        options.add_argument(arg)
    driver = webdriver.Chrome(service=Service(executable_path=str(CHROMEDRIVER)), options=options)
    yield driver
    driver.quit()


def _until(driver, condition, what: str):
    from selenium.common.exceptions import TimeoutException
    from selenium.webdriver.support.ui import WebDriverWait

    try:
        return WebDriverWait(driver, WAIT_S, poll_frequency=0.02).until(lambda d: condition(d))
    except TimeoutException:
        pytest.fail(f"the page never showed {what}")


def _text(driver, css: str) -> str:
    return driver.execute_script("const e = document.querySelector(arguments[0]); return e ? e.textContent : ''", css)


def _frame(driver, prop: str):
    """A property of the camera view's image."""
    return driver.execute_script(f"return document.querySelector('#shot-0 img.frame').{prop}")


def test_the_page_follows_the_saves(browser, tmp_path, record_property):
    from PIL import Image

    shot = tmp_path / "r.yaml"
    shutil.copy(SHOTS_DIR / "reveal.yaml", shot)
    shutil.copy(SHOTS_DIR / "orbit.yaml", tmp_path / "o.yaml")
    w = Watcher(tmp_path, shot.name, "o.yaml", "--port", 0)
    try:
        url = re.search(r"http://127\.0\.0\.1:\d+/", w.wait_for("err", "^serving ")).group(0)
        browser.get(url)
        _until(browser, lambda d: "church reveal  20.0" in _text(d, "#shot-0 pre.summary"), "the first plan")
        _until(browser, lambda d: _frame(d, "naturalWidth") == 640, "the camera frame")
        _until(browser, lambda d: "o.yaml" in _text(d, "#shot-1 h2")
               and "lighthouse orbit" in _text(d, "#shot-1 pre.summary"), "the second shot's own section")
        # reveal's wall and dome, orbit's lighthouse: drawn as they stand, each with its clearance dashed
        count = "return document.querySelectorAll(arguments[0]).length"
        assert [browser.execute_script(count, f"#shot-{i} svg polygon.{kind}") for i in (0, 1)
                for kind in ("solid", "keepout")] == [2, 2, 1, 1]
        screenshot = np.asarray(Image.open(io.BytesIO(browser.get_screenshot_as_png())).convert("RGB"))
        assert len(np.unique(screenshot.reshape(-1, 3), axis=0)) > 200 and screenshot.std() > 20  # not blank

        saved = time.perf_counter()
        shot.write_text(shot.read_text().replace("church reveal", "edited reveal").replace("time: 20", "time: 24"))
        _until(browser, lambda d: "edited reveal  24.0" in _text(d, "#shot-0 pre.summary"), "the edited plan")
        record_property("save_to_page_s", round(time.perf_counter() - saved, 3))  # bench/ measures the bound
        assert browser.execute_script("return document.querySelector('#shot-0 .timeline').max") == "24"
        # the timeline asks for the frame at the time chosen, and it comes
        browser.execute_script("const s = document.querySelector('#shot-0 .timeline'); s.value = 17.5;"
                               "s.dispatchEvent(new Event('input'));")
        _until(browser, lambda d: "t=17.500" in _frame(d, "src") and _frame(d, "complete")
               and _frame(d, "naturalWidth"), "the frame at 17.5 s")
        assert _text(browser, "#shot-0 .time") == "t = 17.50 s"

        shot.write_text(BROKEN)
        _until(browser, lambda d: "invalid YAML" in _text(d, "#shot-0 .errors"), "the broken save's error")
        errors = _text(browser, "#shot-0 .errors")
        assert "error: r.yaml:5:1: invalid YAML" in errors and "last good one" in errors
        assert "edited reveal  24.0" in _text(browser, "#shot-0 pre.summary")  # the old plan stays
        assert _text(browser, "#shot-0 .status") == "error"
        assert len(browser.find_elements("css selector", "#shot-0 .keyframes img")) == 10
        code, err = w.interrupt()
    finally:
        w.kill()
    assert code == 130 and "Traceback" not in err
