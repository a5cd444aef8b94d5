"""Benchmark of design studies (``flexgage sweep``): a 32-variant geometry sweep of the
bundled suspension on the serial, process and dask executors, in one run.

    python benchmarks/sweep.py [DESIGN.toml] [--workers 2] [--through synthesis] [--quick]

The study: hinge thickness (4 values) x rail height (4 values) x VCM effort weight
(2 values) = 32 variants, 16 geometries. Each executor starts from an empty cache of its own.
Printed per executor: wall time, speedup over serial, the stage tasks (distinct, computed,
reused: the dedup of the shared stages -- the effort weight shares mesh, modes and
placement), the summed task time, the executor overhead per variant
``(wall - sum(task seconds) / workers) / variants``, the CPU time of the driver and of the
tasks (load-independent: what the executor costs in work, not in waiting), the task CPU time by
worker process (the load balance) and, from a second run on the full cache (every task a hit), the cost per variant of a resumed study. Then whether the three
tables are byte-identical. ``uptime`` is printed before and after: the reference machine
is shared, so absolute times are noisy and the ratios of one run are what counts. When the
machine is loaded by other sessions (Linux schedules by session: two workers in one session
get the CPU share of one) the wall-time speedup cannot show; the estimate from CPU times,
serial CPU / (busiest worker's task CPU + driver CPU), is what the executor would give on
free cores, assuming no waiting on the file system.

The serial run is held to one CPU (the placement stage would otherwise use a thread per
CPU in its tasks): the speedup is that of the executor over one core.

``--quick`` runs the coarse SMALL mesh of the app tests with 8 variants (a smoke test).
Targets (issue 12): speedup >= 1.8 on 2 cores, overhead < 0.2 s per variant.
"""

from __future__ import annotations

import argparse
import os
import resource
import socket
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

# this folder holds scripts named like the packages (benchmarks/synthesis.py): keep it off
# sys.path so that ``import synthesis`` finds the package
_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:] = [p for p in sys.path if os.path.abspath(p or os.curdir) != _HERE]

from flexgage.design import load_design, parse_design  # noqa: E402
from flexgage.study import parse_study, run_study  # noqa: E402

STUDY = """
[study]
kind = "grid"
through = "{through}"
[parameters."geometry.suspension.hinge_thickness"]
values = {hinge}
[parameters."geometry.suspension.rail_height"]
values = {rail}
[parameters."synthesis.effort_weight"]
values = [1e-6, 2e-6]
"""
QUICK_DESIGN = """
[geometry.suspension]
element_size = 0.5e-3
hinge_element_size = 0.25e-3
flexure_element_size = 0.15e-3
[modes]
count = 4
[placement]
theta_step_deg = 10.0
"""


def _uptime() -> str:
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    except OSError:  # pragma: no cover
        return "uptime unavailable"


def _cpu_seconds() -> tuple[float, float]:
    """User + system CPU seconds (s) of this process (the driver) and of its reaped children
    (the pool's and a LocalCluster's worker processes are reaped when the executor closes)."""
    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime, kids.ru_utime + kids.ru_stime


def _forkserver_cpu() -> float:
    """User + system CPU seconds (s) of the process pool's fork server and of the workers
    it has reaped (``/proc/PID/stat`` utime, stime, cutime, cstime): the pool's workers
    are the fork server's children, not the driver's, and its own import of the stage code
    is no task. 0 when no fork server runs."""
    try:
        from multiprocessing import forkserver

        pid = forkserver._forkserver._forkserver_pid  # no public API for this
        if not pid:
            return 0.0
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return sum(int(x) for x in fields[11:15]) / os.sysconf("SC_CLK_TCK")
    except (OSError, AttributeError, ValueError, IndexError):
        return 0.0


@contextmanager
def _one_cpu(pin: bool):
    """The serial baseline on one CPU: the placement stage sizes its thread pool by the
    CPUs the process may use, so an unpinned serial run would use both cores in its
    placement tasks and the speedup would not measure the executor."""
    saved = os.sched_getaffinity(0) if pin and hasattr(os, "sched_getaffinity") else None
    if saved is not None:
        os.sched_setaffinity(0, {min(saved)})
    try:
        yield
    finally:
        if saved is not None:
            os.sched_setaffinity(0, saved)


def _union_within(intervals: list[tuple[float, float]], a: float, b: float) -> float:
    """Length (s) of the union of ``intervals`` clipped to [a, b]."""
    iv = sorted((max(x, a), min(y, b)) for x, y in intervals if y > a and x < b)
    total, end = 0.0, a
    for x, y in iv:
        x = max(x, end)
        if y > x:
            total, end = total + y - x, y
    return total


def _driver_task_cpu(res) -> float:
    """CPU seconds (s) of the tasks this process (the driver) ran itself."""
    me = f"{socket.gethostname()}:{os.getpid()}"
    return sum(t[5] for t in (res.timeline or {}).get("tasks", ()) if t[1] == me)


def idle_accounting(res, workers: int) -> list[str]:
    """Where the workers' time went between the executor being ready and the last task
    done: per worker process, busy (task wall time), waiting for its first task (start-up of
    the fork server and the worker), gaps between tasks while some submitted task waited
    (dispatch: the driver or the queue), gaps while no task was ready (a dependency stall:
    every ready task ran elsewhere), and the tail after its last task. Lines of text."""
    tl = res.timeline
    if not tl or not tl["tasks"]:
        return []
    t_start, t_ready, t_done, t_figs, t_closed, t_end = tl["marks"]
    tasks = tl["tasks"]
    waiting = [(sub, st) for _s, _w, sub, st, _d, _c in tasks]
    by_worker: dict[str, list] = {}
    for stage, w, sub, st, dur, cpu in tasks:
        by_worker.setdefault(w, []).append((st, st + dur, stage, cpu))
    lines = [f"  timeline: start-up {t_ready - t_start:.2f} s, tasks {t_done - t_ready:.2f} s, "
             f"rows + statistics {t_figs - t_done:.2f} s, figures on the executor + close "
             f"{t_closed - t_figs:.2f} s, tables + study.html {t_end - t_closed:.2f} s"]
    idle_total = 0.0
    me = f"{socket.gethostname()}:{os.getpid()}"
    if me in by_worker and len(by_worker) > 1:  # tasks the driver ran while the pool started
        iv = by_worker.pop(me)
        lines.append(f"  driver {me}: {len(iv)} tasks ({', '.join(sorted({x[2] for x in iv}))}) "
                     f"while the pool started, busy {sum(e - s for s, e, *_x in iv):.2f} s "
                     f"(CPU {sum(x[3] for x in iv):.2f} s), the last done after "
                     f"{max(e for _s, e, *_x in iv) - t_ready:.2f} s")
    for w, iv in sorted(by_worker.items()):
        iv.sort()
        busy = sum(e - s for s, e, _st, _c in iv)
        cpu = sum(c for *_x, c in iv)
        first = iv[0][0] - t_ready
        gaps = [(iv[i][1], iv[i + 1][0]) for i in range(len(iv) - 1)]
        gap = sum(max(0.0, b - a) for a, b in gaps)
        dispatch = sum(_union_within(waiting, a, b) for a, b in gaps if b > a)
        tail = t_done - iv[-1][1]
        idle_total += first + gap + tail
        lines.append(f"  worker {w}: {len(iv)} tasks, busy {busy:.2f} s (CPU {cpu:.2f} s), "
                     f"first task after {first:.2f} s, gaps {gap:.2f} s (dispatch {dispatch:.2f}, "
                     f"no task ready {gap - dispatch:.2f}), tail {tail:.2f} s")
    missing = max(0, workers - len(by_worker))
    lines.append(f"  worker idle time in the task window: {idle_total:.2f} s"
                 + (f" ({missing} worker(s) ran no task)" if missing else ""))
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("design", nargs="?", default=None,
                    help="design file (default: the embedded default design)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--through", default="synthesis", choices=("modes", "placement", "synthesis"))
    ap.add_argument("--quick", action="store_true", help="coarse mesh, 8 variants")
    ap.add_argument("--executors", default="serial,process,dask")
    args = ap.parse_args(argv)
    if args.quick:
        design = parse_design(QUICK_DESIGN)
        hinge, rail = [45e-6, 57e-6], [0.25e-3, 0.35e-3]
    else:
        design = load_design(args.design)
        hinge, rail = [45e-6, 49e-6, 53e-6, 57e-6], [0.20e-3, 0.25e-3, 0.30e-3, 0.35e-3]
    study = parse_study(STUDY.format(through=args.through, hinge=hinge, rail=rail), design)
    n = len(study.points)
    print(f"load before: {_uptime()}")
    print(f"study: {n} variants ({len(hinge) * len(rail)} geometries x 2 effort weights), "
          f"through {args.through}, {'coarse mesh' if args.quick else 'the bundled suspension'}")
    results, cpu_runs = {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.executors.split(","):
            out = Path(tmp) / name
            print(f"\n{name}: load before {_uptime()}", flush=True)
            with _one_cpu(name == "serial"):
                t0, c0, f0 = time.perf_counter(), _cpu_seconds(), _forkserver_cpu()
                res = run_study(design, study, out, executor=name,
                                workers=None if name == "serial" else args.workers, quiet=True)
                c1, pool_cpu = _cpu_seconds(), _forkserver_cpu() - f0
                wall, driver_cpu, reaped_cpu = time.perf_counter() - t0, c1[0] - c0[0], c1[1] - c0[1]
                t0 = time.perf_counter()
                again = run_study(design, study, out, executor=name,
                                  workers=None if name == "serial" else args.workers, quiet=True)
                warm = time.perf_counter() - t0
            results[name] = (res, wall, again, warm, (out / "study.csv").read_bytes(),
                             (out / "study.parquet").read_bytes())
            task_s = sum(s["seconds"] for s in res.counts["stages"].values())
            task_cpu = sum(s["cpu_seconds"] for s in res.counts["stages"].values())
            per_worker = sorted(res.counts["worker_cpu_seconds"].values(), reverse=True)
            # serial: the tasks ran in the driver; process: the driver plus the fork server and
            # its workers (all their CPU: tasks, start-up, figures); dask: the driver plus the
            # workers' task CPU (the LocalCluster's worker processes are reaped children)
            if name == "serial":
                cpu = driver_cpu
            elif name == "process" and pool_cpu > 0:
                cpu = driver_cpu + pool_cpu
            else:
                cpu = driver_cpu + task_cpu
            w = 1 if name == "serial" else args.workers
            print(f"{name}: {res.executor}")
            print(f"  wall {wall:8.1f} s  (summed task time {task_s:.1f} s)  "
                  f"failed variants {len(res.failed)}, internal errors {len(res.errors)}")
            for stage, c in res.counts["stages"].items():
                print(f"  {stage:<10} variants {c['variants']:3d}  tasks {c['tasks']:3d}  "
                      f"computed {c['computed']:3d}  reused {c['reused']:3d}  {c['seconds']:7.1f} s")
            eng = res.engine_seconds
            print(f"  executor start-up {res.startup_seconds:.1f} s, engine {eng:.1f} s (the tasks "
                  f"on the executor), writing the folder and study.html "
                  f"{wall - eng - res.startup_seconds:.1f} s")
            print(f"  executor overhead per variant: {(eng - task_s / w) / n:6.3f} s "
                  f"(engine time - task time / workers)")
            if name != "serial":
                print("\n".join(idle_accounting(res, args.workers)))
            print(f"  CPU time (driver + tasks) {cpu:.1f} s = {cpu / n:.2f} s per variant; "
                  f"CPU / wall = {cpu / wall:.2f} cores; driver {driver_cpu:.1f} s")
            print(f"  task CPU {task_cpu:.1f} s, by worker process "
                  f"{', '.join(f'{c:.1f}' for c in per_worker)} s; by stage "
                  + ", ".join(f"{k} {c['cpu_seconds']:.1f}" for k, c in res.counts["stages"].items())
                  + f" s; reaped child processes {reaped_cpu:.1f} s"
                  + (f"; fork server + pool workers {pool_cpu:.1f} s (of which not in tasks "
                     f"{pool_cpu - task_cpu + _driver_task_cpu(res):.1f} s: the import of the "
                     f"stage code, the page's figures)" if name == "process" else ""))
            cpu_runs[name] = (cpu, driver_cpu, per_worker, task_cpu)
            print(f"  rerun on the full cache: {warm:.1f} s, engine {again.engine_seconds:.1f} s = "
                  f"{again.engine_seconds / n:.3f} s per variant ({again.counts['reused']} tasks "
                  f"reused, {again.counts['computed']} computed)")
            print(f"{name}: load after {_uptime()}", flush=True)
    base = results.get("serial")
    if base:
        print()
        for name, (res, wall, *_rest) in results.items():
            print(f"speedup {name:<8} {base[1] / wall:5.2f}x (wall time: measures the load "
                  f"of the machine as much as the executor)")
        serial_cpu = cpu_runs["serial"][0]
        print("\nfrom CPU times (load-independent: what each core would have to do):")
        serial_task = cpu_runs["serial"][3]
        for name, (cpu, driver_cpu, per_worker, task_cpu) in cpu_runs.items():
            if name == "serial":
                continue
            busiest = per_worker[0] if per_worker else 0.0
            machinery = (cpu - task_cpu) - (serial_cpu - serial_task)
            print(f"  {name:<8} executor CPU overhead {(cpu - serial_cpu) / n:+6.3f} s per "
                  f"variant = machinery {machinery / n:+6.3f} (CPU outside the tasks, over the "
                  f"serial run's: driver, fork server, workers) + the tasks' own "
                  f"{(task_cpu - serial_task) / n:+6.3f} (the same tasks, two at a time; the "
                  f"serial run's include the import of the stage code); estimated speedup on "
                  f"{args.workers} free cores {serial_cpu / (busiest + driver_cpu):5.2f}x = "
                  f"serial CPU / (busiest worker's task CPU + all driver CPU)")
    tables = {k: (v[4], v[5]) for k, v in results.items()}
    same = len({t for t in tables.values()}) == 1
    print(f"tables byte-identical across {', '.join(tables)}: {same}")
    print(f"load after: {_uptime()}")
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
