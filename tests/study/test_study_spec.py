"""The study file is checked before any work: unknown keys (study and design), wrong
types, impossible ranges and refused combinations are one-line errors naming the study
file and the key; infeasible geometry combinations become failed rows."""

from __future__ import annotations

import numpy as np
import pytest

from flexgage.design import default_design
from flexgage.errors import DesignError
from flexgage.study import parse_study


@pytest.fixture(scope="module")
def design():
    return default_design()


def test_grid_product_and_zip_with_linspace_logspace(design):
    s = parse_study("""
[study]
kind = "grid"
[parameters."synthesis.effort_weight"]
logspace = [-7, -5, 3]
[parameters.geometry.suspension.hinge_thickness]   # nested tables mean the same key
values = [45e-6, 51e-6]
""", design)
    assert s.names == ["synthesis.effort_weight", "geometry.suspension.hinge_thickness"]
    assert len(s.points) == 6 and s.points[1] == {"synthesis.effort_weight": 1e-7,
                                                   "geometry.suspension.hinge_thickness": 51e-6}
    z = parse_study("""
[study]
combine = "zip"
[parameters."geometry.suspension.hinge_length"]
linspace = [1.0e-3, 1.4e-3, 3]
[parameters."geometry.suspension.rail_height"]
values = [0.2e-3, 0.3e-3, 0.35e-3]
""", design)
    assert [p["geometry.suspension.hinge_length"] for p in z.points] == pytest.approx([1e-3, 1.2e-3, 1.4e-3])
    assert [p["geometry.suspension.rail_height"] for p in z.points] == [0.2e-3, 0.3e-3, 0.35e-3]


def test_space_filling_samples_are_seeded_and_stratified(design):
    text = """
[study]
kind = "sample"
method = "lhs"
n = 16
seed = 4
[parameters."geometry.suspension.hinge_thickness"]
bounds = [40e-6, 60e-6]
[parameters."synthesis.effort_weight"]
bounds = [1e-7, 1e-5]
scale = "log"
"""
    a, b = parse_study(text, design), parse_study(text, design)
    assert a.points == b.points
    t = np.array([p["geometry.suspension.hinge_thickness"] for p in a.points])
    # Latin hypercube: exactly one point in each of the 16 equal strata
    assert sorted(np.floor((t - 40e-6) / 20e-6 * 16).astype(int).tolist()) == list(range(16))
    w = np.array([p["synthesis.effort_weight"] for p in a.points])
    assert sorted(np.floor(np.log10(w / 1e-7) / 2 * 16).astype(int).tolist()) == list(range(16))
    s = parse_study(text.replace('"lhs"', '"sobol"').replace("seed = 4", "sobol_indices = true"), design)
    assert len(s.points) == 16 * (2 + 2) and s.tags[2] == {"block": "AB1", "base": 0}
    h = parse_study(text.replace('"lhs"', '"halton"'), design)
    assert len(h.points) == 16 and h.points != a.points


def test_tolerance_distributions(design):
    s = parse_study("""
[study]
kind = "montecarlo"
n = 2000
seed = 1
[parameters."geometry.suspension.hinge_thickness"]
tolerance = 0.03            # normal, +-3 % = +-3 sigma about the design's 51 um
[parameters."geometry.suspension.hinge_length"]
distribution = "uniform"
tolerance = 0.02
[parameters."geometry.suspension.loadbeam_thickness"]
distribution = "truncnorm"
std = 2e-6
low = 74e-6
high = 80e-6
""", design)
    t = np.array([p["geometry.suspension.hinge_thickness"] for p in s.points])
    # 2000 samples: the sample std is within 5 % of sigma with probability > 0.998
    assert t.mean() == pytest.approx(51e-6, rel=2e-3) and t.std() == pytest.approx(0.51e-6, rel=0.05)
    h = np.array([p["geometry.suspension.hinge_length"] for p in s.points])
    assert h.min() >= 1.2e-3 * 0.98 and h.max() <= 1.2e-3 * 1.02 and h.std() == pytest.approx(
        1.2e-3 * 0.04 / np.sqrt(12), rel=0.05)
    lb = np.array([p["geometry.suspension.loadbeam_thickness"] for p in s.points])
    assert lb.min() >= 74e-6 and lb.max() <= 80e-6


@pytest.mark.parametrize("text, message", [
    ('[parameters."synthesis.effort_wieght"]\nvalues = [1e-6]',
     'study.toml:1: parameters."synthesis.effort_wieght": unknown key synthesis.effort_wieght; '
     "allowed are "),
    ('[parameters."geometry.suspension.hinge_thicknes"]\nvalues = [5e-5]',
     'study.toml:1: parameters."geometry.suspension.hinge_thicknes": unknown key '
     "geometry.suspension.hinge_thicknes; allowed are"),
    ('[parameters."synthesis.effort_weight"]\nvalues = ["small"]',
     'study.toml:1: parameters."synthesis.effort_weight": the value "small" is impossible: '
     'synthesis.effort_weight = "small": expected a number, got string'),
    ('[parameters."modes.count"]\nvalues = [0, 4]',
     'study.toml:1: parameters."modes.count": the value 0 is impossible: modes.count = 0: must be an integer >= 1'),
    ('[study]\nkind = "sample"\nn = 8\n[parameters."geometry.suspension.hinge_thickness"]\nbounds = [-1e-6, 6e-5]',
     "suspension parameter 'hinge_thickness': must be positive"),
    ('[study]\nkind = "montecarlo"\nn = 200\n[parameters."geometry.suspension.hinge_thickness"]\nstd = 3e-5',
     'parameters."geometry.suspension.hinge_thickness": the value -'),
    ('[study]\nkind = "grid"\nn = 3\n[parameters."modes.count"]\nvalues = [3]',
     'study.n is not used by kind = "grid"'),
    ('[study]\nkind = "sample"\nn = 3\nmethod = "sobol"\n[parameters."modes.count"]\nbounds = [2, 6]',
     "study.n = 3: the Sobol' sequence needs a power of 2"),
    ('[parameters."synthesis.method"]\nlinspace = [1, 2, 3]',
     'parameters."synthesis.method".linspace: synthesis.method is not a number; use values = [...]'),
    ('[study]\nkind = "optimize"\nobjective = "pes_sigmanm"\n[parameters."synthesis.effort_weight"]\nbounds = [1e-7, 1e-5]',
     "study.objective: 'pes_sigmanm' is not an output"),
    ('[study]\nkind = "optimize"\nmethod = "nelder-mead"\nobjective = "pes_sigma_nm"\n'
     '[parameters."synthesis.effort_weight"]\nbounds = [1e-7, 1e-5]\n[[constraints]]\noutput = "f_T1_hz"\nmin = 4e3',
     'constraints need method = "differential_evolution"'),
    ('[study]\ncombine = "zip"\n[parameters."modes.count"]\nvalues = [3, 4]\n[parameters."synthesis.effort_weight"]\nvalues = [1e-6]',
     'study.combine = "zip" needs axes of equal length'),
    ('[parameters."supports.node_set"]\nvalues = ["a"]', "[[supports]] is an array of tables and cannot be varied"),
    # each value alone is valid, the combination (3 modes, 8 ratios) is not
    ('[parameters."modes.count"]\nvalues = [8, 3]\n[parameters."placement.b"]\nvalues = [[1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]]',
     'variant 1 (modes.count = 3, placement.b = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]): placement.b has 8 values for modes.count = 3'),
    ('[paramters."modes.count"]\nvalues = [3]', "study.toml:1: unknown table [paramters]"),
])
def test_bad_study_files_are_refused_before_any_work(design, text, message):
    with pytest.raises(DesignError) as e:
        parse_study(text, design, "study.toml")
    assert message in str(e.value), str(e.value)
    assert "\n" not in str(e.value)


def test_infeasible_geometry_combination_is_a_failed_row_not_an_error(design):
    # each value alone builds (on the 1.2 mm hinge); the 1.1 mm window in a 1.0 mm hinge does not
    s = parse_study("""
[parameters."geometry.suspension.hinge_length"]
values = [1.0e-3, 1.6e-3]
[parameters."geometry.suspension.window_length"]
values = [0.9e-3, 1.1e-3]
""", design)
    assert len(s.points) == 4
    assert list(s.infeasible) == [1]
    assert "window_length" in s.infeasible[1]


def test_docs_hold_the_study_schema():
    from pathlib import Path

    from flexgage.study.spec import schema_markdown

    doc = (Path(__file__).resolve().parents[2] / "docs" / "studies.md").read_text()
    assert schema_markdown() in doc
