"""PSHELL, MAT1, CORD2R/CP, INCLUDE, rigid elements and refusals on the Femap-style plate deck
``tests/meshes/decks/nastran/plate_femap.dat`` and one-line edits of it.

With Nastran's default lumped mass (no rotary inertia) the bending frequencies scale exactly
with sqrt(D) and 1/sqrt(mass per area): those checks are to round-off (1e-9).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fem.deck import model_from_deck
from fem.modal_analysis import modal_analysis
from meshes import MeshError, read

DECKS = Path(__file__).parent / "decks" / "nastran"
PLATE = "plate_femap.dat"
PSHELL = "PSHELL         1       1   .0005       1      1.       1 .833333      0."


def _copy(tmp_path, *edits, bulk: str = "") -> Path:
    """The plate deck (and its includes) in tmp_path, with line edits and extra bulk cards."""
    import shutil

    shutil.copytree(DECKS / "include", tmp_path / "include", dirs_exist_ok=True)
    text = (DECKS / PLATE).read_text()
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new)
    if bulk:
        text = text.replace("ENDDATA", bulk.strip() + "\nENDDATA")
    p = tmp_path / PLATE
    p.write_text(text)
    return p


def _f(path, n=4, mass=None):
    mesh = read(path)
    model, _ = model_from_deck(mesh, mass=mass)
    return modal_analysis(model, n=n, check=False).frequencies_hz, mesh


@pytest.fixture(scope="module")
def base():
    return _f(DECKS / PLATE)


def test_femap_deck_reads_with_includes_frames_and_notes(base):
    f, mesh = base
    assert mesh.n_nodes == 65 and len(mesh.cells["quad4"]) == 48
    # CP 7: the plate's own frame, turned 30 deg about z and moved to (10, 20) mm
    np.testing.assert_allclose(mesh.nodes[1], [0.01 - 0.003 * 0.5, 0.02 + 0.003 * 0.866025, 0.0], atol=1e-9)
    notes = "\n".join(mesh.info["notes"])
    assert "MID3: transverse shear flexibility neglected" in notes
    assert "cards that do not change the normal modes, skipped: FORCE, LOAD" in notes
    assert mesh.deck.frequency == 6
    # first bending of a 60 x 12 x 0.5 mm stainless cantilever: the beam value x ~1.01 (plate)
    f_beam = 1.8751**2 / (2 * np.pi) * np.sqrt(193e9 * 0.0005**2 / (12 * 8000 * 0.06**4))
    assert 1.0 < f[0] / f_beam < 1.03


def test_cp_frame_changes_nothing(tmp_path, base):
    p = _copy(tmp_path, ("CORD2R         7       0     .01     .02      0.     .01     .02      1.+",
                         "CORD2R         7       0      0.      0.      0.      0.      0.      1.+"),
              ("+        .876025     .52      0.", "+             1.      0.      0."))
    f, mesh = _f(p)
    np.testing.assert_allclose(f, base[0], rtol=1e-9)
    assert mesh.nodes[:, 2].max() == 0.0 and mesh.nodes[:, 0].min() == 0.0


def test_pshell_bending_ratio_mid2_and_nsm(tmp_path, base):
    f0 = base[0][0]  # first bending mode
    p = _copy(tmp_path, (PSHELL, "PSHELL         1       1   .0005       1      2.       1 .833333      0."))
    np.testing.assert_allclose(_f(p)[0][0], f0 * np.sqrt(2.0), rtol=1e-9)  # 12I/T^3 = 2
    p = _copy(tmp_path, (PSHELL, "PSHELL         1       1   .0005       2      1.       1 .833333      0."),
              bulk="MAT1,2,3.86+11,,.29,8000.")
    np.testing.assert_allclose(_f(p)[0][0], f0 * np.sqrt(2.0), rtol=1e-9)  # MID2 with 2 E
    p = _copy(tmp_path, (PSHELL, "PSHELL         1       1   .0005       1      1.       1 .833333      4."))
    np.testing.assert_allclose(_f(p)[0], base[0] / np.sqrt(2.0), rtol=1e-9)  # NSM = rho t


def test_corner_thicknesses_and_zoffs(tmp_path, base):
    # every element's T1-T4 = T (TFLAG 0), or all 1.0 (TFLAG 1): the same plate
    lines = (DECKS / "include" / "plate_elements.bdf").read_text().splitlines()
    for tflag, t in ((0, ".0005"), (1, "1.")):
        out = []
        for ln in lines:
            out.append(ln)
            if ln.startswith("CQUAD4"):
                out.append(f"{'+':<8}{'':16}{tflag:<8d}{t:<8}{t:<8}{t:<8}{t:<8}")
        p = _copy(tmp_path)
        (tmp_path / "include" / "plate_elements.bdf").write_text("\n".join(out) + "\n")
        np.testing.assert_allclose(_f(p)[0], base[0], rtol=1e-9)
    # ZOFFS: the whole plate on rigid offsets, clamped through them - the same modes
    out = [ln.ljust(64) + "2.-4" if ln.startswith("CQUAD4") else ln for ln in lines]  # field 9
    p = _copy(tmp_path)
    (tmp_path / "include" / "plate_elements.bdf").write_text("\n".join(out) + "\n")
    f, mesh = _f(p)
    assert mesh.deck.shell_sections[0].element_offset[0] == pytest.approx(2e-4)
    np.testing.assert_allclose(f, base[0], rtol=1e-9)


def test_mat1_completion_as_nastran(tmp_path, base):
    mat = "MAT1           1 1.93+1174.806+9     .29   8000.      0.      0."
    p = _copy(tmp_path, (mat, "MAT1           1 1.93+11             .29   8000."))  # G from E, NU
    np.testing.assert_allclose(_f(p)[0], base[0], rtol=1e-4)
    p = _copy(tmp_path, (mat, "MAT1           1 1.93+1174.806+9           8000."))  # NU from E, G
    mesh = read(p)
    assert mesh.deck.materials["MAT1_1"].nu == pytest.approx(193e9 / (2 * 74.806e9) - 1)
    p = _copy(tmp_path, (mat, "MAT1           1 1.93+11                   8000."))
    with pytest.raises(MeshError, match=r"plate_femap\.dat, line 27, MAT1: MAT1 with only E: Nastran sets"):
        read(p)
    p = _copy(tmp_path, (mat, "MAT1           1 1.93+1160.000+9     .29   8000."))
    with pytest.raises(MeshError, match=r"line 27, MAT1: MAT1 1 has E, G and NU that disagree"):
        read(p)


def test_rbe3_equals_its_mpc(tmp_path):
    """A 5 g mass on an RBE3 reference at the centroid of the tip grids (equal weights, REFC 123)
    moves as their average: the same as MPCs u_ref = mean(u_i) (three components)."""
    tip = [61, 62, 63, 64, 65]
    conm = "CONM2        900     100            5.-3"
    grid = "GRID         100       7     .06    .006      0."
    rbe3 = "RBE3         901             100     123      1.     123      61      62\n+             63      64      65"
    f3, mesh = _f(_copy(tmp_path, bulk="\n".join([grid, conm, rbe3])), n=6)
    assert len(mesh.deck.interpolations) == 1
    mpc = []
    for c in (1, 2, 3):
        mpc.append(f"MPC,7,100,{c},-1.," + ",".join(f"{g},{c},.2" for g in tip[:1]))
        mpc += [f",,{g},{c},.2" for g in tip[1:]]
    # MPC, SID, G1, C1, A1, G2, C2, A2 / , G3, C3, A3, ... : here one term per continuation line
    p = _copy(tmp_path, ("  METHOD = 1", "  METHOD = 1\n  MPC = 7"), bulk="\n".join([grid, conm] + mpc))
    fm, mesh = _f(p, n=6)
    assert len(mesh.deck.constraints) == 3
    np.testing.assert_allclose(f3, fm, rtol=1e-9)
    assert f3[0] < _f(DECKS / PLATE)[0][0]  # the mass lowers the first mode


@pytest.mark.parametrize("bulk,match", [
    ("CHEXA,500,9,1,2,3,4,5,6\n,7,8\nCTETRA,501,9,1,2,3,4\nCTETRA,502,9,1,2,3,4",
     r"3 element\(s\) that flexgage does not solve: CHEXA x1 \(.*line \d+, CHEXA\); CTETRA x2"),
    ("PCOMP,9,,,,,,,\n,1,.1,0.,YES", r"line \d+, PCOMP: composite laminates"),
    ("CBAR,600,5,1,2,0.,0.,1.\n,1", r"line \d+, CBAR 600: pin flags PA/PB"),
    ("RBE3,700,,70,123,1.,123,1,2\n,UM,3,1", r"line \d+, RBE3 700: RBE3 with UM"),
    ("FOOBAR,1,2", r"line \d+, FOOBAR: unsupported card FOOBAR"),
    ("PARAM,CM1,2.", r"line \d+, PARAM: PARAM,CM1,2\. scales the stiffness or mass"),
    ("CSHEAR,800,1,1,2,3,4", r"CSHEAR x1"),
    ("ASET1,123,1", r"Guyan reduction \(ASET1\) changes the modes"),
])
def test_refusals_name_file_line_and_card(tmp_path, bulk, match):
    with pytest.raises(MeshError, match=r"plate_femap\.dat.*" + match):
        read(_copy(tmp_path, bulk=bulk))


@pytest.mark.parametrize("edit,match", [
    (("SOL SEMODES", "SOL 106"), r"plate_femap\.dat:4: SOL 106 is not supported"),
    (("  LOAD = 2", "  STATSUB = 2"), r"plate_femap\.dat:13: STATSUB: a static preload"),
    (("  METHOD = 1", "  METHOD = 3"), r"METHOD = 3, but there is no EIGRL/EIGR 3"),
    ((PSHELL, "PSHELL         1       1   .0005"), r"line 29, PSHELL: PSHELL 1 with MID2 blank \(membrane only\)"),
    (("INCLUDE 'include/", "INCLUDE 'nowhere/"), r"plate_femap\.dat:30: cannot read .*nowhere"),
])
def test_control_and_property_refusals(tmp_path, edit, match):
    with pytest.raises(MeshError, match=match):
        read(_copy(tmp_path, edit))


def test_fast_path_reads_exactly_what_the_card_path_reads(tmp_path, monkeypatch):
    """The vectorized GRID/CQUAD4/CTRIA3 path (large decks) against the card-by-card path, on
    the plate deck (small-field Femap lines, includes, CP frames) and on lines it must hand back
    (a continuation, an integer coordinate, a bad number: the card path names the line)."""
    import meshes.nastran.tokens as tokens

    def both(path):
        monkeypatch.setattr(tokens, "FAST_MIN_LINES", 10**9)
        slow = read(path)
        monkeypatch.setattr(tokens, "FAST_MIN_LINES", 0)
        return slow, read(path)

    slow, fast = both(DECKS / PLATE)
    np.testing.assert_array_equal(slow.nodes, fast.nodes)
    np.testing.assert_array_equal(slow.cells["quad4"], fast.cells["quad4"])
    assert slow.info["notes"] == fast.info["notes"] and slow.regions.keys() == fast.regions.keys()
    lines = (DECKS / "include" / "plate_elements.bdf").read_text().splitlines()
    lines[5] = lines[5].ljust(56) + "        1.-4"  # ZOFFS: back to the card path
    grids = (DECKS / "include" / "plate_parts" / "plate_grids.bdf").read_text().splitlines()
    grids[3] = grids[3][:24] + "0       " + grids[3][32:]  # an integer coordinate (X1 = 0)
    p = _copy(tmp_path)
    (tmp_path / "include" / "plate_elements.bdf").write_text("\n".join(lines) + "\n")
    (tmp_path / "include" / "plate_parts" / "plate_grids.bdf").write_text("\n".join(grids) + "\n")
    slow, fast = both(p)
    np.testing.assert_array_equal(slow.nodes, fast.nodes)
    assert slow.deck.shell_sections[0].element_offset[3] == fast.deck.shell_sections[0].element_offset[3] == 1e-4
    grids[3] = grids[3][:24] + "3.x     " + grids[3][32:]
    (tmp_path / "include" / "plate_parts" / "plate_grids.bdf").write_text("\n".join(grids) + "\n")
    with pytest.raises(MeshError, match=r"plate_grids\.bdf, line 4, GRID 3 X1: '3\.x' is not a number"):
        read(p)


def test_thick_pshell_with_mid3_refused_and_without_mid3_solved(tmp_path):
    """MID3 makes Nastran's plate shear-flexible (Mindlin): beyond t/L = 1/20 (L = sqrt of the
    shell area, 26.8 mm here) that changes the modes and the Kirchhoff shells would be wrong:
    refused. With MID3 blank Nastran's plate has no transverse shear flexibility either: solved."""
    thick = "PSHELL         1       1    .002       1      1.       1 .833333      0."
    with pytest.raises(MeshError, match=r"plate_femap\.dat, line \d+, PSHELL: PSHELL 1 with MID3 .* is thick: "
                                        r"T = 0\.002 is 0\.075 of the model's size"):
        read(_copy(tmp_path, (PSHELL, thick)))
    kirchhoff = "PSHELL         1       1    .002       1      1.         .833333      0."
    f, mesh = _f(_copy(tmp_path, (PSHELL, kirchhoff)), n=2)
    assert "MID3" not in "\n".join(mesh.info["notes"])
    f0, _ = _f(DECKS / PLATE, n=2)
    np.testing.assert_allclose(f[0] / f0[0], 4.0, rtol=1e-6)  # bending: f ~ t (lumped, no rotary inertia)


def test_mystran_debug_switches(tmp_path):
    """MYSTRAN's DEBUG card: the output/eigen-count switches (and any at 0) are skipped in the
    note; another switch is refused by name."""
    _, mesh = _f(_copy(tmp_path, bulk="DEBUG   185     1\nDEBUG   200     1\nDEBUG   17      0"), n=1)
    notes = "\n".join(mesh.info["notes"])
    assert "DEBUG 185 (MYSTRAN)" in notes and "DEBUG 17 (MYSTRAN)" in notes
    with pytest.raises(MeshError, match=r"plate_femap\.dat, line \d+, DEBUG: MYSTRAN DEBUG 17 = 1 is not known"):
        read(_copy(tmp_path, bulk="DEBUG   17      1"))
