"""Dask workers' ``MALLOC_TRIM_THRESHOLD_`` does not cost the stage tasks their CPU: the
study's LocalCluster starts its workers without it (and leaves the driver's environment as
it was), and in a worker started with it (a user's ``dask worker``) a task's numpy
temporaries reuse the heap instead of being fresh mappings (minor page faults counted).
The LocalCluster's workers are checked in tests/study/test_study_executors.py, which starts
one cluster for all the tests of its workers."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest


#: a vectorized loop like the placement stage's Newton sweeps: 1 MiB temporaries. Prints
#: the minor page faults before, inside and after :func:`array_heap`.
_LOOP = r"""
import json, resource, numpy as np
from flexgage.study.heap import array_heap

a = np.random.default_rng(0).random((256, 512))  # 1 MiB
def faults(n=100):
    f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    s = 0.0
    for _ in range(n):
        b = a * 2.0 + 1.0
        s += float((b * b).sum())
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0
faults(5)
before = faults()
with array_heap() as changed:
    faults(5)
    inside = faults()
after = faults()
print(json.dumps({"before": before, "inside": inside, "after": after, "changed": changed}))
"""


def _loop(env_trim: str | None) -> dict:
    env = {k: v for k, v in os.environ.items() if not k.startswith("MALLOC_")}
    if env_trim is not None:
        env["MALLOC_TRIM_THRESHOLD_"] = env_trim
    r = subprocess.run([sys.executable, "-c", _LOOP], env=env, capture_output=True, text=True,
                       timeout=120, check=True)
    return json.loads(r.stdout.strip().splitlines()[-1])


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's allocator")
def test_array_heap_reuses_memory_in_a_worker_started_with_dasks_trim_threshold():
    """With ``MALLOC_TRIM_THRESHOLD_=65536`` (what Dask's nanny sets) each 1 MiB temporary
    is a fresh mapping: ~256 faults per array, 2 arrays per iteration. Inside the block the
    heap is reused; after it the worker's own setting is back."""
    r = _loop("65536")
    assert r["changed"] is True
    assert r["before"] > 100 * 256, r  # 100 iterations x >= 1 fresh MiB (measured ~51 000)
    assert r["inside"] < r["before"] / 10, r
    assert r["after"] > 100 * 256, r  # restored: Dask's memory policy between tasks


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's allocator")
def test_array_heap_leaves_a_default_process_alone():
    r = _loop(None)
    assert r["changed"] is False
    assert r["before"] < 100 * 256 / 10, r  # glibc's dynamic threshold: the heap is reused


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's allocator")
def test_array_heap_ignores_a_variable_set_after_start():
    """A nanny started in this process (a LocalCluster of the user's own) writes
    ``MALLOC_TRIM_THRESHOLD_`` into ``os.environ``; glibc never read it here, so the
    allocator is left alone (fixing thresholds would switch off the dynamic one for good)."""
    code = ("import os, json; os.environ['MALLOC_TRIM_THRESHOLD_'] = '65536'\n" + _LOOP)
    env = {k: v for k, v in os.environ.items() if not k.startswith("MALLOC_")}
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                       timeout=120, check=True)
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out["changed"] is False
    assert out["after"] < 100 * 256 / 10, out
