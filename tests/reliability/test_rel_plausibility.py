"""Physical plausibility at the door (issue 15): a density of 1e-300 gave warnings and a
"singular shifted stiffness"; ``[materials]`` next to the suspension generator was ignored
without a word. Both are refused with one line naming the key."""

from __future__ import annotations

from pathlib import Path

import pytest
from rel_helpers import SMALL

import meshes
from fem.conditioning import DENSITY_RANGE, MODULUS_RANGE
from fem.deck import model_from_deck
from fem.errors import FemError
from fem.modal_analysis import modal_analysis
from flexgage.design import design_from_mapping, load_design
from flexgage.errors import DesignError

DECK = Path(__file__).resolve().parents[2] / "meshes" / "data" / "cantilever_plate.inp"


@pytest.mark.parametrize("card, value, fragment", [
    ("*DENSITY\n8000.0", "*DENSITY\n1e-300", "density rho = 1e-300 kg/m^3"),
    ("*DENSITY\n8000.0", "*DENSITY\n8e-09", "density rho = 8e-09 kg/m^3"),  # mm-t-s read as SI
    ("200000000000.0, 0.3", "2e+20, 0.3", "Young's modulus E = 2e+20 Pa"),
])
def test_rel_implausible_material_refused_before_the_solve(tmp_path, card, value, fragment):
    text = DECK.read_text()
    assert card in text
    p = tmp_path / "plate.inp"
    p.write_text(text.replace(card, value))
    model, n = model_from_deck(meshes.read(p))
    with pytest.raises(FemError) as e:
        modal_analysis(model, n=n)
    msg = str(e.value)
    assert fragment in msg and "material 'steel' (shell region 'plate')" in msg, msg
    assert "units" in msg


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
    # with a file geometry a table no section names is a spare, as in a materials library
    raw = {"geometry": {"kind": "file", "file": str(DECK)},
           "materials": {"alu": {"E": 7e10, "nu": 0.33, "rho": 2700.0}},
           "placement": {"enabled": False}, "synthesis": {"enabled": False}}
    assert design_from_mapping(raw, "test")["materials"]["alu"]["rho"] == 2700.0
