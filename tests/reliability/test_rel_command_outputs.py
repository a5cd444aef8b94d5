"""``flexgage place`` and ``flexgage modes --json/--modal`` onto existing files, and signals
during them (issue 15: ``place`` wrote straight into ``--out``, overwrote the user's own
``P/placement.csv`` and left partial outputs on an error or Ctrl-C)."""

from __future__ import annotations

import json
import os
import signal
from pathlib import Path

import pytest
from rel_helpers import cli, modal_arrays, one_line_error, write_modal

from flexgage import progress

REPO = Path(__file__).resolve().parents[2]
DECK = REPO / "meshes" / "data" / "cantilever_plate.inp"
CFG = "theta_step_deg = 30.0\ncriteria = [\"lqg_exact\", \"lqg_approx\"]\nvtu = false\nfigures = false\n"


@pytest.fixture
def modal(tmp_path):
    (tmp_path / "p.toml").write_text(CFG)
    return write_modal(tmp_path / "modal.npz", modal_arrays())


def _place(tmp_path, modal, out, *extra):
    return ["place", modal, "--config", tmp_path / "p.toml", "--out", out, *extra]


def test_rel_place_never_overwrites_the_users_files(tmp_path, modal, capsys):
    out = tmp_path / "P"
    out.mkdir()
    (out / "placement.csv").write_text("my own table\n")
    one_line_error(*cli(_place(tmp_path, modal, out), capsys)[::2],
                   "is not empty and is not a flexgage results folder", "--overwrite to add")
    one_line_error(*cli(_place(tmp_path, modal, out, "--overwrite"), capsys)[::2],
                   "placement.csv exists and was not written by flexgage")
    assert [p.name for p in out.iterdir()] == ["placement.csv"]
    assert (out / "placement.csv").read_text() == "my own table\n"
    # a fresh folder, then a rerun into it (flexgage's own files are replaced), notes kept
    fresh = tmp_path / "Q"
    assert cli(_place(tmp_path, modal, fresh), capsys)[0] == 0
    (fresh / "notes.txt").write_text("mine")
    assert cli(_place(tmp_path, modal, fresh), capsys)[0] == 0
    assert (fresh / "notes.txt").read_text() == "mine" and (fresh / "manifest.json").is_file()


@pytest.mark.parametrize("where", ["progress", "writing"])
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_rel_place_signal_leaves_nothing(tmp_path, modal, monkeypatch, capsys, where, sig):
    out = tmp_path / "P"
    assert cli(_place(tmp_path, modal, out), capsys)[0] == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    if where == "progress":
        monkeypatch.setattr(progress.Progress, "update",
                            lambda self, *a, **k: os.kill(os.getpid(), sig))
    else:
        from placement import report

        real = report.write_json

        def write_json(*a, **k):
            real(*a, **k)
            os.kill(os.getpid(), sig)

        monkeypatch.setattr(report, "write_json", write_json)
    code = cli(_place(tmp_path, modal, out), capsys)[0]
    assert code == (130 if sig == signal.SIGINT else 143)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert [p.name for p in tmp_path.rglob("*") if ".tmp" in p.name] == []


def test_rel_modes_json_and_modal_onto_existing_files(tmp_path, capsys):
    mine = tmp_path / "freqs.json"
    mine.write_text('{"my": "data"}\n')
    one_line_error(*cli(["modes", DECK, "--json", mine], capsys)[::2],
                   f"--json {mine}: exists and was not written by flexgage", "--overwrite")
    assert mine.read_text() == '{"my": "data"}\n'
    (tmp_path / "m.json").write_text("{}")  # someone's file where the sidecar would go
    one_line_error(*cli(["modes", DECK, "--modal", tmp_path / "m.npz"], capsys)[::2],
                   f"--modal {tmp_path / 'm.json'}: exists and was not written by flexgage")
    one_line_error(*cli(["modes", DECK, "--json", DECK], capsys)[::2],
                   "is an input of this command")
    one_line_error(*cli(["modes", DECK, "--json", tmp_path], capsys)[::2], "is a folder")
    ok = tmp_path / "out.json"
    for _ in range(2):  # flexgage's own file: a rerun replaces it
        assert cli(["modes", DECK, "--json", ok, "--modal", tmp_path / "o.npz"], capsys)[0] == 0
    assert json.loads(ok.read_text())["written_by"] == "flexgage"
    assert cli(["modes", DECK, "--json", mine, "--overwrite"], capsys)[0] == 0
    assert "frequencies_hz" in json.loads(mine.read_text())


def test_rel_modes_signal_during_the_solve_leaves_no_file(tmp_path, monkeypatch, capsys):
    import fem.modal_analysis as ma

    real = ma.solve_modes

    def solve(*a, **k):
        os.kill(os.getpid(), signal.SIGTERM)
        return real(*a, **k)

    monkeypatch.setattr(ma, "solve_modes", solve)
    code = cli(["modes", DECK, "--json", tmp_path / "f.json", "--modal", tmp_path / "m.npz"],
               capsys)[0]
    assert code == 143 and list(tmp_path.iterdir()) == []
