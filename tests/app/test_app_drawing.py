"""The report's figures drawn by a worker process while the design run goes on
(:mod:`flexgage.drawing`): the same files as drawing in the run's process, errors raised
again, the worker reaped on every exit path."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from flexgage import drawing
from flexgage.design import load_design
from flexgage.drawing import Drawer, Job, JobError
from flexgage.pipeline import run_design

from app_fixtures import SMALL, small_copy, small_run  # noqa: F401

_QUAD = (np.array([[0, 0, 0], [1e-3, 0, 0], [1e-3, 1e-3, 0], [0, 1e-3, 0.0]]),
         np.array([[0, 1, 2, 3]]), np.array(["hinge"]))


def _files(root):
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in sorted(root.rglob("*"))
            if p.is_file() and ".flexgage-cache" not in p.parts}


def test_drawer_delivers_raises_and_reaps():
    job = Job("mesh", "flexgage.stages.report:draw_mesh", (*_QUAD, 40))
    bad = Job("bad", "flexgage.stages.report:draw_mesh", (None, None, None, 40))
    with Drawer() as d:
        d.submit(job)
        d.submit(bad)
        assert d.result("never submitted") is None
        got = d.result("mesh")
        assert got == job.run()  # the same bytes as drawing here
        assert d.result("mesh") is None  # delivered once
        with pytest.raises(JobError, match="drawing bad failed in the drawing worker"):
            d.result("bad")
    assert d._proc.returncode is not None  # reaped


def test_a_job_the_worker_has_not_begun_is_drawn_here():
    """collect draws a given job itself when the worker is still on an earlier one (it draws
    in order), instead of waiting; the worker, busy, is then stopped, not waited for.

    The worker sleeps 20 s; drawing the job here takes well under a second on an idle machine
    (the bounds leave room for a loaded one: this test failed at load 4 with a 3 s sleep and a
    2.5 s bound, the first drawing in the process importing matplotlib inside the timing)."""
    import time

    job = Job("mesh", "flexgage.stages.report:draw_mesh", (*_QUAD, 40))
    expected = job.run()  # matplotlib imported here, outside the timing
    slow = Job("slow", "time:sleep", (20.0,))  # the worker is busy for 20 s
    with drawing.drawing() as d:
        d.submit(slow)
        d.submit(job)
        deadline = time.perf_counter() + 30
        while d._begun() < 1 and time.perf_counter() < deadline:  # its imports, then "slow"
            time.sleep(0.01)
        assert not d.take_back("slow")  # begun
        t0 = time.perf_counter()
        assert drawing.collect([job]) == expected  # taken back, drawn here
        assert time.perf_counter() - t0 < 12.0
        assert d.result("mesh") is None
    assert time.perf_counter() - t0 < 15.0  # closed without waiting for the sleep
    assert d._proc.returncode is not None  # reaped


def test_drawer_is_terminated_when_the_run_fails():
    with pytest.raises(KeyboardInterrupt):
        with drawing.drawing() as d:
            assert drawing.active() is d
            d.submit(Job("mesh", "flexgage.stages.report:draw_mesh", (*_QUAD, 40)))
            raise KeyboardInterrupt
    assert drawing.active() is None
    assert d._proc.returncode is not None


def test_dead_worker_means_drawing_here():
    job = Job("mesh", "flexgage.stages.report:draw_mesh", (*_QUAD, 40))
    with drawing.drawing() as d:
        d._proc.kill()
        d._proc.wait()
        d.submit(job)  # may or may not reach the pipe: either way the result is drawn here
        assert drawing.collect([job]) == job.run()


def test_run_with_and_without_the_worker_is_byte_identical(small_run, tmp_path, monkeypatch):
    """The small design's results folder from the session's run (the figures drawn by the
    worker, but those of the last stage, drawn here meanwhile) equals a run drawing
    everything here."""
    d, _ = small_run
    calls = []
    real = Job.run
    monkeypatch.setattr(Job, "run", lambda self: calls.append(self.id) or real(self))
    (tmp_path / "small.toml").write_text(SMALL)
    with_worker = tmp_path / "a"
    run_design(load_design(tmp_path / "small.toml"), with_worker, quiet=True)
    # every other figure came from the worker, but synthesis-2 when the worker had not begun it
    assert calls[0] == "synthesis" and set(calls) <= {"synthesis", "synthesis-2"}
    calls[:] = ["synthesis"]
    monkeypatch.setenv("FLEXGAGE_DRAW_WORKER", "0")
    run_design(load_design(tmp_path / "small.toml"), tmp_path / "b", quiet=True)
    assert calls[1:] == ["mesh", "mode01", "mode02", "placement", "synthesis", "synthesis-2"]
    a, b = _files(with_worker), _files(tmp_path / "b")
    assert a == b and any(k.startswith("figures/") for k in a)
    assert _files(d / "res") == a


def test_figures_are_stored_once_by_default(small_copy):  # noqa: F811
    """``output.figures = false`` (the default): no figures/ folder, the report embeds every
    figure; a results-only option, so the rerun recomputes nothing."""
    d = small_copy
    text = (d / "small.toml").read_text().replace("figures = true", "figures = false")
    (d / "once.toml").write_text(text)
    res = run_design(load_design(d / "once.toml"), d / "res", quiet=True)
    assert {r.status for r in res.records} == {"cached"}
    names = set(_files(d / "res"))
    assert not [n for n in names if n.startswith("figures/")]
    html = (d / "res" / "report.html").read_text()
    assert html.count('src="data:image/png;base64,') == len(res.values["report"].png) >= 8


_RELEASE = """
import numpy as np
from flexgage.pipeline import release_memory

def rss_mb():
    with open("/proc/self/status") as f:
        return next(int(ln.split()[1]) for ln in f if ln.startswith("VmRSS:")) / 1024

start = rss_mb()
keep = [np.ones(1000) for _ in range(8000)]  # 64 MB in 8 kB blocks (below the mmap threshold)
last = np.ones(10)  # allocated after them: the heap top stays in use
grown = rss_mb() - start
del keep
before = rss_mb()
release_memory()
print(grown, before - rss_mb())
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's malloc_trim, /proc")
def test_release_memory_returns_freed_heap():
    """pipeline.release_memory (called after every computed stage) gives freed heap pages
    back to the OS: freed small arrays stay resident until then (a fresh process, as a run)."""
    import subprocess

    out = subprocess.run([sys.executable, "-c", _RELEASE], capture_output=True, text=True,
                         check=True).stdout
    grown, dropped = map(float, out.split())
    assert grown > 40 and dropped > 0.7 * grown, (grown, dropped)
