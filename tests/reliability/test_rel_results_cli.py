"""The results-folder rules and the shared cache through the command line (issue 15 and 11).

The reproductions of issue 15 (``my_notes.txt`` deleted by a rerun, a web app's
``index.html`` deleted, a symlinked ``--out`` replaced by a folder) and issue 11's "two
concurrent runs on one cache", with the mesh and modes stages of a small design.
"""

from __future__ import annotations

import json
import subprocess
import sys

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
    # a run killed before its rename left .res.tmp-PID; an up-to-date rerun removes it too
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], check=True,
                          capture_output=True, text=True).stdout.strip()
    (tmp_path / f".res.tmp-{dead}" / "figures").mkdir(parents=True)
    code, _, err = cli([*base, "--out", res], capsys)
    assert code == 0 and "up to date" in err, err
    assert not (tmp_path / f".res.tmp-{dead}").exists()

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
    """Two ``flexgage run --stage mesh`` processes at once on one ``--cache`` and into one
    results folder: both succeed, the folder holds one complete run (its manifest matches
    its files), the cache only valid entries, and no temporary folder is left anywhere."""
    from flexgage.outputs import _sha256, read_manifest

    design = tmp_path / "small.toml"
    design.write_text(SMALL)
    cache = tmp_path / "cache"
    procs = [flexgage("-q", "run", design, "--stage", "mesh", "--cache", cache, "--out",
                      tmp_path / "a") for _ in range(2)]
    for p in procs:
        _, err = p.communicate(timeout=600)
        assert p.returncode == 0, err
    listed = read_manifest(tmp_path / "a")
    assert listed and all(_sha256(tmp_path / "a" / f) in h for f, h in listed.items())
    entries = Cache(cache).entries()
    assert {e.stage for e in entries} == {"mesh", "report"}
    assert all(e.problem is None for e in entries)
    assert [p.name for p in cache.iterdir() if p.name.startswith(".")] == []
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_rel_corrupted_cache_is_recomputed_not_served(tmp_path, capsys):
    """Issue 15's reproduction: an edited cached frequency and a cached figure replaced by
    garbage; the rerun says so in one line per entry and reports the true values."""
    design = tmp_path / "small.toml"
    design.write_text(SMALL)
    cache, res = tmp_path / "cache", tmp_path / "res"
    argv = ("run", design, "--stage", "modes", "--cache", cache, "--out", res)
    assert cli(argv, capsys)[0] == 0
    true = json.loads((res / "modes.json").read_text())["frequencies_hz"]
    (modes,) = cache.glob("modes-*")
    text = (modes / "modes.json").read_text()
    (modes / "modes.json").write_text(text.replace(repr(true[0]), "9999.0", 1))
    png = next(cache.glob("report-*/figs/*.png"))
    png.write_bytes(b"garbage")
    p = flexgage(*argv)
    _, err = p.communicate(timeout=600)
    assert p.returncode == 0, err
    lines = [ln for ln in err.splitlines() if ln.startswith("cache:")]
    assert len(lines) == 2, err
    assert any("modes entry" in ln and "modes.json changed since it was written; recomputing"
               in ln for ln in lines)
    assert any("report entry" in ln and f"{png.name} changed" in ln for ln in lines)
    assert json.loads((res / "modes.json").read_text())["frequencies_hz"] == true
    assert b"garbage" not in (res / "report.html").read_bytes()
    assert all(e.problem is None for e in Cache(cache).entries())
