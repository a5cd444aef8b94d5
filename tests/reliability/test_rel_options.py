"""Every command-line option range-checked at the door like the design file (issue 15): no
zero or negative counts, no negative or non-finite physical values, each refused with one line
naming the option, before any file is read."""

from __future__ import annotations

from pathlib import Path

import pytest

from flexgage.cli import main

DECK = Path(__file__).resolve().parents[2] / "meshes" / "data" / "cantilever_plate.inp"


@pytest.mark.parametrize("argv, option", [
    (["modes", DECK, "--n", "0"], "--n"),
    (["modes", DECK, "--n", "-3"], "--n"),
    (["modes", DECK, "--f-max", "-1"], "--f-max"),
    (["modes", DECK, "--f-max", "nan"], "--f-max"),
    (["modes", DECK, "--zeta", "nan"], "--zeta"),
    (["modes", DECK, "--zeta", "1"], "--zeta"),  # as modes.damping in a design: [0, 1)
    (["modes", "plate.msh", "--thickness", "-1e-4", "--material", "steel"], "--thickness"),
    (["modes", "plate.msh", "--thickness", "inf", "--material", "steel"], "--thickness"),
    (["sweep", "d.toml", "s.toml", "--workers", "0"], "--workers"),
    (["synth", "m.npz", "--out", "o", "--modes", "-1"], "--modes"),
])
def test_rel_option_out_of_range_is_one_line_naming_it(tmp_path, monkeypatch, capsys, argv, option):
    monkeypatch.chdir(tmp_path)  # the files named need not exist: refused before any is read
    with pytest.raises(SystemExit) as e:
        main([str(a) for a in argv])
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if "error:" in ln]
    assert e.value.code == 2 and "Traceback" not in err and len(lines) == 1, err
    assert f"argument {option}:" in lines[0] and "must be" in lines[0], err
    assert list(tmp_path.iterdir()) == []
