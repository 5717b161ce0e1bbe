"""The report in a real browser: headless Chromium via selenium; never skipped."""

from __future__ import annotations

from pathlib import Path

import pytest
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.support.ui import WebDriverWait

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"
FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-dev-shm-usage",
    "--window-size=1280,1600",
)

ELEMENTS_JS = """
return Array.from(document.querySelectorAll('img, svg'))
  .filter(e => e.tagName.toLowerCase() === 'img' || !e.parentElement.closest('svg'))
  .map(e => {
    const r = e.getBoundingClientRect();
    const img = e.tagName.toLowerCase() === 'img';
    return {tag: e.tagName, id: (e.closest('figure') || {}).id || '', w: r.width, h: r.height,
            loaded: img ? (e.complete && e.naturalWidth > 0) : e.childElementCount > 0};
  });
"""


@pytest.fixture
def driver(tmp_path: Path):
    """Headless Chromium; if it cannot start, the test errors (it is never skipped)."""
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in FLAGS:
        options.add_argument(flag)
    options.add_argument(f"--user-data-dir={tmp_path / 'chromium-profile'}")
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    browser = webdriver.Chrome(options=options, service=Service(CHROMEDRIVER))
    try:
        yield browser
    finally:
        browser.quit()


def test_report_in_headless_chromium(driver, two_run_page, tmp_path):
    page, timing = two_run_page
    driver.get(page.resolve().as_uri())
    WebDriverWait(driver, 20).until(
        lambda d: d.execute_script("return document.readyState") == "complete"
    )
    assert driver.title == "coordtool report: 2 runs"

    errors = [e for e in driver.get_log("browser") if e["level"] in {"SEVERE", "ERROR"}]
    assert errors == [], f"console errors: {errors}"

    elements = driver.execute_script(ELEMENTS_JS)
    assert len(elements) == timing.figure_count == 11
    for el in elements:
        assert el["loaded"], f"{el} did not load"
        assert el["w"] > 100 and el["h"] > 100, f"{el} has no size"

    resources = driver.execute_script(
        "return performance.getEntriesByType('resource').map(e => e.name)"
    )
    assert resources == [], f"the page fetched {resources}"

    height = driver.execute_script("return document.documentElement.scrollHeight")
    driver.set_window_size(1280, min(int(height), 12000))
    shot = tmp_path / "report-screenshot.png"
    assert driver.save_screenshot(str(shot))
    assert shot.stat().st_size > 50_000
