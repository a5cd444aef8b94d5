"""A rerun into a results folder that already holds exactly its results does nothing: no
stage value is loaded, no library (scipy, control, matplotlib, fem's assembly) is imported,
no file is rewritten; any difference (a missing result, another output option, another
design value) writes the folder again."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from app_fixtures import SMALL, small_copy, small_run  # noqa: F401

RERUN = """
import sys
from flexgage.cli import main
code = main(sys.argv[1:])
heavy = sorted({"scipy", "control", "matplotlib", "jinja2", "pyarrow", "fem.assembly",
                "placement.lqg", "synthesis", "meshio", "gmsh"} & set(sys.modules))
print("HEAVY", ",".join(heavy))
sys.exit(code)
"""


def _rerun(d: Path, toml: str = "small.toml") -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    env.pop("FLEXGAGE_CACHE", None)
    return subprocess.run([sys.executable, "-c", RERUN, "run", str(d / toml), "--out",
                           str(d / "res")], capture_output=True, text=True, timeout=600, env=env)


def _stamps(root: Path) -> dict[str, tuple[int, bytes]]:
    return {p.relative_to(root).as_posix(): (p.stat().st_mtime_ns, p.read_bytes())
            for p in sorted(root.rglob("*")) if p.is_file() and ".flexgage-cache" not in p.parts}


def test_app_current_results_are_not_rewritten(small_copy):  # noqa: F811
    d = small_copy
    before = _stamps(d / "res")
    p = _rerun(d)
    assert p.returncode == 0, p.stderr[-2000:]
    assert "up to date" in p.stderr and "HEAVY \n" in p.stdout, (p.stdout, p.stderr)
    # the summary table is the one of a run that wrote the folder
    run = json.loads((d / "res" / "run.json").read_text())
    assert run["summary"]["pes"]["method"] in p.stdout
    assert f"element {run['summary']['best_gage']['element']}" in p.stdout
    assert [line.split()[:2] for line in p.stdout.splitlines() if line.startswith("modes ")] \
        == [["modes", "cached"]]
    assert _stamps(d / "res") == before


def test_app_incomplete_or_other_results_are_written_again(small_copy):  # noqa: F811
    d = small_copy
    before = _stamps(d / "res")
    (d / "res" / "figures" / "mesh.png").unlink()
    p = _rerun(d)
    assert p.returncode == 0 and "up to date" not in p.stderr, p.stderr[-2000:]
    after = _stamps(d / "res")
    assert {k: v[1] for k, v in after.items()} == {k: v[1] for k, v in before.items()}
    assert after["report.html"][0] != before["report.html"][0]  # written again
    # a results-only option (no stage key changes): the folder is not current either
    (d / "novtu.toml").write_text(SMALL + "vtu = false\n")
    p = _rerun(d, "novtu.toml")
    assert p.returncode == 0 and "up to date" not in p.stderr, p.stderr[-2000:]
    assert not (d / "res" / "mesh.vtu").exists() and (d / "res" / "report.html").is_file()
    assert "vtu = false" in (d / "res" / "design.toml").read_text()


def test_app_renamed_design_file_is_written_again(small_copy):  # noqa: F811
    """The same design under another file name: the report and run.json name the design file,
    so the folder is not current."""
    d = small_copy
    (d / "renamed.toml").write_text((d / "small.toml").read_text())
    p = _rerun(d, "renamed.toml")
    assert p.returncode == 0 and "up to date" not in p.stderr, p.stderr[-2000:]
    assert json.loads((d / "res" / "run.json").read_text())["design"] == "renamed.toml"
    assert "renamed.toml" in (d / "res" / "report.html").read_text()
    assert "up to date" in _rerun(d, "renamed.toml").stderr
