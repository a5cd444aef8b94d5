"""Resource estimates, time limits and signals (issue 15).

``theta_step_deg = 1e-9`` was a MemoryError after 36 s; a 1 M-node mesh beyond memory a
traceback; SIGTERM during ``run`` left a ``.R.tmp-PID/`` copy. Now: a refusal with the
estimate and the limit before allocating, ``--timeout``, and SIGTERM/SIGINT at every stage
leaving nothing partial.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from rel_helpers import SMALL, cli, env, modal_arrays, one_line_error, write_modal

from flexgage import progress

REPO = Path(__file__).resolve().parents[2]


def test_rel_angle_grid_refused_before_allocation(tmp_path, capsys):
    modal = write_modal(tmp_path / "modal.npz", modal_arrays())
    cfg = tmp_path / "p.toml"
    cfg.write_text("theta_step_deg = 1e-9\n")
    line = one_line_error(*cli(["place", modal, "--config", cfg, "--out", tmp_path / "o"],
                                capsys)[::2], "placement.theta_step_deg = 1e-09: 180,000,000,001 angles",
                          "more than the memory limit of")
    assert "TiB" in line
    cfg.write_text("theta_step_deg = 0.001\n")  # 180,001 angles: the map is what is large
    one_line_error(*cli(["--max-memory", "64M", "place", modal, "--config", cfg, "--out",
                         tmp_path / "o"], capsys)[::2],
                   "placement: 2 surface(s) x 6 elements x 180,000 angles x 3 modes needs about",
                   "more than the memory limit of 64.0 MiB (--max-memory)", "coarser theta_step_deg")
    assert not (tmp_path / "o").exists()


def test_rel_modal_analysis_refused_by_estimate(tmp_path, capsys):
    deck = REPO / "meshes" / "data" / "cantilever_plate.inp"
    one_line_error(*cli(["modes", deck, "--max-memory", "1M"], capsys)[::2],
                   "the modal analysis of", "DOFs) needs about", "1.0 MiB (--max-memory)")


def test_rel_ulimit_caps_the_default_limit(tmp_path):
    """Under ``ulimit -v`` the default limit follows the resource limit (a refusal with the
    estimate instead of a MemoryError)."""
    import resource

    modal = write_modal(tmp_path / "modal.npz", modal_arrays())
    cfg = tmp_path / "p.toml"
    cfg.write_text("theta_step_deg = 0.0001\n")  # ~1.9 GiB of maps and tables

    def cap():
        resource.setrlimit(resource.RLIMIT_AS, (1536 << 20, 1536 << 20))

    r = subprocess.run(check=False, args=[sys.executable, "-m", "flexgage", "place", str(modal), "--config",
                        str(cfg), "--out", str(tmp_path / "o")], capture_output=True, text=True,
                       env={**env(), "OPENBLAS_NUM_THREADS": "1"}, preexec_fn=cap, timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert "resource limit (ulimit -v)" in r.stderr and "needs about" in r.stderr, r.stderr


def test_rel_memory_error_is_one_line(monkeypatch, capsys):
    from flexgage.commands import init

    def boom(args):
        raise MemoryError

    monkeypatch.setattr(init, "run", boom)
    one_line_error(*cli(["init", "x.toml"], capsys)[::2], "out of memory", "nothing was written")


def test_rel_timeout_leaves_nothing(tmp_path, capsys):
    (tmp_path / "small.toml").write_text(SMALL)
    out = tmp_path / "res"
    one_line_error(*cli(["run", tmp_path / "small.toml", "--out", out, "--timeout", "1.5"],
                        capsys)[::2], "time limit of 1.5 s reached (--timeout) during the",
                   "nothing was written")
    assert not out.exists() or {p.name for p in out.iterdir()} <= {".flexgage-cache"}
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


@pytest.fixture(scope="module")
def warm(tmp_path_factory):
    """A shared cache holding every stage of the small design."""
    d = tmp_path_factory.mktemp("warm")
    (d / "small.toml").write_text(SMALL)
    from flexgage.cli import main

    assert main(["-q", "run", str(d / "small.toml"), "--out", str(d / "res"), "--cache",
                 str(d / "cache")]) == 0
    return d


def test_rel_every_real_cached_file_is_verified(warm, tmp_path):
    """Each kind of file the stages really store (mesh, modes, placement, synthesis, report
    entries of a full run: JSON, npz, parquet, PNG, ...), one byte changed, is a miss naming
    that file, never loaded; the untouched entries still load (issue 15: "a test corrupts
    each kind of cached file"; here on the files the stages write, test_rel_cache.py on a
    synthetic entry). A stage that stored a file outside the entry's hashes fails here."""
    import shutil

    from flexgage.cache import Cache
    from flexgage.stages import REGISTRY

    stages = dict(REGISTRY)
    entries = [e for e in Cache(warm / "cache").entries() if e.problem is None]
    assert {e.stage for e in entries} >= {"mesh", "modes", "placement", "synthesis", "report"}
    kinds = set()
    for e in entries:
        files = sorted(f for f in e.path.rglob("*") if f.is_file() and f.name != "entry.json")
        assert files, e.path
        for f in files:
            root = tmp_path / f"{e.stage}-{len(kinds)}"
            shutil.copytree(warm / "cache", root)
            g = root / e.path.name / f.relative_to(e.path)
            data = bytearray(g.read_bytes())
            data[len(data) // 2] ^= 0x01  # one bit in the middle of the file
            g.write_bytes(bytes(data))
            cache = Cache(root)
            with cache:
                assert cache.fetch(e.stage, e.key, stages[e.stage].load) is None, g
                rel = f.relative_to(e.path).as_posix()
                assert cache.last_miss == f"{rel} changed since it was written", cache.last_miss
                other = next(o for o in entries if o.stage != e.stage)
                assert cache.fetch(other.stage, other.key, stages[other.stage].load) is not None
            shutil.rmtree(root)
            kinds.add(f.suffix)
    assert {".json", ".npz", ".png", ".parquet", ".csv", ".vtu"} <= kinds, kinds


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
@pytest.mark.parametrize("at", range(6))
def test_rel_signal_at_every_step_of_run(warm, tmp_path, monkeypatch, sig, at):
    """The signal arrives at the ``at``-th progress event (stage starts, cache hits, the
    report pictures, writing the results): the exit status is 128 + signal, and the results
    folder either does not exist or is complete; no temporary file or folder is left."""
    events = [0]
    real_write = progress.Progress._write

    def write(self, text, newline):
        events[0] += 1
        if events[0] == at + 1:
            os.kill(os.getpid(), sig)
        return real_write(self, text, newline)

    monkeypatch.setattr(progress.Progress, "_write", write)
    out = tmp_path / "res"
    from flexgage.cli import main

    code = main(["run", str(warm / "small.toml"), "--out", str(out), "--cache",
                 str(warm / "cache")])
    if events[0] <= at:
        assert code == 0
        pytest.skip(f"the run has only {events[0]} progress events")
    assert code == (130 if sig == signal.SIGINT else 128 + sig)
    if out.exists():
        from flexgage.outputs import read_manifest

        assert read_manifest(out) is not None and (out / "report.html").is_file()
    left = [p for p in tmp_path.rglob("*") if ".tmp" in p.name or ".trash" in p.name]
    assert left == []
    cache_left = [p for p in (warm / "cache").iterdir() if p.name.startswith(".")]
    assert cache_left == []


def test_rel_sigterm_to_a_running_process(tmp_path):
    """A real SIGTERM to ``flexgage run`` during the modal solve: status 143, one line, no
    results folder, no temporary folder (the issue's ``.R.tmp-PID/``)."""
    (tmp_path / "small.toml").write_text(SMALL)
    out = tmp_path / "R"
    p = subprocess.Popen([sys.executable, "-m", "flexgage", "run", str(tmp_path / "small.toml"),
                          "--out", str(out)], stderr=subprocess.PIPE, stdout=subprocess.PIPE,
                         text=True, env=env())
    seen = ""
    while "modes:" not in seen:
        line = p.stderr.readline()
        assert line, seen
        seen += line
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 143, seen + err
    assert "terminated by SIGTERM" in err and "Traceback" not in err
    assert not out.exists() or {q.name for q in out.iterdir()} <= {".flexgage-cache"}
    assert [q.name for q in tmp_path.iterdir() if q.name.startswith(".")] == []


def test_rel_one_nanometre_hinge_refused_with_the_reason(tmp_path, capsys):
    """A pathological but valid input: refused before the eigen solve, naming the region."""
    d = tmp_path / "hinge.toml"
    d.write_text(SMALL.replace("[modes]", "hinge_thickness = 1e-9\n[modes]"))
    one_line_error(*cli(["run", d, "--stage", "modes", "--out", tmp_path / "res"], capsys)[::2],
                   "region 'hinge' (thickness 1e-09 m", "times softer than region",
                   "beyond what a double-precision eigen solver resolves")
    assert not (tmp_path / "res" / "manifest.json").exists()


def test_rel_lmi_size_refused_before_the_solve():
    """Dense LMIs: the interior-point KKT blocks grow with the fourth power of the LMI size;
    the solve is refused with the sizes and the estimate (here under a tiny limit)."""
    import control as ct

    from fem.resources import ResourceLimitError, lmi_bytes, max_memory
    from synthesis import hinfsyn

    P = ct.ss([[0.0, 1.0], [0.0, 0.0]], [[0, 0, 0], [1, 0, 1]], [[1, 0], [0, 0], [1, 0]],
              [[0, 0, 0], [0, 0, 1], [0, 1, 0]])
    assert lmi_bytes([200]) > 8 * 2**30 > lmi_bytes([60]) * 50  # m = 200 -> ~9.7 GB
    with max_memory(1000), pytest.raises(ResourceLimitError, match=r"LMI\(s\) of sizes up to"):
        hinfsyn(P, 1, 1, method="lmi")
    assert hinfsyn(P, 1, 1, method="lmi")[2] > 0  # the default limit lets it run


def test_rel_timeout_holds_when_the_alarm_is_lost():
    """The alarm's exception can be lost where Python cannot propagate it (a finalizer, a
    library's bare except): the next stage boundary stops the command, naming the stage that
    overran (flaky before: a whole small run completed under --timeout 1.5 about 1 in 20)."""
    import time

    from flexgage.limits import TimeLimitExceeded, guarded, set_activity

    with pytest.raises(TimeLimitExceeded, match=r"0.05 s reached \(--timeout\) during the modes stage"):
        with guarded(timeout=0.05):
            set_activity("modes")
            try:
                time.sleep(0.3)
            except TimeLimitExceeded:
                pass  # what a swallowing library does
            set_activity("placement")
    set_activity("after")  # outside the guarded command: no deadline
