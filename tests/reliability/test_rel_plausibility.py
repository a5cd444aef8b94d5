"""Physical plausibility at the door (issue 15): a density of 1e-300 gave warnings and a
"singular shifted stiffness"; ``[materials]`` next to the suspension generator was ignored
without a word. Both are refused with one line naming the key."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from rel_helpers import SMALL, cli, one_line_error

import meshes
from fem.conditioning import (DENSITY_RANGE, MODULUS_RANGE, check_materials, check_thickness,
                              material_problem)
from fem.deck import model_from_deck
from fem.errors import FemError
from fem.modal_analysis import modal_analysis
from flexgage.design import design_from_mapping, load_design
from flexgage.errors import DesignError
from flexgage.pipeline import run_design

DECK = Path(__file__).resolve().parents[2] / "meshes" / "data" / "cantilever_plate.inp"


def _deck(tmp_path, card, value):
    text = DECK.read_text()
    assert card in text
    p = tmp_path / "plate.inp"
    p.write_text(text.replace(card, value))
    return p


def test_rel_impossible_material_refused_before_the_solve(tmp_path):
    """rho = 1e-300 is no solid in any unit system (E / rho overflows): named, not solved."""
    model, n = model_from_deck(meshes.read(_deck(tmp_path, "*DENSITY\n8000.0", "*DENSITY\n1e-300")))
    with pytest.raises(FemError) as e:
        modal_analysis(model, n=n)
    msg = str(e.value)
    assert "density rho = 1e-300" in msg and "material 'steel' (shell region 'plate')" in msg, msg
    assert msg.endswith("check the density"), msg


@pytest.mark.parametrize("card, value, fragment", [
    ("*DENSITY\n8000.0", "*DENSITY\n8e-09", "density rho = 8e-09 kg/m^3"),  # mm-t-s read as SI
    ("200000000000.0, 0.3", "2e+20, 0.3", "Young's modulus E = 2e+20 Pa"),
])
def test_rel_unlike_si_material_refused_where_si_is_claimed(tmp_path, capsys, card, value, fragment):
    """A design run and ``--modal`` data are SI: a material no solid has in SI is refused there;
    the library solves it (frequencies hold in any consistent unit system: an inch-lbf-s
    Nastran deck read as given is right, tests/meshes/test_mesh_nastran_decks.py)."""
    p = _deck(tmp_path, card, value)
    model, n = model_from_deck(meshes.read(p))
    assert material_problem(model) is None
    msg = material_problem(model, si=True)
    assert fragment in msg and "material 'steel' (shell region 'plate')" in msg and "units" in msg
    with pytest.raises(FemError, match="outside what solids have"):
        check_materials(model, si=True)
    (tmp_path / "d.toml").write_text('[geometry]\nkind = "file"\nfile = "plate.inp"\n'
                                     "[placement]\nenabled = false\n[synthesis]\nenabled = false\n")
    with pytest.raises(FemError, match=re.escape(fragment)):
        run_design(load_design(tmp_path / "d.toml"), tmp_path / "R", quiet=True)
    assert not (tmp_path / "R" / "manifest.json").exists()
    code, _, err = cli(["modes", p, "--modal", tmp_path / "m.npz"], capsys)
    one_line_error(code, err, fragment, "--modal data is in SI")
    assert not (tmp_path / "m.npz").exists()


def test_rel_unlike_si_material_is_a_note_for_frequencies(tmp_path, capsys):
    p = _deck(tmp_path, "*DENSITY\n8000.0", "*DENSITY\n8e-09")
    code, out, err = cli(["modes", p, "--n", "2"], capsys)
    assert code == 0, err
    assert "note: material 'steel'" in out and "any consistent unit system" in out, out


def test_rel_plausible_ranges_hold_real_materials():
    for E, rho in ((193e9, 7930.0), (70e9, 2700.0), (2.5e9, 1420.0), (1e6, 1100.0)):  # steel .. rubber
        assert MODULUS_RANGE[0] < E < MODULUS_RANGE[1] and DENSITY_RANGE[0] < rho < DENSITY_RANGE[1]
    model, n = model_from_deck(meshes.read(DECK))
    assert modal_analysis(model, n=2).frequencies_hz[0] > 0  # the bundled deck passes


def test_rel_materials_the_geometry_does_not_use(tmp_path):
    d = tmp_path / "d.toml"
    d.write_text(SMALL + "[materials.steel]\nE = 2e11\nnu = 0.3\nrho = 7800.0\n")
    with pytest.raises(DesignError, match=r"materials.steel: \[materials\] tables are only read "
                                          r"with geometry.kind = \"file\".*youngs_modulus"):
        load_design(d)
    d.write_text('[geometry]\nunits = "mm"\n' + SMALL)  # the generator works in metres
    with pytest.raises(DesignError, match=r'geometry.units = "mm" is only read with '
                                          r'geometry.kind = "file"'):
        load_design(d)
    # with a file geometry a table no section names is a spare, as in a materials library
    raw = {"geometry": {"kind": "file", "file": str(DECK)},
           "materials": {"alu": {"E": 7e10, "nu": 0.33, "rho": 2700.0}},
           "placement": {"enabled": False}, "synthesis": {"enabled": False}}
    assert design_from_mapping(raw, "test")["materials"]["alu"]["rho"] == 2700.0


def test_rel_shell_thicker_than_its_region_is_refused():
    """A 50 m "shell" on the 10 m x 10 m plate (a thickness in mm given in m, x 1000) is no
    thin shell in any unit system: refused by fem naming the region, before the solve, whatever
    reader built the model (the Abaqus reader refuses this deck's card itself, eng-10); the
    deck's own 0.05 m (t / L = 0.0035) passes."""
    import dataclasses

    model, n = model_from_deck(meshes.read(DECK))
    check_thickness(model)
    sec = model.shell_sections["plate"]
    model.shell_sections["plate"] = dataclasses.replace(sec, thickness=50.0)
    with pytest.raises(FemError, match=r"shell region 'plate': thickness 50 is 3\.\d+ times the "
                                       r"region's extent .*thickness in mm given in m"):
        modal_analysis(model, n=n)
