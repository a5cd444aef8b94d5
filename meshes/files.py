"""Atomic file output, shared by every writer of the project.

``meshes`` is the bottom of the dependency graph, so the one implementation lives here;
``fem.files`` re-exports it for ``placement`` and ``synthesis`` (which must not import
``meshes`` directly).
"""

from __future__ import annotations

import errno
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

__all__ = ["atomic_write", "atomic_write_text", "named_oserror"]


def atomic_write(path: str | os.PathLike, write: Callable[[str], object], suffix: str = ".tmp") -> Path:
    """Create ``path`` atomically: ``write(tmp)`` fills a temporary sibling, then it is renamed.

    Parameters
    ----------
    path : path-like
        Final file; its folder is created if needed.
    write : callable
        ``write(tmp_path: str)`` writes the whole content to ``tmp_path``.
    suffix : str
        Suffix of the temporary name (writers that infer the format from the extension,
        such as gmsh, need the real one, e.g. ``".msh"``).

    Returns
    -------
    Path
        ``path``. On any exception (including Ctrl-C) the temporary file is removed and
        ``path`` is left as it was.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "a" / "x.txt"
    >>> _ = atomic_write(p, lambda tmp: pathlib.Path(tmp).write_text("hi"))
    >>> p.read_text(), sorted(q.name for q in p.parent.iterdir())
    ('hi', ['x.txt'])
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=suffix)
    except OSError as exc:  # an unwritable folder: the file asked for, not the temporary name
        raise named_oserror(exc, path) from exc
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException as exc:
        named = (named_oserror(exc, path)  # name the file the user asked for
                 if isinstance(exc, OSError) and exc.filename in (None, tmp) else None)
        if os.path.exists(tmp):
            os.unlink(tmp)
        if named is not None:
            raise named from exc
        raise
    return path


def named_oserror(exc: OSError, path: str | os.PathLike) -> OSError:
    """``exc`` naming ``path`` (the file the user knows, not a temporary one).

    A short write reported without ``errno`` (numpy's ``"N requested and M written"``) on a
    filesystem with no free blocks left is reported as ``ENOSPC``.

    >>> str(named_oserror(OSError(28, "No space left on device"), "/r/modal.npz"))
    "[Errno 28] No space left on device: '/r/modal.npz'"
    """
    code, text = exc.errno, exc.strerror or str(exc)
    if code is None:
        folder = Path(path)
        while not folder.exists() and folder != folder.parent:
            folder = folder.parent
        try:
            st = os.statvfs(folder)
            full = st.f_bavail * st.f_frsize < (1 << 16)
        except (OSError, AttributeError):
            full = False
        if full:
            code, text = errno.ENOSPC, f"{os.strerror(errno.ENOSPC)} ({text})"
    if code is None:
        new = OSError(f"{text}: {str(path)!r}")
    else:
        new = OSError(code, text, str(path))
    new.__cause__ = exc
    return new


def atomic_write_text(path: str | os.PathLike, data: str | bytes) -> Path:
    """Atomically write text (UTF-8) or bytes to ``path``."""
    raw = data.encode() if isinstance(data, str) else data
    return atomic_write(path, lambda tmp: Path(tmp).write_bytes(raw))
