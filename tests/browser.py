"""Headless Chromium for the page tests (report.html, study.html), driven through
chromedriver's W3C HTTP API with urllib (no selenium): console errors, image decoding and a
full-page screenshot. ``.ci/run`` installs the Debian packages; elsewhere the tests skip."""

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
from external_tools import require_tool

__all__ = ["Chrome", "CHROME_ARGS", "need_chromium", "check_page"]


def need_chromium() -> None:
    """Fail (CI) or skip (elsewhere) without chromium and chromedriver."""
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



def check_page(chrome: Chrome, page: Path, shot: Path) -> list[str]:
    """Open ``page``: no console errors or warnings, every image decodes, a long full-page
    screenshot (saved to ``shot``) with text, tables and coloured figures. Returns the ids of
    the page's sections."""
    from matplotlib.image import imread

    html = page.read_text()
    assert "http://" not in html and "https://" not in html  # self-contained
    chrome.get(page.as_uri())
    severe = [e for e in chrome.logs() if e["level"] in ("SEVERE", "WARNING")]
    assert severe == []
    n_img, n_ok = chrome.js("return [document.images.length, Array.from(document.images)"
                            ".filter(i => i.complete && i.naturalWidth > 0).length]")
    assert n_img >= 1 and n_ok == n_img
    png = chrome.full_screenshot()
    shot.write_bytes(png)
    im = imread(io.BytesIO(png))
    h, w = im.shape[:2]
    assert w >= 1000 and h > 1500  # a long page, not a blank viewport
    gray = im[..., :3].mean(axis=2)
    assert 0.03 < (gray < 0.95).mean() < 0.9  # text, tables and figures; not empty or black
    sat = im[..., :3].max(axis=2) - im[..., :3].min(axis=2)
    assert (sat > 0.2).mean() > 0.005  # colour figures, not only black text
    assert len(np.unique((gray * 255).astype(np.uint8))) > 50
    return chrome.js("return Array.from(document.querySelectorAll('section')).map(s => s.id)")
