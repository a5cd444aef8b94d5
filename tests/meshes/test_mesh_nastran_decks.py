"""Nastran semantics that a reader easily gets wrong, each against an analytic answer, on the
hand-written decks of ``tests/meshes/decks/nastran`` (and one-line edits of them).

Tolerances: Euler-Bernoulli cantilever frequencies on 20 consistent-mass elements are within
1e-5 of ``1.8751^2 / (2 pi) sqrt(EI / (m L^4))``; Nastran's default lumped mass within 0.2 %;
single-DOF spring-mass systems are exact to round-off.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fem.deck import model_from_deck
from fem.modal_analysis import modal_analysis
from meshes import MeshError, read

DECKS = Path(__file__).parent / "decks" / "nastran"
BETA1 = 1.8751040687  # first root of cos b cosh b = -1


def _modes(path, n=None, mass=None):
    mesh = read(path)
    model, n_deck = model_from_deck(mesh, mass=mass)
    return modal_analysis(model, n=n or n_deck, check=False).frequencies_hz, mesh


def _edit(tmp_path, name, *edits, new_name=None):
    text = (DECKS / name).read_text()
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new)
    p = tmp_path / (new_name or name)
    p.write_text(text)
    return p


def _bar_f1(E=30e6, b=0.25, L=10.0, rho=0.283 * 0.00259):
    A, I = b * b, b**4 / 12
    return BETA1**2 / (2 * np.pi) * np.sqrt(E * I / (rho * A * L**4))


def test_wtmass_scales_frequencies_by_one_over_sqrt_wtmass(tmp_path):
    f, mesh = _modes(DECKS / "cantilever_bar_inch.bdf", mass="consistent")
    np.testing.assert_allclose(f[0], _bar_f1(), rtol=1e-5)  # weight density x WTMASS = mass density
    assert any("WTMASS,0.00259" in n and "x 19.6494" in n for n in mesh.info["notes"])
    # the same deck without the PARAM: 1/sqrt(0.00259) = 19.65 x lower - the silent error of issue 10
    p = _edit(tmp_path, "cantilever_bar_inch.bdf", ("PARAM   WTMASS  .00259", "$ no WTMASS"))
    f_plain, _ = _modes(p, mass="consistent")
    np.testing.assert_allclose(f / f_plain, 1 / np.sqrt(0.00259), rtol=1e-10)
    # WTMASS in the case control counts too (and wins over the bulk value)
    p = _edit(tmp_path, "cantilever_bar_inch.bdf", ("    SPC = 1", "    SPC = 1\nPARAM,WTMASS,0.01"),
              new_name="cc.bdf")
    f_cc, _ = _modes(p, mass="consistent")
    np.testing.assert_allclose(f_cc, f * np.sqrt(0.00259 / 0.01), rtol=1e-10)


def test_nastran_default_mass_is_lumped_and_coupmass_selects_consistent(tmp_path):
    f_lumped, mesh = _modes(DECKS / "cantilever_bar_inch.bdf")
    assert "mass matrix: lumped (Nastran's default lumped mass (no PARAM,COUPMASS))" in mesh.info["notes"]
    np.testing.assert_allclose(f_lumped[0], _bar_f1(), rtol=2e-3)
    assert f_lumped[0] < _bar_f1()  # lumped mass: lower bound on this mesh
    p = _edit(tmp_path, "cantilever_bar_inch.bdf", ("PARAM,POST,-1", "PARAM,COUPMASS,1"))
    f_coupled, mesh = _modes(p)
    assert mesh.deck.mass == "consistent"
    np.testing.assert_allclose(f_coupled[0], _bar_f1(), rtol=1e-5)


def test_spc_set_is_selected_by_the_case_control(tmp_path):
    f_clamped, _ = _modes(DECKS / "cantilever_bar_inch.bdf", mass="consistent")
    p = _edit(tmp_path, "cantilever_bar_inch.bdf", ("    SPC = 1", "    SPC = 2"))
    f_pinned, mesh = _modes(p, mass="consistent")
    E, b, L, rho = 30e6, 0.25, 10.0, 0.283 * 0.00259
    f_ss = np.pi / (2 * L**2) * np.sqrt(E * b**4 / 12 / (rho * b * b))  # simply supported, n = 1
    np.testing.assert_allclose(f_pinned[0], f_ss, rtol=1e-4)
    np.testing.assert_allclose(f_clamped[0], _bar_f1(), rtol=1e-5)
    assert "SPC_1_123456" not in mesh.node_sets  # the unselected set is not applied
    assert any("SPC set(s) [1] not selected" in n for n in mesh.info["notes"])
    # no SPC = n in the case control: Nastran applies no SPC set -> a free bar (rigid modes)
    p = _edit(tmp_path, "cantilever_bar_inch.bdf", ("    SPC = 1", "$"), new_name="free.bdf")
    f_free, _ = _modes(p, n=8, mass="consistent")
    assert np.sum(f_free < 1e-3 * f_clamped[0]) == 6


def test_subcases_selecting_different_sets_are_refused(tmp_path):
    p = _edit(tmp_path, "cantilever_bar_inch.bdf",
              ("    DISPLACEMENT(PLOT) = ALL", "    DISPLACEMENT(PLOT) = ALL\n  SUBCASE 2\n    SPC = 2"))
    with pytest.raises(MeshError, match=r"cantilever_bar_inch\.bdf:14: this subcase selects SPC=2, MPC=None, "
                                        r"METHOD=None, the first \(.*bdf:9\) SPC=1, MPC=None, METHOD=10"):
        read(p)


def test_cbar_offsets_couple_axial_and_bending(tmp_path):
    """Two strips at +-h on rigid offsets bend as one section of EI = 2 E (I + A h^2)."""
    E, rho, h, L = 2.1e11, 7850.0, 0.002, 0.2
    A, I_y, I_z = 4e-6, 4e-3 * 1e-3**3 / 12, 1e-3 * 4e-3**3 / 12
    f20, mesh = _modes(DECKS / "sandwich_offset_bars.bdf")
    assert mesh.deck.mass == "consistent" and mesh.info["duplicate_cells"] == {"line2": 20}
    f_lateral = BETA1**2 / (2 * np.pi) * np.sqrt(E * I_z / (rho * A * L**4))  # in-plane: no coupling
    f_sandwich = BETA1**2 / (2 * np.pi) * np.sqrt(2 * E * (I_y + A * h**2) / (2 * rho * A * L**4))
    np.testing.assert_allclose(f20[0], f_lateral, rtol=1e-5)
    # offset bars converge at second order (constant axial strain per element under a linear
    # curvature): refine once and extrapolate; the residual 0.05 % is the rotary inertia 2 rho A h^2
    lines = (DECKS / "sandwich_offset_bars.bdf").read_text().splitlines()
    head = [ln for ln in lines if not ln.startswith(("GRID", "*G", "CBAR", "+B", ",,,"))]
    body = [f"GRID,{i + 1},,{i * L / 40:.10g},0.,0." for i in range(41)]
    for i in range(40):
        body += [f"CBAR,{100 + i},1,{i + 1},{i + 2},0.,1.,0.", f",,,0.,0.,{h},0.,0.,{h}",
                 f"CBAR,{200 + i},1,{i + 1},{i + 2},0.,1.,0.", f",,,0.,0.,{-h},0.,0.,{-h}"]
    k = head.index("PBARL,1,2,,BAR")
    (tmp_path / "s40.bdf").write_text("\n".join(head[:k] + body + head[k:]) + "\n")
    f40, _ = _modes(tmp_path / "s40.bdf")
    richardson = (4 * f40[1] - f20[1]) / 3
    np.testing.assert_allclose(richardson, f_sandwich, rtol=1e-3)
    uncoupled = BETA1**2 / (2 * np.pi) * np.sqrt(2 * E * I_y / (2 * rho * A * L**4))  # sqrt(49) lower
    assert f20[1] > 5 * uncoupled


def test_conm2_offset_and_inertia_in_its_cid():
    """Massless shaft GJ/L, CONM2 m at r = 30 mm (CID 9 y = basic z), I11 about the shaft axis:
    f = sqrt(GJ/L / (I11 + m r^2)) / 2 pi (G as given on MAT1)."""
    f, _ = _modes(DECKS / "torsion_pendulum.bdf")
    k = 7.69e10 * 1.4e-9 / 0.1
    np.testing.assert_allclose(f[0], np.sqrt(k / (2e-4 + 0.5 * 0.03**2)) / (2 * np.pi), rtol=1e-10)


def test_cord2c_output_frame_makes_the_spc_radial():
    """SPC 1 in a cylindrical CD frame holds the radial motion: the mass moves tangentially,
    k_t = kx sin^2 phi + ky cos^2 phi."""
    f, mesh = _modes(DECKS / "cylinder_radial_spc.bdf")
    phi = np.arctan2(0.05, 0.0866025)
    kt = 4000 * np.sin(phi) ** 2 + 9000 * np.cos(phi) ** 2
    np.testing.assert_allclose(f[0], np.sqrt(kt / 2.0) / (2 * np.pi), rtol=1e-10)
    assert list(mesh.cells) == ["vertex"]  # a spring-mass deck


def test_loads_and_outputs_are_skipped_in_one_note():
    _, mesh = _modes(DECKS / "cantilever_bar_inch.bdf")
    notes = mesh.info["notes"]
    assert "cards that do not change the normal modes, skipped: FORCE, GRAV" in notes
    assert any(n.startswith("control statements that do not change the modes, skipped: DISPLACEMENT") for n in notes)


def _free_field_deck(path, cards, sol="103"):
    """A deck in free-field format (commas) from (name, fields...) tuples."""
    lines = [f"SOL {sol}", "CEND", "SPC = 1", "METHOD = 1", "BEGIN BULK"]
    for c in cards:  # 8 data fields a line; a continuation line starts with a comma (blank field 1)
        fields = [str(f) for f in c]
        lines.append(",".join(fields[:9]))
        lines += ["," + ",".join(fields[i:i + 8]) for i in range(9, len(fields), 8)]
    lines.append("ENDDATA")
    path.write_text("\n".join(lines) + "\n")
    return path


def test_pbar_k1_k2_make_timoshenko_bars_plane_by_plane(tmp_path):
    """A pinned-pinned stubby bar (L/h = 6), PBAR K1 = 0.5 (plane 1: I1, displacement along the
    orientation vector y), K2 = 5/6 (plane 2): each plane's bending frequencies match
    omega^2 = (E I k^4 / rho A) / (1 + E I k^2 / (K G A)) (shear, no rotary inertia - Nastran's
    lumped mass) within 0.5 % on 40 bars; blank K1, K2 = Euler-Bernoulli (MSC: infinite shear
    stiffness) within 0.5 % of the classical values."""
    E, nu, rho, L, b, h, n = 2.0e11, 0.3, 7800.0, 0.3, 0.02, 0.05, 40
    G, A = E / (2 * (1 + nu)), b * h
    I1, I2 = b * h**3 / 12, h * b**3 / 12  # I1: h along the element y (the orientation vector)
    cards = [("GRID", i + 1, "", L * i / n, 0.0, 0.0) for i in range(n + 1)]
    cards += [("CBAR", i + 1, 1, i + 1, i + 2, 0.0, 1.0, 0.0) for i in range(n)]
    cards += [("MAT1", 1, E, "", nu, rho), ("EIGRL", 1, "", "", 12),
              ("SPC1", 1, 1234, 1), ("SPC1", 1, 23, n + 1)]
    pbar = ("PBAR", 1, 1, A, I1, I2, 0.229 * h * b**3, "", "", *[""] * 8, 0.5, 5 / 6)  # fields 17, 18: K1, K2
    deck = _free_field_deck(tmp_path / "bars.bdf", cards + [pbar])
    f, mesh = _modes(deck)
    assert any("Timoshenko" in s for s in mesh.info["notes"])
    k = np.arange(1, 4) * np.pi / L

    def timo(I, K):
        return np.sqrt((E * I * k**4 / (rho * A)) / (1 + (E * I * k**2 / (K * G * A) if K else 0))) / (2 * np.pi)

    for want in (*timo(I1, 0.5), *timo(I2, 5 / 6)):
        assert np.min(np.abs(f / want - 1)) < 5e-3, (want, f)
    assert timo(I1, 0.5)[2] < 0.75 * timo(I1, 0)[2]  # shear matters in this deck
    f0, _ = _modes(_free_field_deck(tmp_path / "eb.bdf", cards + [pbar[:17]]))
    for want in (*timo(I1, 0), *timo(I2, 0)):
        assert np.min(np.abs(f0 / want - 1)) < 5e-3, (want, f0)


def test_cbeam_lumped_mass_carries_the_polar_inertia_cbar_does_not(tmp_path):
    """A clamped-free PBEAML ROD shaft: with CBEAMs (lumped mass, MSC's default) the torsion mode
    is (1 / 4L) sqrt(G / rho) (J = Ip for a circle) within 0.1 % on 100 elements; the same
    shaft of CBARs has no torsional inertia, so a tip CONM2 I11 alone sets its torsion mode:
    (1 / 2 pi) sqrt(G J / (L I11)) to round-off."""
    E, nu, rho, L, r, n = 2.0e11, 0.3, 7800.0, 1.0, 0.01, 100
    G = E / (2 * (1 + nu))
    grids = [("GRID", i + 1, "", L * i / n, 0.0, 0.0) for i in range(n + 1)]
    common = [("MAT1", 1, E, "", nu, rho), ("EIGRL", 1, "", "", 30), ("SPC1", 1, 123456, 1),
              ("PBEAML", 1, 1, "", "ROD", "", "", "", "", r), ("PBARL", 2, 1, "", "ROD", "", "", "", "", r)]
    beams = [("CBEAM", i + 1, 1, i + 1, i + 2, 0.0, 1.0, 0.0) for i in range(n)]
    f, _ = _modes(_free_field_deck(tmp_path / "shaft.bdf", grids + common + beams))
    want = np.sqrt(G / rho) / (4 * L)
    assert np.min(np.abs(f / want - 1)) < 1e-3, (want, f)
    I11 = 1e-3
    bars = [("CBAR", i + 1, 2, i + 1, i + 2, 0.0, 1.0, 0.0) for i in range(n)]
    conm2 = [("CONM2", 999, n + 1, 0, 0.0, "", "", "", "", I11)]
    f2, _ = _modes(_free_field_deck(tmp_path / "bars.bdf", grids + common + bars + conm2))
    J = np.pi * r**4 / 2
    want2 = np.sqrt(G * J / (L * I11)) / (2 * np.pi)
    assert np.min(np.abs(f2 / want2 - 1)) < 1e-9, (want2, f2)


def test_open_sections_noted(tmp_path):
    """PBARL CHAN (an open section): Saint-Venant torsion only, said in a note; BAR: no note."""
    text = (DECKS / "sandwich_offset_bars.bdf").read_text()
    _, mesh = _modes(DECKS / "sandwich_offset_bars.bdf")
    assert not any("open sections" in s for s in mesh.info["notes"])
    (tmp_path / "chan.bdf").write_text(text.replace("PBARL,1,2,,BAR\n,1.-3,4.-3", "PBARL,1,2,,CHAN\n,2.-3,4.-3,3.-4,3.-4"))
    _, mesh = _modes(tmp_path / "chan.bdf")
    assert any(s.startswith("open sections (PBARL CHAN): Saint-Venant torsion only") for s in mesh.info["notes"])
