"""SIGTERM stops a command promptly even inside a long call into compiled code.

CPython's C-level handler only sets a flag; the Python handler that raises ``Terminated``
runs at the main thread's next bytecode — after the compiled call returns (``flexgage synth
--microactuator chen9.2`` sat 42 s in one ``numpy.linalg.solve`` after SIGTERM). The watcher
of :func:`flexgage.limits.guarded` ends such a process :data:`TERM_GRACE_S` seconds after the
signal with status 143 and says so; a command that gets back to Python in time still exits
through ``Terminated`` (its cleanup runs)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from flexgage.limits import TERM_GRACE_S

ROOT = Path(__file__).resolve().parents[2]

# one LAPACK call of ~10-40 s (dgeev of a 3000 x 3000 matrix, one BLAS thread): no bytecode
# boundary until it returns; numpy releases the GIL inside it, so the watcher can run
LONG_C_CALL = """
import os, sys
os.environ["OPENBLAS_NUM_THREADS"] = "1"
import numpy as np
from flexgage.limits import guarded, Terminated
a = np.random.default_rng(0).standard_normal((3000, 3000))
try:
    with guarded():
        print("ready", flush=True)
        np.linalg.eigvals(a)
        print("returned", flush=True)
except Terminated:
    print("terminated", flush=True)
    sys.exit(143)
"""

PYTHON_LOOP = """
import sys, time
from flexgage.limits import guarded, Terminated
try:
    with guarded():
        print("ready", flush=True)
        while True:
            time.sleep(0.01)
except Terminated:
    print("terminated", flush=True)
    sys.exit(143)
"""


def _term_after_ready(code: str) -> tuple[int, float, str, str]:
    env = dict(os.environ, PYTHONPATH=str(ROOT), OPENBLAS_NUM_THREADS="1")
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, env=env)
    assert p.stdout.readline().strip() == "ready"
    time.sleep(0.3)
    t0 = time.monotonic()
    p.send_signal(signal.SIGTERM)
    try:
        out, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
    return p.returncode, time.monotonic() - t0, out, err


def test_rel_sigterm_inside_a_long_compiled_call_exits_promptly():
    rc, dt, out, err = _term_after_ready(LONG_C_CALL)
    assert rc == 143, (rc, out, err)
    assert "returned" not in out and "terminated" not in out  # forced: the call never returned
    assert "terminated by SIGTERM (forced after" in err
    assert dt < TERM_GRACE_S + 3.0, dt


def test_rel_sigterm_in_python_code_raises_terminated():
    rc, dt, out, err = _term_after_ready(PYTHON_LOOP)
    assert rc == 143 and "terminated" in out and "forced" not in err, (rc, out, err)
    assert dt < TERM_GRACE_S
