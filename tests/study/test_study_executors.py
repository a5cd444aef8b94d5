"""The same study on every executor gives byte-identical tables: serial, a process pool, and
a real Dask cluster (a ``dask scheduler`` and two ``dask worker`` processes started here on
localhost), and the same figures on the page; a study killed with SIGKILL and started again recomputes only what is missing."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from study_fixtures import write_strip

import flexgage

pytest.importorskip("distributed")

#: 2 variants (thickness and effort weight zipped): 1 mesh, 2 modes, 2 placement and 2
#: synthesis tasks.
GRID = """
[study]
kind = "grid"
combine = "zip"
[parameters."geometry.sections.strip.thickness"]
values = [0.1e-3, 0.11e-3]
[parameters."synthesis.effort_weight"]
values = [5e-7, 2e-6]
"""
ROOT = Path(flexgage.__file__).resolve().parents[1]


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT)] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    env.pop("FLEXGAGE_CACHE", None)
    return env


@pytest.fixture(scope="module")
def grid(tmp_path_factory):
    d = tmp_path_factory.mktemp("exec")
    design = write_strip(d)
    (d / "grid.toml").write_text(GRID)
    return design, d / "grid.toml"


@pytest.fixture(scope="module")
def dask_cluster(tmp_path_factory):
    """``dask scheduler`` + two single-threaded ``dask worker`` processes on localhost."""
    d = tmp_path_factory.mktemp("dask")
    sched_file = d / "scheduler.json"
    dask = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    worker = [sys.executable, "-m", "distributed.cli.dask_worker"]
    procs = [subprocess.Popen(dask + ["--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                                      "--scheduler-file", str(sched_file)],
                              env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        for _ in range(600):
            if sched_file.is_file() and sched_file.stat().st_size:
                break
            time.sleep(0.1)
        address = json.loads(sched_file.read_text())["address"]
        for i in range(2):
            procs.append(subprocess.Popen(
                worker + [address, "--nthreads", "1", "--nworkers", "1", "--no-dashboard",
                          "--name", f"w{i}", "--local-directory", str(d / f"w{i}")],
                env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        import distributed

        with distributed.Client(address, timeout="60s") as c:
            c.wait_for_workers(2, timeout=120)
        yield address
    finally:
        for p in reversed(procs):  # killed: a graceful Dask shutdown took 8.7 s of the module
            p.kill()
        for p in procs:
            p.wait(timeout=30)


def test_tables_are_byte_identical_across_executors(grid, dask_cluster, tmp_path):
    from flexgage.design import load_design
    from flexgage.study import load_study, run_study

    design, study = grid
    d = load_design(design)
    s = load_study(study, d)
    runs = {"serial": {"executor": "serial"},
            "process": {"executor": "process", "workers": 2},
            "dask": {"executor": "dask", "scheduler": dask_cluster}}
    out = {}
    for name, opts in runs.items():
        res = run_study(d, s, tmp_path / name, quiet=True, **opts)  # each with a fresh cache
        assert (res.counts["tasks"], res.counts["computed"]) == (7, 7), (name, res.counts)
        out[name] = tmp_path / name
    assert res.executor.startswith(f"dask, scheduler {dask_cluster}, 2 workers")
    for f in ("study.csv", "study.parquet"):
        ref = (out["serial"] / f).read_bytes()
        for name in ("process", "dask"):
            assert (out[name] / f).read_bytes() == ref, (name, f)
    rows = (out["serial"] / "study.csv").read_text().splitlines()
    assert len(rows) == 3 and all(",ok,," in r for r in rows[1:])
    # the page's figures, drawn on the executor's workers, are the driver's to the byte
    import re

    imgs = {n: re.findall(r'src="(data:image/png;base64,[^"]+)"', (out[n] / "study.html").read_text())
            for n in runs}
    assert len(imgs["serial"]) >= 3 and imgs["process"] == imgs["serial"] == imgs["dask"]


def test_resume_after_sigkill_recomputes_only_the_missing_tasks(grid, tmp_path, capsys, monkeypatch):
    """Killed in a process of its own; resumed, and computed afresh for the reference, in
    this one (``flexgage.cli.main``: the same command without an interpreter start each)."""
    from flexgage.cli import main

    design, _ = grid
    study = tmp_path / "thick.toml"
    study.write_text("""
[study]
kind = "grid"
through = "modes"
[parameters."geometry.sections.strip.thickness"]
linspace = [0.08e-3, 0.12e-3, 6]
""")
    out = tmp_path / "res"
    cmd = [sys.executable, "-m", "flexgage", "sweep", str(design), str(study), "--out", str(out),
           "--executor", "serial"]
    proc = subprocess.Popen(cmd, env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    cache = out / ".flexgage-cache"
    try:
        for _ in range(3000):  # until two modes tasks are in the cache
            if len(list(cache.glob("modes-*"))) >= 2 or proc.poll() is not None:
                break
            time.sleep(0.02)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait(timeout=60)
    assert proc.returncode == -signal.SIGKILL, "the study finished before it was killed"
    done = len(list(cache.glob("modes-*")))
    assert 2 <= done < 6 and not (out / "study.csv").exists()
    monkeypatch.delenv("FLEXGAGE_CACHE", raising=False)
    capsys.readouterr()
    assert main(["sweep", str(design), str(study), "--out", str(out), "--executor", "serial"]) == 0
    reused = 1 + done  # the mesh and the finished modes
    r = capsys.readouterr().out
    assert f"stage tasks: 7 distinct, {7 - reused} computed, {reused} reused from the cache" in r
    assert main(["sweep", str(design), str(study), "--out", str(tmp_path / "fresh"),
                 "--executor", "serial"]) == 0
    assert "7 computed, 0 reused" in capsys.readouterr().out
    assert (out / "study.csv").read_bytes() == (tmp_path / "fresh" / "study.csv").read_bytes()


#: the variables Dask's nanny sets in the environment of the process starting the workers
NANNY_ENV = ("MALLOC_TRIM_THRESHOLD_", "OMP_NUM_THREADS", "MKL_NUM_THREADS",
             "OPENBLAS_NUM_THREADS", "PYTHONHASHSEED")


@pytest.fixture(scope="module")
def local_cluster():
    """The study's own two-worker LocalCluster (``make_executor("dask", 2)``), started once
    for the tests of its workers, in a driver without the nanny's variables: (executor,
    driver environment before, driver environment while the cluster runs)."""
    from flexgage.study.executors import make_executor

    with pytest.MonkeyPatch.context() as mp:
        for k in NANNY_ENV:
            mp.delenv(k, raising=False)
        before = dict(os.environ)
        with make_executor("dask", 2) as ex:
            yield ex, before, dict(os.environ)


def test_local_cluster_workers_are_bound_to_one_cpu_each(local_cluster):
    """Like the pool's workers, a LocalCluster's: the placement stage sizes its thread pool
    by the CPUs the task's thread may use (two threads per worker on two cores otherwise)."""
    if not hasattr(os, "sched_getaffinity") or len(os.sched_getaffinity(0)) < 2:
        pytest.skip("needs 2 CPUs")
    from placement.run import default_workers

    ex = local_cluster[0]
    futs = [ex.submit(os.sched_getaffinity, 0, key=f"cpus-{i}") for i in range(4)]
    cpus = [ex.result(f) for f in futs]
    threads = ex.result(ex.submit(default_workers, key="threads"))
    assert all(len(c) == 1 for c in cpus), cpus
    assert threads == 1


def test_local_cluster_workers_start_without_dasks_trim_threshold(local_cluster):
    """The study's LocalCluster (:mod:`flexgage.study.heap`): its workers have no
    ``MALLOC_TRIM_THRESHOLD_`` and the nanny's variables (``OMP_NUM_THREADS=1``, the trim
    threshold, ``PYTHONHASHSEED``) do not stay in the driver's environment."""
    ex, before, during = local_cluster
    envs = [ex.result(ex.submit(os.getenv, "MALLOC_TRIM_THRESHOLD_", key=f"trim-{i}"))
            for i in range(2)]
    omp = ex.result(ex.submit(os.getenv, "OMP_NUM_THREADS", key="omp"))
    assert envs == [None, None]
    assert omp == "1"  # Dask's one-thread setting of its workers is kept
    assert during == before


def test_every_preloaded_module_exists():
    """The fork server and ``dask_preload`` skip a module that cannot be imported, silently:
    a renamed or removed stage module would drop out of the preload and its import would
    come back into every worker's first task. Only an optional package absent from this
    installation may be missing."""
    import importlib.util

    from flexgage.study.dask_preload import import_stage_code

    missing = import_stage_code()
    assert missing == [m for m in missing if importlib.util.find_spec(m.split(".")[0]) is None]
