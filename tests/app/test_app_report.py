"""Golden test of the report's structure, plus its content on the small design."""

from __future__ import annotations

import json
import os
import re
from html.parser import HTMLParser
from pathlib import Path

from app_fixtures import small_run  # noqa: F401

GOLDEN = Path(__file__).with_name("golden_report_structure.json")


class _Structure(HTMLParser):
    """Section ids, h1-h3 headings, figure ids and table header rows, in page order."""

    def __init__(self) -> None:
        super().__init__()
        self.items: list[list[str]] = []
        self._text: list[str] | None = None
        self._tag = ""
        self._in_thead = False
        self._header: list[str] = []
        self.scripts = 0
        self.external = []
        self.images = 0

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "section":
            self.items.append(["section", a.get("id", "")])
        elif tag == "figure":
            self.items.append(["figure", a.get("id", "")])
        elif tag in ("h1", "h2", "h3", "th"):
            self._text, self._tag = [], tag
        elif tag == "thead":
            self._in_thead, self._header = True, []
        elif tag == "script":
            self.scripts += 1
        elif tag == "img":
            self.images += 1
            if not a.get("src", "").startswith("data:image/png;base64,"):
                self.external.append(a.get("src"))
        elif tag in ("link", "iframe", "object", "embed"):
            self.external.append(tag)

    def handle_data(self, data):
        if self._text is not None:
            self._text.append(data)

    def handle_endtag(self, tag):
        if tag == self._tag and self._text is not None:
            text = "".join(self._text).strip()
            if tag == "th":
                self._header.append(text)
            else:
                self.items.append([tag, text if tag != "h1" else "title"])
            self._text = None
        elif tag == "thead":
            self._in_thead = False
            self.items.append(["table", " | ".join(self._header)])


def structure(html: str) -> _Structure:
    p = _Structure()
    p.feed(html)
    return p


def test_app_report_structure_golden(small_run):
    d, res = small_run
    html = (d / "res" / "report.html").read_text()
    s = structure(html)
    assert s.scripts == 0 and s.external == []  # self-contained, no JavaScript
    if os.environ.get("FLEXGAGE_REGEN_GOLDEN"):
        GOLDEN.write_text("[\n" + ",\n".join(json.dumps(i, ensure_ascii=False) for i in s.items)
                          + "\n]\n")
    golden = json.loads(GOLDEN.read_text())
    assert s.items == golden


def test_app_report_content(small_run):
    d, res = small_run
    out = d / "res"
    html = (out / "report.html").read_text()
    modes = json.loads((out / "modes.json").read_text())
    # every frequency of modes.json is in the mode table, with its type label
    for f, lab in zip(modes["frequencies_hz"], modes["mode_labels"]):
        assert f"{f:.4g}" in html and lab in html
    # the best gage and PES sigma of the machine-readable files appear on the page
    pj = json.loads((out / "placement.json").read_text())
    b = pj["best"][0]
    assert re.search(rf"<td[^>]*>{b['element']}</td>", html)
    sj = json.loads((out / "synthesis.json").read_text())
    assert f"{sj['pes_sigma_nm']:.4g}" in html
    # the exact inputs: the page embeds the resolved design
    assert "theta_step_deg = 10.0" in html and "count = 4" in html
    # figures: mesh, 2 mode shapes, placement map/orientation/requirement, Bode, S, PES
    figs = re.findall(r'<figure id="fig-([a-z0-9_]+)"', html)
    assert figs == ["mesh", "mode01", "mode02", "placement_map", "placement_theta",
                    "sensor_requirement", "bode", "sensitivity", "pes"]
    assert res.summary["pes"]["sigma_nm"] == sj["pes_sigma_nm"]
