"""Names from a user's files reach the report as text, never as markup: a gmsh physical group,
a node set, a material and the mesh file itself named like HTML (jinja2 autoescape)."""

from __future__ import annotations

import json
from pathlib import Path

import meshes
from flexgage.design import load_design
from flexgage.pipeline import run_design

DECK = Path(meshes.__file__).parent / "data" / "cantilever_plate.inp"
REGION = "<img src=x onerror=alert(1)>"
NODE_SET = "<script>alert(2)</script>"
MATERIAL = "\"><svg onload=alert(3)>"
FILE = "<b>plate</b>&.msh"

q = json.dumps  # a JSON string is a valid TOML basic string (and key) for these names
DESIGN = f"""
[geometry]
kind = "file"
file = {q(FILE)}
head_point = [10.0, 5.0, 0.0]
pivot = [-10.0, 5.0, 0.0]
[geometry.sections.{q(REGION)}]
material = {q(MATERIAL)}
thickness = 1e-3
[materials.{q(MATERIAL)}]
E = 2.0e11
[[supports]]
node_set = {q(NODE_SET)}
[modes]
count = 2
[placement]
regions = [{q(REGION)}]
theta_step_deg = 45.0
open_loop_offtrack_nm = 0.0
[synthesis]
enabled = false
use_gages = false
[output]
mode_pictures = 1
dpi = 30
vtu = false
"""


def test_app_report_escapes_hostile_names(tmp_path):
    m = meshes.read(DECK)
    m.regions = {REGION: m.regions["plate"]}
    m.node_sets = {NODE_SET: m.node_sets["clamp"]}
    m.deck = None
    meshes.write_msh(m, tmp_path / FILE)
    back = meshes.read(tmp_path / FILE)
    assert REGION in back.regions and NODE_SET in back.node_sets  # the names survive the reader
    (tmp_path / "d.toml").write_text(DESIGN)
    res = run_design(load_design(tmp_path / "d.toml"), tmp_path / "res", quiet=True)
    assert res.record("placement").status == "ran"
    html = (tmp_path / "res" / "report.html").read_text()
    for name in (REGION, NODE_SET, MATERIAL, FILE):
        assert name not in html, name
    assert "&lt;img src=x onerror=alert(1)&gt;" in html  # region table, placement text
    assert "&lt;script&gt;alert(2)&lt;/script&gt;" in html  # node-set table
    assert "&lt;b&gt;plate&lt;/b&gt;&amp;.msh" in html  # geometry row
    assert "<script" not in html and "<svg" not in html
    assert html.count("<img ") == html.count('<img alt="') == html.count('src="data:image/png;base64,')
