"""The results folder is flexgage's, or it is refused; foreign files are never touched.

Issue 15: any folder holding a file named ``manifest.json`` was taken for a results folder
and replaced; a rerun deleted ``my_notes.txt`` and the design's own mesh; ``--out`` at a web
app deleted ``index.html`` and ``src/app.js``; a symlinked ``--out`` became a folder;
SIGTERM left ``.R.tmp-PID/`` copies that no run removed.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from flexgage.errors import DesignError
from flexgage.outputs import (
    JOURNAL,
    MANIFEST,
    ResultsFolder,
    check_output_dir,
    read_manifest,
)


def _write(out: Path, files: dict[str, str], **kw) -> Path:
    with ResultsFolder(out, **kw) as rf:
        for name, text in files.items():
            rf.write_text(name, text)
        return rf.commit()


def _tree(folder: Path) -> dict[str, str]:
    return {p.relative_to(folder).as_posix(): p.read_text() for p in sorted(folder.rglob("*"))
            if p.is_file()}


RUN1 = {"report.html": "<p>1</p>", "figures/a.png": "A", "figures/b.png": "B", "mesh.json": "{}"}
RUN2 = {"report.html": "<p>2</p>", "figures/a.png": "A2", "mesh.json": "{}"}


def test_rel_rerun_replaces_only_what_flexgage_wrote(tmp_path):
    out = tmp_path / "res"
    _write(out, RUN1)
    (out / "my_notes.txt").write_text("mine")
    (out / "figures" / "sketch.png").write_text("my figure")
    (out / "suspension.msh").write_text("the design's own mesh")
    _write(out, RUN2)
    tree = _tree(out)
    assert tree["my_notes.txt"] == "mine" and tree["figures/sketch.png"] == "my figure"
    assert tree["suspension.msh"] == "the design's own mesh"
    assert tree["report.html"] == "<p>2</p>" and "figures/b.png" not in tree  # flexgage's, gone
    assert set(json.loads(tree[MANIFEST])["files"]) == set(RUN2)
    assert [p.name for p in tmp_path.iterdir()] == ["res"]
    assert not [p for p in out.iterdir() if p.name.startswith(".flexgage-tmp")]


def test_rel_a_file_named_manifest_json_is_not_a_marker(tmp_path):
    web = tmp_path / "webapp"
    (web / "src").mkdir(parents=True)
    files = {"index.html": "<html>", "src/app.js": "let x = 1;",
             MANIFEST: json.dumps({"name": "My App", "start_url": "/"})}
    for k, v in files.items():
        (web / k).write_text(v)
    assert read_manifest(web) is None
    with pytest.raises(DesignError, match="is not empty and is not a flexgage results folder"):
        ResultsFolder(web)
    # --force adds to the folder, but the foreign manifest.json is never overwritten
    with pytest.raises(DesignError, match=r"manifest.json exists and was not written by flexgage"):
        _write(web, {"report.html": "r"}, force=True)
    assert _tree(web) == files


def test_rel_force_reuses_a_foreign_folder_without_touching_its_files(tmp_path):
    out = tmp_path / "thesis"
    out.mkdir()
    (out / "thesis.tex").write_text("precious")
    with pytest.raises(DesignError) as e:
        check_output_dir(out)
    assert "--force" in str(e.value) and "'thesis.tex'" in str(e.value)
    _write(out, RUN1, force=True)
    _write(out, RUN2)  # now it carries the marker: plain reruns work
    tree = _tree(out)
    assert tree["thesis.tex"] == "precious" and tree["report.html"] == "<p>2</p>"
    # a foreign file where a result goes is refused even with --force, naming it
    (out / "figures" / "b.png").write_text("mine now")
    with pytest.raises(DesignError, match=r"figures/b.png exists and was not written by flexgage"):
        _write(out, RUN1, force=True)
    assert _tree(out) == tree | {"figures/b.png": "mine now"}


def test_rel_changed_flexgage_file_is_refused_unless_force(tmp_path):
    out = tmp_path / "res"
    _write(out, RUN1)
    (out / "report.html").write_text("annotated by hand")
    with pytest.raises(DesignError, match=r"report.html was changed after flexgage wrote it"):
        _write(out, RUN2)
    assert (out / "report.html").read_text() == "annotated by hand"
    _write(out, RUN2, force=True)
    assert (out / "report.html").read_text() == "<p>2</p>"


def test_rel_inputs_of_the_run_are_never_replaced(tmp_path):
    out = tmp_path / "res"
    _write(out, RUN1)
    design = out / "design.toml"
    design.write_text("[modes]\ncount = 3\n")
    with pytest.raises(DesignError, match="would overwrite the input"):
        _write(out, {**RUN2, "design.toml": "resolved"}, inputs=[design], force=True)
    assert design.read_text() == "[modes]\ncount = 3\n"


def test_rel_symlinked_out_is_followed(tmp_path):
    real = tmp_path / "disk" / "results"
    real.parent.mkdir()
    link = tmp_path / "res"
    link.symlink_to(real, target_is_directory=True)
    _write(link, RUN1)  # a dangling link: the target is created
    _write(link, RUN2)
    assert link.is_symlink() and real.is_dir() and (real / "report.html").read_text() == "<p>2</p>"


def test_rel_not_a_folder_and_interrupted_commit(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(DesignError, match="exists and is not a folder"):
        ResultsFolder(f)
    # a journal left by a crash in the middle of a commit still identifies flexgage's files
    out = tmp_path / "res"
    _write(out, RUN1)
    (out / "report.html").write_text("half-committed")
    import hashlib

    h = hashlib.sha256(b"half-committed").hexdigest()
    (out / JOURNAL).write_text(json.dumps({"flexgage_results": 1, "files": {"report.html": h}}))
    _write(out, RUN2)
    assert (out / "report.html").read_text() == "<p>2</p>" and not (out / JOURNAL).exists()


def test_rel_dead_temporary_folders_are_removed(tmp_path):
    """``.R.tmp-PID`` of a run killed by SIGKILL/SIGTERM (older and current naming) go."""
    from flexgage.tempnames import HOST as _HOST

    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], check=False,
                          capture_output=True, text=True).stdout.strip()
    out = tmp_path / "R"
    _write(out, RUN1)
    stale = [tmp_path / f".R.tmp-{dead}", tmp_path / f".R.tmp-{_HOST}-{dead}-0123456789ab",
             out / f".flexgage-tmp.tmp-{_HOST}-{dead}-0123456789ab"]
    live = tmp_path / f".R.tmp-{_HOST}-{os.getppid()}-0123456789ab"
    for p in stale + [live]:
        (p / "figures").mkdir(parents=True)
    _write(out, RUN2)
    assert not any(p.exists() for p in stale) and live.is_dir()
