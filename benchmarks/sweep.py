"""Benchmark of design studies (``flexgage sweep``): a 32-variant geometry sweep of the
bundled suspension on the serial, process and dask executors, in interleaved rounds.

    python benchmarks/sweep.py [DESIGN.toml] [--repeat 2] [--workers 2]
                               [--executors serial,process[,dask]] [--through synthesis] [--quick]

The study: hinge thickness (4 values) x rail height (4 values) x VCM effort weight
(2 values) = 32 variants, 16 geometries. Each pass (one executor on an empty cache of its
own) runs in a fresh Python process, started like ``flexgage sweep`` (the process pool's fork
server is started before the files are read): every executor pays its own imports and none
inherits another pass's heap, loaded modules, thread pools or environment. Before the
first round an untimed one-variant warm-up study brings what a first run after a code change
compiles (numba's on-disk kernels, Python's bytecode) and reads from disk (the libraries) up
to date -- without it the first pass of the first round pays for all passes (measured: the
first placement task 4.7 s of CPU instead of 0.4 s after a change of the kernel's source).

Rounds: the executors in order, the next round in reverse order (serial, process | process,
serial | ...: a drift of the machine's speed cancels over two rounds), the serial pass held
to one CPU, CPU 0 in the first round, CPU 1 in the second, ... (the placement stage would
otherwise use a thread per CPU: the speedup is that of the executor over one core). Printed
per pass: wall time (from the pass's process start to the study written: what the user of
``flexgage sweep`` waits for, the interpreter's start aside; and of ``run_study`` alone), the
stage tasks (distinct, computed, reused: the dedup of the shared stages), the summed task
time, the executor
overhead per variant ``(engine - task seconds / workers) / variants``, the CPU time of the
driver and of the tasks, the task CPU by worker process and stage, the workers' idle time
(from the task timeline), the CPU other processes used on the machine during the pass
(``/proc/stat``: the total minus the pass's own -- a busy machine shows here), the core time
the pass left unused (workers x wall - the pass's whole CPU, its imports and fork server
included) and, from a second run on the full cache, the cost per variant of a resumed study. Per round: the wall
speedup over that round's serial pass and the estimate from CPU times of what the executor
would give on free cores: the serial pass's whole CPU over the larger of the executor pass's
whole CPU / workers (its imports and fork server included: perfect balance) and its busiest
worker's task CPU + driver CPU (the critical path); the old estimate, without the whole-CPU
bound, overstated the speedup by what the pool's fork server does outside the tasks. At
the end: each executor's speedups of all rounds and their median, and whether all tables
are byte-identical; a round in which other processes used more than ``BUSY_CORES`` (0.1
cores) is flagged busy, and the median of the quiet rounds is printed apart. One round
proves little on a shared virtual machine: two idle runs of the same code gave 1.60x and
2.10x (2026-12-25).

``--quick`` runs the coarse SMALL design of the application tests with 8 variants (a smoke
test). Targets (issue 12): speedup >= 1.8 on 2 cores, overhead < 0.2 s per variant.
"""

from __future__ import annotations

import time

_T0 = time.perf_counter()  # a pass's clock starts with its process (before flexgage's imports)

import argparse  # noqa: E402
import json  # noqa: E402
import os  # noqa: E402
import resource  # noqa: E402
import socket  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
from contextlib import contextmanager  # noqa: E402
from pathlib import Path  # noqa: E402

# this folder holds scripts named like the packages (benchmarks/synthesis.py): keep it off
# sys.path so that ``import synthesis`` finds the package
_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:] = [p for p in sys.path if os.path.abspath(p or os.curdir) != _HERE]

STUDY = """
[study]
kind = "grid"
through = "{through}"
[parameters."geometry.suspension.hinge_thickness"]
values = {hinge}
[parameters."geometry.suspension.rail_height"]
values = {rail}
[parameters."synthesis.effort_weight"]
values = {effort}
"""
FULL_GRID = ([45e-6, 49e-6, 53e-6, 57e-6], [0.20e-3, 0.25e-3, 0.30e-3, 0.35e-3], [1e-6, 2e-6])
QUICK_GRID = ([45e-6, 57e-6], [0.25e-3, 0.35e-3], [1e-6, 2e-6])
WARMUP_GRID = ([49e-6], [0.25e-3], [1e-6])
#: Other processes using more than this many cores (on average over a pass) make the machine
#: busy: that round's wall ratio measures the load as much as the executor
BUSY_CORES = 0.1


def _uptime() -> str:
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    except OSError:  # pragma: no cover
        return "uptime unavailable"


def _load() -> float:
    """The 1-minute load average."""
    return os.getloadavg()[0]


def _machine_cpu() -> float:
    """CPU seconds (s) all processes of the machine have used since boot: user, nice, system,
    irq, softirq and steal of ``/proc/stat`` (NaN where there is none)."""
    try:
        with open("/proc/stat") as f:
            fields = f.readline().split()[1:]
        user, nice, system, _idle, _iowait, irq, softirq, steal = (int(x) for x in fields[:8])
        return (user + nice + system + irq + softirq + steal) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError):
        return float("nan")


def _cpu_seconds() -> tuple[float, float]:
    """User + system CPU seconds (s) of this process (the driver) and of its reaped children
    (a LocalCluster's worker processes are reaped when the executor closes)."""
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
def _one_cpu(cpu: int | None):
    """The serial baseline on CPU ``cpu`` (None: unchanged): the placement stage sizes its
    thread pool by the CPUs the process may use, so an unpinned serial run would use both
    cores in its placement tasks and the speedup would not measure the executor."""
    saved = os.sched_getaffinity(0) if cpu is not None and hasattr(os, "sched_getaffinity") else None
    if saved is not None:
        os.sched_setaffinity(0, {sorted(saved)[cpu % len(saved)]})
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


def _study_text(grid: tuple, through: str) -> str:
    hinge, rail, effort = grid
    return STUDY.format(through=through, hinge=hinge, rail=rail, effort=effort)


def _design(args):
    from flexgage.design import load_design, parse_design

    if args.quick:
        sys.path.insert(0, os.path.join(os.path.dirname(_HERE), "tests"))
        from designs import SMALL  # the application tests' coarse design: one home

        return parse_design(SMALL)
    return load_design(args.design)


def one_pass(args) -> int:
    """One executor's pass in this (fresh) process: the study, then its rerun on the full
    cache; prints the pass's figures and writes them to ``args.json``."""
    name = args.one_pass
    serial = name == "serial"
    if name == "process":  # as `flexgage sweep` does: the pool's imports overlap the rest
        from flexgage.study.executors import prestart_pool

        prestart_pool()
    from flexgage.study import parse_study, run_study

    design = _design(args)
    grid = WARMUP_GRID if args.warmup else (QUICK_GRID if args.quick else FULL_GRID)
    study = parse_study(_study_text(grid, args.through), design)
    n, out, w = len(study.points), Path(args.out), 1 if serial else args.workers
    workers = None if serial else args.workers
    m0, load0 = _machine_cpu(), _load()
    with _one_cpu(args.serial_cpu if serial else None):
        t0, c0, f0 = time.perf_counter(), _cpu_seconds(), _forkserver_cpu()
        res = run_study(design, study, out, executor=name, workers=workers, quiet=True)
        c1, pool_cpu = _cpu_seconds(), _forkserver_cpu() - f0
        t1, m1, load1 = time.perf_counter(), _machine_cpu(), _load()
        wall, driver_cpu, reaped_cpu = t1 - _T0, c1[0] - c0[0], c1[1] - c0[1]
        again = run_study(design, study, out, executor=name, workers=workers, quiet=True)
        warm = time.perf_counter() - t1
    if args.warmup:
        print(f"warm-up: {n} variant through {args.through}, serial, {wall:.1f} s (untimed)")
        return 0
    task_s = sum(s["seconds"] for s in res.counts["stages"].values())
    task_cpu = sum(s["cpu_seconds"] for s in res.counts["stages"].values())
    per_worker = sorted(res.counts["worker_cpu_seconds"].values(), reverse=True)
    # serial: the tasks ran in the driver; process: the driver plus the fork server and its
    # workers (all their CPU: tasks, start-up, figures); dask: the driver plus the workers'
    # task CPU (the LocalCluster's worker processes are reaped children)
    if serial:
        cpu = driver_cpu
    elif name == "process" and pool_cpu > 0:
        cpu = driver_cpu + pool_cpu
    else:
        cpu = driver_cpu + task_cpu
    other = (m1 - m0) - (driver_cpu + reaped_cpu + (pool_cpu if name == "process" else 0.0))
    cpus = sorted(os.sched_getaffinity(0))
    where = f" on CPU {cpus[args.serial_cpu % len(cpus)]}" if serial else ""
    print(f"{name}: {res.executor}{where}; load {load0:.2f} -> {load1:.2f}")
    print(f"  wall {wall:8.1f} s from the process start (run_study {t1 - t0:.1f} s; summed task "
          f"time {task_s:.1f} s)  failed variants {len(res.failed)}, internal errors {len(res.errors)}")
    for stage, c in res.counts["stages"].items():
        print(f"  {stage:<10} variants {c['variants']:3d}  tasks {c['tasks']:3d}  computed "
              f"{c['computed']:3d}  reused {c['reused']:3d}  {c['seconds']:7.1f} s")
    eng = res.engine_seconds
    print(f"  executor start-up {res.startup_seconds:.1f} s, engine {eng:.1f} s (the tasks on the "
          f"executor), writing the folder and study.html {t1 - t0 - eng - res.startup_seconds:.1f} s")
    print(f"  executor overhead per variant: {(eng - task_s / w) / n:6.3f} s "
          f"(engine time - task time / workers)")
    if not serial:
        print("\n".join(idle_accounting(res, args.workers)))
    print(f"  CPU time (driver + tasks) {cpu:.1f} s = {cpu / n:.2f} s per variant; "
          f"CPU / wall = {cpu / wall:.2f} cores; driver {driver_cpu:.1f} s; other processes on "
          f"the machine {other:.1f} s ({other / (t1 - t0):.2f} cores)")
    pass_cpu = c1[0] + c1[1] + (f0 + pool_cpu if name == "process" else 0.0)  # since the start
    print(f"  cores the pass did not use: {w * wall - pass_cpu:.1f} core-seconds of {w} x "
          f"{wall:.1f} s ({1 - pass_cpu / (w * wall):.1%}; the pass's whole CPU {pass_cpu:.1f} s"
          f"): on an idle machine, what a better executor could still win at the same CPU")
    print(f"  task CPU {task_cpu:.1f} s, by worker process "
          f"{', '.join(f'{c:.1f}' for c in per_worker)} s; by stage "
          + ", ".join(f"{k} {c['cpu_seconds']:.1f}" for k, c in res.counts["stages"].items())
          + f" s; reaped child processes {reaped_cpu:.1f} s"
          + (f"; fork server + pool workers {pool_cpu:.1f} s (of which not in tasks "
             f"{pool_cpu - task_cpu + _driver_task_cpu(res):.1f} s: the import of the "
             f"stage code, the page's figures)" if name == "process" else ""))
    print(f"  rerun on the full cache: {warm:.1f} s, engine {again.engine_seconds:.1f} s = "
          f"{again.engine_seconds / n:.3f} s per variant ({again.counts['reused']} tasks "
          f"reused, {again.counts['computed']} computed)", flush=True)
    Path(args.json).write_text(json.dumps({
        "wall": wall, "run_wall": t1 - t0, "cpu": cpu, "driver_cpu": driver_cpu,
        "task_cpu": task_cpu,
        "per_worker": per_worker, "pass_cpu": pass_cpu, "other_cpu": other,
        "other_cores": other / (t1 - t0), "load": [load0, load1], "variants": n,
        "stages": {k: c["cpu_seconds"] for k, c in res.counts["stages"].items()}}))
    return 0


def _run_pass(args, name: str, tmp: Path, tag: str, serial_cpu: int = 0,
              warmup: bool = False) -> dict | None:
    """One pass in a fresh process (:func:`one_pass`); its figures, or None if it failed."""
    out, js = tmp / tag, tmp / f"{tag}.json"
    cmd = [sys.executable, os.path.abspath(__file__), "--one-pass", name, "--out", str(out),
           "--json", str(js), "--workers", str(args.workers), "--through", args.through,
           "--serial-cpu", str(serial_cpu)] + (["--quick"] if args.quick else []) \
        + (["--warmup"] if warmup else []) + ([args.design] if args.design else [])
    code = subprocess.run(cmd).returncode
    if code != 0 or warmup:
        return None if code != 0 else {}
    fig = json.loads(js.read_text())
    fig["tables"] = ((out / "study.csv").read_bytes(), (out / "study.parquet").read_bytes())
    return fig


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("design", nargs="?", default=None,
                    help="design file (default: the embedded default design)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--through", default="synthesis", choices=("modes", "placement", "synthesis"))
    ap.add_argument("--quick", action="store_true", help="coarse mesh, 8 variants")
    ap.add_argument("--executors", default="serial,process",
                    help="comma-separated, of serial, process, dask (default: serial,process)")
    ap.add_argument("--repeat", type=int, default=2,
                    help="rounds, interleaved; the median is printed (default: 2)")
    ap.add_argument("--no-warmup", action="store_true", help="skip the untimed warm-up study")
    ap.add_argument("--one-pass", default=None, help=argparse.SUPPRESS)  # internal: one pass
    ap.add_argument("--out", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--json", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--serial-cpu", type=int, default=0, help=argparse.SUPPRESS)
    ap.add_argument("--warmup", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.one_pass:
        return one_pass(args)
    names = args.executors.split(",")
    grid = QUICK_GRID if args.quick else FULL_GRID
    print(f"load before: {_uptime()}")
    print(f"study: {len(grid[0]) * len(grid[1]) * len(grid[2])} variants ({len(grid[0]) * len(grid[1])}"
          f" geometries x {len(grid[2])} effort weights), through {args.through}, "
          f"{'coarse mesh' if args.quick else 'the bundled suspension'}; {args.repeat} round(s), "
          f"each pass in a fresh process", flush=True)
    rounds: list[dict[str, dict]] = []
    with tempfile.TemporaryDirectory() as tmp:
        if not args.no_warmup and _run_pass(args, "serial", Path(tmp), "warmup", warmup=True) is None:
            print("warm-up: the study failed")
            return 1
        for r in range(args.repeat):
            order = names if r % 2 == 0 else names[::-1]
            print(f"\n=== round {r + 1}: {', '.join(order)} ({_uptime()})", flush=True)
            figs: dict[str, dict] = {}
            for name in order:
                fig = _run_pass(args, name, Path(tmp), f"{name}-{r}", serial_cpu=r)
                if fig is None:
                    print(f"{name}: the pass failed")
                    return 1
                figs[name] = fig
            rounds.append(figs)
            if "serial" in figs:
                s = figs["serial"]
                for name, f in figs.items():
                    if name != "serial":
                        busiest = f["per_worker"][0] if f["per_worker"] else 0.0
                        f["speedup"] = s["wall"] / f["wall"]
                        f["run_speedup"] = s["run_wall"] / f["run_wall"]
                        f["estimate"] = s["pass_cpu"] / max(f["pass_cpu"] / args.workers,
                                                            busiest + f["driver_cpu"])
                        others = max(x["other_cores"] for x in (s, f))
                        f["quiet"] = others < BUSY_CORES
                        print(f"round {r + 1}: {name} {f['speedup']:.2f}x wall over serial "
                              f"({s['wall']:.1f} / {f['wall']:.1f} s; run_study alone "
                              f"{f['run_speedup']:.2f}x), {f['estimate']:.2f}x "
                              f"estimated from CPU; task CPU {f['task_cpu'] / s['task_cpu']:.3f} "
                              f"of serial's; other processes {s['other_cpu']:.1f} / "
                              f"{f['other_cpu']:.1f} s of CPU: "
                              + ("quiet machine" if f["quiet"] else
                                 f"BUSY machine (others up to {others:.2f} cores): this wall "
                                 f"ratio measures the load"), flush=True)
    print()
    for name in names:
        if name == "serial" or not all("speedup" in rd.get(name, {}) for rd in rounds):
            continue
        sp = [rd[name]["speedup"] for rd in rounds]
        est = [rd[name]["estimate"] for rd in rounds]
        run = [rd[name]["run_speedup"] for rd in rounds]
        print(f"speedup {name:<8} wall {', '.join(f'{x:.2f}' for x in sp)}x: median "
              f"{statistics.median(sp):.2f}x (run_study alone {', '.join(f'{x:.2f}' for x in run)}x: "
              f"median {statistics.median(run):.2f}x); from CPU times "
              f"{', '.join(f'{x:.2f}' for x in est)}x: median {statistics.median(est):.2f}x")
        quiet = [rd[name]["speedup"] for rd in rounds if rd[name]["quiet"]]
        print(f"  quiet rounds (other processes < {BUSY_CORES} cores): {len(quiet)} of "
              f"{len(rounds)}" + (f", wall median {statistics.median(quiet):.2f}x" if quiet else
                                  ": the wall speedup is not measured"))
    tables = [f["tables"] for rd in rounds for f in rd.values()]
    same = len(set(tables)) == 1
    print(f"tables byte-identical across {len(tables)} passes ({', '.join(names)}): {same}")
    print(f"load after: {_uptime()}")
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
