"""The results folder: flexgage's own, written atomically, never touching foreign files.

Rules (issue 15; what git does with untracked files)
----------------------------------------------------
- A results folder is marked by its ``manifest.json``: a JSON object with
  ``"flexgage_results": 1`` and ``"files"`` (every file flexgage wrote, with its SHA-256).
  The name alone is not a marker: the file is read and checked.
- A rerun replaces only files listed in the manifest and removes listed files the new run
  no longer writes; any other file in the folder is never deleted or overwritten. A
  listed file that was changed after flexgage wrote it (its hash differs) is refused
  unless ``force``; a foreign file where flexgage would write is always refused, naming it.
- An existing, non-empty folder without the marker is refused with one line; ``force``
  reuses it, still without deleting or overwriting any foreign file.
- A symbolic link given as the folder is followed (the link stays a link).
- Every output is built in a temporary folder with a unique name (host, pid, uuid): a
  sibling ``.NAME.tmp-HOST-PID-UUID`` for a new folder, which is renamed into place, or
  ``NAME/.flexgage-tmp-HOST-PID-UUID`` inside an existing one, whose files are renamed over
  the old ones one by one under a lock, SIGINT/SIGTERM blocked, the manifest last. An error,
  a full disk or a signal before the commit leaves the folder as it was; leftovers of dead
  runs (also the older ``.NAME.tmp-PID``) are removed by the next run.

JSON and figures are serialized byte-stably by :mod:`flexgage.serialize`.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import signal
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any, Self


from meshes.files import named_oserror as _named

from .cache import CACHE_DIR
from .errors import DesignError
from .serialize import json_text, png_bytes
from .tempnames import leftover_is_dead, tmp_name

__all__ = [
    "CACHE_DIR",
    "MANIFEST",
    "WRITTEN_BY",
    "ResultsFolder",
    "check_output_dir",
    "check_output_file",
    "check_writable",
    "read_manifest",
]

#: Name of the manifest that marks a folder as flexgage results.
MANIFEST = "manifest.json"
#: The journal of an interrupted commit (the hashes being written), inside the folder.
JOURNAL = ".flexgage-commit.json"
#: Prefix of the temporary folder inside an existing results folder.
INNER_TMP = ".flexgage-tmp"
#: Names inside a results folder that belong to flexgage without being listed.
_OWN = (CACHE_DIR, JOURNAL)

def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _is_hex64(s: Any) -> bool:
    return isinstance(s, str) and len(s) == 64 and all(c in "0123456789abcdef" for c in s)


def read_manifest(folder: Path) -> dict[str, set[str]] | None:
    """The files flexgage wrote into ``folder`` (relative path -> the SHA-256 values it may
    have written there), or None when ``folder`` holds no valid flexgage manifest (absent,
    unreadable, another program's ``manifest.json``).

    The journal of an interrupted commit adds the hashes it was writing, so a folder left
    by a crash (power loss) in the middle of a commit is still recognised, file by file.
    """
    files: dict[str, set[str]] | None = None
    for name in (MANIFEST, JOURNAL):
        try:
            obj = json.loads((folder / name).read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, ValueError):
            continue
        if not (isinstance(obj, dict) and obj.get("flexgage_results") == 1
                and isinstance(obj.get("files"), dict)):
            continue
        files = files if files is not None else {}
        for rel, h in obj["files"].items():
            if isinstance(rel, str) and _is_hex64(h) and _safe_rel(rel):
                files.setdefault(rel, set()).add(h)
    return files


def _safe_rel(rel: str) -> bool:
    """A relative name that stays inside the folder (no absolute path, no ``..``)."""
    p = Path(rel)
    return bool(rel) and not p.is_absolute() and ".." not in p.parts


def _foreign(folder: Path) -> list[str]:
    """Top-level names in ``folder`` that flexgage did not create."""
    return sorted(p.name for p in folder.iterdir()
                  if p.name not in _OWN and not p.name.startswith(INNER_TMP))


def resolve_out(out: str | os.PathLike) -> Path:
    """The absolute results folder, a symbolic link followed to its target."""
    p = Path(out).expanduser().absolute()
    return p.resolve() if p.is_symlink() else p


def check_writable(path: str | os.PathLike, what: str, option: str) -> Path:
    """Refuse before any work (DesignError naming ``what`` and ``option``) a folder ``path``
    (results, cache root, a file's folder) that cannot be created or written: the nearest
    existing one of it and its parents must be a folder this process may write."""
    p = Path(path).expanduser().absolute()
    q = p
    while not q.exists() and q != q.parent:
        q = q.parent
    if not q.is_dir():
        where = "exists and is not a folder" if q == p else f"cannot be created: {q} is a file"
        raise DesignError(f"{what} {p} {where}; choose another {option}")
    if not os.access(q, os.W_OK | os.X_OK):
        where = "is not writable" if q == p else f"cannot be created: {q} is not writable"
        raise DesignError(f"{what} {p} {where} (Permission denied); choose another {option}")
    return p


def check_output_dir(out: str | os.PathLike, force: bool = False, option: str = "--force") -> Path:
    """Refuse a results folder that flexgage may not write; returns the resolved folder.

    Raises
    ------
    DesignError
        ``out`` is not a folder, or is a non-empty folder without a flexgage manifest (and
        not ``force``), or holds files flexgage wrote that were changed since (and not
        ``force``). The message names the folder or file and the way out.
    """
    p = resolve_out(out)
    if p.exists() and not p.is_dir():
        raise DesignError(f"output {p} exists and is not a folder; choose another --out")
    check_writable(p, "output folder", "--out")
    if not p.is_dir():
        return p
    manifest = read_manifest(p)
    if manifest is None:
        foreign = _foreign(p)
        if foreign and force and (p / MANIFEST).exists():  # always written: refused now, not
            raise DesignError(                            # after the computation
                f"{p / MANIFEST} exists and was not written by flexgage; move it away "
                "(flexgage never overwrites files it did not write)")
        if foreign and not force:
            raise DesignError(
                f"output folder {p} is not empty and is not a flexgage results folder (no "
                f"flexgage {MANIFEST}; it holds {foreign[0]!r}); choose another --out, or "
                f"{option} to add the results to it (none of its files is deleted or overwritten)"
            )
        return p
    if not force:
        for rel, hashes in sorted(manifest.items()):
            f = p / rel
            if f.is_file() and _sha256(f) not in hashes:
                raise DesignError(
                    f"{f} was changed after flexgage wrote it; move it away, or {option} to "
                    f"replace it")
    return p


#: Value of the ``"written_by"`` key that marks a single JSON output (``flexgage modes
#: --json``, the sidecar of ``--modal``) as flexgage's own, so that a rerun may replace it.
WRITTEN_BY = "flexgage"


def written_by_flexgage(path: Path) -> bool:
    """Whether ``path`` is a file flexgage wrote: a JSON object with ``"written_by":
    "flexgage"``, or a ``.npz`` whose JSON sidecar is one."""
    path = Path(path)
    probe = path.with_suffix(".json") if path.suffix == ".npz" else path
    try:
        with open(probe, "rb") as f:
            head = f.read(1 << 20)
        obj = json.loads(head.decode("utf-8-sig"))
    except (OSError, UnicodeDecodeError, ValueError):
        return False
    return isinstance(obj, dict) and obj.get("written_by") == WRITTEN_BY


def check_output_file(path: str | os.PathLike, overwrite: bool, option: str,
                      inputs: Iterable[str | os.PathLike] = ()) -> Path:
    """Refuse to replace a file flexgage did not write (``--json``, ``--modal``).

    Parameters
    ----------
    path : path-like
        The output file (a symbolic link is followed).
    overwrite : bool
        ``--overwrite``: replace it anyway (an input of the command never).
    option : str
        The option naming the file, for the message (``"--json"``).
    inputs : iterable of path-like
        Input files of the command.

    Raises
    ------
    DesignError
        One line naming the option, the file and the way out.
    """
    p = resolve_out(path)
    if p.is_dir():
        raise DesignError(f"{option} {p}: is a folder; give a file name")
    if p in {Path(q).expanduser().absolute().resolve() for q in inputs}:
        raise DesignError(f"{option} {p}: is an input of this command; choose another file")
    if p.exists() and not overwrite and not written_by_flexgage(p):
        raise DesignError(f"{option} {p}: exists and was not written by flexgage; choose "
                          f"another file, or --overwrite to replace it")
    check_writable(p.parent, f"{option} {p}: its folder", option)
    return p


def remove_leftovers(out: Path) -> list[Path]:
    """Remove temporary folders of dead runs next to and inside ``out``; returns them."""
    found: list[Path] = []
    places = [(out.parent, f".{out.name}."), (out, INNER_TMP)]
    for folder, prefix in places:
        try:
            cands = [p for p in folder.iterdir() if p.name.startswith(prefix)]
        except OSError:
            continue
        for p in cands:
            if p.is_dir() and not p.is_symlink() and leftover_is_dead(p):
                shutil.rmtree(p, ignore_errors=True)
                found.append(p)
    return found


@contextlib.contextmanager
def _signals_blocked() -> Iterator[None]:
    """SIGINT/SIGTERM held back (delivered after the block) in the main thread."""
    sigs = {signal.SIGINT, signal.SIGTERM}
    can = hasattr(signal, "pthread_sigmask")
    if can:
        signal.pthread_sigmask(signal.SIG_BLOCK, sigs)
    try:
        yield
    finally:
        if can:
            signal.pthread_sigmask(signal.SIG_UNBLOCK, sigs)


@contextlib.contextmanager
def _locked(folder: Path) -> Iterator[None]:
    """An exclusive ``flock`` on ``folder`` (best effort: filesystems without it pass)."""
    try:
        import fcntl

        fd = os.open(folder, os.O_RDONLY)
    except (ImportError, OSError):
        yield
        return
    try:
        with contextlib.suppress(OSError):
            fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)


class ResultsFolder:
    """Build a results folder atomically; a rerun replaces only what flexgage wrote.

    Parameters
    ----------
    out : path-like
        The results folder (a symbolic link is followed).
    force : bool
        Reuse a non-empty folder without a flexgage manifest, and replace listed files that
        were changed since flexgage wrote them. Foreign files are never deleted or
        overwritten.
    inputs : iterable of path-like
        Input files of the run (design, mesh); a result that would replace or delete one
        is refused.
    option : str
        The command-line option that sets ``force``, named in the refusals.

    >>> import tempfile
    >>> root = Path(tempfile.mkdtemp())
    >>> with ResultsFolder(root / "res") as r:
    ...     _ = r.write_text("a.txt", "hello\\n")
    ...     _ = r.commit()
    >>> _ = (root / "res" / "notes.txt").write_text("mine")
    >>> with ResultsFolder(root / "res") as r:
    ...     _ = r.write_text("b.txt", "half")
    ...     raise RuntimeError("stage failed")
    Traceback (most recent call last):
    ...
    RuntimeError: stage failed
    >>> sorted(p.name for p in (root / "res").iterdir())  # unchanged
    ['a.txt', 'manifest.json', 'notes.txt']
    >>> with ResultsFolder(root / "res") as r:
    ...     _ = r.write_text("b.txt", "new")
    ...     _ = r.commit()
    >>> sorted(p.name for p in (root / "res").iterdir())  # a.txt was flexgage's
    ['b.txt', 'manifest.json', 'notes.txt']
    >>> sorted(p.name for p in root.iterdir())  # no temporary folder left behind
    ['res']
    """

    def __init__(self, out: str | os.PathLike, force: bool = False,
                 inputs: Iterable[str | os.PathLike] = (), option: str = "--force") -> None:
        self.option = option
        self.out = check_output_dir(out, force, option)
        self.force = force
        self.inputs = {Path(p).expanduser().absolute().resolve() for p in inputs}
        remove_leftovers(self.out)
        if self.out.is_dir():
            self.tmp = self.out / tmp_name(INNER_TMP.lstrip("."))
        else:
            self.tmp = self.out.parent / tmp_name(self.out.name)
        self._committed = False

    # -- context manager ---------------------------------------------------------------
    def __enter__(self) -> Self:
        try:
            self.tmp.parent.mkdir(parents=True, exist_ok=True)
            self.tmp.mkdir()
        except OSError as exc:
            raise _named(exc, self.tmp.parent) from None
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if not self._committed:
            self.abort()
        if isinstance(exc, OSError):  # a full disk names the result, not the temporary file
            name = Path(str(exc.filename)) if exc.filename else None
            if name is None or name == self.tmp or self.tmp in name.parents:
                target = self.out if name is None else self.out / name.relative_to(self.tmp)
                raise _named(exc, target) from None

    def abort(self) -> None:
        """Remove the temporary folder (the target is left as it was)."""
        shutil.rmtree(self.tmp, ignore_errors=True)

    # -- writing -------------------------------------------------------------------------
    def path(self, name: str) -> Path:
        """Path of ``name`` inside the folder being built (parents created)."""
        if not _safe_rel(name):
            raise ValueError(f"results file name {name!r} leaves the folder")
        p = self.tmp / name
        p.parent.mkdir(parents=True, exist_ok=True)
        return p

    def _guard(self, name: str, write) -> Path:
        p = self.path(name)
        try:
            write(p)
        except OSError as exc:
            raise _named(exc, self.out / name) from None
        return p

    def write_text(self, name: str, text: str) -> Path:
        return self._guard(name, lambda p: p.write_text(text, encoding="utf-8", newline="\n"))

    def write_bytes(self, name: str, data: bytes) -> Path:
        return self._guard(name, lambda p: p.write_bytes(data))

    def write_json(self, name: str, obj: Any) -> Path:
        return self.write_text(name, json_text(obj))

    def copy(self, src: Path, name: str) -> Path:
        return self._guard(name, lambda p: shutil.copyfile(src, p))

    def save_figure(self, fig, name: str, dpi: int = 100) -> bytes:
        """Write ``fig`` as PNG to ``name`` and return the bytes (for embedding)."""
        data = png_bytes(fig, dpi=dpi)
        self.write_bytes(name, data)
        return data

    # -- commit --------------------------------------------------------------------------
    def files(self) -> list[str]:
        """Relative paths of the files written so far (the manifest excluded)."""
        return sorted(
            p.relative_to(self.tmp).as_posix() for p in self.tmp.rglob("*")
            if p.is_file() and CACHE_DIR not in p.relative_to(self.tmp).parts
            and p.name != MANIFEST
        )

    def commit(self) -> Path:
        """Write ``manifest.json`` and move the results into place; returns the folder.

        Raises
        ------
        DesignError
            A foreign file (or an input of the run) sits where a result goes, or a listed
            file was changed since flexgage wrote it (without ``force``); nothing is changed.
        """
        new = {f: _sha256(self.tmp / f) for f in self.files()}
        self._check_inputs(new)
        manifest = {"flexgage_results": 1, "files": new}
        self.write_json(MANIFEST, manifest)
        with _signals_blocked():
            if self.tmp.parent == self.out.parent:
                try:
                    os.rename(self.tmp, self.out)  # a new folder: one atomic rename
                    self._committed = True
                    return self.out
                except OSError as exc:
                    if not self.out.is_dir():
                        raise _named(exc, self.out) from None
                    # another run created the folder meanwhile: merge into it below
            self._merge(new)
            self._committed = True
        self.abort()
        return self.out

    def _check_inputs(self, new: dict[str, str]) -> None:
        """Refuse to change an input of the run (the same bytes again are harmless)."""
        for rel, h in new.items():
            target = self.out / rel
            if target.absolute().resolve() in self.inputs and _sha256(target) != h:
                raise DesignError(
                    f"the results would overwrite the input {self.out / rel}; choose another --out")

    def _merge(self, new: dict[str, str]) -> None:
        """Rename the new files over the listed old ones (under the folder lock)."""
        with _locked(self.out):
            old = read_manifest(self.out)
            if old is None:
                check_output_dir(self.out, self.force, self.option)  # the refusal, if due
                old = {}
            for rel in sorted(new) + [MANIFEST]:
                target = self.out / rel
                self._check_parents(rel)
                if rel == MANIFEST or not (target.exists() or target.is_symlink()):
                    continue
                if rel not in old or not target.is_file() or target.is_symlink():
                    raise DesignError(
                        f"{target} exists and was not written by flexgage; move it away "
                        f"(flexgage never overwrites files it did not write)")
                if not self.force and _sha256(target) not in old[rel]:
                    raise DesignError(
                        f"{target} was changed after flexgage wrote it; move it away, or "
                        f"{self.option} to replace it")
            if (self.out / MANIFEST).exists() and not old and read_manifest(self.out) is None:
                raise DesignError(
                    f"{self.out / MANIFEST} exists and was not written by flexgage; move it "
                    f"away (flexgage never overwrites files it did not write)")
            stale = [rel for rel in sorted(set(old) - set(new))
                     if (self.out / rel).is_file() and not (self.out / rel).is_symlink()
                     and (self.force or _sha256(self.out / rel) in old[rel])
                     and (self.out / rel).resolve() not in self.inputs]
            journal = {"flexgage_results": 1, "files": new}
            self._write_atomic(self.out / JOURNAL, json_text(journal))
            for rel in sorted(new):
                target = self.out / rel
                target.parent.mkdir(parents=True, exist_ok=True)
                os.replace(self.tmp / rel, target)
            for rel in stale:
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(self.out / rel)
                self._prune_dirs(Path(rel).parent)
            os.replace(self.tmp / MANIFEST, self.out / MANIFEST)
            with contextlib.suppress(FileNotFoundError):
                os.unlink(self.out / JOURNAL)

    def _check_parents(self, rel: str) -> None:
        for parent in list(Path(rel).parents)[:-1]:
            q = self.out / parent
            if q.is_symlink() or (q.exists() and not q.is_dir()):
                raise DesignError(
                    f"{q} exists and is not a folder of flexgage's; move it away "
                    f"(flexgage never overwrites files it did not write)")

    def _prune_dirs(self, rel: Path) -> None:
        """Remove now-empty folders that held flexgage's files (never the folder itself)."""
        while rel.parts:
            with contextlib.suppress(OSError):
                (self.out / rel).rmdir()  # only succeeds when empty
            rel = rel.parent

    @staticmethod
    def _write_atomic(path: Path, text: str) -> None:
        tmp = path.parent / tmp_name(path.name)
        try:
            with open(tmp, "w", encoding="utf-8") as f:
                f.write(text)
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, path)
        except OSError as exc:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            raise _named(exc, path) from None
