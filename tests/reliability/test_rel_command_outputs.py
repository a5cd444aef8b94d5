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


def test_rel_modes_options_of_the_other_mode_are_refused(tmp_path, capsys):
    """``--out/--force/--cache`` do nothing on a deck, ``--json/--n/...`` nothing on a design:
    refused naming them, before any work (they were silently ignored)."""
    one_line_error(*cli(["modes", DECK, "--out", tmp_path / "r", "--cache", tmp_path], capsys)[::2],
                   "does not use --out, --cache", "design")
    design = tmp_path / "d.toml"
    design.write_text("[modes]\ncount = 4\n")
    one_line_error(*cli(["modes", design, "--json", tmp_path / "f.json", "--n", "3"], capsys)[::2],
                   "does not use --n, --json", "deck")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.toml"]


def _synth(modal, out, *extra):
    return ["synth", modal, "--gage", "1:top:0", "--method", "h2", "--arm-length", "0.02",
            "--out", out, *extra]


def test_rel_synth_output_rules(tmp_path, modal, capsys):
    """``synth`` writes through the results folder like ``place``: an unmarked non-empty
    folder is refused before any work, foreign files are never touched (not even with
    --overwrite), flexgage's own files are replaced by a rerun, the modal data is an input."""
    out = tmp_path / "S"
    out.mkdir()
    (out / "controller.mat").write_bytes(b"my own controller")
    one_line_error(*cli(_synth(modal, out), capsys)[::2],
                   "is not empty and is not a flexgage results folder", "--overwrite")
    one_line_error(*cli(_synth(modal, out, "--overwrite"), capsys)[::2],
                   "controller.mat exists and was not written by flexgage")
    assert [p.name for p in out.iterdir()] == ["controller.mat"]
    assert cli(_synth(modal, tmp_path / "T"), capsys)[0] == 0
    (tmp_path / "T" / "notes.txt").write_text("mine")
    assert cli(_synth(modal, tmp_path / "T"), capsys)[0] == 0
    names = {p.name for p in (tmp_path / "T").iterdir()}
    assert {"notes.txt", "manifest.json", "controller.mat", "synthesis.json"} <= names
    # the modal data inside --out is the command's input: refused, not replaced
    own = tmp_path / "T" / "modal.npz"
    own.write_bytes(modal.read_bytes())
    assert cli(_synth(own, tmp_path / "T"), capsys)[0] == 0 and own.read_bytes() == modal.read_bytes()


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_rel_synth_signal_leaves_nothing(tmp_path, modal, monkeypatch, capsys, sig):
    from flexgage import figures

    real = figures.synthesis_figures

    def drawn(*a, **k):  # the signal arrives while the figures are written
        for item in real(*a, **k):
            yield item
            os.kill(os.getpid(), sig)

    out = tmp_path / "S"
    assert cli(_synth(modal, out), capsys)[0] == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    monkeypatch.setattr(figures, "synthesis_figures", drawn)
    assert cli(_synth(modal, out), capsys)[0] == (130 if sig == signal.SIGINT else 143)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    code = cli(_synth(modal, tmp_path / "new"), capsys)[0]
    assert code != 0 and not (tmp_path / "new").exists()
    assert [p.name for p in tmp_path.rglob("*") if ".tmp" in p.name] == []


def test_rel_example_output_rules(tmp_path, monkeypatch, capsys):
    """``flexgage example NAME --out DIR`` wrote straight into DIR: a user's ``report.html``
    there was kept and taken for the example's (which then skipped its own), other files
    overwritten, an error left half a folder. Now DIR is a results folder like ``run``'s."""
    from flexgage import examples

    user = tmp_path / "mine"
    user.mkdir()
    (user / "report.html").write_text("<p>my report</p>")
    one_line_error(*cli(["example", "chen_rpt", "--out", user], capsys)[::2],
                   "not a flexgage results folder", "--overwrite")
    one_line_error(*cli(["example", "chen_rpt", "--out", user, "--overwrite"], capsys)[::2],
                   "report.html exists and was not written by flexgage")
    assert [p.name for p in user.iterdir()] == ["report.html"]
    assert (user / "report.html").read_text() == "<p>my report</p>"

    out = tmp_path / "ex"
    assert cli(["example", "chen_rpt", "--out", out], capsys)[0] == 0
    assert {"results.json", "report.html", "manifest.json"} <= {p.name for p in out.iterdir()}
    (out / "notes.txt").write_text("mine")
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    real = examples.write_report

    def broken(*a, **k):  # the example fails after it wrote results.json
        raise OSError(5, "Input/output error")

    monkeypatch.setattr(examples, "write_report", broken)
    code, _, err = cli(["example", "chen_rpt", "--out", out], capsys)
    assert code == 2 and str(out) in err and "Traceback" not in err, err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # nothing partial
    monkeypatch.setattr(examples, "write_report", real)
    assert cli(["example", "chen_rpt", "--out", out], capsys)[0] == 0  # a rerun: notes kept
    assert (out / "notes.txt").read_text() == "mine"
    assert [p.name for p in tmp_path.rglob("*") if ".tmp" in p.name] == []


def test_rel_modes_deck_reports_progress_on_a_terminal(monkeypatch, capsys):
    """``flexgage modes DECK`` said nothing while it read and solved (a large deck: minutes of
    silence); on a terminal the steps now tick with the elapsed time on stderr; piped, stderr
    stays empty (one line per error) and the table on stdout is unchanged."""
    import sys

    deck = Path(__file__).resolve().parents[2] / "meshes" / "data" / "cantilever_plate.inp"
    shown = []
    real = progress.Progress.ticker

    def ticker(self, what):
        if not self.quiet:
            shown.append(what)
        return real(self, what)

    monkeypatch.setattr(progress.Progress, "ticker", ticker)
    code, out, err = cli(["modes", deck, "--n", "3"], capsys)
    assert code == 0 and err == "" and shown == [] and "0.6883286E+01" in out, err
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    code, out_tty, err = cli(["modes", deck, "--n", "3"], capsys)
    assert code == 0 and out_tty == out
    assert shown == ["reading cantilever_plate.inp", "solving for 3 modes (121 nodes)"], shown


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_rel_example_signal_leaves_nothing(tmp_path, monkeypatch, capsys, sig):
    """A signal while ``flexgage example`` writes (after results.json, before the report):
    128 + signal, no results folder, no temporary file or folder."""
    from flexgage import examples

    real = examples.write_report

    def killed(*a, **k):
        os.kill(os.getpid(), sig)
        return real(*a, **k)

    monkeypatch.setattr(examples, "write_report", killed)
    code = cli(["example", "chen_rpt", "--out", tmp_path / "ex"], capsys)[0]
    assert code == (130 if sig == signal.SIGINT else 143)
    assert list(tmp_path.iterdir()) == []


def test_rel_init_follows_a_symlink(tmp_path, capsys):
    """``flexgage init --force LINK`` writes the link's target; the link (the user's) stays."""
    target = tmp_path / "real.toml"
    target.write_text("# old\n")
    link = tmp_path / "design.toml"
    link.symlink_to(target)
    one_line_error(*cli(["init", link], capsys)[::2], "exists", "--force")
    assert cli(["init", link, "--force"], capsys)[0] == 0
    assert link.is_symlink() and "[geometry" in target.read_text()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["design.toml", "real.toml"]
