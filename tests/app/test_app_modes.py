"""The modal settings of the design file reach the solver: band requests, per-mode and
Rayleigh damping (checked against the Rayleigh formula), and the stage stop option."""

from __future__ import annotations

import json

import numpy as np

from app_fixtures import SMALL
from flexgage.design import load_design
from flexgage.pipeline import run_design


def _modes(tmp_path, extra: str, name: str) -> dict:
    text = SMALL.replace("[modes]\ncount = 4\n", "[modes]\n" + extra)
    (tmp_path / f"{name}.toml").write_text(text)
    res = run_design(load_design(tmp_path / f"{name}.toml"), tmp_path / name, quiet=True,
                     stop_after="modes")
    st = {r.name: r.status for r in res.records}
    assert st["modes"] == "ran" and st["placement"] == "not run" and st["synthesis"] == "not run"
    return json.loads((tmp_path / name / "modes.json").read_text())


def test_app_band_and_rayleigh_damping(tmp_path):
    alpha, beta = 200.0, 2e-6
    m = _modes(tmp_path, f"f_max_hz = 8000.0\nrayleigh = [{alpha}, {beta}]\n", "band")
    f = np.array(m["frequencies_hz"])
    assert f.size >= 2 and f.max() < 8000.0  # every mode of the band, none above
    w = 2 * np.pi * f
    # Rayleigh C = alpha M + beta K: zeta_i = alpha / (2 w_i) + beta w_i / 2
    assert np.allclose(m["zeta"], alpha / (2 * w) + beta * w / 2, rtol=1e-12)
    sturm = m["solver"]["sturm_check"]
    assert sturm is not None


def test_app_per_mode_damping(tmp_path):
    m = _modes(tmp_path, "count = 3\ndamping = [0.01, 0.02, 0.03]\n", "table")
    assert m["solver"]["sparse_backend"]  # recorded
    assert m["zeta"] == [0.01, 0.02, 0.03] and len(m["frequencies_hz"]) == 3
    assert m["mode_labels"][0].startswith("B1")  # the first mode of a suspension: first bending


def test_app_modes_command_on_a_deck_is_the_modes_stage(tmp_path):
    """``flexgage modes DECK --modal`` and ``flexgage run`` on a design over the same deck
    (its own sections, supports and no rigid-body mode) write the same modal data: the same
    ``modal.npz`` bytes and the same sidecar but for the stand-alone file's marker."""
    from pathlib import Path

    import meshes
    from flexgage.cli import main

    deck = tmp_path / "plate.inp"
    deck.write_bytes((Path(meshes.__file__).parent / "data" / "cantilever_plate.inp").read_bytes())
    (tmp_path / "d.toml").write_text(
        '[geometry]\nkind = "file"\nfile = "plate.inp"\nunits = "m"\n[modes]\ncount = 5\n'
        'damping = 0.03\n[placement]\nenabled = false\n[synthesis]\nenabled = false\n'
        'use_gages = false\n[output]\nmode_pictures = 0\ndpi = 30\nvtu = false\n')
    assert main(["-q", "run", str(tmp_path / "d.toml"), "--stage", "modes",
                 "--out", str(tmp_path / "run")]) == 0
    assert main(["-q", "modes", str(deck), "--n", "5", "--zeta", "0.03",
                 "--modal", str(tmp_path / "cli" / "modal.npz")]) == 0
    run, cli = tmp_path / "run", tmp_path / "cli"
    assert (run / "modal.npz").read_bytes() == (cli / "modal.npz").read_bytes()
    a = json.loads((run / "modal.json").read_text())
    b = json.loads((cli / "modal.json").read_text())
    assert b.pop("written_by") == "flexgage"
    assert a == b
    assert a["source"] == str(deck) and a["units_input"] == "m" and len(a["frequencies_hz_all"]) == 5


def test_app_sparse_backend_comes_from_the_plan(tmp_path, monkeypatch):
    """The solver's sparse backend is the one the key was computed with (planning time), not
    whatever FLEXGAGE_SPARSE_BACKEND says where the stage runs (e.g. a study worker)."""
    from flexgage.cache import Cache
    from flexgage.pipeline import obtain
    from flexgage.stages import plan

    (tmp_path / "d.toml").write_text(SMALL.replace("count = 4", "count = 2"))
    monkeypatch.setenv("FLEXGAGE_SPARSE_BACKEND", "superlu")
    tasks = {t.name: t for t in plan(load_design(tmp_path / "d.toml"), stop_after="modes")}
    monkeypatch.setenv("FLEXGAGE_SPARSE_BACKEND", "mumps")  # would be refused by the solver
    cache = Cache(tmp_path / "cache")
    mesh, rec = obtain(tasks["mesh"].stage, tasks["mesh"].inputs, {}, {}, cache)
    modes, _ = obtain(tasks["modes"].stage, tasks["modes"].inputs, {"mesh": mesh},
                      {"mesh": rec.key}, cache)
    assert modes.info["solver"]["sparse_backend"] == "superlu"
