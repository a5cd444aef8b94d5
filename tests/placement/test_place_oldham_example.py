"""``flexgage example oldham`` on coarse angle grids (5° in the paper regimes, 20° in the
default one): the regimes are what they claim to be, the paper's findings return once the
close mode pair is separated, Tables 3–4 are reproduced with the printed discrepancies in
their own column, and the results/report carry the labels."""

import json

import pytest

from flexgage.cli import main

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    from flexgage.examples import oldham

    out = tmp_path_factory.mktemp("oldham")
    res = oldham.run(out, theta_step=5.0, default_theta_step=20.0)
    return out, res


def test_regimes(result):
    _, res = result
    R = res["regimes"]
    P, S, D, L = R["paper"], R["separated"], R["default"], R["table1_literal"]
    # the paper regime has the paper's (28) = 0.16; Table 1's literal w leaves the gage blind
    assert P["validity_28"] == pytest.approx(0.16, rel=0.011)
    assert S["validity_28"] == pytest.approx(0.16, rel=0.011)
    assert L["validity_28"] < 1e-2 and L["J_best_over_open"] > 0.999
    assert 0.2 < P["J_best_over_open"] < 0.9
    # the default design run: 8 modes, 5 nm open-loop σ, (28) ~ 1 (outside the regime)
    assert D["n_modes"] == 8 and D["J_open"] == pytest.approx(25e-18, rel=1e-6)
    assert D["validity_28"] > 0.5 and max(map(abs, D["table2"]["error"])) > 0.5
    for st in (P, S, D):
        assert st["best"]["region"] == "hinge"
    # modes 4-5 are the cause: correlated in the paper regime, not once mode 5 is dropped
    assert P["table2"]["largest_offdiag"]["modes"] == [4, 5]
    assert P["table2"]["largest_offdiag"]["correlation"] > 0.5 > S["table2"]["largest_offdiag"]["correlation"]
    assert S["same_element"] and max(map(abs, S["table2"]["error"])) < 0.333
    assert "(27)" in res["why_the_regimes_differ"]


def test_labels_and_tables(result):
    out, res = result
    assert res["seed"] == "oldham"
    by = {v["key"]: v for v in res["values"]}
    assert by["[separated] exact and approximate maps pick the same element"]["status"] == "agrees"
    assert by["[paper] best gage region"]["status"] == "agrees"
    assert all(v["kind"] in ("analogue", "derived", "code_parameter")
               for k, v in by.items() if k.startswith("["))
    assert by["[paper] validity (28) at the exact optimum"]["status"] == "not counted"
    # Tables 3-4: printed values in "published", the stated method's in "recomputed"
    v = by["Table 4 PZT sensitivity (V/strain)"]
    assert v["published"] == 1200.0 and v["recomputed"] == pytest.approx(866.19, rel=1e-4)
    assert v["status"] == "reproduced" and v["rel_error_published"] > 0.25
    assert by["Table 4 PVDF sensitivity (V/strain)"]["recomputed"] is None
    v = by["Table 3 Constantan gage resistance (kOhm)"]
    assert v["published"] == 0.49 and v["computed"] == pytest.approx(0.0049)
    assert by["Table 3 p-poly gage resistance (kOhm)"]["recomputed"] is None
    # the fitted electronics noise reproduces the printed resolutions, not counted
    fit = [v for k, v in by.items() if "7.6 nV" in k]
    assert len(fit) == 5 and all(v["kind"] == "alternative" for v in fit)
    assert all(abs(v["rel_error"]) < 0.05 for v in fit)
    tables = [v for k, v in by.items() if k.startswith("Table ")]
    assert all(v["status"] in ("reproduced", "not counted") for v in tables)
    assert res["counts"]["reproduced"] == sum(v["status"] == "reproduced" for v in res["values"])
    on_disk = json.loads((out / "results.json").read_text())
    assert on_disk["counts"] == res["counts"]
    html = (out / "report.html").read_text()
    for f in res["figures"].values():
        assert (out / f).stat().st_size > 5000 and f in html
    assert "conclusions set against ours" in html and "Table 2" in html


def test_listed():
    assert main(["example", "--list"]) == 0
