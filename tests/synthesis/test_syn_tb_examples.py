"""Example registry and the ``flexgage example`` command end to end."""

import json

import pytest

from flexgage import examples
from flexgage.cli import main


def test_registry_discovers_modules_without_work():
    names = examples.example_names()
    for n in ("gawronski_modal", "gawronski_norms", "gawronski_control", "gawronski_placement",
              "chen_rpt",
              "chen_servo", "chen_cnf", "chen_piezo", "chen_dual", "chen_ident"):
        assert n in names
    for n in names:
        mod = examples.load_example(n)
        assert mod.NAME == n and mod.TITLE and callable(mod.run)
    with pytest.raises(KeyError):
        examples.load_example("no_such_example")


def test_value_relative_error():
    v = examples.value("k", [1.0, 2.2], [1.0, 2.0])
    assert v["rel_error"] == pytest.approx([0.0, 0.1])
    assert v["status"] == "missed" and v["kind"] == "seed"
    assert examples.value("k", 1.0, None)["rel_error"] is None


def test_labels_published_recomputed_and_kinds():
    value = examples.value
    # printed digits: 0.003854 is "0.0039" to the printed digits although 1.2 % off
    assert value("z", 0.003854, "0.0039")["status"] == "reproduced"
    assert value("z", 0.003854, 0.0039)["status"] == "approximate"
    assert value("z", 0.00380, "0.0039")["status"] == "approximate"
    # an erratum: the printed value stays in "published", the comparison uses "recomputed"
    v = value("B", [7.9952e6, -4.1637e7], ["7.9952e6", "-4.1367e7"],
              recomputed=[7.9952e6, -4.1637e7], recomputed_reason="typo")
    assert v["published"] == [7.9952e6, -4.1367e7] and v["reference"] == "recomputed"
    assert v["status"] == "reproduced" and v["rel_error_published"][1] > 6e-3
    with pytest.raises(ValueError):
        value("B", 1.0, 1.1, recomputed=1.0)                 # no reason given
    with pytest.raises(ValueError):
        value("B", 1.0, 1.1, tol=0.2)                        # tolerance without reason
    with pytest.raises(ValueError):
        value("B", 1.0, 1.1, kind="guess")
    # non-seed values are listed, never counted; analogues agree or differ
    for kind in ("round_trip", "self_check", "figure_reading", "code_parameter", "input"):
        assert value("x", 1.0, 1.0, kind=kind)["status"] == "not counted"
    assert value("a", True, True, kind="analogue")["status"] == "agrees"
    assert value("a", 0.5, 0.16, kind="analogue", tol=0.5, tol_reason="order")["status"] == "differs"
    # stated limits, names, lists of names
    assert value("u", 80.0, 90.0, bound="upper")["status"] == "reproduced"
    assert value("u", 93.0, 90.0, bound="upper")["status"] == "approximate"
    assert value("u", 99.0, 90.0, bound="upper")["status"] == "missed"
    assert value("s", ["4y", "5y"], ["4y", "5y"])["status"] == "reproduced"
    assert value("s", ["4y", "6y"], ["4y", "5y"])["status"] == "missed"
    c = examples.count([value("a", 1.0, 1.0), value("b", 2.0, 1.0), value("c", 1.0, kind="derived")])
    assert (c["reproduced"], c["missed"], c["not counted"]) == (1, 1, 1)


def test_agreement_counts_against_the_printed_value():
    """``agreement`` judges the printed value, not the stated tolerance nor the erratum."""
    value = examples.value
    vals = [value("a", 1.004, 1.0), value("b", 1.03, 1.0), value("c", 1.2, 1.0, tol=0.25,
                                                                    tol_reason="loose"),
            value("d", [1.0, 1.02], [1.0, 1.0]),
            value("e", 2.0, 1.9, recomputed=2.0, recomputed_reason="typo"),
            value("f", True, True), value("g", ["4y"], ["5y"]),
            value("h", 80.0, 90.0, bound="upper"), value("i", 99.0, 90.0, bound="upper"),
            value("j", 5.0, 1.0, kind="round_trip"), value("k", 3.0, kind="derived")]
    a = examples.agreement(vals)
    assert vals[2]["status"] == "reproduced"          # within its stated 25 % ...
    assert (a["numbers"], a["within_1pct"], a["within_5pct"], a["beyond_5pct"]) == (5, 1, 3, 2)
    assert (a["bounds"], a["bounds_met"], a["statements"], a["statements_equal"]) == (2, 1, 2, 1)
    assert a["errata"] == [{"key": "e", "reason": "typo"}]  # e: 5.3 % off its printed 1.9


def test_every_example_declares_its_seed():
    for n in examples.example_names():
        assert examples.seed_of(examples.load_example(n)) in examples.SEEDS, n


def test_cli_example_end_to_end(tmp_path, capsys):
    out = tmp_path / "rpt"
    assert main(["example", "chen_rpt", "--out", str(out)]) == 0
    res = json.loads((out / "results.json").read_text())
    assert res["name"] == "chen_rpt"
    by = {v["key"]: v for v in res["values"]}
    assert by["(6.13) A"]["published"] == 0.46275      # as printed in (6.13)
    assert by["(6.13) A"]["rel_error"] < 1e-5 and by["(6.13) A"]["status"] == "reproduced"
    assert res["seed"] == "chen" and res["counts"]["reproduced"] >= 8
    html = (out / "report.html").read_text()
    assert "(6.13) A" in html and "recomputed" in html and "not counted" in html
    assert all(set(v) >= {"key", "computed", "published", "rel_error"} for v in res["values"])
    assert "(6.13) A" in capsys.readouterr().out
    assert main(["example", "--list"]) == 0
    assert "gawronski_modal" in capsys.readouterr().out
    assert main(["example", "no_such_example", "--out", str(tmp_path / "x")]) == 2
    assert not (tmp_path / "x").exists()


def test_cli_example_all(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(examples, "example_names", lambda: ["chen_rpt", "chen_cnf"])
    assert main(["example", "--all", "--out", str(tmp_path)]) == 0
    summ = json.loads((tmp_path / "summary.json").read_text())["examples"]
    assert set(summ) == {"chen_rpt", "chen_cnf"}
    assert (tmp_path / "chen_rpt" / "results.json").exists()
    assert summ["chen_rpt"]["max_rel_error"] < 1e-3
    full = json.loads((tmp_path / "summary.json").read_text())
    assert full["per_seed"]["chen"]["reproduced"] == (summ["chen_rpt"]["counts"]["reproduced"]
                                                      + summ["chen_cnf"]["counts"]["reproduced"])
    agree = full["printed_agreement"]["chen"]
    assert agree == examples.agreement(
        json.loads((tmp_path / "chen_rpt" / "results.json").read_text())["values"]
        + json.loads((tmp_path / "chen_cnf" / "results.json").read_text())["values"])
    assert agree["numbers"] >= 8 and agree["within_1pct"] >= 8
    out = capsys.readouterr().out
    assert "per seed" in out and "chen" in out.split("per seed")[1]
    assert "as printed" in out and "within 1 %" in out
