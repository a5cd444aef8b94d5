"""CPU of the design run's synthesis stage on the bundled default design (issues 12 and 13:
the stage was ~59 % of a sweep variant's task CPU), against a peer code tree in the same run.

    python benchmarks/synthesis_stage.py [--peer DIR] [--runs 10] [--pair] [--parts]

The modes and placement of the bundled default design are computed once into ``--cache``
(default: a folder in the temporary directory, reused by later calls). Then one warm
process per code tree (this one, and ``--peer``: e.g. ``git worktree add --detach /tmp/old
REV``), each pinned to CPU 0, runs the stage's compute with the upstream values in memory,
the runs of the trees alternated (so that the machine's load falls on both alike); the
Riccati memo (:mod:`synthesis.riccati`) is cleared before every run, as for a new variant.
Printed: median / min / max CPU (user + sys of the process) per tree and ``uptime``. BLAS
threads are the environment's (OpenBLAS's default, as a plain ``flexgage run``; set
``OPENBLAS_NUM_THREADS=1`` for a study worker's setting).

``--pair``: each tree also runs two copies at once, pinned to CPU 0 and CPU 1, against one
alone, with a pure-Python loop measured the same way as the host's calibration (on a shared
or SMT host two copies of anything take longer; a larger ratio than the loop's points at
memory traffic). ``--parts``: CPU per part of this tree's stage (wrapped timers, one run).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:] = [p for p in sys.path if os.path.abspath(p or os.curdir) != _HERE]
ROOT = os.path.dirname(_HERE)
if "--child" not in sys.argv:
    sys.path.insert(0, ROOT)  # this tree's flexgage and synthesis, not an installed one


def _upstream(cache: str):
    """``(stage, inputs, upstream values)`` of the synthesis stage of the default design."""
    from flexgage.design import default_design
    from flexgage.pipeline import run_design
    from flexgage.stages.tasks import plan

    d = default_design()
    r = run_design(d, os.path.join(cache, "out"), stop_after="placement", quiet=True,
                   cache_dir=os.path.join(cache, "cache"))
    task = next(t for t in plan(d, "synthesis") if t.name == "synthesis")
    return task.stage, task.inputs, {"modes": r.values["modes"],
                                     "placement": r.values.get("placement")}


def _child(cache: str, cpu: int, mode: str) -> None:
    """Pinned worker: reads a line per run from stdin, prints the run's CPU seconds."""
    os.sched_setaffinity(0, {cpu})
    if mode == "python":
        def run():
            s = 0
            for i in range(3_000_000):
                s += i * i
    else:
        import synthesis.riccati as ric
        from flexgage.progress import Progress

        stage, inputs, ups = _upstream(cache)

        def run():
            ric._memo.clear()
            stage.compute(inputs, ups, Progress("synthesis", quiet=True))
    run()  # warm: imports, first calls
    print("ready", flush=True)
    for _ in sys.stdin:
        c0 = time.process_time()
        run()
        print(json.dumps(time.process_time() - c0), flush=True)


def _start(tree: str, cache: str, cpu: int, mode: str = "stage") -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=tree)  # BLAS threads as the caller's environment says
    p = subprocess.Popen([sys.executable, os.path.abspath(__file__), "--child", cache, str(cpu),
                          mode], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                         env=env, cwd=tree)
    if p.stdout.readline().strip() != "ready":
        raise SystemExit(f"worker for {tree} did not start")
    return p


def _runs(ps: list, n: int) -> list[list[float]]:
    """``n`` runs of every worker in ``ps`` (all at once), their CPU seconds."""
    out: list[list[float]] = [[] for _ in ps]
    for _ in range(n):
        for p in ps:
            p.stdin.write("\n")
            p.stdin.flush()
        for k, p in enumerate(ps):
            out[k].append(json.loads(p.stdout.readline()))
    for p in ps:
        p.stdin.close()
        p.wait()
    return out


def _parts(cache: str) -> None:
    """CPU per part of one run of this tree's stage (wrapped timers)."""
    import synthesis
    import synthesis.disturbances as dist
    import synthesis.h2 as h2
    import synthesis.margin_h2 as mh
    import synthesis.margins as mg
    import synthesis.riccati as ric
    import flexgage.stages.synthesis_loop as sl
    from flexgage.progress import Progress

    stage, inputs, ups = _upstream(cache)
    T: dict[str, list[float]] = {}
    for mod, name in ((mh, "margin_h2"), (h2, "_h2_matrices"), (sl, "pes_3sigma_nm"),
                      (sl, "evaluate"), (dist, "harmonic_sigma"), (mg, "loop_margins"),
                      (sl, "plant"), (sl, "pes_figures"), (mh, "_fr")):
        f = getattr(mod, name)

        def g(*a, _f=f, _k=name, **k):
            c0 = time.process_time()
            try:
                return _f(*a, **k)
            finally:
                T.setdefault(_k, []).append(time.process_time() - c0)
        setattr(mod, name, g)
    synthesis.loop_margins = mg.loop_margins
    stage.compute(inputs, ups, Progress("s", quiet=True))
    T.clear()
    ric._memo.clear()
    c0 = time.process_time()
    stage.compute(inputs, ups, Progress("s", quiet=True))
    print(f"stage {time.process_time() - c0:.3f} s CPU; parts (nested, calls):")
    for k, v in sorted(T.items(), key=lambda kv: -sum(kv[1])):
        print(f"  {k:16s} {sum(v):.3f} s  ({len(v)})")


def main() -> None:
    if sys.argv[1:2] == ["--child"]:
        _child(sys.argv[2], int(sys.argv[3]), sys.argv[4])
        return
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--peer", help="another code tree measured in the same run")
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--pair", action="store_true")
    ap.add_argument("--parts", action="store_true")
    ap.add_argument("--cache", default=os.path.join(tempfile.gettempdir(), "flexgage-bench-synthesis"))
    a = ap.parse_args()
    print(os.popen("uptime").read().strip())
    _upstream(a.cache)  # mesh, modes, placement once
    trees = [ROOT] + ([os.path.abspath(a.peer)] if a.peer else [])
    ps = [_start(t, a.cache, 0) for t in trees]
    res: dict[str, list[float]] = {t: [] for t in trees}
    for i in range(a.runs):  # alternated: the first tree first, then the peer first, ...
        order = list(zip(trees, ps)) if i % 2 == 0 else list(zip(trees, ps))[::-1]
        for t, p in order:
            res[t].append(_one(p))
    for p in ps:
        p.stdin.close()
        p.wait()
    for t in trees:
        v = res[t]
        print(f"{t}: stage CPU median {statistics.median(v):.3f} s, min {min(v):.3f}, "
              f"max {max(v):.3f} ({len(v)} runs)")
    if a.pair:
        for t, mode in [(t, "stage") for t in trees] + [(ROOT, "python")]:
            n = max(3, a.runs // 2)
            alone = _runs([_start(t, a.cache, 0, mode)], n)[0]
            two = _runs([_start(t, a.cache, 0, mode), _start(t, a.cache, 1, mode)], n)
            r = statistics.mean(two[0] + two[1]) / statistics.mean(alone)
            print(f"{'pure-Python loop' if mode == 'python' else t}: alone "
                  f"{statistics.mean(alone):.3f} s, two at once {statistics.mean(two[0]):.3f} / "
                  f"{statistics.mean(two[1]):.3f} s: ratio {r:.3f}")
    if a.parts:
        _parts(a.cache)
    print(os.popen("uptime").read().strip())


def _one(p: subprocess.Popen) -> float:
    p.stdin.write("\n")
    p.stdin.flush()
    return json.loads(p.stdout.readline())


if __name__ == "__main__":
    main()
