"""A full disk leaves nothing partial behind and the message names the file.

Uses a small tmpfs (needs root: ``mount -t tmpfs``); skipped with the reason elsewhere.
"""

from __future__ import annotations

import errno
import os
import subprocess

import numpy as np
import pytest
from rel_helpers import SMALL, cli, one_line_error

from flexgage.cache import Cache
from flexgage.outputs import ResultsFolder
from meshes.files import atomic_write


@pytest.fixture
def small_disk(tmp_path):
    """A 256 KiB tmpfs mounted at ``tmp_path / "disk"``."""
    mnt = tmp_path / "disk"
    mnt.mkdir()
    if os.geteuid() != 0:
        pytest.skip("disk-full cases need root to mount a small tmpfs (mount -t tmpfs)")
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", str(mnt)],
                       capture_output=True, text=True, check=False)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {r.stderr.strip() or r.returncode}")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], check=False)


def _big(path) -> None:
    with open(path, "wb") as f:
        np.save(f, np.zeros(100_000))  # 800 kB: more than the disk holds


def test_rel_disk_full_cache_entry(small_disk):
    c = Cache(small_disk / "cache")
    with pytest.raises(OSError) as e:
        c.put("modes", "ab" * 32, lambda d: _big(d / "modal.npy"))
    assert e.value.errno == errno.ENOSPC and "modes-abababab" in str(e.value)
    assert list((small_disk / "cache").iterdir()) == []  # no half entry, no temp folder


def test_rel_disk_full_results_and_atomic_writer(small_disk):
    out = small_disk / "res"
    with ResultsFolder(out) as rf:
        rf.write_text("report.html", "<p>ok</p>")
        rf.commit()
    before = sorted(p.name for p in out.iterdir())
    with pytest.raises(OSError) as e, ResultsFolder(out) as rf:
        rf.write_text("report.html", "<p>new</p>")
        rf.write_bytes("figures/big.png", bytes(800_000))
        rf.commit()
    assert e.value.errno == errno.ENOSPC and str(out / "figures/big.png") in str(e.value)
    assert sorted(p.name for p in out.iterdir()) == before
    assert (out / "report.html").read_text() == "<p>ok</p>"
    with pytest.raises(OSError) as e:
        atomic_write(small_disk / "modal.npy", _big)
    assert e.value.errno == errno.ENOSPC and str(small_disk / "modal.npy") in str(e.value)
    assert sorted(p.name for p in small_disk.iterdir()) == ["res"]


def test_rel_disk_full_design_run(small_disk, tmp_path, capsys):
    """``flexgage run --stage mesh`` onto a full disk: one line naming the file, exit 2, no
    results folder and no temporary folder."""
    design = tmp_path / "small.toml"
    design.write_text(SMALL)
    code, _, err = cli(["run", design, "--stage", "mesh", "--out", small_disk / "res"], capsys)
    line = one_line_error(code, err, "No space left on device", str(small_disk / "res"))
    assert ".tmp" not in line  # the file the user knows, not a temporary name
    left = [p for p in small_disk.rglob("*") if ".tmp-" in p.name or ".trash-" in p.name]
    assert left == []
    assert not (small_disk / "res" / "manifest.json").exists()
