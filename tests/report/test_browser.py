"""The report in a real browser: headless Chromium via selenium; never skipped."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pytest
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.support.ui import WebDriverWait

pytestmark = pytest.mark.slow  # a real headless Chromium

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
RESOURCES_JS = "return performance.getEntriesByType('resource').map(e => e.name)"


@dataclass(frozen=True)
class PageCheck:
    """What the browser saw: console errors, images/SVGs, and fetched resources."""

    errors: list[dict]
    elements: list[dict]
    resources: list[str]

    @property
    def broken(self) -> list[dict]:
        return [e for e in self.elements if not e["loaded"] or e["w"] <= 100 or e["h"] <= 100]


@pytest.fixture(scope="module")
def driver(tmp_path_factory: pytest.TempPathFactory):
    """Headless Chromium; if it cannot start, the tests error (they are never skipped)."""
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in FLAGS:
        options.add_argument(flag)
    options.add_argument(f"--user-data-dir={tmp_path_factory.mktemp('chromium-profile')}")
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    browser = webdriver.Chrome(options=options, service=Service(CHROMEDRIVER))
    try:
        yield browser
    finally:
        browser.quit()


def open_page(driver, page: Path) -> PageCheck:
    driver.get_log("browser")  # drop what earlier pages logged
    driver.get(page.resolve().as_uri())
    WebDriverWait(driver, 20).until(
        lambda d: d.execute_script("return document.readyState") == "complete"
    )
    errors = [e for e in driver.get_log("browser") if e["level"] in {"SEVERE", "ERROR"}]
    return PageCheck(
        errors, driver.execute_script(ELEMENTS_JS), driver.execute_script(RESOURCES_JS)
    )


def test_report_in_headless_chromium(driver, two_run_page, tmp_path):
    page, timing = two_run_page
    seen = open_page(driver, page)
    assert driver.title == "coordtool report: 2 runs"
    assert seen.errors == [], f"console errors: {seen.errors}"
    assert len(seen.elements) == timing.figure_count == 11
    assert seen.broken == [], f"not loaded or without size: {seen.broken}"
    assert seen.resources == [], f"the page fetched {seen.resources}"

    height = driver.execute_script("return document.documentElement.scrollHeight")
    driver.set_window_size(1280, min(int(height), 12000))
    shot = tmp_path / "report-screenshot.png"
    assert driver.save_screenshot(str(shot))
    assert shot.stat().st_size > 50_000
    driver.set_window_size(1280, 1600)


def test_the_checks_catch_a_broken_page(driver, tmp_path):
    """Control: the same checks see a console error, a broken image and a failed fetch."""
    page = tmp_path / "broken.html"
    page.write_text(
        "<!DOCTYPE html><html><head><title>broken</title></head><body>"
        '<img src="data:image/png;base64,AAAA" width="300" height="300">'
        '<img src="missing.png" width="300" height="300">'
        "<script>console.error('boom')</script></body></html>"
    )
    seen = open_page(driver, page)
    assert any("boom" in e["message"] for e in seen.errors)
    assert len(seen.broken) == 2
    assert any("missing.png" in e["message"] for e in seen.errors), "a failed fetch is an error"
