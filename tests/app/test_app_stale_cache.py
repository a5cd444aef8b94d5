"""Two wrong answers of the old pipeline, reproduced (issue 11): a placement served from the
cache after a change of the sample rate it is discretized at, and a broken library turned
into a green run."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from flexgage.design import load_design
from flexgage.pipeline import run_design

DISCRETE = """
[geometry.suspension]
element_size = 0.5e-3
hinge_element_size = 0.25e-3
flexure_element_size = 0.15e-3
[modes]
count = 3
[placement]
time = "discrete"
theta_step_deg = 30.0
criteria = ["lqg_exact", "h2", "hinf"]
[synthesis]
enabled = false
use_gages = false
sample_rate_hz = {rate}
[output]
mode_pictures = 0
dpi = 30
vtu = false
"""


def _run(folder: Path, name: str, rate: float, out: Path):
    (folder / name).write_text(DISCRETE.format(rate=rate))
    res = run_design(load_design(folder / name), out, quiet=True)
    return {r.name: r.status for r in res.records}


def test_app_discrete_placement_follows_the_sample_rate(tmp_path):
    """placement.time = "discrete": 25 kHz, then 5 kHz into the same folder. The placement
    reruns (its ZOH step dt is one of its inputs) and equals a fresh run at 5 kHz."""
    import json

    out = tmp_path / "res"
    assert _run(tmp_path, "a.toml", 25e3, out)["placement"] == "ran"
    assert json.loads((out / "placement.json").read_text())["parameters"]["dt"] == 4e-5
    st = _run(tmp_path, "b.toml", 5e3, out)
    assert st["mesh"] == "cached" and st["modes"] == "cached" and st["placement"] == "ran"
    rerun = (out / "placement.json").read_bytes()
    assert json.loads(rerun)["parameters"]["dt"] == pytest.approx(2e-4, rel=1e-15)
    _run(tmp_path, "c.toml", 5e3, tmp_path / "fresh")
    assert rerun == (tmp_path / "fresh" / "placement.json").read_bytes()
    assert (out / "placement.csv").read_bytes() == (tmp_path / "fresh" / "placement.csv").read_bytes()


BROKEN = """
import sys
import fem
{delete}
from flexgage.cli import main
sys.exit(main(["-q", "run", "--stage", "modes", "--out", sys.argv[1]]))
"""


@pytest.mark.parametrize("delete", [
    # fem exports its names lazily (PEP 562): remove the export, or the function itself
    "fem.__dict__.pop('classify_modes', None)\ndel fem._LAZY['classify_modes']",
    "import fem.mode_type\nfem.__dict__.pop('classify_modes', None)\ndel fem.mode_type.classify_modes",
], ids=["namespace", "everywhere"])
def test_app_missing_library_function_fails_the_run(tmp_path, delete):
    """A library function the stages need is missing: the run fails with a traceback naming
    it (a bug, not a user error), and writes no results."""
    out = tmp_path / "res"
    p = subprocess.run([sys.executable, "-c", BROKEN.format(delete=delete), str(out)],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode not in (0, 2), (p.returncode, p.stderr[-2000:])
    assert "Traceback" in p.stderr and "classify_modes" in p.stderr.splitlines()[-1]
    # the stages import their libraries when they run: the mesh stage may have been cached
    assert not out.exists() or {q.name for q in out.iterdir()} <= {".flexgage-cache"}


def test_app_broken_deck_reader_is_a_bug_not_a_user_error(tmp_path):
    """The project's own Abaqus reader failing to import is a traceback, not the one-line
    'cannot read the file' of a user error (exit 2) that hid it before."""
    import meshes

    deck = Path(meshes.__file__).parent / "data" / "cantilever_plate.inp"
    script = ("import sys\nimport meshes.abaqus\ndel meshes.abaqus.read_abaqus\n"
              "from flexgage.cli import main\nsys.exit(main(['-q', 'modes', sys.argv[1]]))\n")
    p = subprocess.run([sys.executable, "-c", script, str(deck)], capture_output=True, text=True,
                       timeout=300)
    assert p.returncode not in (0, 2), (p.returncode, p.stderr[-2000:])
    assert "Traceback" in p.stderr and "read_abaqus" in p.stderr.splitlines()[-1]
