"""Cache entries are verified before use; writers are atomic and safe side by side.

Issue 15: an edited ``modes.json`` frequency, an edited best gage, a PNG replaced by
garbage were served; a removed key gave a traceback. Here each kind of cached file is
corrupted and must be a miss with one line naming it, never served and never a traceback.
"""

from __future__ import annotations

import json
import logging
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from flexgage.cache import Cache, cache_root
from flexgage.tempnames import leftover_is_dead

KEY = "3f" * 32


def _writer(d: Path) -> None:
    """One file of every kind a stage stores."""
    with open(d / "modal.npz", "wb") as f:
        np.savez(f, omega=np.array([1.0, 2.0]))
    (d / "modes.json").write_text(json.dumps({"frequencies_hz": [2591.9, 4555.6]}))
    (d / "placement.csv").write_text("element,cost\n1076,1e-19\n")
    (d / "figs").mkdir()
    (d / "figs" / "modes.png").write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(200))


def _edit_json(p: Path) -> None:
    p.write_text(p.read_text().replace("2591.9", "9999"))


def _edit_csv(p: Path) -> None:
    p.write_text(p.read_text().replace("1076", "7"))


def _garbage(p: Path) -> None:
    p.write_bytes(os.urandom(p.stat().st_size))


def _truncate(p: Path) -> None:
    p.write_bytes(p.read_bytes()[:10])


CORRUPTIONS = [
    ("modes.json", _edit_json, "modes.json changed since it was written"),
    ("placement.csv", _edit_csv, "placement.csv changed since it was written"),
    ("figs/modes.png", _garbage, "figs/modes.png changed since it was written"),
    ("modal.npz", _truncate, "modal.npz changed since it was written"),
    ("modes.json", lambda p: p.unlink(), "modes.json is missing"),
    ("extra.json", lambda p: p.write_text("{}"), "extra.json was not written with the entry"),
    ("modes.json", lambda p: (p.unlink(), p.symlink_to("/etc/hostname")),
     "modes.json is a symbolic link"),
    ("entry.json", lambda p: p.unlink(), "entry.json is missing"),
    ("entry.json", lambda p: p.write_text("{not json"), "entry.json is unreadable"),
    ("entry.json", lambda p: p.write_text(json.dumps(
        {k: v for k, v in json.loads(p.read_text()).items() if k != "key"})),
     "entry.json lacks its key"),
    ("entry.json", lambda p: p.write_text(json.dumps(
        {**json.loads(p.read_text()), "key": "00" * 32})), "it holds another key"),
]


@pytest.mark.parametrize("name, corrupt, reason", CORRUPTIONS,
                         ids=[f"{c[0]}:{c[2].split()[-1]}" for c in CORRUPTIONS])
def test_rel_corrupted_entry_is_a_miss_with_one_line(tmp_path, caplog, name, corrupt, reason):
    c = Cache(tmp_path / "cache")
    entry = c.put("modes", KEY, _writer)
    assert c.get("modes", KEY) == entry
    corrupt(entry / name)
    with caplog.at_level(logging.WARNING, logger="flexgage.cache"):
        assert c.get("modes", KEY) is None
        assert c.fetch("modes", KEY, lambda d: pytest.fail("served a corrupted entry")) is None
    assert c.last_miss == reason or c.last_miss.startswith(reason)
    lines = [r.getMessage() for r in caplog.records]
    assert lines and all("\n" not in ln and reason in ln and "recomputing" in ln for ln in lines)
    # the next put replaces the bad entry (moved aside first), and it is served again
    again = c.put("modes", KEY, _writer)
    assert again == entry and c.get("modes", KEY) == entry and c.last_miss is None
    assert [p.name for p in c.root.iterdir()] == [entry.name]


def test_rel_unreadable_cached_file_is_a_miss(tmp_path):
    """A cached file that cannot be read (here: replaced by a folder) is a miss."""
    c = Cache(tmp_path)
    e = c.put("mesh", KEY, _writer)
    (e / "modes.json").unlink()
    (e / "modes.json").mkdir()
    assert c.get("mesh", KEY) is None and "modes.json" in c.last_miss


def test_rel_cache_root_override_and_environment(tmp_path, monkeypatch):
    monkeypatch.delenv("FLEXGAGE_CACHE", raising=False)
    assert cache_root(tmp_path / "res") == tmp_path / "res" / ".flexgage-cache"
    monkeypatch.setenv("FLEXGAGE_CACHE", str(tmp_path / "shared"))
    assert cache_root(tmp_path / "res") == tmp_path / "shared"
    assert cache_root(tmp_path / "res", tmp_path / "cli") == tmp_path / "cli"


def test_rel_temp_names_are_unique_and_dead_ones_pruned(tmp_path):
    c = Cache(tmp_path)
    seen = []
    c.put("modes", KEY, lambda d: seen.append(d.name) or (d / "a").write_text("1"))
    c.put("mesh", KEY, lambda d: seen.append(d.name) or (d / "a").write_text("1"))
    host_pid = f"-{os.getpid()}-"
    assert len(set(seen)) == 2 and all(".tmp-" in s and host_pid in s for s in seen)
    # leftovers: a dead local writer (old and new naming), a live one, a foreign host's
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], check=False,
                          capture_output=True, text=True).stdout.strip()
    from flexgage.tempnames import HOST as _HOST

    names = [f".modes-x.tmp-{dead}", f".modes-x.tmp-{_HOST}-{dead}-abc",
             f".modes-x.tmp-{_HOST}-{os.getpid()}-live", ".modes-x.tmp-otherhost-1-abc"]
    for n in names:
        (tmp_path / n).mkdir()
    old = time.time() - 2 * 24 * 3600
    os.utime(tmp_path / names[3], (old, old))
    assert [leftover_is_dead(tmp_path / n) for n in names] == [True, True, False, True]
    removed = {p.name for p in c.prune()}
    assert removed == {names[0], names[1], names[3]}
    assert (tmp_path / names[2]).is_dir()


def test_rel_prune_and_info(tmp_path):
    c = Cache(tmp_path)
    for i in range(4):
        c.put("modes", f"{i:02d}" * 32, lambda d: (d / "a.json").write_text("x" * 1000))
        os.utime(c._dir("modes", f"{i:02d}" * 32) / "entry.json", (1000.0 + i, 1000.0 + i))
    bad = c.put("mesh", KEY, _writer)
    (bad / "modes.json").write_text("{}")
    info = c.info()
    assert info["entries"] == 5 and info["stages"]["modes"]["entries"] == 4
    assert info["invalid"] == [{"entry": bad.name, "problem": "modes.json changed since it was written"}]
    assert c.prune(dry_run=True) == [bad] and bad.is_dir()
    assert c.prune() == [bad] and not bad.exists()  # by default only broken entries go
    removed = c.prune(keep=2)
    assert sorted(p.name for p in removed) == sorted(c._dir("modes", f"{i:02d}" * 32).name
                                                     for i in (0, 1))
    assert len(c.prune(max_bytes=1500)) == 1 and len(c.entries()) == 1
    assert len(c.prune(everything=True)) == 1 and c.entries() == []
    with pytest.raises(ValueError, match="keep must be >= 0"):
        c.prune(keep=-1)


def test_rel_prune_never_touches_folders_it_did_not_create(tmp_path, capsys):
    """``--cache`` (or $FLEXGAGE_CACHE) pointed at a user's folder: ``prune --all`` removed every
    folder there as an "invalid entry" (no entry.json). Only folders named like entries
    (``STAGE-<20 hex>``) are entries; a torn one of those is still removed."""
    from rel_helpers import cli

    home = tmp_path / "home"
    (home / "photos").mkdir(parents=True)
    (home / "photos" / "a.jpg").write_bytes(b"jpg")
    (home / "src-code").mkdir()
    (home / "notes.txt").write_text("mine")
    c = Cache(home)
    entry = c.put("modes", KEY, _writer)
    torn = home / f"mesh-{'ab' * 10}"
    torn.mkdir()
    assert [e.path for e in c.entries()] == [torn, entry]
    c.close()  # its lease on the entry it wrote would keep it (in use)
    assert cli(["cache", "prune", "--cache", home, "--all"], capsys)[0] == 0
    assert sorted(p.name for p in home.iterdir()) == ["notes.txt", "photos", "src-code"]
    assert (home / "photos" / "a.jpg").read_bytes() == b"jpg"


def test_rel_prune_keeps_entries_in_use(tmp_path):
    """A run (another Cache) holding an entry keeps it through a prune; once the run has
    ended, the prune removes it. The pruner's own leases do not keep its entries."""
    run, pruner = Cache(tmp_path), Cache(tmp_path)
    e = run.put("modes", KEY, _writer)
    other = pruner.put("mesh", KEY, _writer)
    assert pruner.prune(everything=True) == [other] and pruner.in_use == [e]
    assert e.is_dir() and run.fetch("modes", KEY, lambda d: (d / "modes.json").read_text())
    assert pruner.prune(everything=True, dry_run=True) == [e]  # a dry run lists it
    run.close()
    assert pruner.prune(everything=True) == [e] and pruner.in_use == [] and not e.exists()


def test_rel_dropped_cache_releases_its_leases(tmp_path):
    """A Cache that goes out of scope (a study worker's per-task cache) holds no descriptor
    and no lock any more: 300 tasks do not exhaust the process's files."""
    def task(i: int) -> None:
        c = Cache(tmp_path)
        c.put("modes", f"{i % 7:02d}" * 32, lambda d: (d / "a.json").write_text("{}"))
        assert c.get("modes", f"{i % 7:02d}" * 32)

    before = len(os.listdir("/proc/self/fd"))
    for i in range(300):
        task(i)
    assert len(os.listdir("/proc/self/fd")) <= before + 2
    pruner = Cache(tmp_path)
    assert len(pruner.prune(everything=True)) == 7 and pruner.in_use == []


def test_rel_filesystem_without_locks(tmp_path, monkeypatch):
    """A shared filesystem without flock (ENOLCK): entries are served and pruned as before
    the leases, never all misses."""
    import errno
    import fcntl

    def no_locks(fd, op):
        raise OSError(errno.ENOLCK, "No locks available")

    monkeypatch.setattr(fcntl, "flock", no_locks)
    c = Cache(tmp_path)
    e = c.put("modes", KEY, _writer)
    assert c.get("modes", KEY) == e and Cache(tmp_path).get("modes", KEY) == e
    assert Cache(tmp_path).prune(everything=True) == [e] and not e.exists()


def test_rel_entry_being_pruned_is_a_miss(tmp_path, caplog):
    """While a prune holds an entry (exclusive lock), a reader gets a miss, not a torn
    entry; a file vanishing during the load is a miss as well."""
    import fcntl

    c = Cache(tmp_path)
    e = c.put("modes", KEY, _writer)
    c.close()
    fd = os.open(e / "entry.json", os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        with caplog.at_level(logging.WARNING, logger="flexgage.cache"):
            assert Cache(tmp_path).get("modes", KEY) is None
        assert "being removed by a cache prune" in caplog.text
    finally:
        os.close(fd)

    def vanish(d: Path) -> str:
        (d / "modes.json").unlink()  # what a prune by an older flexgage (or rm) does
        return (d / "modes.json").read_text()

    c2 = Cache(tmp_path)
    assert c2.fetch("modes", KEY, vanish) is None and "vanished" in c2.last_miss


_HAMMER = r"""
import sys, time, numpy as np
from pathlib import Path
from flexgage.cache import Cache
root, me, rounds = Path(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
c = Cache(root)
keys = [f"{k:02x}" * 32 for k in range(3)]
def writer(key):
    def write(d):
        a = np.full(200_000, int(key[:2], 16), dtype=np.uint8)
        (d / "data.bin").write_bytes(a.tobytes())
        time.sleep(0.002)
        (d / "key.txt").write_text(key)
    return write
def load(d):
    data = (d / "data.bin").read_bytes()
    key = (d / "key.txt").read_text()
    assert len(data) == 200_000 and set(data) == {int(key[:2], 16)}, "torn entry"
    return key
hits = puts = misses = 0
for r in range(rounds):
    for key in keys:
        got = c.fetch("stage", key, load)
        if got is None:
            c.put("stage", key, writer(key)); puts += 1
            got = c.fetch("stage", key, load)
            misses += got is None
        else:
            hits += 1
        assert got in (key, None), (got, key)
    if me == 1 and r % 7 == 3:
        c.prune(everything=True)
    c.close()  # a run ends: its leases go, the other process may prune its entries
print(hits, puts, misses)
"""


def test_rel_two_processes_share_one_cache(tmp_path):
    """Two writers/readers (and a pruner) on one cache root: no torn entry is ever
    served, no error, no leftover (each process asserts what it loads)."""
    from rel_helpers import env

    procs = [subprocess.Popen([sys.executable, "-c", _HAMMER, str(tmp_path / "c"), str(i), "40"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                              env=env()) for i in range(2)]
    outs = [p.communicate(timeout=240) for p in procs]
    for p, (out, err) in zip(procs, outs):
        assert p.returncode == 0, err
    c = Cache(tmp_path / "c")
    assert all(e.problem is None for e in c.entries())
    assert [p.name for p in (tmp_path / "c").iterdir() if p.name.startswith(".")] == []
    hits = sum(int(o.split()[0]) for o, _ in outs)
    assert hits > 0  # the processes did use each other's entries


def test_rel_cache_command(tmp_path, capsys, monkeypatch):
    from rel_helpers import cli, one_line_error

    monkeypatch.delenv("FLEXGAGE_CACHE", raising=False)
    c = Cache(tmp_path / "c")
    for i in range(3):
        c.put("modes", f"{i:02d}" * 32, lambda d: (d / "a.json").write_text("{}"))
    bad = c.put("mesh", KEY, _writer)
    (bad / "placement.csv").write_text("element,cost\n7,0\n")
    code, out, _ = cli(["cache", "prune", "--cache", c.root, "--all", "--dry-run"], capsys)
    assert code == 0 and "would remove 4 folder(s)" in out
    code, out, _ = cli(["cache", "prune", "--cache", c.root, "--keep", "0"], capsys)
    assert code == 0 and "removed 0 folder(s)" in out  # c, a "run", still holds all four
    assert "kept 4 entries in use by a running flexgage" in out
    c.close()  # the "run" holding them ends
    code, out, _ = cli(["cache", "info", "--cache", c.root], capsys)
    assert code == 0 and "4 entries" in out and "modes" in out
    assert f"invalid: {bad.name}: placement.csv changed since it was written" in out
    code, out, _ = cli(["cache", "prune", "--cache", c.root, "--keep", "1", "--dry-run"], capsys)
    assert code == 0 and "would remove 3 folder(s)" in out and bad.is_dir()
    monkeypatch.setenv("FLEXGAGE_CACHE", str(c.root))
    code, out, _ = cli(["cache", "prune", "--keep", "1"], capsys)
    assert code == 0 and "removed 3 folder(s)" in out and len(c.entries()) == 1
    monkeypatch.delenv("FLEXGAGE_CACHE")
    one_line_error(*cli(["cache", "info"], capsys)[::2], "give --cache DIR or --out RESULTS")
    with pytest.raises(SystemExit) as e:
        cli(["cache", "prune", "--cache", c.root, "--keep", "-1"], capsys)
    assert e.value.code == 2 and "-1: must be an integer >= 0" in capsys.readouterr().err
