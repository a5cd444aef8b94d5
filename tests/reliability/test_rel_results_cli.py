"""The results-folder rules and the shared cache through the command line (issue 15 and 11).

The reproductions of issue 15 (``my_notes.txt`` deleted by a rerun, a web app's
``index.html`` deleted, a symlinked ``--out`` replaced by a folder) and issue 11's "two
concurrent runs on one cache", with the mesh and modes stages of a small design.
"""

from __future__ import annotations

import json

from rel_helpers import SMALL, cli, flexgage, one_line_error

from flexgage.cache import Cache


def test_rel_cli_rerun_keeps_foreign_files_and_refuses_foreign_folders(tmp_path, capsys):
    design = tmp_path / "small.toml"
    design.write_text(SMALL)
    cache = tmp_path / "cache"
    base = ["run", design, "--stage", "mesh", "--cache", cache]
    res = tmp_path / "res"
    assert cli([*base, "--out", res], capsys)[0] == 0
    (res / "my_notes.txt").write_text("mine")
    listed = set(json.loads((res / "manifest.json").read_text())["files"])
    assert "my_notes.txt" not in listed and "mesh.vtu" in listed
    assert cli([*base, "--out", res], capsys)[0] == 0
    assert (res / "my_notes.txt").read_text() == "mine"
    assert not (res / ".flexgage-cache").exists()  # the shared root was used

    web = tmp_path / "web"
    (web / "src").mkdir(parents=True)
    (web / "index.html").write_text("<html>")
    (web / "src" / "app.js").write_text("app")
    (web / "manifest.json").write_text('{"name": "app"}')
    one_line_error(*cli([*base, "--out", web], capsys)[::2],
                   "is not empty and is not a flexgage results folder", "--force")
    one_line_error(*cli([*base, "--out", web, "--force"], capsys)[::2],
                   "manifest.json exists and was not written by flexgage")
    assert sorted(p.relative_to(web).as_posix() for p in web.rglob("*")) == [
        "index.html", "manifest.json", "src", "src/app.js"]

    real = tmp_path / "elsewhere"
    real.mkdir()
    link = tmp_path / "link"
    link.symlink_to(real)
    assert cli([*base, "--out", link], capsys)[0] == 0
    assert link.is_symlink() and (real / "manifest.json").is_file()


def test_rel_two_concurrent_runs_share_one_cache(tmp_path):
    """Two ``flexgage run --stage modes`` processes at once on one ``--cache`` (into two
    folders and, the second time, into one): both succeed, agree byte for byte, and the
    cache holds only valid entries and no temporary folders."""
    design = tmp_path / "small.toml"
    design.write_text(SMALL)
    cache = tmp_path / "cache"
    for outs in (("a", "b"), ("c", "c")):
        procs = [flexgage("-q", "run", design, "--stage", "modes", "--cache", cache, "--out",
                          tmp_path / o) for o in outs]
        for p in procs:
            _, err = p.communicate(timeout=600)
            assert p.returncode == 0, err
    texts = {(tmp_path / o / "modes.json").read_bytes() for o in "abc"}
    assert len(texts) == 1
    entries = Cache(cache).entries()
    assert {e.stage for e in entries} == {"mesh", "modes", "report"}
    assert all(e.problem is None for e in entries)
    assert [p.name for p in cache.iterdir() if p.name.startswith(".")] == []
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []
