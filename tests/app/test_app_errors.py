"""Every documented error path of the design run ends with one line on stderr, exit status 2,
no traceback, and no results folder (docs/design-file.md, "Errors")."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from flexgage.cli import main

SMALL = """
[geometry.suspension]
element_size = 0.5e-3
hinge_element_size = 0.25e-3
flexure_element_size = 0.15e-3
"""


def _run(argv, capsys):
    code = main(argv)
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def _design(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "d.toml"
    p.write_text(text)
    return p


CASES = [
    # (design text, expected fragment of the one-line message)
    ("[mode]\ncount = 3\n", "unknown table [mode]; allowed are geometry"),
    ("[modes]\ncuont = 3\n", "unknown key modes.cuont; allowed are count, damping"),
    ("[modes]\ncount = \"six\"\n", "modes.count = \"six\": expected an integer, got string"),
    ("[modes]\ncount = 0\n", "modes.count = 0: must be an integer >= 1"),
    ("[modes]\ndamping = 1.5\n", "damping ratios must be in [0, 1)"),
    ("[modes]\ncount = 3\ndamping = [0.01, 0.02]\n", "modes.damping has 2 values for modes.count = 3"),
    ("[placement]\ntheta_step_deg = 0\n", "placement.theta_step_deg = 0: must be in (0, 90]"),
    ("[placement]\nsurfaces = [\"middle\"]\n", "\"middle\" is not allowed; allowed are \"top\", \"bottom\""),
    ("[placement]\nw = -1.0\n", "placement.w = -1.0: must be > 0"),
    ("[synthesis]\nmethod = \"mu\"\n", "allowed are \"lqg\", \"h2\", \"hinf\", \"periodic\""),
    ("[synthesis]\nmethod = \"periodic\"\nsample_rate_hz = 20000.0\nfast_rate_hz = 50000.0\n",
     "must be an integer multiple of synthesis.sample_rate_hz"),
    ("[geometry]\nkind = \"file\"\n", "geometry.file is required when geometry.kind = \"file\""),
    ("[geometry]\nkind = \"file\"\nfile = \"nope.msh\"\n[placement]\nenabled = false\n"
     "[synthesis]\nenabled = false\n", "geometry.file = 'nope.msh': no such file"),
    ("[geometry]\nunits = \"furlong\"\n", "\"furlong\" is not allowed; allowed are \"m\", \"cm\", \"mm\""),
    ("[geometry.suspension]\nhinge_thickness = -1e-5\n",
     "geometry.suspension: suspension parameter 'hinge_thickness': must be positive"),
    ("[geometry.suspension]\nhinge_thicknes = 3e-5\n", "unknown parameter; did you mean hinge_thickness"),
    ("[output]\ndpi = 5\n", "output.dpi = 5: must be in [30, 400]"),
    ("[modes\ncount = 3\n", "not valid TOML"),
    ("[geometry]\nkind = \"file\"\nfile = \"m.inp\"\n[geometry.sections.hinge]\nmaterial = \"steel\"\n"
     "thickness = 3e-5\n", "no table [materials.steel]"),
    (SMALL + "[placement]\nregions = [\"hinge\", \"gimbal\"]\n",
     "placement.regions: the mesh has no region 'gimbal'; regions are baseplate, flexure, hinge"),
]


@pytest.mark.parametrize("text, fragment", CASES, ids=[c[1][:40] for c in CASES])
def test_app_design_errors_one_line(tmp_path, capsys, text, fragment):
    (tmp_path / "m.inp").write_text("*NODE\n")
    d = _design(tmp_path, text)
    out = tmp_path / "res"
    code, _, err = _run(["run", str(d), "--out", str(out)], capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert lines[-1].startswith("flexgage: error: "), err
    assert fragment in lines[-1], lines[-1]
    assert "Traceback" not in err
    # no results folder, and no temporary sibling left behind
    assert not out.exists() or {p.name for p in out.iterdir()} <= {".flexgage-cache"}
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".res")]


def test_app_missing_design_file(tmp_path, capsys):
    code, _, err = _run(["run", str(tmp_path / "none.toml")], capsys)
    assert code == 2 and "none.toml: no such design file" in err


def test_app_refuses_foreign_output_folder(tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("precious")
    d = _design(tmp_path, SMALL)
    code, _, err = _run(["mesh", str(d), "--out", str(out)], capsys)
    assert code == 2 and "is not a flexgage results folder" in err
    assert sorted(p.name for p in out.iterdir()) == ["thesis.tex"]


def test_app_report_needs_cache(tmp_path, capsys):
    d = _design(tmp_path, SMALL)
    out = tmp_path / "res"
    code, _, err = _run(["report", str(d), "--out", str(out)], capsys)
    assert code == 2 and "has no cached results in" in err and "run `flexgage run` first" in err
    assert not out.exists() or {p.name for p in out.iterdir()} <= {".flexgage-cache"}


def test_app_init_refuses_overwrite(tmp_path, capsys):
    p = tmp_path / "design.toml"
    assert _run(["init", str(p)], capsys)[0] == 0
    code, _, err = _run(["init", str(p)], capsys)
    assert code == 2 and "exists; use --force" in err


def test_app_error_subprocess_no_traceback_and_debug(tmp_path):
    """The real console entry: one line without --debug, the traceback with it."""
    d = _design(tmp_path, "[modes]\ncount = -2\n")
    cmd = [sys.executable, "-m", "flexgage", "run", str(d), "--out", str(tmp_path / "r")]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert p.returncode == 2
    assert p.stderr.strip() == f"flexgage: error: {d}:2: modes.count = -2: must be an integer >= 1"
    p = subprocess.run([sys.executable, "-m", "flexgage", "--debug"] + cmd[3:],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode != 0 and "Traceback" in p.stderr and "DesignError" in p.stderr


def test_app_docs_list_every_key():
    """docs/design-file.md contains the key tables generated from the schema verbatim."""
    from flexgage.schema import schema_markdown

    doc = (Path(__file__).resolve().parents[2] / "docs" / "design-file.md").read_text()
    assert schema_markdown() in doc


def test_app_file_geometry_needs_head_point(tmp_path, capsys):
    (tmp_path / "m.inp").write_text("*NODE\n")
    d = _design(tmp_path, '[geometry]\nkind = "file"\nfile = "m.inp"\n')
    code, _, err = _run(["run", str(d), "--out", str(tmp_path / "r")], capsys)
    assert code == 2 and "placement needs the head off-track output: set geometry.head_point" in err


def test_app_corrupt_mesh_file(tmp_path, capsys):
    """A mesh the reader rejects: one line naming the file, nothing written."""
    (tmp_path / "bad.inp").write_text("*NODE\n1, 0.0, 0.0\n*ELEMENT, TYPE=S4, ELSET=plate\n1, 1, 2, 3, 4\n")
    d = _design(tmp_path, '[geometry]\nkind = "file"\nfile = "bad.inp"\n'
                '[placement]\nenabled = false\n[synthesis]\nenabled = false\n')
    out = tmp_path / "r"
    code, _, err = _run(["run", str(d), "--out", str(out)], capsys)
    errors = [x for x in err.splitlines() if x.startswith("flexgage: error:")]
    assert code == 2 and len(errors) == 1 and "bad.inp" in errors[0] and "Traceback" not in err
    assert not out.exists() or {p.name for p in out.iterdir()} <= {".flexgage-cache"}


def test_app_infeasible_synthesis(tmp_path, capsys, monkeypatch):
    """A synthesis failure (here: the H-inf gamma iteration finds no feasible gamma) ends
    with the library's one-line message; the modes and placement stay cached."""
    import synthesis
    from synthesis.errors import SynthesisError

    def infeasible(*a, **k):
        raise SynthesisError("hinfsyn: no gamma up to 1e+40 is feasible")

    monkeypatch.setattr(synthesis, "hinfsyn", infeasible)  # the stage imports it when it runs
    d = _design(tmp_path, SMALL + '[modes]\ncount = 2\n[placement]\ntheta_step_deg = 45.0\n'
                '[synthesis]\nmethod = "hinf"\n')
    out = tmp_path / "r"
    code, _, err = _run(["run", str(d), "--out", str(out)], capsys)
    assert code == 2 and err.strip().endswith("flexgage: error: hinfsyn: no gamma up to 1e+40 is feasible")
    assert {p.name for p in out.iterdir()} == {".flexgage-cache"}
    cached = sorted(p.name.split("-")[0] for p in (out / ".flexgage-cache").iterdir())
    assert cached == ["mesh", "modes", "placement"]


LOCATED = [  # (design text, the text of the line the refusal must name)
    ("# a comment\n[modes]\ncount = -2\n", "count = -2"),
    ("[modes]\ncount = 3\n\n[placement]\n# the step\ntheta_step_deg = 0\n", "theta_step_deg = 0"),
    ("[modes]\ncont = 3\n", "cont = 3"),
    ("[output]\ndpi = 30\n[mode]\ncount = 3\n", "[mode]"),
    # a check of the mesh stage (names against the mesh), after the design was read
    (SMALL + "[placement]\nregions = [\"hinge\", \"gimbal\"]\n", 'regions = ["hinge", "gimbal"]'),
]


@pytest.mark.parametrize("text, line", LOCATED, ids=[c[1] for c in LOCATED])
def test_app_design_errors_name_file_and_line(tmp_path, capsys, text, line):
    """A refused design names the file and the line of the key: ``d.toml:N: key ...``."""
    d = _design(tmp_path, text)
    code, _, err = _run(["run", str(d), "--out", str(tmp_path / "res")], capsys)
    n = text.splitlines().index(line) + 1
    assert code == 2 and err.strip().splitlines()[-1].startswith(f"flexgage: error: {d}:{n}: "), err
