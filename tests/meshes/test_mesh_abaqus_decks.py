"""Abaqus/CalculiX decks of ``tests/meshes/decks/abaqus`` solved by flexgage and by CalculiX
(``ccx``) on the same deck, and against analytic answers.

Tolerances (measured on these meshes): ccx expands S8R shells into C3D20R bricks and B31/B32
beams into C3D20R bricks of their section, flexgage solves Kirchhoff facets (each S8R split into
four) and Euler-Bernoulli beams: the first six modes of the S8R plate agree to 0.8 %, of the
stiffened T-joint panel to 1.6 % (ccx's rigid knot at the T-junction against shared rotations;
both converge towards each other under refinement), the strip's first four to 1.3 %; all
within the 2 % of issue 10. With element normals that disagree, ccx's expansion puts knots at
every flip and stiffens the plate by up to 12 % (measured), so the flipped deck is checked
against the consistently oriented one instead: it is the same structure, and flexgage gives
the same modes to round-off.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from external_tools import require_tool

from fem.deck import model_from_deck
from fem.modal_analysis import modal_analysis
from meshes import MeshError, read

DECKS = Path(__file__).parent / "decks" / "abaqus"


def _ccx(deck: Path, tmp_path: Path) -> np.ndarray:
    exe = require_tool("ccx", "calculix-ccx")
    shutil.copy(deck, tmp_path / deck.name)
    proc = subprocess.run([exe, "-i", deck.stem], cwd=tmp_path, capture_output=True, text=True,
                          env={"OMP_NUM_THREADS": "1", "PATH": "/usr/bin:/bin"}, timeout=300)
    dat = tmp_path / f"{deck.stem}.dat"
    assert proc.returncode == 0 and dat.is_file(), proc.stdout[-2000:]
    block = dat.read_text().split("E I G E N V A L U E   O U T P U T")[1].split("P A R T I C I P")[0]
    rows = [ln.split() for ln in block.splitlines() if re.match(r"\s+\d+\s+[-+\d.]+E[-+]\d+", ln)]
    return np.array([float(r[3]) for r in rows])


def _solve(path, n=None, **read_kw):
    mesh = read(path, **read_kw)
    model, n_deck = model_from_deck(mesh)
    return modal_analysis(model, n=n or n_deck, check=False), mesh


def test_s8r_plate_with_a_static_step_agrees_with_ccx(tmp_path):
    ma, mesh = _solve(DECKS / "plate_s8r.inp")
    notes = "\n".join(mesh.info["notes"])
    assert "plate_s8r.inp:1: text before the first card ignored (as CalculiX does): 'x'" in notes
    assert "36 S8R element(s) split into four linear facets" in notes
    assert "*CLOAD, *DAMPING, *EL FILE, *NODE FILE, *NODE PRINT, *STATIC step" in notes
    f_ccx = _ccx(DECKS / "plate_s8r.inp", tmp_path)
    np.testing.assert_allclose(ma.frequencies_hz, f_ccx, rtol=0.02)
    md = ma.to_modal_data()  # strains per original S8R element
    assert md.element_id.tolist() == list(range(1, 37))
    np.testing.assert_allclose(md.element_area.sum(), 0.06 * 0.012, rtol=1e-12)


def test_b31_and_b32_strip_agrees_with_ccx_and_euler_bernoulli(tmp_path):
    ma, mesh = _solve(DECKS / "beam_b31_b32.inp")
    assert any("6 B32 element(s) split into two B31" in n for n in mesh.info["notes"])
    E, rho, a, b, L = 2.1e11, 7850.0, 0.004, 0.001, 0.1
    f_z = 1.8751041**2 / (2 * np.pi) * np.sqrt(E * a * b**3 / 12 / (rho * a * b * L**4))
    np.testing.assert_allclose(ma.frequencies_hz[:2], [f_z, 4 * f_z], rtol=1e-4)  # n1 = y: a along y
    np.testing.assert_allclose(ma.frequencies_hz, _ccx(DECKS / "beam_b31_b32.inp", tmp_path), rtol=0.02)


def test_beam_general_section_and_transform(tmp_path):
    text = (DECKS / "beam_b31_b32.inp").read_text()
    a, b = 0.004, 0.001
    A, I11, I22 = a * b, a * b**3 / 12, b * a**3 / 12  # I11 about local 1 (n1 = y)
    gen = text.replace("*BEAM SECTION, ELSET=STRIP, MATERIAL=STEEL, SECTION=RECT\n0.004, 0.001\n0., 1., 0.",
                       f"*BEAM GENERAL SECTION, ELSET=STRIP, SECTION=GENERAL, DENSITY=7850.\n"
                       f"{A!r}, {I11!r}, 0., {I22!r}, 1e-12\n0., 1., 0.\n2.1e11, 8.0769230769e10")
    (tmp_path / "gen.inp").write_text(gen)
    ma_gen, _ = _solve(tmp_path / "gen.inp")
    ma_rect, _ = _solve(DECKS / "beam_b31_b32.inp")
    np.testing.assert_allclose(ma_gen.frequencies_hz[:3], ma_rect.frequencies_hz[:3], rtol=1e-9)
    # a tip support in a *TRANSFORM frame whose local y is the global z: a propped cantilever
    tip = text.replace("*NSET, NSET=ROOT\n1", "*NSET, NSET=ROOT\n1\n*NSET, NSET=TIP\n25\n"
                       "*TRANSFORM, NSET=TIP\n0., 1., 0., 0., 0., 1.").replace(
        "ROOT, 1, 6", "ROOT, 1, 6\nTIP, 2, 2")
    (tmp_path / "tip.inp").write_text(tip)
    ma, _ = _solve(tmp_path / "tip.inp")
    E, rho, L = 2.1e11, 7850.0, 0.1
    f_prop = 3.9266023**2 / (2 * np.pi) * np.sqrt(E * I11 / (rho * A * L**4))
    assert min(abs(ma.frequencies_hz / f_prop - 1)) < 1e-4


def test_tjoint_panel_agrees_with_ccx(tmp_path):
    ma, mesh = _solve(DECKS / "panel_tjoint.inp")
    assert mesh.info["nonmanifold_edges"] == 36  # the web's root edge (18 S8R edges, split in two)
    np.testing.assert_allclose(ma.frequencies_hz, _ccx(DECKS / "panel_tjoint.inp", tmp_path), rtol=0.02)


def test_disagreeing_normals_are_solved_and_keep_their_own_top():
    ref, _ = _solve(DECKS / "panel_tjoint.inp")
    flipped, mesh = _solve(DECKS / "panel_tjoint_flipped.inp")
    assert mesh.info["inconsistent_orientation_cells"] > 0
    np.testing.assert_allclose(flipped.frequencies_hz, ref.frequencies_hz, rtol=1e-9)
    a, b = ref.to_modal_data(), flipped.to_modal_data()
    assert a.element_id.tolist() == b.element_id.tolist()
    flip = np.einsum("ek,ek->e", a.element_normal, b.element_normal) < 0
    assert flip.sum() == 108  # every other of the 216 plate elements
    # the mode shapes' signs may differ between the two solves: fix them on the unflipped elements
    s = np.sign(np.einsum("mek,mek->m", b.strain_top[:, ~flip], a.strain_top[:, ~flip]))[:, None, None]
    tol = 1e-7 * np.abs(a.strain_top).max()
    np.testing.assert_allclose(s * b.strain_top[:, ~flip], a.strain_top[:, ~flip], atol=tol)
    # the top of a reversed element is the bottom of the element as oriented in the other deck
    # (outward frame): each element keeps its own normal's side as top, like Abaqus' SPOS
    np.testing.assert_allclose(s * b.strain_top[:, flip], a.strain_bottom[:, flip], atol=tol)


@pytest.mark.parametrize("edit,match", [
    (("*STEP\n*STATIC", "*STEP, PERTURBATION\n*STATIC"), None),  # a perturbation static step: fine
    (("*STEP\n*FREQUENCY", "*STEP, PERTURBATION\n*FREQUENCY"),
     r"plate_s8r\.inp:\d+: \*FREQUENCY step with PERTURBATION after a loaded step"),
    (("*SHELL SECTION, ELSET=SHEET, MATERIAL=AISI304", "*SHELL SECTION, ELSET=SHEET, MATERIAL=AISI304, COMPOSITE"),
     r"plate_s8r\.inp:\d+: \*SHELL SECTION parameter\(s\) \['COMPOSITE'\] not supported"),
])
def test_steps_and_sections_honoured_or_refused(tmp_path, edit, match):
    text = (DECKS / "plate_s8r.inp").read_text()
    assert edit[0] in text
    p = tmp_path / "plate_s8r.inp"
    p.write_text(text.replace(edit[0], edit[1]))
    if match is None:
        read(p)
    else:
        with pytest.raises(MeshError, match=match):
            read(p)


@pytest.mark.parametrize("etype,per_line", [("S6", 6), ("STRI65", 6), ("S9R5", 9)])
def test_other_quadratic_shells_split_with_area_and_orientation(tmp_path, etype, per_line):
    """S6/STRI65 (four triangles) and S9R5 (four quads around node 9) on a 2 x 1 rectangle."""
    nodes = {1: (0, 0), 2: (2, 0), 3: (2, 1), 4: (0, 1), 5: (1, 0), 6: (2, .5), 7: (1, 1), 8: (0, .5), 9: (1, .5)}
    conn = [[1, 2, 3, 5, 6, 9], [1, 3, 4, 9, 7, 8]] if per_line == 6 else [[1, 2, 3, 4, 5, 6, 7, 8, 9]]
    text = "*NODE\n" + "".join(f"{k}, {x}, {y}, 0\n" for k, (x, y) in nodes.items())
    text += f"*ELEMENT, TYPE={etype}, ELSET=P\n" + "".join(f"{e + 1}, " + ", ".join(map(str, c)) + "\n"
                                                         for e, c in enumerate(conn))
    (tmp_path / "q.inp").write_text(text)
    m = read(tmp_path / "q.inp")
    kind = "tri3" if per_line == 6 else "quad4"
    assert len(m.cells[kind]) == 4 * len(conn) and sorted(set(m.cell_ids[kind].tolist())) == list(range(1, len(conn) + 1))
    X = m.nodes[m.cells[kind]]
    n = np.cross(X[:, 1] - X[:, 0], X[:, 2] - X[:, 0])
    assert np.all(n[:, 2] > 0)  # every facet keeps the parent's normal
    area = 0.5 * np.abs(n[:, 2]).sum() if kind == "tri3" else np.abs(np.cross(X[:, 2] - X[:, 0], X[:, 3] - X[:, 1])[:, 2]).sum() / 2
    assert area == pytest.approx(2.0)


def test_vectorized_tables_read_what_the_line_by_line_path_reads(tmp_path, monkeypatch):
    """*NODE and *ELEMENT blocks parsed as whole arrays (large decks) against line by line, and
    blocks the fast path must hand back (a sign inside a number, digits apart, 2-D nodes)."""
    import meshes.abaqus.cards as cards

    slow_table = lambda card, width: None  # noqa: E731
    for name in ("plate_s8r.inp", "beam_b31_b32.inp", "panel_tjoint_flipped.inp"):
        fast = read(DECKS / name)
        monkeypatch.setattr(cards, "numeric_table", slow_table)
        slow = read(DECKS / name)
        monkeypatch.undo()
        np.testing.assert_array_equal(fast.nodes, slow.nodes)
        for k in slow.cells:
            np.testing.assert_array_equal(fast.cells[k], slow.cells[k])
    base = "*NODE\n1, 0, 0, 0\n2, 1, 0, 0\n3, 1, 1\n4, 0, 1, 0\n*ELEMENT, TYPE=S4, ELSET=P\n"
    for elem, match in (("1, 1, 2, 3, 4-1\n", r"d\.inp:7: \*ELEMENT: node id '4-1' is not an integer"),
                        ("1, 1, 2, 3, 4 4\n", r"d\.inp:7: \*ELEMENT: node id '4 4' is not an integer")):
        (tmp_path / "d.inp").write_text(base + elem)
        with pytest.raises(MeshError, match=match):
            read(tmp_path / "d.inp")
    (tmp_path / "d.inp").write_text(base + "1, 1, 2, 3, +4\n")
    assert read(tmp_path / "d.inp").cells["quad4"].tolist() == [[0, 1, 2, 3]]


def _nodal(tmp_path, name, taper, parameter=True):
    """plate_s8r.inp with *NODAL THICKNESS t(x) = 0.5 mm (1 - taper x / 0.06) on every node."""
    text = (DECKS / "plate_s8r.inp").read_text()
    nodes = re.findall(r"^(\d+), ([-\d.e]+), [-\d.e]+, [-\d.e]+$", text.split("*ELEMENT")[0], re.M)
    lines = "\n".join(f"{n}, {0.0005 * (1 - taper * float(x) / 0.06):.9g}" for n, x in nodes)
    sec = "*SHELL SECTION, ELSET=SHEET, MATERIAL=AISI304"
    text = text.replace(sec, f"*NODAL THICKNESS\n{lines}\n{sec}" + (", NODAL THICKNESS" if parameter else ""))
    p = tmp_path / name
    p.write_text(text)
    return p


def test_nodal_thickness_with_the_section_parameter_agrees_with_ccx(tmp_path):
    """A plate tapered from 0.5 to 0.25 mm by *NODAL THICKNESS (section parameter NODAL
    THICKNESS, as Abaqus and ccx 2.20 need): within 2 % of ccx; uniform nodal thicknesses equal
    the section's own thickness to round-off."""
    deck = _nodal(tmp_path, "taper.inp", 0.5)
    ma, mesh = _solve(deck)
    assert any(s.startswith("*NODAL THICKNESS: element thicknesses") for s in mesh.info["notes"])
    (tmp_path / "ccx").mkdir()
    np.testing.assert_allclose(ma.frequencies_hz, _ccx(deck, tmp_path / "ccx"), rtol=0.02)
    flat, _ = _solve(_nodal(tmp_path, "flat.inp", 0.0))
    ref, _ = _solve(DECKS / "plate_s8r.inp")
    np.testing.assert_allclose(flat.frequencies_hz, ref.frequencies_hz, rtol=1e-10)
    assert abs(ma.frequencies_hz[0] / ref.frequencies_hz[0] - 1) > 0.03  # the taper matters


def test_nodal_thickness_without_the_section_parameter_is_refused(tmp_path):
    """CalculiX up to 2.1x applied it (its test deck shellf), Abaqus and ccx 2.20 do not: refused."""
    with pytest.raises(MeshError, match=r"taper.inp:\d+: \*NODAL THICKNESS without NODAL THICKNESS on a \*SHELL"):
        read(_nodal(tmp_path, "taper.inp", 0.5, parameter=False))


def test_distributing_coupling_agrees_with_ccx(tmp_path):
    """CalculiX's *DISTRIBUTING COUPLING (DCOUP3D reference node, weights): the S8R strip with
    the mean tip translation held by a *BOUNDARY on the reference node - a clamped / (mean-)
    pinned strip, first mode (3.9266 / 1.8751)^2 = 4.385 x the cantilever's (within 3 %: plate
    effects) - against ccx within 2 %."""
    text = (DECKS / "plate_s8r.inp").read_text()
    text = text.replace("*NSET, NSET=CLAMP", "*NODE\n9999, 0.07, 0.02, 0.01\n*ELEMENT, TYPE=DCOUP3D, ELSET=DC\n"
                        "9001, 9999\n*NSET, NSET=CLAMP", 1)
    text = text.replace("*BOUNDARY\nCLAMP, 1, 6", "*DISTRIBUTING COUPLING, ELSET=DC\nTIP, 1.\n*BOUNDARY\nCLAMP, 1, 6\n"
                        "9999, 1, 3", 1)
    deck = tmp_path / "dcoup.inp"
    deck.write_text(text)
    ma, mesh = _solve(deck)
    assert any("1 *DISTRIBUTING COUPLING(s)" in s for s in mesh.info["notes"])
    (tmp_path / "ccx").mkdir()
    np.testing.assert_allclose(ma.frequencies_hz, _ccx(deck, tmp_path / "ccx"), rtol=0.02)
    free, _ = _solve(DECKS / "plate_s8r.inp")
    assert ma.frequencies_hz[0] / free.frequencies_hz[0] == pytest.approx((3.9266 / 1.8751) ** 2, rel=0.03)


def test_step_cards_after_the_frequency_step_without_a_step_are_noted(tmp_path):
    """CalculiX's uprofile deck lacks a later *STEP: ccx reports an error after it has solved the
    frequency step and goes on; those cards cannot change the modes - noted, the modes as without
    them. Before the frequency step the same slip is refused."""
    text = (DECKS / "plate_s8r.inp").read_text()
    deck = tmp_path / "stray.inp"
    deck.write_text(text + "*STATIC\n*CLOAD\nTIP, 3, 0.01\n*END STEP\n")
    ma, mesh = _solve(deck)
    notes = "\n".join(mesh.info["notes"])
    assert re.search(r"\*STATIC after the \*FREQUENCY step, outside a \*STEP \(\S*stray\.inp:\d+: a missing \*STEP\?\)",
                     notes)
    ref, _ = _solve(DECKS / "plate_s8r.inp")
    np.testing.assert_allclose(ma.frequencies_hz, ref.frequencies_hz, rtol=1e-12)
    deck.write_text(text.replace("*STEP\n*STATIC", "*STATIC", 1))
    with pytest.raises(MeshError, match=r"stray\.inp:\d+: \*STATIC outside a \*STEP"):
        read(deck)


def test_thick_shear_flexible_shells_refused_thin_types_solved(tmp_path):
    """Abaqus' S8R is shear-flexible (ccx expands it into bricks): at t/L beyond 1/20 (L = sqrt of
    the shell area, 26.8 mm for the 60 x 12 mm plate) flexgage's Kirchhoff facets would be off -
    refused by the *SHELL SECTION. S8R5 is Abaqus' thin shell (a Kirchhoff constraint): solved."""
    text = (DECKS / "plate_s8r.inp").read_text().replace("MATERIAL=AISI304\n0.0005", "MATERIAL=AISI304\n0.002", 1)
    deck = tmp_path / "thick.inp"
    deck.write_text(text)
    with pytest.raises(MeshError, match=r"thick\.inp:\d+: \*SHELL SECTION, ELSET=SHEET: the section is thick: t = 0\.002 is "
                                        r"0\.075 of the model's size"):
        read(deck)
    deck.write_text(text.replace("TYPE=S8R,", "TYPE=S8R5,", 1))
    ma, _ = _solve(deck, n=1)
    thin, _ = _solve(DECKS / "plate_s8r.inp", n=1)
    assert ma.frequencies_hz[0] / thin.frequencies_hz[0] == pytest.approx(4.0, rel=0.01)  # Kirchhoff: f ~ t


def test_calculix_box_general_section_noted(tmp_path):
    """CalculiX's *BEAM GENERAL SECTION, SECTION=BOX, MATERIAL=: Bredt's J (a 10 x 10 x 0.5 mm
    tube: 4 (9.5^2)^2 / (4 * 9.5 / 0.5) = 428.7 mm^4), and a note that ccx comes out stiffer in
    torsion (its boxprofile deck: as with J = I1 + I2)."""
    text = (DECKS / "beam_b31_b32.inp").read_text().replace(
        "*BEAM SECTION, ELSET=STRIP, MATERIAL=STEEL, SECTION=RECT\n0.004, 0.001\n0., 1., 0.",
        "*BEAM GENERAL SECTION, ELSET=STRIP, MATERIAL=STEEL, SECTION=BOX\n0.01, 0.01, 5e-4, 5e-4, 5e-4, 5e-4\n"
        "0., 1., 0.")
    (tmp_path / "box.inp").write_text(text)
    mesh = read(tmp_path / "box.inp")
    sec = mesh.deck.beam_sections[0]
    assert sec.J == pytest.approx(4 * 9.5e-3**4 / (4 * 9.5 / 0.5), rel=1e-12)
    assert any("CalculiX's BOX beam section: torsion from Bredt's J" in n and "1.34 x" in n
               for n in mesh.info["notes"])


def test_open_beam_sections_noted(tmp_path):
    """*BEAM SECTION, SECTION=L: no warping, the shear centre on the centroid - noted."""
    text = (DECKS / "beam_b31_b32.inp").read_text().replace(
        "*BEAM SECTION, ELSET=STRIP, MATERIAL=STEEL, SECTION=RECT\n0.004, 0.001",
        "*BEAM SECTION, ELSET=STRIP, MATERIAL=STEEL, SECTION=L\n0.004, 0.004, 0.0005, 0.0005", 1)
    (tmp_path / "angle.inp").write_text(text)
    notes = read(tmp_path / "angle.inp").info["notes"]
    assert any(s.startswith("open sections (L): Saint-Venant torsion only") for s in notes)
    assert not any("open sections" in s for s in read(DECKS / "beam_b31_b32.inp").info["notes"])


def test_arbitrary_beam_section_in_a_deck(tmp_path):
    """SECTION=ARBITRARY as Abaqus/CAE writes it: a thin-walled rectangle 4 x 1 mm (midline), a
    closed one-cell section: bending as the strip sums, the n1 line after the points."""
    text = (DECKS / "beam_b31_b32.inp").read_text().replace(
        "*BEAM SECTION, ELSET=STRIP, MATERIAL=STEEL, SECTION=RECT\n0.004, 0.001\n0., 1., 0.",
        "*BEAM SECTION, ELSET=STRIP, MATERIAL=STEEL, SECTION=ARBITRARY\n4, -0.002, -0.0005, 0.002, -0.0005, 1e-4\n"
        "0.002, 0.0005, 1e-4\n-0.002, 0.0005, 1e-4\n-0.002, -0.0005, 1e-4\n0., 1., 0.", 1)
    (tmp_path / "arb.inp").write_text(text)
    mesh = read(tmp_path / "arb.inp")
    sec = mesh.deck.beam_sections[0]
    t, a, b = 1e-4, 0.004, 0.001
    assert sec.A == pytest.approx(2 * (a + b) * t, rel=1e-12)
    assert sec.J == pytest.approx(4 * (a * b) ** 2 / (2 * (a + b) / t), rel=1e-12)
    assert not any("open sections" in s for s in mesh.info["notes"])
    ma, _ = _solve(tmp_path / "arb.inp", n=2)
    assert ma.frequencies_hz[0] > 0


def _coupled_tip(tmp_path: Path, name: str, form: str) -> Path:
    """The S8R strip with its tip edge coupled kinematically to a reference node that is held."""
    text = (DECKS / "plate_s8r.inp").read_text()
    text = text.replace("*NSET, NSET=CLAMP", "*NODE\n9999, 0.06, 0.006, 0.\n*NSET, NSET=CLAMP", 1)
    cpl = ("*SURFACE, NAME=TIPS, TYPE=NODE\nTIP\n*COUPLING, CONSTRAINT NAME=C1, REF NODE=9999, SURFACE=TIPS\n*KINEMATIC\n"
           if form == "coupling" else "*KINEMATIC COUPLING, REF NODE=9999\nTIP, 1, 6\n")
    text = text.replace("*BOUNDARY\nCLAMP, 1, 6", cpl + "*BOUNDARY\nCLAMP, 1, 6\n9999, 1, 6", 1)
    deck = tmp_path / name
    deck.write_text(text)
    return deck


def test_kinematic_coupling_agrees_with_a_clamp(tmp_path):
    """A tip edge coupled in all six DOFs to a held reference node is a clamped edge: the same
    modes as *BOUNDARY TIP, 1, 6 (rigid links to a fixed node, to round-off) in both Abaqus forms
    (*COUPLING + *KINEMATIC on a node surface, *KINEMATIC COUPLING); coupled in 1-3 only, the
    tip's translations are held and its rotations free: *BOUNDARY TIP, 1, 3. (ccx 2.20 cannot be
    the check here: given this node surface it leaves the coupling out without a word - the
    strip stays a cantilever, 112.4 Hz, measured.)"""
    ma, mesh = _solve(_coupled_tip(tmp_path, "cpl.inp", "coupling"))
    assert any("1 kinematic coupling(s)" in s for s in mesh.info["notes"])
    mk, _ = _solve(_coupled_tip(tmp_path, "kc.inp", "kinematic coupling"))
    clamped = tmp_path / "cc.inp"
    clamped.write_text((DECKS / "plate_s8r.inp").read_text().replace("*BOUNDARY\nCLAMP, 1, 6", "*BOUNDARY\nCLAMP, 1, 6\n"
                                                                       "TIP, 1, 6", 1))
    mc, _ = _solve(clamped)
    np.testing.assert_allclose(ma.frequencies_hz, mc.frequencies_hz, rtol=1e-8)
    np.testing.assert_allclose(mk.frequencies_hz, mc.frequencies_hz, rtol=1e-8)
    part = tmp_path / "kc3.inp"
    part.write_text(_coupled_tip(tmp_path, "kc3.inp", "kinematic coupling").read_text().replace("TIP, 1, 6\n", "TIP, 1, 3\n", 1))
    mp, _ = _solve(part)
    pinned = tmp_path / "pp.inp"
    pinned.write_text(clamped.read_text().replace("TIP, 1, 6", "TIP, 1, 3"))
    np.testing.assert_allclose(mp.frequencies_hz, _solve(pinned)[0].frequencies_hz, rtol=1e-8)
    assert mp.frequencies_hz[0] < 0.9 * mc.frequencies_hz[0]


def test_coupling_refusals(tmp_path):
    text = _coupled_tip(tmp_path, "d.inp", "coupling").read_text()
    # the tip edge as Abaqus/CAE writes it: an element surface on the edges E2 of the tip elements
    # (corner and mid-side nodes: the TIP node set) - the same rigid links
    (tmp_path / "e.inp").write_text(text.replace("*SURFACE, NAME=TIPS, TYPE=NODE\nTIP",
                                                 "*ELSET, ELSET=TIPEL\n12, 24, 36\n*SURFACE, NAME=TIPS, TYPE=ELEMENT\n"
                                                 "TIPEL, E2", 1))
    np.testing.assert_allclose(_solve(tmp_path / "e.inp")[0].frequencies_hz,
                               _solve(tmp_path / "d.inp")[0].frequencies_hz, rtol=1e-12)
    (tmp_path / "e2.inp").write_text((tmp_path / "e.inp").read_text().replace("TIPEL, E2", "TIPEL, S3"))
    with pytest.raises(MeshError, match=r"e2\.inp:\d+: element \*SURFACE face 'S3' of a shell is not supported"):
        read(tmp_path / "e2.inp")
    (tmp_path / "f.inp").write_text(text.replace("*KINEMATIC\n", "*DISTRIBUTING\n"))
    with pytest.raises(MeshError, match=r"f\.inp:\d+: \*COUPLING with \*DISTRIBUTING is not supported"):
        read(tmp_path / "f.inp")
    # REF NODE= a set of one node, as Abaqus/CAE writes it: the same; a set of two: refused
    (tmp_path / "h.inp").write_text(text.replace("REF NODE=9999", "REF NODE=RP", 1).replace(
        "*NSET, NSET=CLAMP", "*NSET, NSET=RP\n9999\n*NSET, NSET=CLAMP", 1))
    np.testing.assert_allclose(_solve(tmp_path / "h.inp")[0].frequencies_hz, _solve(tmp_path / "d.inp")[0].frequencies_hz,
                               rtol=1e-12)
    (tmp_path / "i.inp").write_text(text.replace("REF NODE=9999", "REF NODE=CLAMP", 1))
    with pytest.raises(MeshError, match=r"i\.inp:\d+: coupling REF NODE=CLAMP: the set holds \d+ nodes, not one"):
        read(tmp_path / "i.inp")
    (tmp_path / "g.inp").write_text(text.replace("*KINEMATIC\n", ""))
    with pytest.raises(MeshError, match=r"g\.inp:\d+: \*COUPLING without \*KINEMATIC"):
        read(tmp_path / "g.inp")


def test_general_equations_agree_with_ccx(tmp_path):
    """*EQUATION ties of the tip nodes' z translations to node 25's (u_z,n - u_z,25 = 0) and one
    with a rotation term (u_z,50 - u_z,25 - 0.003 theta_x,25 = 0: the length unit on the
    coefficient) - linear constraints, the first term's DOF dependent; against ccx within 2 %."""
    eq = "*EQUATION\n" + "".join(f"2\n{n}, 3, 1., 25, 3, -1.\n" for n in (75, 100, 125, 150, 175))
    eq += "3\n50, 3, 1., 25, 3, -1., 25, 4, -0.003\n"
    text = (DECKS / "plate_s8r.inp").read_text().replace("*BOUNDARY\nCLAMP, 1, 6", eq + "*BOUNDARY\nCLAMP, 1, 6", 1)
    deck = tmp_path / "eq.inp"
    deck.write_text(text)
    ma, mesh = _solve(deck)
    assert len(mesh.deck.constraints) == 6 and not mesh.deck.equations
    free, _ = _solve(DECKS / "plate_s8r.inp")
    assert not np.allclose(ma.frequencies_hz, free.frequencies_hz, rtol=0.02)  # the ties change the modes
    (tmp_path / "ccx").mkdir()
    np.testing.assert_allclose(ma.frequencies_hz, _ccx(deck, tmp_path / "ccx"), rtol=0.02)
