"""The report in headless Chromium (the harness of tests/browser.py): no console,
JavaScript or network errors, every embedded image decodes, and a full-page screenshot
has non-trivial content. Skipped when chromium/chromedriver are not installed."""

from __future__ import annotations

from pathlib import Path

import pytest
from browser import Chrome, check_page, need_chromium

from app_fixtures import small_run  # noqa: F401


@pytest.fixture(autouse=True)
def _need_chromium():
    need_chromium()


@pytest.fixture(scope="module")
def chrome(tmp_path_factory):
    c = Chrome(tmp_path_factory.mktemp("chrome-profile"))
    yield c
    c.close()


@pytest.fixture(scope="module")
def report(small_run) -> Path:
    return small_run[0] / "res" / "report.html"


def test_app_browser_detects_errors(chrome, tmp_path):
    """The harness itself: a page with a script error and a missing resource is caught."""
    bad = tmp_path / "bad.html"
    bad.write_text('<html><body><script>nosuchfunction();</script>'
                   '<img src="missing.png"></body></html>')
    chrome.get(bad.as_uri())
    severe = [e for e in chrome.logs() if e["level"] == "SEVERE"]
    assert any("nosuchfunction" in e["message"] for e in severe)
    assert any("missing.png" in e["message"] for e in severe)


def test_app_report_in_chromium(chrome, report, tmp_path):
    ids = check_page(chrome, report, tmp_path / "report.png")
    assert ids == ["summary", "modes", "placement", "sensor", "controller", "inputs", "provenance"]
