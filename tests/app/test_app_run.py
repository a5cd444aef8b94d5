"""The design run end to end on a small design: outputs, byte-identical reruns, the stage
cache (hit/miss/--force), and atomicity under errors and Ctrl-C."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

import meshes
from flexgage.cli import main
from flexgage.stages import REGISTRY
from flexgage.design import load_design
from flexgage.pipeline import run_design

from app_fixtures import SMALL, small_copy, small_run  # noqa: F401


def _files(root: Path) -> dict[str, bytes]:
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in sorted(root.rglob("*"))
            if p.is_file() and ".flexgage-cache" not in p.parts}


@pytest.fixture
def first(small_run, small_copy):
    return small_copy, small_run[1]


def test_app_full_run_outputs(first):
    d, res = first
    out = d / "res"
    names = set(_files(out))
    assert {"report.html", "manifest.json", "design.toml", "run.json", "mesh.json",
            "mesh.vtu", "figures/mesh.png"} <= names
    manifest = json.loads((out / "manifest.json").read_text())
    assert set(manifest["files"]) == names - {"manifest.json"}
    st = {r.name: r.status for r in res.records}
    assert st["mesh"] == "ran" and st["report"] == "ran"
    assert st == {"mesh": "ran", "modes": "ran", "placement": "ran", "synthesis": "ran",
                  "report": "ran"}
    assert {"modes.json", "modal.npz", "modal.json", "modes.vtu"} <= names
    f = json.loads((out / "modes.json").read_text())["frequencies_hz"]
    assert len(f) == 4 and all(a < b for a, b in zip(f, f[1:])) and f[0] > 100
    # the resolved inputs reproduce the design
    again = load_design(out / "design.toml")
    assert again.data == load_design(d / "small.toml").data


def test_app_rerun_is_cached_and_byte_identical(first):
    d, res = first
    before = _files(d / "res")
    res2 = run_design(load_design(d / "small.toml"), d / "res", quiet=True)
    done = [r for r in res2.records if r.status in ("ran", "cached")]
    assert done and all(r.status == "cached" for r in done)
    assert _files(d / "res") == before
    res3 = run_design(load_design(d / "small.toml"), d / "res", quiet=True, force=True)
    assert all(r.status == "ran" for r in res3.records if r.status in ("ran", "cached"))
    assert _files(d / "res") == before


def test_app_change_redoes_only_downstream(first, tmp_path):
    d, _ = first
    text = SMALL.replace("dpi = 60", "dpi = 50")
    (d / "dpi.toml").write_text(text)
    res = run_design(load_design(d / "dpi.toml"), d / "res", quiet=True)
    st = {r.name: r.status for r in res.records}
    assert st == {"mesh": "cached", "modes": "cached", "placement": "cached",
                  "synthesis": "cached", "report": "ran"}
    text = SMALL.replace("count = 4", "count = 3")
    (d / "three.toml").write_text(text)
    # the modes stage's own change: the run up to it is enough (the stages after it would
    # be computed too, for 15 of the test's 24 s at load 5, and nothing here reads them)
    res = run_design(load_design(d / "three.toml"), d / "res", quiet=True, stop_after="modes")
    st = {r.name: r.status for r in res.records}
    assert st["mesh"] == "cached" and st["modes"] == "ran"


class Boom(Exception):
    pass


@pytest.mark.parametrize("exc", [KeyboardInterrupt, Boom])
def test_app_interrupt_leaves_previous_results(first, monkeypatch, exc):
    d, _ = first
    before = _files(d / "res")

    def explode(*a, **k):
        raise exc()

    monkeypatch.setattr(meshes, "write_vtu", explode)
    with pytest.raises(exc):
        run_design(load_design(d / "small.toml"), d / "res", quiet=True)
    assert _files(d / "res") == before
    assert not [p for p in d.iterdir() if p.name.startswith(".res.")]


def test_app_fresh_failure_writes_nothing(small_run, tmp_path, monkeypatch, capsys):
    """Ctrl-C in the last stage of a run into a new results folder: exit status 130, no
    results file, no temporary folder. The stages before the report come from a copy of the
    small run's cache (``--cache``, without its report entry), so the run reaches the report
    stage with every earlier value in hand and the figure worker drawing, without computing
    the small design again (10 of the test's 10.5 s at load 5)."""
    import shutil

    d, _ = small_run
    shutil.copytree(d / "res" / ".flexgage-cache", tmp_path / "cache",
                    ignore=lambda folder, names: [n for n in names if n.startswith("report-")])
    (tmp_path / "small.toml").write_text(SMALL)

    def explode(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setitem(REGISTRY, "report", dataclasses.replace(REGISTRY["report"], compute=explode))
    code = main(["run", str(tmp_path / "small.toml"), "--out", str(tmp_path / "res"),
                 "--cache", str(tmp_path / "cache")])
    err = capsys.readouterr().err
    assert code == 130 and "interrupted" in err
    assert all(f"{s}: cached" in err for s in ("mesh", "modes", "placement", "synthesis")), err
    assert not (tmp_path / "res").exists() or _files(tmp_path / "res") == {}
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".res")] == []


def test_app_summary_and_report_command(first, capsys):
    d, _ = first
    assert main(["report", str(d / "small.toml"), "--out", str(d / "res")]) == 0
    out = capsys.readouterr().out
    assert "stage" in out and f"report: {d / 'res' / 'report.html'}" in out


def test_app_init_then_parse(tmp_path, capsys):
    p = tmp_path / "x" / "design.toml"
    assert main(["init", str(p)]) == 0
    assert load_design(p).data == load_design(None).data


def test_app_real_ctrl_c(tmp_path):
    """SIGINT to a running ``flexgage run`` (during the modal stage): exit status 130, one
    line, no results folder and no temporary folder left behind."""
    import signal
    import subprocess
    import sys
    import time

    (tmp_path / "small.toml").write_text(SMALL)
    out = tmp_path / "res"
    p = subprocess.Popen([sys.executable, "-m", "flexgage", "run", str(tmp_path / "small.toml"),
                          "--out", str(out)], stderr=subprocess.PIPE, stdout=subprocess.PIPE,
                         text=True)
    seen = ""
    t0 = time.time()
    while "modes:" not in seen and time.time() - t0 < 120:
        line = p.stderr.readline()
        if not line:
            break
        seen += line
    assert "modes:" in seen, seen
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130, (p.returncode, seen + err)
    assert err.strip().splitlines()[-1] == "flexgage: interrupted" and "Traceback" not in err
    assert not out.exists() or _files(out) == {}
    assert [q.name for q in tmp_path.iterdir() if q.name.startswith(".res")] == []


def test_app_place_command_is_the_placement_stage(small_run, tmp_path):
    """``flexgage place`` on the run's modal data with the run's (resolved) placement
    parameters writes the run's placement table, summary and figures byte for byte."""
    d, res = small_run
    out = d / "res"
    p = json.loads((out / "placement.json").read_text())["parameters"]
    # the run scaled w to the open-loop off-track target; give place that w
    (tmp_path / "p.toml").write_text(f"w = {p['w']!r}\ntheta_step_deg = 10.0\nvtu = false\n")
    assert main(["-q", "place", str(out / "modal.npz"), "--config", str(tmp_path / "p.toml"),
                 "--out", str(tmp_path / "P")]) == 0
    for name in ("placement.csv", "placement.json"):
        assert (tmp_path / "P" / name).read_bytes() == (out / name).read_bytes(), name
    for name in ("placement_map", "placement_theta", "sensor_requirement"):
        assert (tmp_path / "P" / f"{name}.png").read_bytes() == \
            (out / "figures" / f"{name}.png").read_bytes(), name
