"""The report's figures drawn in a second process while the design run goes on.

Drawing is a quarter of the CPU time of a cold ``flexgage run`` and needs nothing but the
values of the stages it shows; the run computes on one core for most of its stages (the
placement map alone uses both). So :func:`flexgage.pipeline.run_design` opens a
:class:`Drawer` when the report stage will be computed: one worker process (a fresh interpreter,
so it inherits no threads and no solver state) that imports matplotlib while the
mesh and the modes are computed, and draws the figures of every stage as soon as the stage
has its value -- the mode pictures while the placement map is evaluated, the placement
figures during the synthesis. The report stage (:mod:`flexgage.stages.report`) draws the
first job of the last stage (the synthesis: Bode and sensitivity) itself while the worker
finishes its queue and draws that stage's other jobs (the PES spectrum), then collects the
worker's pictures (:func:`collect`).

Results do not depend on it: a job is a module-level function of picklable arguments
(:class:`Job`), run by the same code in either process, and the report stage draws any job
the worker was not given (or cannot deliver) itself. An exception raised by a job in the
worker is raised again in the run (with the worker's traceback as its cause); only a worker
that died or cannot start makes the run draw in its own process. The worker runs in its
own process group and ignores SIGINT (a Ctrl-C at the terminal stops the run, whose handlers
clean up, :mod:`flexgage.limits`), exits when its pipe closes (the run died) and is
terminated and reaped when the :class:`Drawer` closes, on every exit path: no stray or
zombie process.

``FLEXGAGE_DRAW_WORKER=0`` in the environment (and a system other than POSIX) draws
everything in the run's process.
"""

from __future__ import annotations

import contextlib
import importlib
import logging
import os
import pickle
import queue
import signal
import threading
import traceback
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

__all__ = ["Job", "Drawer", "JobError", "active", "collect", "drawing", "enabled"]

log = logging.getLogger("flexgage")

#: Modules the worker imports before its first job (while the run meshes and solves).
WARM = ("matplotlib.backends.backend_agg", "mpl_toolkits.mplot3d", "flexgage.figures",
        "placement.figures")


@dataclass(frozen=True)
class Job:
    """One drawing job: ``func`` (``"module:function"``) called with ``args``; it returns a
    list of ``(name, png bytes, caption)``. ``id`` names the job within a run."""

    id: str
    func: str
    args: tuple

    def run(self) -> list[tuple[str, bytes, str]]:
        """Run the job in this process."""
        mod, name = self.func.split(":")
        return getattr(importlib.import_module(mod), name)(*self.args)


class JobError(RuntimeError):
    """A drawing job raised in the worker; the message is the worker's traceback."""


def enabled() -> bool:
    """Whether the design run draws in a worker: on POSIX systems (the worker inherits its
    pipes by descriptor and gets its own process group), unless ``FLEXGAGE_DRAW_WORKER`` is
    ``0``."""
    return os.name == "posix" and os.environ.get("FLEXGAGE_DRAW_WORKER", "1").strip() != "0"


def _serve(r_fd: int, w_fd: int, s_fd: int = -1, warm: tuple[str, ...] = WARM) -> None:
    """The worker process's main (started by :class:`Drawer`): jobs from file descriptor
    ``r_fd``, results to ``w_fd``, one byte to ``s_fd`` as each job begins; the modules
    ``warm`` imported first."""
    import sys
    from multiprocessing.connection import Connection

    _worker(Connection(r_fd, writable=False), Connection(w_fd, readable=False), s_fd, warm)
    # no interpreter shutdown (collecting matplotlib's objects takes a few hundred ms, which
    # the run would wait for): the results are sent, nothing else is to be written
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)


def _worker(conn, out, started: int = -1, warm: tuple[str, ...] = WARM) -> None:
    """The worker's loop: receive jobs, send back ``("ok", id, result)`` or
    ``("error", id, traceback text)``, until the pipe closes or ``None`` arrives. Results
    are sent by a thread, so that the worker keeps reading jobs while the run has not yet
    asked for its results (a full pipe in both directions would block both processes).
    Before each job one byte goes to the descriptor ``started`` (if any): the run counts
    the jobs begun (:meth:`Drawer.take_back`); the pipe holds 64 KiB of them, never full."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the run handles Ctrl-C and terminates us
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    outbox: queue.SimpleQueue = queue.SimpleQueue()

    def send() -> None:
        while (msg := outbox.get()) is not None:
            try:
                out.send(msg)
            except (OSError, ValueError):
                return

    sender = threading.Thread(target=send, daemon=True)
    sender.start()
    for mod in warm:
        with contextlib.suppress(Exception):  # a failing import fails again in the job itself
            importlib.import_module(mod)
    while True:
        try:
            job = conn.recv()
        except (EOFError, OSError):
            break
        if job is None:
            break
        if started >= 0:
            with contextlib.suppress(OSError):
                os.write(started, b"j")
        try:
            outbox.put(("ok", job.id, job.run()))
        except Exception:  # sent back and raised again in the run
            outbox.put(("error", job.id, traceback.format_exc()))
    outbox.put(None)
    sender.join()
    out.close()


class Drawer:
    """One drawing worker process: :meth:`submit` jobs (FIFO), :meth:`result` collects them.

    Use as a context manager; :meth:`close` (also on exceptions) terminates and reaps the
    worker. A drawer whose worker cannot be started or has died reports every job as not
    available (:meth:`result` returns None), and the caller draws it itself. ``warm``: the
    modules the worker imports before its first job (default :data:`WARM`, the design run's).
    """

    def __init__(self, warm: tuple[str, ...] = WARM) -> None:
        import json
        import subprocess
        import sys
        from multiprocessing.connection import Connection

        # a plain interpreter, not multiprocessing's spawn: that one re-runs the caller's
        # main script in the child (a user's script calling run_design unguarded by
        # ``if __name__ == "__main__"`` would run twice)
        r_job, w_job = os.pipe()
        r_res, w_res = os.pipe()
        r_st, w_st = os.pipe()  # one byte per job begun by the worker
        os.set_blocking(r_st, False)
        self._started_fd = r_st
        self._n_started = 0
        self._proc: subprocess.Popen | None = None
        self._sent: list[str] = []
        self._done: dict[str, tuple[str, Any]] = {}
        self._collected: set[str] = set()
        self._abandoned = False  # a job was taken back: the worker may still be drawing it
        self._broken = False
        self._stopping = False
        code = ("import json, sys; sys.path[:] = json.loads(sys.argv[1]); "
                "from flexgage.drawing import _serve; _serve(*map(int, sys.argv[2:5]), tuple(json.loads(sys.argv[5])))")
        try:
            self._proc = subprocess.Popen(
                [sys.executable, "-c", code, json.dumps(sys.path), str(r_job), str(w_res), str(w_st), json.dumps(list(warm))],
                pass_fds=(r_job, w_res, w_st), stdin=subprocess.DEVNULL, close_fds=True,
                # its own process group: a Ctrl-C at the terminal reaches the run only (which
                # stops the worker); the same session, so it shares the run's scheduling group
                process_group=0)
        except (OSError, ValueError, subprocess.SubprocessError) as exc:  # draw in the run
            log.debug("drawing worker not started (%s); drawing in-process", exc)
            self._broken = True
        finally:
            os.close(r_job)
            os.close(w_res)
            os.close(w_st)
        self._out = Connection(w_job, readable=False)
        self._in = Connection(r_res, writable=False)
        # jobs are pickled by :meth:`submit` and written by a thread: a job larger than the
        # pipe's buffer (a mode shape) would otherwise stop the run until the worker, busy
        # with its imports or a figure, reads it
        self._outbox: queue.SimpleQueue = queue.SimpleQueue()
        self._sender = threading.Thread(target=self._send, name="flexgage-draw-send", daemon=True)
        if not self._broken:
            self._sender.start()

    def _send(self) -> None:
        # a write into the pipe of a worker that is gone fails with EPIPE, and must not raise
        # SIGPIPE (a library of the run may have set it to its default action: death)
        if hasattr(signal, "pthread_sigmask"):
            signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGPIPE})
        while (data := self._outbox.get()) is not None:
            try:
                self._out.send_bytes(data)
            except (OSError, ValueError):  # the worker is gone: result() sees its pipe close
                return
        if not self._stopping:
            with contextlib.suppress(OSError, ValueError):
                self._out.send_bytes(pickle.dumps(None))  # the worker's "exit"

    @property
    def submitted(self) -> tuple[str, ...]:
        """Ids of the jobs sent to the worker."""
        return tuple(self._sent)

    def submit(self, job: Job) -> None:
        """Send ``job`` to the worker (ignored when the worker is gone or has it already)."""
        if self._broken or job.id in self._sent:
            return
        self._outbox.put(pickle.dumps(job, protocol=pickle.HIGHEST_PROTOCOL))
        self._sent.append(job.id)

    def _begun(self) -> int:
        """How many jobs the worker has begun (it takes them in the order sent)."""
        while self._started_fd >= 0:
            try:
                got = os.read(self._started_fd, 4096)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:
                break
            if not got:  # the worker is gone
                break
            self._n_started += len(got)
        return self._n_started

    def take_back(self, job_id: str) -> bool:
        """Whether the run may draw the submitted job ``job_id`` itself because the worker
        has not begun it (it is still on an earlier job). Then :meth:`result` no longer
        waits for it (returns None), and :meth:`close` stops the worker rather than waiting
        for it."""
        if job_id not in self._sent or job_id in self._collected or self._broken:
            return False
        if self._begun() > self._sent.index(job_id):
            return False
        self._collected.add(job_id)
        self._abandoned = True  # close() then stops the worker instead of waiting for it
        return True

    def result(self, job_id: str) -> list[tuple[str, bytes, str]] | None:
        """The result of a submitted job (waits for it), once; None when the job was not
        submitted, was collected already, or the worker died before delivering it.

        Raises
        ------
        JobError
            The job raised in the worker.
        """
        if job_id not in self._sent or job_id in self._collected:
            return None
        self._collected.add(job_id)
        while job_id not in self._done and not self._broken:
            try:
                status, jid, payload = self._in.recv()
            except (EOFError, OSError) as exc:
                log.debug("drawing worker died (%s); drawing in-process", exc)
                self._broken = True
                break
            self._done[jid] = (status, payload)
        if job_id not in self._done:
            return None
        status, payload = self._done.pop(job_id)
        if status == "error":
            raise JobError(f"drawing {job_id} failed in the drawing worker:\n{payload}")
        return payload

    def close(self, terminate: bool = False) -> None:
        """Stop the worker and reap it: a clean exit when it is idle, else (or with
        ``terminate``, or when a job was taken back) SIGTERM, then SIGKILL."""
        import subprocess

        terminate = terminate or self._abandoned
        self._stopping = terminate or self._broken  # then the sender writes no "exit"
        self._outbox.put(None)  # the sender's end
        proc = self._proc
        if proc is not None:
            if terminate or self._broken:
                proc.terminate()
            try:
                proc.wait(2.0)  # an idle worker exits at once (os._exit)
            except subprocess.TimeoutExpired:
                proc.terminate()
                try:
                    proc.wait(5.0)
                except subprocess.TimeoutExpired:  # pragma: no cover - SIGTERM is not ignored
                    proc.kill()
                    proc.wait()
        if self._sender.is_alive():  # its write ends with the worker (EPIPE)
            self._sender.join(1.0)
        for c in (self._out, self._in):
            with contextlib.suppress(OSError):
                c.close()
        if self._started_fd >= 0:
            with contextlib.suppress(OSError):
                os.close(self._started_fd)
            self._started_fd = -1

    def __enter__(self) -> "Drawer":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close(terminate=exc_type is not None)


_current: list[Drawer | None] = [None]


def active() -> Drawer | None:
    """The drawer of the design run in progress (None outside :func:`drawing`)."""
    return _current[0]


@contextlib.contextmanager
def drawing(on: bool = True, warm: tuple[str, ...] = WARM) -> Iterator[Drawer | None]:
    """A :class:`Drawer` (importing ``warm`` first) for the body, :func:`active` inside it;
    ``on=False`` (or ``FLEXGAGE_DRAW_WORKER=0``) gives None and draws nothing in a worker."""
    if not (on and enabled()) or _current[0] is not None:
        yield None
        return
    with Drawer(warm) as d:
        _current[0] = d
        try:
            yield d
        finally:
            _current[0] = None


def collect(jobs: list[Job], progress: Callable[[int, int], None] | None = None,
            ) -> list[tuple[str, bytes, str]]:
    """The results of ``jobs``, in their order: first the jobs the active drawer was not
    given are drawn here (while the worker finishes its queue), then those it was given but
    has not begun (:meth:`Drawer.take_back`), then the worker's results are collected (a job
    it could not deliver is drawn here too). ``progress(done, total)`` after each job."""
    d = active()
    given = set(d.submitted) if d is not None else set()
    res: dict[int, list[tuple[str, bytes, str]]] = {}
    mine = [i for i, j in enumerate(jobs) if j.id not in given]
    theirs = [i for i, j in enumerate(jobs) if j.id in given]
    n = 0
    for i in mine:
        res[i] = jobs[i].run()
        n += 1
        if progress:
            progress(n, len(jobs))
    # the worker's jobs it has not begun (it is still behind on earlier ones): drawn here
    # rather than waited for
    taken = [i for i in theirs if d.take_back(jobs[i].id)]
    for i in taken + [i for i in theirs if i not in taken]:
        got = None if i in taken else d.result(jobs[i].id)
        res[i] = jobs[i].run() if got is None else got
        n += 1
        if progress:
            progress(n, len(jobs))
    return [item for i in range(len(jobs)) for item in res[i]]
