"""The watch page's side view over a terrain model in a real browser (skipped as test_watch_browser is,
when Chromium is missing): hillside's ground, its clearance band, and the keyframes' heights above it."""

from __future__ import annotations

import re
import shutil

from tests.conftest import SHOTS_DIR
from tests.e2e.test_watch_browser import _text, _until, browser  # noqa: F401 - the fixture
from tests.watch.test_watch_cli import Watcher


def test_the_page_shows_the_ground_profile(browser, tmp_path):  # noqa: F811 - the fixture
    shutil.copy(SHOTS_DIR / "hillside.yaml", tmp_path / "hillside.yaml")
    shutil.copytree(SHOTS_DIR / "terrain", tmp_path / "terrain")
    w = Watcher(tmp_path, "hillside.yaml", "--port", 0)
    try:
        url = re.search(r"http://127\.0\.0\.1:\d+/", w.wait_for("err", "^serving ")).group(0)
        browser.get(url)
        _until(browser, lambda d: "hillside" in _text(d, "#shot-0 pre.summary"), "the plan")
        count = "return document.querySelectorAll(arguments[0]).length"
        assert browser.execute_script(count, "#shot-0 .side svg path.ground") == 1
        assert browser.execute_script(count, "#shot-0 .side svg path.clearance") == 1
        assert [t.strip() for t in browser.execute_script(
            "return [...document.querySelectorAll('#shot-0 .side svg text.agl')].map((e) => e.textContent)")] \
            == ["15 m", "30 m", "40 m", "35 m"]
        title = browser.execute_script("return document.querySelector('#shot-0 .side').previousSibling.textContent")
        assert "S36E149.hgt.zip" in title and "clearance 12 m" in title
        code, err = w.interrupt()
    finally:
        w.kill()
    assert code == 130 and "Traceback" not in err
