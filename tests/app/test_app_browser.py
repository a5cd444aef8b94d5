"""The report in headless Chromium (via chromedriver's HTTP API, no selenium): no console,
JavaScript or network errors, every embedded image decodes, and a full-page screenshot
has non-trivial content. Skipped when chromium/chromedriver are not installed."""

from __future__ import annotations

import base64
import io
import json
import shutil
import socket
import subprocess
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from external_tools import require_tool

from app_fixtures import small_run  # noqa: F401


@pytest.fixture(autouse=True)
def _need_chromium():
    require_tool("chromium", "chromium chromium-driver")
    require_tool("chromedriver", "chromium chromium-driver")


CHROME_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
               "--disable-background-networking", "--disable-component-update", "--disable-sync",
               "--window-size=1200,1000"]


class Chrome:
    """A minimal W3C WebDriver client for chromedriver (urllib only)."""

    def __init__(self, user_data: Path) -> None:
        s = socket.socket()
        s.bind(("127.0.0.1", 0))
        self.port = s.getsockname()[1]
        s.close()
        self.proc = subprocess.Popen(["chromedriver", f"--port={self.port}"],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        for _ in range(100):
            try:
                self._req("GET", "/status")
                break
            except OSError:
                time.sleep(0.1)
        caps = {"capabilities": {"alwaysMatch": {
            "browserName": "chrome",
            "goog:chromeOptions": {"binary": shutil.which("chromium"),
                                   "args": CHROME_ARGS + [f"--user-data-dir={user_data}"]},
            "goog:loggingPrefs": {"browser": "ALL"},
        }}}
        self.sid = self._req("POST", "/session", caps)["value"]["sessionId"]

    def _req(self, method: str, path: str, body=None):
        data = None if body is None else json.dumps(body).encode()
        r = urllib.request.Request(f"http://127.0.0.1:{self.port}{path}", data=data, method=method,
                                   headers={"Content-Type": "application/json"})
        with urllib.request.urlopen(r, timeout=90) as f:
            return json.loads(f.read())

    def get(self, url: str) -> None:
        self._req("POST", f"/session/{self.sid}/url", {"url": url})

    def logs(self) -> list[dict]:
        return self._req("POST", f"/session/{self.sid}/se/log", {"type": "browser"})["value"]

    def js(self, script: str):
        return self._req("POST", f"/session/{self.sid}/execute/sync", {"script": script, "args": []})["value"]

    def full_screenshot(self) -> bytes:
        v = self._req("POST", f"/session/{self.sid}/goog/cdp/execute",
                      {"cmd": "Page.captureScreenshot",
                       "params": {"captureBeyondViewport": True, "format": "png"}})["value"]
        return base64.b64decode(v["data"])

    def close(self) -> None:
        try:
            self._req("DELETE", f"/session/{self.sid}")
        finally:
            self.proc.terminate()
            self.proc.wait(timeout=30)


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
    html = report.read_text()
    assert "http://" not in html and "https://" not in html  # self-contained
    chrome.get(report.as_uri())
    severe = [e for e in chrome.logs() if e["level"] in ("SEVERE", "WARNING")]
    assert severe == []
    n_img, n_ok = chrome.js("return [document.images.length, Array.from(document.images)"
                            ".filter(i => i.complete && i.naturalWidth > 0).length]")
    assert n_img >= 1 and n_ok == n_img
    ids = chrome.js("return Array.from(document.querySelectorAll('section')).map(s => s.id)")
    assert ids == ["summary", "modes", "placement", "sensor", "controller", "inputs", "provenance"]
    png = chrome.full_screenshot()
    (tmp_path / "report.png").write_bytes(png)
    from matplotlib.image import imread

    im = imread(io.BytesIO(png))
    h, w = im.shape[:2]
    assert w >= 1000 and h > 1500  # a long page, not a blank viewport
    gray = im[..., :3].mean(axis=2)
    non_white = (gray < 0.95).mean()
    assert 0.03 < non_white < 0.9  # text, tables and figures, not an empty or black page
    # colour content (figures), not only black text
    sat = im[..., :3].max(axis=2) - im[..., :3].min(axis=2)
    assert (sat > 0.2).mean() > 0.005
    assert len(np.unique((gray * 255).astype(np.uint8))) > 50
