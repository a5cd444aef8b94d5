"""Abaqus/CalculiX deck reader and writer (meshes.abaqus), deck -> Model (fem.deck) and the
``flexgage modes`` command on decks written here."""

import json
import textwrap
from pathlib import Path

import numpy as np
import pytest
from _fem_modal_helpers import plate_model

from fem.deck import model_from_deck
from fem.errors import FemError
from fem.modal_analysis import modal_analysis
from fem.modal_data import load_modal
from flexgage.cli import main
from meshes.abaqus import read_abaqus, write_abaqus
from meshes.errors import MeshError

DECK = textwrap.dedent("""\
    *HEADING
    all supported cards
    ** a comment line
    *NODE, NSET=CORNERS
    1, 0.0, 0.0, 0.0
    2, 1.0, 0.0
    *node
    3, 2.0, 0.0, 0.0
    4, 0.0, 1.0, 0.0
    5, 1.0, 1.0, 0.0
    6, 2.0, 1.0, 0.0
    7, 3.0, 0.5, 0.0
    *ELEMENT, TYPE=S4, ELSET=LEFT
    1, 1, 2, 5,
    4
    *ELEMENT, TYPE=S4R, ELSET=MID
    2, 2, 3, 6, 5
    *Element, type=S3
    10, 3, 7, 6
    *ELSET, ELSET=TIP
    10
    *ELSET, ELSET=ALLSH
    LEFT, mid
    tip
    *ELSET, ELSET=EVEN, GENERATE
    2, 10, 8
    *NSET, NSET=EDGE, GENERATE
    1, 4, 3
    *NSET, NSET=BOTH
    edge, 7
    *MATERIAL, NAME=Steel
    *ELASTIC
    210000, 0.3
    *DENSITY
    7.85e-9
    *SHELL SECTION, ELSET=ALLSH, MATERIAL=STEEL
    0.05
    *BOUNDARY
    EDGE, 1, 6
    7, 3
    5, 1, 2, 0.0
    6, ENCASTRE
    *STEP
    *FREQUENCY
    5, 0.0, 1e6
    *NODE FILE
    U
    *EL FILE
    S
    *NODE PRINT, NSET=NALL
    U
    *END STEP
    """)


def _write(tmp_path, text, name="d.inp"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_reader_all_cards_mm_units(tmp_path):
    m = read_abaqus(_write(tmp_path, DECK), units="mm")
    np.testing.assert_allclose(m.nodes[1], [1e-3, 0, 0])  # z defaults to 0, mm -> m
    assert m.node_ids.tolist() == [1, 2, 3, 4, 5, 6, 7]
    assert m.cells["quad4"].tolist() == [[0, 1, 4, 3], [1, 2, 5, 4]]  # continuation line
    assert m.cells["tri3"].tolist() == [[2, 6, 5]] and m.cell_ids["tri3"].tolist() == [10]
    assert m.regions["ALLSH"]["quad4"].tolist() == [0, 1]  # nested, case-insensitive
    assert m.regions["ALLSH"]["tri3"].tolist() == [0]
    assert m.regions["EVEN"]["quad4"].tolist() == [1] and m.regions["EVEN"]["tri3"].tolist() == [0]
    assert m.node_sets["EDGE"].tolist() == [0, 3]  # GENERATE 1, 4, 3
    assert m.node_sets["BOTH"].tolist() == [0, 3, 6]
    assert m.node_sets["CORNERS"].tolist() == [0, 1]
    assert len(m.node_sets["NALL"]) == 7 and "EALL" in m.regions  # CalculiX automatic sets
    mat = m.deck.materials["Steel"]
    assert mat.E == pytest.approx(210e9) and mat.rho == pytest.approx(7850.0) and mat.nu == 0.3
    sec = m.deck.shell_sections[0]
    assert (sec.elset, sec.material, sec.thickness) == ("ALLSH", "Steel", pytest.approx(5e-5))
    b = [(c.target, c.first_dof, c.last_dof) for c in m.deck.boundaries]
    assert b == [("EDGE", 1, 6), ("#7", 3, 3), ("#5", 1, 2), ("#6", 1, 6)]
    assert m.deck.frequency == 5 and m.deck.frequency_band == (0.0, 1e6)
    model, n = model_from_deck(m)
    assert n == 5
    sup = {tuple(s.nodes.tolist()): s.dofs for s in model.supports}
    assert sup == {(0, 3): (0, 1, 2, 3, 4, 5), (6,): (2,), (4,): (0, 1), (5,): (0, 1, 2, 3, 4, 5)}
    assert model.shell_sections["ALLSH"].thickness == pytest.approx(5e-5)


def test_include_and_b31_lines(tmp_path):
    _write(tmp_path, "*NODE\n1, 0, 0, 0\n2, 1, 0, 0\n", "nodes.inp")
    p = _write(tmp_path, "*INCLUDE, INPUT=nodes.inp\n*ELEMENT, TYPE=B31, ELSET=B\n1, 1, 2\n")
    m = read_abaqus(p)
    assert m.cells["line2"].tolist() == [[0, 1]]
    with pytest.raises(FemError, match="BEAM SECTION"):
        model_from_deck(m)


@pytest.mark.parametrize(
    "text, match",
    [
        ("*NODE\n1, 0, 0, 0\n*FOO\n1, 3, 1.0\n", r"d\.inp:3: unsupported card \*FOO"),
        ("*NODE\n1, 0, 0, 0\n*ELEMENT, TYPE=C3D8\n1, 1, 1, 1, 1, 1, 1, 1, 1\n", r"d\.inp:3: element type C3D8 \(solid\)"),
        ("*NODE\n1, 0, 0, 0\n*TIE, NAME=T\nA, B\n", r"d\.inp:3: \*TIE: tied surfaces are not supported"),
        ("*NODE\n1, 0, 0, 0\n2, 1, x, 0\n", r"d\.inp:3: \*NODE: coordinate 'x' is not a number"),
        ("*NODE\n1, 0, 0, 0\n*ELEMENT, TYPE=S3\n1, 1, 2, 3\n", "undefined node 2"),
        ("*NODE\n1, 0, 0, 0\n*NSET, NSET=A\nB\n", r"d\.inp:4: \*NSET: unknown node set 'B'"),
        ("*NODE\n1, 0, 0, 0\n*ELSET, ELSET=E, GENERATE\n5, 1\n", r"d\.inp:4: .*bad range"),
        ("*NODE\n1, 0, 0, 0\n*MATERIAL, NAME=M\n*ELASTIC\n1, .3\n2, .3\n", r"d\.inp:4: \*ELASTIC: exactly one"),
        ("*NODE\n1, 0, 0, 0\n*MATERIAL, NAME=M\n*ELASTIC\n1, .3\n", "material 'M' has no \\*DENSITY"),
        ("*NODE\n1, 0, 0, 0\n*SHELL SECTION, ELSET=X, MATERIAL=M\n1\n", "undefined element set 'X'"),
        ("*NODE\n1, 0, 0, 0\n*BOUNDARY\n2, 1, 3\n", "undefined node 2"),
        ("*NODE\n1, 0, 0, 0\n*BOUNDARY\n1, 1, 7\n", r"d\.inp:4: \*BOUNDARY: DOFs 1\.\.7"),
        ("*NODE\n1, 0, 0, 0\n*STEP\n*STATIC\n*CLOAD\n1, 3, 1.\n*END STEP\n*STEP, PERTURBATION\n*FREQUENCY\n3\n"
         "*END STEP\n", r"d\.inp:8: \*FREQUENCY step with PERTURBATION after a loaded step \(.*d\.inp:5\)"),
        ("*NODE\n1, 0, 0, 0\n*PART, NAME=P\n", r"d\.inp:3: \*PART: parts and instances"),
        ("*NODE\n1, 0, 0, 0\n*BEAM SECTION, ELSET=B, MATERIAL=M, SECTION=ARBITRARY\n1\n",
         r"d\.inp:\d+: \*BEAM SECTION, SECTION=ARBITRARY: expected 'number of segments, y1, z1, y2, z2, t'"),
        ("*NODE\n1, 0, 0, 0\n*STEP\n*FREQUENCY\n3\n", r"\*STEP without \*END STEP"),
        ("*NODE\n1, 0, 0, 0\n1, 1, 0, 0\n", r"node id\(s\) \[1\] defined twice"),
        ("*NODE\nnan, 0, 0, 0\n", r"d\.inp:2: \*NODE: node id 'nan' is not an integer"),
        ("*NODE\ninf, 0, 0, 0\n", r"d\.inp:2: \*NODE: node id 'inf' is not an integer"),
    ],
)
def test_reader_errors_name_file_and_line(tmp_path, text, match):
    with pytest.raises(MeshError, match=match):
        read_abaqus(_write(tmp_path, text))


def test_units_mm_give_the_same_modes(tmp_path):
    model = plate_model(6, 4, a=0.02, b=0.005, t=1e-4, E=193e9, rho=7900.0)
    si = write_abaqus(model, tmp_path / "si.inp", n_modes=4, units="m")
    mm = write_abaqus(model, tmp_path / "mm.inp", n_modes=4, units="mm")
    assert "193000.0" in mm.read_text()  # MPa
    f = []
    for p, u in ((si, "m"), (mm, "mm")):
        mdl, n = model_from_deck(read_abaqus(p, units=u))
        f.append(modal_analysis(mdl, n=n).frequencies_hz)
    direct = modal_analysis(model, n=4).frequencies_hz
    np.testing.assert_allclose(f[0], direct, rtol=1e-10)
    np.testing.assert_allclose(f[1], direct, rtol=1e-9)


def test_write_read_roundtrip_folded(tmp_path):
    model = plate_model(8, 3, b=4.0, flange=2.0, nz=2)
    p = write_abaqus(model, tmp_path / "f.inp", n_modes=5)
    back, n = model_from_deck(read_abaqus(p))
    assert n == 5
    # Numbers longer than CalculiX's 20-character fields are written with 13 significant
    # digits, so coordinates round-trip to ~1e-13 relative (of the model size).
    np.testing.assert_allclose(back.mesh.nodes, model.mesh.nodes, rtol=0, atol=1e-12 * 4.0)
    assert max(len(tok) for line in p.read_text().splitlines() for tok in line.split(",")) <= 21
    np.testing.assert_allclose(modal_analysis(back, n=5).frequencies_hz,
                               modal_analysis(model, n=5).frequencies_hz, rtol=1e-10)


def test_model_from_deck_errors(tmp_path):
    base = "*NODE\n1,0,0,0\n2,1,0,0\n3,1,1,0\n4,0,1,0\n*ELEMENT, TYPE=S4, ELSET=P\n1,1,2,3,4\n"
    mat = "*MATERIAL, NAME=M\n*ELASTIC\n2e11, .3\n*DENSITY\n7800\n"
    with pytest.raises(FemError, match=r"shell elements \[1\] have no shell section \(\*SHELL SECTION"):
        model_from_deck(read_abaqus(_write(tmp_path, base + mat)))
    # OFFSET=SPOS: the nodes on the top surface, the mid-surface half a thickness below them
    model, _ = model_from_deck(read_abaqus(_write(tmp_path, base + mat + "*SHELL SECTION, ELSET=P, MATERIAL=M, OFFSET=SPOS\n0.01\n")))
    assert model.shell_sections["P"].offset == pytest.approx(-0.005)


def test_modes_command_on_bundled_deck(tmp_path, capsys):
    from importlib.resources import files

    deck = files("meshes") / "data" / "cantilever_plate.inp"
    out, npz = tmp_path / "o.json", tmp_path / "modal.npz"
    assert main(["modes", str(deck), "--json", str(out), "--modal", str(npz), "--zeta", "0.02"]) == 0
    out_text = capsys.readouterr().out
    assert "E I G E N V A L U E   O U T P U T" in out_text  # CalculiX .dat layout
    lines = [ln for ln in out_text.splitlines() if ln[:7].strip().isdigit() and "E+" in ln]
    assert len(lines) == 6
    res = json.loads(out.read_text())
    f = np.array(res["frequencies_hz"])
    # NAFEMS FV16 / Leissa values (approximate series solution, ~1 %) on a coarse 10 x 10 mesh
    np.testing.assert_allclose(f, [0.421, 1.029, 2.582, 3.306, 3.753, 6.555], rtol=0.03)
    assert res["n_dof"] == 660 and res["n_rigid"] == 0 and res["sturm_check"]["passed"]
    assert set(res["timings_s"]) >= {"assembly", "eigen", "total"}
    md = load_modal(npz)
    np.testing.assert_allclose(md.frequencies_hz, f, rtol=1e-12)
    assert md.strain_top.shape == (6, 100, 3) and np.all(md.zeta == 0.02)
    assert md.meta["source_sha256"] == res["deck_sha256"]
    # --n and --f-max override the deck
    assert main(["-q", "modes", str(deck), "--f-max", "2.0", "--json", str(out)]) == 0
    assert len(json.loads(out.read_text())["frequencies_hz"]) == 2


def test_modes_command_errors_are_one_line(tmp_path, capsys):
    p = _write(tmp_path, "*NODE\n1, 0, 0, 0\n*SOLID SECTION, ELSET=A, MATERIAL=M\n\n")
    assert main(["modes", str(p)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "d.inp:3: *SOLID SECTION: solid elements are not supported" in err[0]
    nofreq = write_abaqus(plate_model(2, 2), tmp_path / "nf.inp", n_modes=None)
    assert main(["modes", str(nofreq)]) == 2
    assert "no mode request (*FREQUENCY, EIGRL)" in capsys.readouterr().err


def test_modes_command_on_a_nastran_deck_and_a_mesh(tmp_path, capsys):
    """`flexgage modes FILE`: a Nastran deck (its notes printed, lumped mass) and a VTU mesh with
    --thickness/--material/--clamp give the same plate frequencies as the library."""
    import shutil

    from fem.file_model import model_from_file
    from meshes import read, write_vtu

    src = Path(__file__).parents[1] / "meshes" / "decks" / "nastran"
    shutil.copytree(src / "include", tmp_path / "include")
    shutil.copy(src / "plate_femap.dat", tmp_path / "plate.dat")
    out = tmp_path / "p.json"
    assert main(["modes", str(tmp_path / "plate.dat"), "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "note: mass matrix: lumped (Nastran's default lumped mass (no PARAM,COUPMASS))" in text
    assert "E I G E N V A L U E   O U T P U T" in text
    res = json.loads(out.read_text())
    assert res["mass"] == "lumped" and res["n_modes"] == 6
    f_lumped = np.array(res["frequencies_hz"])
    assert main(["-q", "modes", str(tmp_path / "plate.dat"), "--mass", "consistent", "--json", str(out)]) == 0
    f_cons = np.array(json.loads(out.read_text())["frequencies_hz"])
    assert 0.97 < f_lumped[0] / f_cons[0] < 1.0  # lumped: slightly lower on this mesh
    # the same plate as a mesh with the section on the command line (clamped node set)
    mesh = read(tmp_path / "plate.dat")
    clamp = mesh.node_sets["SPC_1_123456"]
    mesh.node_sets = {"ROOT": clamp}
    write_vtu(mesh, tmp_path / "plate.vtu")
    assert main(["-q", "modes", str(tmp_path / "plate.vtu"), "--n", "6", "--thickness", "5e-4",
                 "--material", "193e9,0.29,8000", "--clamp", "ROOT", "--json", str(out)]) == 0
    f_mesh = np.array(json.loads(out.read_text())["frequencies_hz"])
    np.testing.assert_allclose(f_mesh, f_cons, rtol=1e-9)
    fm = model_from_file(tmp_path / "plate.vtu", thickness=5e-4, material="stainless", clamp=["ROOT"])
    assert fm.model.shell_sections and fm.n_modes is None
    assert main(["modes", str(tmp_path / "plate.vtu"), "--n", "3"]) == 2
    assert "a mesh without sections: give the thickness and the material" in capsys.readouterr().err
