"""Where a study's tasks run: in the driver (``serial``), in a process pool on this machine
(``process``) or on a Dask cluster (``dask``).

All three have the same two operations -- :meth:`Executor.submit` a picklable function call
under a key, and :meth:`Executor.wait_first` -- so the study engine does not know which one
it drives (a process pool also lets the driver run held first-stage tasks while its workers
start: :meth:`Executor.warming`, :meth:`Executor.take_back`). Every task runs with one
BLAS/OpenMP thread (threadpoolctl, in the task itself, so that the serial executor computes
bit-for-bit what a worker computes) and with its progress output silenced; the driver draws
the one progress bar of the study.

``dask`` needs the optional extra ``flexgage[dask]`` (``dask.distributed``); it is imported
here only, when a Dask executor is made. Without ``scheduler`` a ``LocalCluster`` of
``workers`` single-threaded worker processes is started; with it (``tcp://host:8786``) the
study runs on that cluster, whose workers must import the same flexgage (the task checks
the code fingerprint) and see the same cache folder (a shared file system on a cluster);
started with ``--preload flexgage.study.dask_preload`` they import the stage code when they
start, once for all the studies they serve.
"""

from __future__ import annotations

import concurrent.futures as cf
import ctypes
import logging
import multiprocessing
import os
import signal
import sys
import threading
from collections.abc import Callable
from typing import Any

from ..errors import DesignError

__all__ = ["Executor", "make_executor", "EXECUTORS", "one_thread", "prestart_pool"]

EXECUTORS = ("serial", "process", "dask")


def one_thread():
    """Context manager limiting BLAS/OpenMP pools to one thread (threadpoolctl)."""
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=1)


def _init_worker(counter: Any = None, pin: bool = True) -> None:
    """Process-pool initializer: end this worker when the driver dies (Linux
    ``PR_SET_PDEATHSIG``), so that a killed study leaves no orphan computing; ignore
    Ctrl-C (the driver handles it and shuts the pool down); bind the worker to one CPU of
    those the driver may use (worker i to the i-th, round robin), so that libraries sizing
    their thread pools by the CPUs they may use (the placement map) run one thread per
    worker instead of oversubscribing the cores (``pin``; ``counter`` numbers the
    workers)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    i = 0
    if counter is not None:
        with counter.get_lock():
            i = counter.value
            counter.value += 1
    if pin and counter is not None and hasattr(os, "sched_setaffinity"):
        cpus = sorted(os.sched_getaffinity(0))
        try:
            os.sched_setaffinity(0, {cpus[i % len(cpus)]})
        except OSError:  # pragma: no cover - a restricted container
            pass
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL("libc.so.6", use_errno=True)
            libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG = 1
        except OSError:  # pragma: no cover - no libc
            pass
    os.environ.setdefault("OMP_NUM_THREADS", "1")


class _Deferred(cf.Future):
    """A future whose call runs in the driver when first waited for."""

    def __init__(self, fn: Callable[..., Any], args: tuple) -> None:
        super().__init__()
        self._call = (fn, args)

    def run(self) -> None:
        fn, args = self._call
        try:
            self.set_result(fn(*args))
        except Exception as exc:  # noqa: BLE001 - handed to the caller via the future
            self.set_exception(exc)


class Executor:
    """Base class: runs calls in the driver, one after the other."""

    name = "serial"

    def __init__(self, workers: int = 1) -> None:
        self.workers = workers

    def submit(self, fn: Callable[..., Any], *args: Any, key: str) -> Any:
        """Schedule ``fn(*args)``; returns a future. (The serial executor runs the call
        when :meth:`wait_first` asks for it, one at a time, in submission order.)"""
        return _Deferred(fn, args)

    def wait_first(self, futures: list[Any]) -> tuple[list[Any], list[Any]]:
        """Wait until at least one of ``futures`` is done: (done, not done)."""
        done = [f for f in futures if f.done()]
        if not done:
            futures[0].run()
            done = [futures[0]]
        return done, [f for f in futures if f not in done]

    @staticmethod
    def result(fut: Any) -> Any:
        return fut.result()

    def warming(self) -> bool:
        """True while no worker has started yet (the driver may run queued tasks itself:
        :meth:`take_back`)."""
        return False

    def take_back(self, fut: Any) -> bool:
        """Withdraw a submitted call that no worker has taken (True: the caller runs it)."""
        return False

    def describe(self) -> str:
        return "serial (in the driver)"

    def close(self) -> None:
        pass

    def abort(self) -> None:
        """Stop at once (Ctrl-C, an error in the driver): running tasks are killed; what
        they had not stored is simply missing from the cache."""
        self.close()

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, exc_type: Any, *exc: Any) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()


#: Imported once by the fork server, so that its workers start with what the stage tasks
#: import (2.5 s of CPU per worker otherwise, on its first task) -- the last two lines: what
#: the first mesh, modes, placement and synthesis task and a figure of the page import on
#: demand (measured: 0.7 s of CPU per worker at load 7, and numba for the placement kernel,
#: 0.9 s). Imports only: the fork server computes nothing (no OpenMP pool; numba compiles or
#: loads its cached kernels on their first call, in the worker). A missing optional module
#: is skipped.
_PRELOAD = ("flexgage.study.tasks", "flexgage.pipeline", "flexgage.stages", "meshes.read",
            "meshes.suspension_gmsh", "fem.modal_analysis", "fem.file_model", "fem.factor",
            "placement.run", "placement.lqg", "synthesis", "synthesis.plant", "synthesis.lqg",
            "gmsh", "threadpoolctl", "pypardiso", "pyarrow.parquet", "meshio", "placement.report",
            "synthesis.hdd.drive", "synthesis.hdd.ieej", "flexgage.study.report",
            "placement._lqg_kernel")


def _pool_context() -> Any:
    """The multiprocessing context of the pool: ``forkserver`` where there is one (Linux).

    Not ``fork``: a driver that has computed anything before the study (a design run, a
    notebook, the serial study of a benchmark) holds running OpenMP thread pools, and a
    forked child of a process whose GNU OpenMP pool has started deadlocks in its first
    parallel region (CHOLMOD's supernodal factorization in the modes stage: measured, the
    workers hung for good). The fork server is a fresh process that has imported the stage
    code once (:data:`_PRELOAD`) and computed nothing; workers forked from it start in
    milliseconds, clean. It exits when the driver dies, and the workers with it
    (``PR_SET_PDEATHSIG`` in :func:`_init_worker`)."""
    if "forkserver" in multiprocessing.get_all_start_methods():
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(list(_PRELOAD))
        return ctx
    return multiprocessing.get_context("spawn")  # pragma: no cover - not POSIX


def prestart_pool() -> None:
    """Start the process pool's fork server now (it imports the stage code, about 2.5 s of
    CPU, in its own process), so that the import overlaps what the driver does before the
    study runs -- reading and checking the study file (``flexgage sweep``). The pool made
    later uses this server; without the call it starts on the first task."""
    ctx = _pool_context()
    if ctx.get_start_method() == "forkserver":
        from multiprocessing import forkserver

        forkserver.ensure_running()


class ProcessExecutor(Executor):
    """A :class:`concurrent.futures.ProcessPoolExecutor` of ``workers`` processes."""

    name = "process"

    def __init__(self, workers: int) -> None:
        super().__init__(workers)
        ctx = _pool_context()
        pin = workers <= _cpus()  # more workers than CPUs: leave the scheduling to the OS
        self.pool = cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx,
                                           initializer=_init_worker,
                                           initargs=(ctx.Value("i", 0), pin))
        # The first worker is forked once the fork server has imported the stage code (2-4 s):
        # pool.submit blocks until then. A thread waits for it; calls submitted meanwhile are
        # held here, and the driver may take them back and run them itself (Engine).
        self._lock = threading.Lock()
        self._held: dict[cf.Future, tuple[Callable[..., Any], tuple]] = {}
        self._up = threading.Event()
        threading.Thread(target=self._start, name="flexgage-pool-start", daemon=True).start()

    def _start(self) -> None:
        try:
            self.pool.submit(int).result()  # a worker has started and run a call
        except BaseException:  # noqa: BLE001 - a broken pool: the held calls fail there
            pass
        with self._lock:
            self._up.set()
            held, self._held = self._held, {}
        for f, (fn, args) in held.items():
            self._forward(f, fn, args)

    def _forward(self, f: cf.Future, fn: Callable[..., Any], args: tuple) -> None:
        try:
            pf = self.pool.submit(fn, *args)
        except Exception as exc:  # noqa: BLE001 - a shut-down or broken pool, to the caller
            f.set_exception(exc)
            return
        pf.add_done_callback(lambda pf: _copy_outcome(pf, f))

    def submit(self, fn: Callable[..., Any], *args: Any, key: str) -> Any:
        with self._lock:
            if not self._up.is_set():
                f: cf.Future = cf.Future()
                self._held[f] = (fn, args)
                return f
        return self.pool.submit(fn, *args)

    def warming(self) -> bool:
        """No worker has started: the fork server is still importing the stage code."""
        return not self._up.is_set()

    def take_back(self, fut: Any) -> bool:
        with self._lock:
            return self._held.pop(fut, None) is not None

    def wait_first(self, futures: list[Any]) -> tuple[list[Any], list[Any]]:
        done, rest = cf.wait(futures, return_when=cf.FIRST_COMPLETED)
        return list(done), list(rest)

    def describe(self) -> str:
        return f"process pool, {self.workers} worker{'s' if self.workers != 1 else ''}"

    def _drop_held(self) -> None:
        with self._lock:
            self._up.set()
            held, self._held = self._held, {}
        for f in held:
            f.cancel()

    def close(self) -> None:
        self._drop_held()
        self.pool.shutdown(wait=True, cancel_futures=True)

    def abort(self) -> None:
        self._drop_held()
        procs = list(getattr(self.pool, "_processes", {}).values())  # no public API for this
        self.pool.shutdown(wait=False, cancel_futures=True)
        for p in procs:
            p.kill()
        for p in procs:
            p.join(timeout=10)


class DaskExecutor(Executor):
    """A ``dask.distributed`` client: of a new ``LocalCluster`` or of ``scheduler``."""

    name = "dask"

    def __init__(self, workers: int, scheduler: str | None) -> None:
        super().__init__(workers)
        try:
            import distributed
        except ImportError:
            raise DesignError("--executor dask needs dask.distributed: "
                              "pip install 'flexgage[dask]'") from None
        self._distributed = distributed
        self.cluster = None
        if scheduler:
            try:
                self.client = distributed.Client(scheduler, timeout="20s")
            except OSError as exc:
                raise DesignError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
        else:
            self.cluster = _local_cluster(distributed, workers)
            self.client = distributed.Client(self.cluster)
            if workers <= _cpus():  # as the pool: one CPU per worker, else the OS schedules
                self.client.register_plugin(_pin_plugin(distributed), name="flexgage-pin")
        self.scheduler = scheduler or self.cluster.scheduler_address
        self.workers = len(self.client.scheduler_info().get("workers", {})) or workers

    def submit(self, fn: Callable[..., Any], *args: Any, key: str) -> Any:
        # The stage's content hash is the task key: the scheduler itself deduplicates
        # identical tasks, within a study and across clients.
        return self.client.submit(fn, *args, key=key, pure=False, retries=0)

    def wait_first(self, futures: list[Any]) -> tuple[list[Any], list[Any]]:
        done, rest = self._distributed.wait(futures, return_when="FIRST_COMPLETED")
        return list(done), list(rest)

    def describe(self) -> str:
        where = f"scheduler {self.scheduler}" if self.cluster is None else "LocalCluster"
        return f"dask, {where}, {self.workers} worker{'s' if self.workers != 1 else ''}"

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()

    def abort(self) -> None:
        # closing the client releases its futures: the scheduler forgets the tasks (a
        # LocalCluster is shut down with it)
        self.close()


def _local_cluster(distributed: Any, workers: int) -> Any:
    """A ``LocalCluster`` of ``workers`` single-threaded worker processes, without
    Dask's ``MALLOC_TRIM_THRESHOLD_`` and without leaking its worker environment into the
    driver.

    Dask's nanny sets ``MALLOC_TRIM_THRESHOLD_=65536`` (and ``OMP_NUM_THREADS=1`` etc.,
    ``distributed.nanny.pre-spawn-environ``) in the environment of the *process that starts
    the workers* -- for a ``LocalCluster``, the driver -- before spawning them. The trim
    threshold fixes glibc's mmap threshold at 128 kiB: every numpy temporary is a fresh
    mapping the kernel zeroes, and the stage tasks took 2-3 times their CPU
    (:mod:`flexgage.study.heap`). The study's own cluster does not set it; the driver's
    environment is restored once the workers run, so that what the driver starts later (a
    process pool, ``ccx``) does not inherit ``OMP_NUM_THREADS=1`` and the rest.
    No dashboard; the scheduler's HTTP server (health routes) on a free port, not on 8787,
    which another cluster on the machine may hold (a warning otherwise). Its workers do not
    preload the stage code (:mod:`flexgage.study.dask_preload`): they import it in their first
    tasks, in parallel, as they would while starting -- no wall time to win for a cluster that
    lives for one study (by this reasoning; not measured on an idle machine), while the start
    of every test's cluster would wait for it (measured: two LocalCluster tests 19-37 s each
    with the preload against 2.5-8 s without, load 8-10).
    """
    import dask

    saved = dict(os.environ)
    try:
        with dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}):
            return distributed.LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                scheduler_kwargs={"dashboard_address": ":0"}, silence_logs=logging.ERROR)
    finally:
        for k in set(os.environ) - set(saved):
            del os.environ[k]
        for k, v in saved.items():
            if os.environ.get(k) != v:
                os.environ[k] = v


def _pin_threads(index: int) -> None:
    """Bind every thread of this process to the ``index``-th CPU (round robin) of those it
    may use: the placement stage sizes its thread pool by the CPUs the calling thread may
    use, and would otherwise run a thread per core in each single-threaded worker."""
    cpus = sorted(os.sched_getaffinity(0))
    cpu = {cpus[index % len(cpus)]}
    for tid in os.listdir("/proc/self/task"):
        try:
            os.sched_setaffinity(int(tid), cpu)
        except OSError:  # pragma: no cover - a thread that ended, a restricted container
            pass


def _pin_plugin(distributed: Any) -> Any:
    """A worker plugin binding each worker of a ``LocalCluster`` (named 0, 1, ...) to one
    CPU (:func:`_pin_threads`). Only for the cluster the study starts itself: the workers of
    a user's scheduler are left as the user started them."""

    class PinToOneCPU(distributed.WorkerPlugin):
        def setup(self, worker: Any) -> None:
            if hasattr(os, "sched_setaffinity") and os.path.isdir("/proc/self/task"):
                try:
                    index = int(worker.name)
                except (TypeError, ValueError):
                    return
                _pin_threads(index)

    return PinToOneCPU()


def _copy_outcome(src: cf.Future, dst: cf.Future) -> None:
    """The outcome of the pool's future ``src`` into the held future ``dst``."""
    if src.cancelled():
        dst.cancel()
    elif src.exception() is not None:
        dst.set_exception(src.exception())
    else:
        dst.set_result(src.result())


def _cpus() -> int:
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1  # pragma: no cover - not Linux


def make_executor(name: str, workers: int | None = None, scheduler: str | None = None) -> Executor:
    """The executor ``name`` (one of :data:`EXECUTORS`).

    ``workers`` defaults to the CPUs available to this process; ``scheduler`` is only for
    ``dask``.
    """
    if name not in EXECUTORS:
        raise DesignError(f"--executor {name!r}: allowed are {', '.join(EXECUTORS)}")
    if scheduler and name != "dask":
        raise DesignError("--scheduler needs --executor dask")
    if workers is not None and workers < 1:
        raise DesignError(f"--workers {workers}: must be >= 1")
    n = workers or _cpus()
    if name == "serial":
        return Executor(1)
    if name == "process":
        return ProcessExecutor(n)
    return DaskExecutor(n, scheduler)
