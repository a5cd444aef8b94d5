"""Content-hash cache of stage results, safe for many processes and machines at once.

Layout
------
An entry is a folder ``<root>/<stage>-<key[:20]>/`` holding the stage's files and an
``entry.json``::

    {"format": 2, "stage": "modes", "key": "<64 hex>",
     "files": {"modal.npz": {"sha256": "...", "size": 123}, ...}, "written_by": {...}}

The key of a stage is the SHA-256 of what its computation reads (design tables, upstream
keys, input-file bytes, library source, :func:`flexgage.stages.base.source_fingerprint`); the cache never
computes keys, it only stores and verifies.

Guarantees
----------
- **Verified before use.** :meth:`Cache.get` re-hashes every file of the entry and compares
  it with ``entry.json``. A missing or unreadable ``entry.json``, a missing key, another
  key, a missing, extra, changed or unreadable file is a *miss*: the entry is not served,
  one warning line says why (``cache: modes entry 3f2a…: modes.json changed since it was
  written; recomputing``) and :attr:`Cache.last_miss` keeps the reason.
- **Atomic publication.** :meth:`Cache.put` fills a temporary folder with a unique name
  (``.<entry>.tmp-<host>-<pid>-<uuid>``), hashes it and renames it into place: readers see
  a complete entry or none. Two writers of one key (two runs, two workers of a study) are
  both correct: the first rename wins, the second writer finds a valid entry and discards
  its own. An invalid entry is moved aside (rename) before it is replaced, never
  overwritten in place.
- **Explicit pruning.** Nothing is deleted after a run; :meth:`Cache.prune`
  (``flexgage cache prune``) removes leftovers of dead writers, invalid entries and, on
  request, entries by age, count per stage or total size. An entry is removed by renaming
  it away first, so a concurrent reader gets a miss, never half an entry.
- **Entries in use are kept.** A :class:`Cache` holds a shared ``flock`` on the
  ``entry.json`` of every entry it served or wrote until :meth:`Cache.close` (a run's
  published files are copied from its entries at the end of the run); a prune takes an
  exclusive lock without waiting and keeps an entry it cannot lock (reported as in use). An
  entry being pruned cannot be leased: a miss.

The root is ``--cache DIR``, else ``$FLEXGAGE_CACHE``, else ``<results>/.flexgage-cache``
(:func:`cache_root`); one root can be shared by many results folders, processes and
machines on a shared filesystem.

>>> import tempfile
>>> c = Cache(Path(tempfile.mkdtemp()))
>>> c.get("modes", "ab" * 32) is None
True
>>> e = c.put("modes", "ab" * 32, lambda d: (d / "x.json").write_text("{}"))
>>> c.get("modes", "ab" * 32) == e, sorted(p.name for p in e.iterdir())
(True, ['entry.json', 'x.json'])
>>> _ = (e / "x.json").write_text('{"edited": 1}')
>>> c.get("modes", "ab" * 32) is None, c.last_miss
(True, 'x.json changed since it was written')
"""

from __future__ import annotations

import errno
import fcntl
import hashlib
import json
import logging
import os
import re
import shutil
import socket
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

from meshes.files import named_oserror as _named

from .tempnames import leftover_is_dead, remove_tree, tmp_name

__all__ = ["CACHE_DIR", "CACHE_ENV", "Cache", "EntryInfo", "cache_root"]

log = logging.getLogger("flexgage.cache")

#: Name of the default cache folder inside a results folder.
CACHE_DIR = ".flexgage-cache"
#: Environment variable naming a cache root shared between results folders.
CACHE_ENV = "FLEXGAGE_CACHE"
#: Version of the ``entry.json`` layout; entries of another format are misses.
FORMAT = 2
_META = "entry.json"
#: Names of entry folders (:meth:`Cache._dir`); any other folder in the root is not flexgage's
#: and is never listed, verified or removed (``--cache ~`` must not prune a home folder).
_ENTRY_NAME = re.compile(r"[a-z][a-z0-9_]*-[0-9a-f]{20}")

T = TypeVar("T")


def cache_root(results: str | os.PathLike, override: str | os.PathLike | None = None) -> Path:
    """The cache root for a results folder.

    Parameters
    ----------
    results : path-like
        The results folder (``--out``).
    override : path-like or None
        ``--cache DIR`` of the command line; wins over the environment.

    Returns
    -------
    Path
        ``override``, else ``$FLEXGAGE_CACHE``, else ``results/.flexgage-cache`` (absolute).

    >>> cache_root("/r", "/shared/c").as_posix()
    '/shared/c'
    """
    chosen = override if override not in (None, "") else os.environ.get(CACHE_ENV) or None
    if chosen is None:
        return Path(results).expanduser().absolute() / CACHE_DIR
    return Path(chosen).expanduser().absolute()


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _files(folder: Path) -> dict[str, Path]:
    """Regular files under ``folder`` by relative POSIX path (``entry.json`` excluded).

    Raises ``ValueError`` on anything that is not a regular file or a folder (a symlink
    could make a verified entry read bytes from elsewhere).
    """
    out: dict[str, Path] = {}
    for p in sorted(folder.rglob("*")):
        rel = p.relative_to(folder).as_posix()
        if p.is_symlink():
            raise ValueError(f"{rel} is a symbolic link")
        if p.is_dir():
            continue
        if not p.is_file():
            raise ValueError(f"{rel} is not a regular file")
        if rel != _META:
            out[rel] = p
    return out


@dataclass(frozen=True)
class EntryInfo:
    """One entry of the cache, as :meth:`Cache.entries` lists it.

    ``size`` in bytes, ``last_used`` a POSIX time (the mtime of ``entry.json``, touched on
    every hit), ``problem`` None for a valid entry or the reason it would be a miss.
    """

    path: Path
    stage: str
    key: str
    size: int
    last_used: float
    problem: str | None


class Cache:
    """A folder of verified stage-result entries keyed by content hash.

    Parameters
    ----------
    root : path-like
        The cache root (see :func:`cache_root`); created on the first :meth:`put`.
    """

    def __init__(self, root: str | os.PathLike) -> None:
        self.root = Path(root)
        #: Why the last :meth:`get` was a miss (None after a hit or a plain absence).
        self.last_miss: str | None = None
        #: Entry folder -> open descriptor of its entry.json holding a shared flock.
        self._leases: dict[Path, int] = {}
        #: Entries the last :meth:`prune` kept because another process uses them.
        self.in_use: list[Path] = []

    def __enter__(self) -> Cache:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Release the leases on the entries this cache served or wrote."""
        for d in list(self._leases):
            self._release(d)

    def __del__(self) -> None:  # a Cache dropped without close(): no descriptor leaks
        leases = getattr(self, "_leases", {})
        for fd in leases.values():
            try:
                os.close(fd)
            except OSError:
                pass
        leases.clear()

    def _lease(self, d: Path) -> bool:
        """Hold a shared lock on ``d``'s entry.json; False if it is being pruned."""
        if d in self._leases:
            return True
        try:
            fd = os.open(d / _META, os.O_RDONLY | os.O_CLOEXEC)
        except OSError:
            return True  # no entry.json: check() names the problem
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except OSError as exc:
            os.close(fd)
            # held exclusively: a prune is removing it; no locks on this filesystem: usable,
            # unprotected (the behaviour without leases)
            return exc.errno not in (errno.EWOULDBLOCK, errno.EAGAIN)
        self._leases[d] = fd
        return True

    def _release(self, d: Path) -> None:
        fd = self._leases.pop(d, None)
        if fd is not None:
            os.close(fd)  # closing the descriptor drops its lock

    def __repr__(self) -> str:
        return f"Cache({str(self.root)!r})"

    def _dir(self, stage: str, key: str) -> Path:
        return self.root / f"{stage}-{key[:20]}"

    # -- reading ---------------------------------------------------------------------------
    def check(self, folder: Path, stage: str | None = None, key: str | None = None) -> str | None:
        """Why ``folder`` is not a valid entry (of ``stage``/``key`` if given), or None."""
        try:
            meta = json.loads((folder / _META).read_text(encoding="utf-8"))
        except FileNotFoundError:
            return f"{_META} is missing"
        except (OSError, UnicodeDecodeError, ValueError) as exc:
            return f"{_META} is unreadable ({type(exc).__name__})"
        if not isinstance(meta, dict) or meta.get("format") != FORMAT:
            return f"{_META} has another format"
        files = meta.get("files")
        if not isinstance(files, dict) or not isinstance(meta.get("key"), str):
            return f"{_META} lacks its key or file list"
        if stage is not None and meta.get("stage") != stage:
            return f"{_META} names stage {meta.get('stage')!r}"
        if key is not None and meta["key"] != key:
            return "it holds another key"
        try:
            present = _files(folder)
        except (OSError, ValueError) as exc:
            return str(exc) if isinstance(exc, ValueError) else f"unreadable ({exc.strerror})"
        for rel in sorted(set(files) - set(present)):
            return f"{rel} is missing"
        for rel in sorted(set(present) - set(files)):
            return f"{rel} was not written with the entry"
        for rel, p in present.items():
            rec = files[rel]
            if not isinstance(rec, dict):
                return f"{_META} is damaged at {rel}"
            try:
                if p.stat().st_size != rec.get("size") or _sha256(p) != rec.get("sha256"):
                    return f"{rel} changed since it was written"
            except OSError as exc:
                return f"{rel} is unreadable ({exc.strerror})"
        return None

    def has(self, stage: str, key: str) -> bool:
        """Whether an entry folder of ``(stage, key)`` exists (not verified, no warning: a
        cheap guess of whether the stage will be computed, for scheduling only)."""
        return self._dir(stage, key).is_dir()

    def get(self, stage: str, key: str) -> Path | None:
        """The verified entry folder of ``(stage, key)``, or None on a miss.

        A present but invalid entry is a miss with one warning line naming the reason
        (kept in :attr:`last_miss`); it is not deleted here (:meth:`put` replaces it).
        """
        self.last_miss = None
        d = self._dir(stage, key)
        if not d.is_dir():
            return None
        problem = None if self._lease(d) else "it is being removed by a cache prune"
        problem = problem or self.check(d, stage, key)
        if problem is not None:
            self._release(d)
            self.last_miss = problem
            log.warning("cache: %s entry %s is not used: %s; recomputing", stage, key[:12], problem)
            return None
        try:
            now = time.time()
            os.utime(d / _META, (now, now))  # last use, for pruning
        except OSError:
            pass  # a read-only shared cache is still usable
        return d

    def fetch(self, stage: str, key: str, load: Callable[[Path], T]) -> T | None:
        """``load(entry)`` of the verified entry, or None on a miss.

        A file that vanishes between verification and loading (a concurrent
        ``flexgage cache prune``) is a miss too.
        """
        d = self.get(stage, key)
        if d is None:
            return None
        try:
            return load(d)
        except FileNotFoundError as exc:
            self.last_miss = f"{Path(exc.filename or d).name} vanished while it was read"
            log.warning("cache: %s entry %s is not used: %s; recomputing", stage, key[:12],
                        self.last_miss)
            return None

    # -- writing ---------------------------------------------------------------------------
    def put(self, stage: str, key: str, write: Callable[[Path], object]) -> Path:
        """Create the entry by calling ``write(folder)``; returns the published entry folder.

        ``write`` fills an empty temporary folder; its files are hashed into ``entry.json``
        and the folder is renamed into place. If another writer published a valid entry of
        the same key meanwhile, that one is kept and returned.

        Raises
        ------
        OSError
            From ``write`` or the filesystem, with the entry folder as file name when the
            error has none (a full disk names the entry); the temporary folder is removed.
        """
        final = self._dir(stage, key)
        try:
            self.root.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise _named(exc, self.root) from None
        tmp = self.root / tmp_name(final.name)
        try:
            tmp.mkdir()
            write(tmp)
            files = {rel: {"sha256": _sha256(p), "size": p.stat().st_size}
                     for rel, p in _files(tmp).items()}
            meta = {"format": FORMAT, "stage": stage, "key": key, "files": files,
                    "written_by": {"host": socket.gethostname(), "pid": os.getpid()}}
            with open(tmp / _META, "w", encoding="utf-8") as f:
                f.write(json.dumps(meta, indent=1, sort_keys=True) + "\n")
                f.flush()
                os.fsync(f.fileno())
            entry = self._publish(tmp, final, stage, key)
            self._lease(entry)
            return entry
        except OSError as exc:
            raise _named(exc, final) from None
        finally:
            if tmp.exists():
                shutil.rmtree(tmp, ignore_errors=True)

    def _publish(self, tmp: Path, final: Path, stage: str, key: str) -> Path:
        for _ in range(20):
            try:
                os.rename(tmp, final)  # atomic; fails if ``final`` is a non-empty folder
                return final
            except OSError as exc:
                if exc.errno not in (errno.ENOTEMPTY, errno.EEXIST, errno.EISDIR, errno.ENOTDIR):
                    raise
            if self._lease(final) and self.check(final, stage, key) is None:
                return final  # another writer was first with an equally valid entry
            self._release(final)
            remove_tree(final)  # invalid or being pruned: move it aside, then retry
        raise OSError(errno.EBUSY, "could not publish the cache entry (concurrent writers)",
                      str(final))

    # -- housekeeping ------------------------------------------------------------------------
    def entries(self, verify: bool = True) -> list[EntryInfo]:
        """Every entry folder of the root (``verify=False`` skips re-hashing the files)."""
        out: list[EntryInfo] = []
        if not self.root.is_dir():
            return out
        for d in sorted(self.root.iterdir()):
            if not _ENTRY_NAME.fullmatch(d.name) or not d.is_dir() or d.is_symlink():
                continue  # not an entry: a user's folder or file is never touched
            stage, _, _ = d.name.rpartition("-")
            try:
                meta = json.loads((d / _META).read_text(encoding="utf-8"))
                key = str(meta.get("key", ""))
                used = (d / _META).stat().st_mtime
            except (OSError, ValueError, AttributeError):
                key, used = "", _mtime(d)
            size = sum(_size(p) for p in d.rglob("*"))
            problem = self.check(d) if verify else None
            out.append(EntryInfo(d, stage or d.name, key, size, used, problem))
        return out

    def leftovers(self) -> list[Path]:
        """Temporary and trash folders of writers that no longer run."""
        if not self.root.is_dir():
            return []
        return [p for p in sorted(self.root.iterdir())
                if p.name.startswith(".") and leftover_is_dead(p)]

    def info(self) -> dict[str, Any]:
        """Root, entries per stage (count, bytes), invalid entries and dead leftovers."""
        entries = self.entries(verify=True)
        stages: dict[str, dict[str, int]] = {}
        for e in entries:
            s = stages.setdefault(e.stage, {"entries": 0, "bytes": 0})
            s["entries"] += 1
            s["bytes"] += e.size
        return {
            "root": str(self.root),
            "entries": len(entries),
            "bytes": sum(e.size for e in entries),
            "stages": dict(sorted(stages.items())),
            "invalid": [{"entry": e.path.name, "problem": e.problem} for e in entries if e.problem],
            "leftovers": [p.name for p in self.leftovers()],
        }

    def prune(self, *, keep: int | None = None, older_than_s: float | None = None,
              max_bytes: int | None = None, everything: bool = False,
              dry_run: bool = False) -> list[Path]:
        """Remove entries; returns the removed (or, with ``dry_run``, removable) folders.

        Always removed: leftovers of dead writers and invalid entries. Then, if given:
        entries unused for more than ``older_than_s`` seconds; all but the ``keep`` most
        recently used entries of every stage; the least recently used entries until the
        total is at most ``max_bytes``; with ``everything``, every entry. An entry another
        process holds (a running flexgage) is kept and listed in :attr:`in_use`.
        """
        for name, v in (("keep", keep), ("older_than_s", older_than_s), ("max_bytes", max_bytes)):
            if v is not None and v < 0:
                raise ValueError(f"prune: {name} must be >= 0, got {v}")
        doomed: list[Path] = list(self.leftovers())
        entries = self.entries(verify=True)
        valid = []
        for e in entries:
            (doomed.append(e.path) if e.problem or everything else valid.append(e))
        now = time.time()
        if older_than_s is not None:
            old = [e for e in valid if now - e.last_used > older_than_s]
            doomed += [e.path for e in old]
            valid = [e for e in valid if e not in old]
        if keep is not None:
            by_stage: dict[str, list[EntryInfo]] = {}
            for e in valid:
                by_stage.setdefault(e.stage, []).append(e)
            valid = []
            for group in by_stage.values():
                group.sort(key=lambda e: e.last_used, reverse=True)
                doomed += [e.path for e in group[keep:]]
                valid += group[:keep]
        if max_bytes is not None:
            valid.sort(key=lambda e: e.last_used, reverse=True)
            total = 0
            for e in valid:
                total += e.size
                if total > max_bytes:
                    doomed.append(e.path)
        self.in_use = []
        if dry_run:
            return doomed
        removed = []
        for p in doomed:
            if self._remove_unused(p):
                removed.append(p)
            else:
                self.in_use.append(p)
        return removed

    def _remove_unused(self, d: Path) -> bool:
        """Remove entry (or leftover) ``d`` unless another process holds a lease on it."""
        self._release(d)  # this cache's own lease does not keep it
        try:
            fd = os.open(d / _META, os.O_RDONLY | os.O_CLOEXEC)
        except OSError:
            remove_tree(d)  # no entry.json (a leftover, a damaged entry): nobody leases it
            return True
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN):
                    return False  # a running flexgage holds it
                # no locks on this filesystem: removed unprotected (renamed away first)
            remove_tree(d)  # renamed away under the lock: a later reader finds nothing
            return True
        finally:
            os.close(fd)


def _size(p: Path) -> int:
    try:
        return p.lstat().st_size if p.is_file() else 0
    except OSError:
        return 0


def _mtime(p: Path) -> float:
    try:
        return p.lstat().st_mtime
    except OSError:
        return 0.0
