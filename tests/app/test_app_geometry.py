"""A design on a mesh file: the bundled CalculiX deck of the NAFEMS FV16-type cantilever
plate (sections, material and clamp from its cards), solved through the design run and
checked against Leissa's plate frequencies (REFERENCES.md)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

import meshes
from flexgage.design import load_design
from flexgage.pipeline import run_design

DECK = Path(meshes.__file__).parent / "data" / "cantilever_plate.inp"
LEISSA_HZ = np.array([0.421, 1.029, 2.582, 3.306, 3.753, 6.555])
PLATE_DESIGN = f"""
[geometry]
kind = "file"
file = "{DECK.as_posix()}"
units = "m"
head_point = [10.0, 5.0, 0.0]
pivot = [-10.0, 5.0, 0.0]
[modes]
count = 4
[synthesis]
enabled = false
"""


def test_app_mesh_file_design(tmp_path):
    (tmp_path / "plate.toml").write_text(PLATE_DESIGN + """
[placement]
theta_step_deg = 15.0
open_loop_offtrack_nm = 0.0
[output]
mode_pictures = 1
dpi = 40
""")
    res = run_design(load_design(tmp_path / "plate.toml"), tmp_path / "res", quiet=True)
    st = {r.name: r.status for r in res.records}
    assert st == {"mesh": "ran", "modes": "ran", "placement": "ran", "synthesis": "disabled",
                  "report": "ran"}
    f = np.array(json.loads((tmp_path / "res" / "modes.json").read_text())["frequencies_hz"])
    # 10 x 10 quad4 mesh of a thin plate: the first four plate frequencies within 3 %
    # (the solver's own convergence tests are in tests/fem; this checks the wiring: units,
    # sections, material and the clamp of the deck all reach the solver)
    assert np.allclose(f, LEISSA_HZ[:4], rtol=0.03), f
    html = (tmp_path / "res" / "report.html").read_text()
    assert "disabled in the design (synthesis.enabled = false)" in html
    assert (tmp_path / "res" / "placement.csv").is_file()


def test_app_offtrack_target_needs_offtrack_motion(tmp_path, capsys):
    """The plate's modes are all out of plane: its head point has round-off off-track motion,
    so scaling w to a 5 nm off-track target is refused with a one-line error."""
    from flexgage.cli import main

    (tmp_path / "plate.toml").write_text(PLATE_DESIGN)
    code = main(["-q", "run", str(tmp_path / "plate.toml"), "--out", str(tmp_path / "res")])
    err = capsys.readouterr().err
    assert code == 2
    assert "placement.open_loop_offtrack_nm: no flexible mode moves the head off track" in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "res" / "report.html").exists()


def test_app_nastran_deck_design_keeps_the_decks_physics(tmp_path):
    """geometry.file = a Femap-style Nastran deck with a tip mass on an RBE3 (issue 10): the
    design's modes are the deck's (lumped mass, CP frame, the mass) - the same as
    `flexgage modes FILE` - and the report lists the reader's notes."""
    import shutil

    from fem.file_model import model_from_file
    from fem.modal_analysis import modal_analysis

    src = Path(__file__).parents[1] / "meshes" / "decks" / "nastran"
    shutil.copytree(src / "include", tmp_path / "include")
    text = (src / "plate_femap.dat").read_text().replace("ENDDATA", (
        "GRID         100       7     .06    .006      0.\nCONM2        900     100            5.-3\n"
        "RBE3         901             100     123      1.     123      61      62\n"
        "+             63      64      65\nENDDATA"))
    (tmp_path / "plate.dat").write_text(text)
    (tmp_path / "d.toml").write_text(f"""
[geometry]
kind = "file"
file = "{(tmp_path / 'plate.dat').as_posix()}"
units = "m"
[modes]
count = 3
[placement]
enabled = false
[synthesis]
enabled = false
""")
    res = run_design(load_design(tmp_path / "d.toml"), tmp_path / "res", quiet=True)
    assert {r.name: r.status for r in res.records}["modes"] == "ran"
    f = np.array(json.loads((tmp_path / "res" / "modes.json").read_text())["frequencies_hz"])
    fm = model_from_file(tmp_path / "plate.dat")
    np.testing.assert_allclose(f, modal_analysis(fm.model, n=3, check=False).frequencies_hz, rtol=1e-9)
    html = (tmp_path / "res" / "report.html").read_text()
    import html as html_lib

    assert "Reader: mass matrix: lumped (Nastran's default lumped mass" in html_lib.unescape(html)
