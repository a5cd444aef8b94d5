"""Messages name the real problem (issue 15): a folder is not "no such file", a duplicate
node id is not an inverted cell, NaN is called NaN, a UTF-8 byte-order mark is no card,
a garbage STL is a bad file (not a missing module), permission errors name the path."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import meshes
from meshes.errors import MeshError

TRI = "*NODE\n1, 0, 0, 0\n2, 1, 0, 0\n3, 1, 1, 0\n*ELEMENT, TYPE=S3, ELSET=E\n1, 1, 2, 3\n"
MSH = """$MeshFormat
2.2 0 8
$EndMeshFormat
$Nodes
4
1 0 0 0
2 1 0 0
{dup} 1 1 0
4 0 1 0
$EndNodes
$Elements
2
1 2 2 1 1 1 2 3
2 2 2 1 1 1 3 4
$EndElements
"""


def _error(path) -> str:
    with pytest.raises(MeshError) as e:
        meshes.read(path)
    return str(e.value)


def test_rel_mesh_messages(tmp_path):
    (tmp_path / "d.msh").mkdir()
    assert _error(tmp_path / "d.msh").endswith("is a folder, not a mesh file")
    (tmp_path / "dup.msh").write_text(MSH.format(dup=2))
    assert "line 8: node 2 is defined twice (first on line 7)" in _error(tmp_path / "dup.msh")
    (tmp_path / "ok.msh").write_text(MSH.format(dup=3))
    assert meshes.read(tmp_path / "ok.msh").n_nodes == 4
    (tmp_path / "nan.inp").write_text(TRI.replace("2, 1, 0, 0", "2, NaN, 0, 0"))
    assert "nan.inp:3: *NODE: coordinate is 'NaN' (NaN)" in _error(tmp_path / "nan.inp")
    (tmp_path / "inf.inp").write_text(TRI.replace("2, 1, 0, 0", "2, inf, 0, 0"))
    assert "(infinite)" in _error(tmp_path / "inf.inp")
    (tmp_path / "nan.msh").write_text(MSH.format(dup=3).replace("2 1 0 0", "2 nan 0 0"))
    assert "node 2 has NaN coordinates" in _error(tmp_path / "nan.msh")
    (tmp_path / "g.stl").write_bytes(os.urandom(300))
    msg = _error(tmp_path / "g.stl")
    assert "g.stl" in msg and "module" not in msg and "import" not in msg.lower()


def test_rel_utf8_bom_decks(tmp_path):
    (tmp_path / "bom.inp").write_text(TRI, encoding="utf-8-sig")
    assert meshes.read(tmp_path / "bom.inp").n_nodes == 3
    bdf = ("GRID,1,,0.,0.,0.\nGRID,2,,1.,0.,0.\nGRID,3,,1.,1.,0.\nCTRIA3,1,1,1,2,3\n"
           "PSHELL,1,1,1e-4,1\nMAT1,1,2e11,,0.3,7800.\n")
    (tmp_path / "bom.bdf").write_text(bdf, encoding="utf-8-sig")
    assert meshes.read(tmp_path / "bom.bdf").n_nodes == 3


def _unprivileged() -> list[str]:
    """A command prefix without the power to read or write others' files: none as a normal
    user; as root, ``setpriv`` dropping CAP_DAC_OVERRIDE/CAP_DAC_READ_SEARCH."""
    if os.geteuid() != 0:
        return []
    setpriv = shutil.which("setpriv")
    if setpriv is None:
        pytest.skip("root reads every file and setpriv (Debian util-linux) is missing")
    caps = "-dac_override,-dac_read_search"
    return [setpriv, "--bounding-set", caps, "--inh-caps", caps]


def test_rel_permission_errors_name_the_path(tmp_path):
    from rel_helpers import env

    os.chmod(tmp_path, 0o755)
    deck = tmp_path / "secret.inp"
    deck.write_text(TRI)
    deck.chmod(0)
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o555)
    (tmp_path / "d.toml").write_text("[geometry]\nkind = \"file\"\nfile = \"secret.inp\"\n"
                                     "[placement]\nenabled = false\n[synthesis]\nenabled = false\n")
    pre = _unprivileged()
    r = subprocess.run(check=False, args=[*pre, sys.executable, "-m", "flexgage", "modes", str(deck)],
                       capture_output=True, text=True, env=env(), timeout=300)
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert str(deck) in r.stderr.strip().splitlines()[-1], r.stderr
    deck.chmod(0o644)
    r = subprocess.run(check=False, args=[*pre, sys.executable, "-m", "flexgage", "run", str(tmp_path / "d.toml"),
                        "--stage", "mesh", "--out", str(locked / "res")],
                       capture_output=True, text=True, env=env(), timeout=300)
    assert r.returncode == 2 and "Permission denied" in r.stderr and str(locked) in r.stderr, r.stderr


def test_rel_unwritable_outputs_refused_before_any_work(tmp_path, monkeypatch, capsys):
    """``--out``/``--cache``/``--json`` through a file: one line naming the path and the
    option, before the mesh or the solve (they failed after the work with "[Errno 17] File
    exists: '/dev/null'" or named the temporary file)."""
    from rel_helpers import SMALL, cli, one_line_error

    import fem.modal_analysis as ma
    import meshes.files
    from flexgage import pipeline

    design = tmp_path / "small.toml"
    design.write_text(SMALL)
    blocker = tmp_path / "a_file"
    blocker.write_text("x")

    def no_work(*a, **k):
        raise AssertionError("the work started")

    monkeypatch.setattr(pipeline, "obtain", no_work)
    monkeypatch.setattr(ma, "solve_modes", no_work)
    base = ["run", design, "--stage", "mesh"]
    one_line_error(*cli([*base, "--out", blocker / "R"], capsys)[::2],
                   f"output folder {blocker / 'R'} cannot be created: {blocker} is a file", "--out")
    one_line_error(*cli([*base, "--out", tmp_path / "R", "--cache", blocker], capsys)[::2],
                   f"cache folder {blocker} exists and is not a folder", "--cache")
    assert not (tmp_path / "R").exists()
    deck = Path(meshes.__file__).parent / "data" / "cantilever_plate.inp"
    one_line_error(*cli(["modes", deck, "--json", blocker / "f.json"], capsys)[::2],
                   f"--json {blocker / 'f.json'}: its folder {blocker} exists and is not a folder")
    with pytest.raises(OSError) as e:  # the one atomic writer names the file asked for
        meshes.files.atomic_write_text(blocker / "sub" / "x.txt", "hi")
    assert e.value.filename == str(blocker / "sub" / "x.txt")


def test_rel_design_file_messages(tmp_path):
    """A folder given as the design file is a folder ("no such design file" before); a UTF-8
    byte-order mark (Windows editors) is skipped as in the decks ("Invalid statement" before)."""
    from rel_helpers import SMALL

    from flexgage.design import load_design
    from flexgage.errors import DesignError

    (tmp_path / "d.toml").mkdir()
    with pytest.raises(DesignError, match=r"d\.toml: is a folder, not a design file"):
        load_design(tmp_path / "d.toml")
    bom = tmp_path / "bom.toml"
    bom.write_bytes(b"\xef\xbb\xbf" + SMALL.encode())
    plain = tmp_path / "plain.toml"
    plain.write_text(SMALL)
    assert load_design(bom).data == load_design(plain).data


def test_rel_placement_config_and_gage_messages(tmp_path, capsys):
    """A folder as ``--config`` is a folder, a BOM in it is skipped; a gage angle of NaN is
    named at the door (it was "plant matrix C contains NaN or inf" after the model was built)."""
    from rel_helpers import cli, modal_arrays, one_line_error, write_modal

    from placement.config import load_config
    from placement.errors import PlacementError

    (tmp_path / "cfg").mkdir()
    with pytest.raises(PlacementError, match=r"cfg: is a folder, not a placement config file"):
        load_config(tmp_path / "cfg")
    (tmp_path / "bom.toml").write_bytes(b"\xef\xbb\xbftheta_step_deg = 30.0\n")
    assert load_config(tmp_path / "bom.toml").theta_deg == [0.0, 30.0, 60.0, 90.0, 120.0, 150.0]
    m = write_modal(tmp_path / "m.npz", modal_arrays())
    for theta in ("nan", "inf"):
        one_line_error(*cli(["synth", m, "--gage", f"1:top:{theta}", "--method", "h2",
                             "--arm-length", "0.02", "--out", tmp_path / "S"], capsys)[::2],
                       "gage 1:top: the angle THETA must be a finite number")
    assert not (tmp_path / "S").exists()


def test_rel_study_file_messages(tmp_path):
    """``flexgage sweep``'s study file at the door like the design file: a folder is a
    folder, a UTF-8 byte-order mark is skipped."""
    from flexgage.design import default_design
    from flexgage.errors import DesignError
    from flexgage.study import load_study

    d = default_design()
    (tmp_path / "s.toml").mkdir()
    with pytest.raises(DesignError, match=r"s\.toml: is a folder, not a study file"):
        load_study(tmp_path / "s.toml", d)
    text = ('[study]\nkind = "grid"\n[parameters."synthesis.method"]\nvalues = ["h2", "hinf"]\n')
    (tmp_path / "bom.toml").write_bytes(b"\xef\xbb\xbf" + text.encode())
    (tmp_path / "plain.toml").write_text(text)
    bom, plain = load_study(tmp_path / "bom.toml", d), load_study(tmp_path / "plain.toml", d)
    assert bom.points == plain.points and len(plain.points) == 2
