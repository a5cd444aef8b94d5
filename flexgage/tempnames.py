"""Unique temporary names and the leftovers of writers that died (the cache and the
results folder build everything under such names and rename it into place).

A name is ``.FINAL.KIND-HOST-PID-UUID`` (KIND ``tmp``, ``trash`` or ``old``): unique across
machines sharing a filesystem, processes and calls. A leftover is dead when its host is this
one and its process is gone, or its host is another one and it was untouched for
:data:`FOREIGN_TMP_AGE`.
"""

from __future__ import annotations

import os
import shutil
import socket
import time
import uuid
from pathlib import Path

__all__ = ["FOREIGN_TMP_AGE", "HOST", "leftover_is_dead", "remove_tree", "tmp_name"]

#: A temporary folder of a writer on another machine is considered dead after this, s.
FOREIGN_TMP_AGE = 24 * 3600.0
#: This host's name as it appears in temporary names (no ``-``).
HOST = socket.gethostname().replace("-", "_") or "host"


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, owned by someone else
        return True
    except OSError:
        return True
    return True


def tmp_name(final: str, kind: str = "tmp") -> str:
    """A hidden name next to ``final`` unique across hosts, processes and calls:
    ``.FINAL.KIND-HOST-PID-UUID``."""
    return f".{final}.{kind}-{HOST}-{os.getpid()}-{uuid.uuid4().hex[:12]}"


def leftover_is_dead(path: Path, now: float | None = None) -> bool:
    """Whether a temporary folder ``.NAME.tmp-HOST-PID-UUID`` (or the older ``.NAME.tmp-PID``)
    belongs to a writer that no longer runs: same host and the process is gone, or another
    host and untouched for :data:`FOREIGN_TMP_AGE`.

    >>> leftover_is_dead(Path(f".x.tmp-{HOST}-{os.getpid()}-abc"))
    False
    """
    name = path.name
    kind = next((k for k in (".tmp-", ".trash-", ".old-") if k in name), None)
    if kind is None:
        return False
    tail = name.rsplit(kind, 1)[1].split("-")
    if len(tail) == 1 and tail[0].isdigit():  # legacy ``.NAME.tmp-PID``: this host
        host, pid = HOST, int(tail[0])
    elif len(tail) >= 2 and tail[1].isdigit():
        host, pid = tail[0], int(tail[1])
    else:
        return False
    if host == HOST:
        return pid != os.getpid() and not _pid_alive(pid)
    try:
        age = (now if now is not None else time.time()) - path.lstat().st_mtime
    except OSError:
        return False
    return age > FOREIGN_TMP_AGE


def remove_tree(path: Path) -> None:
    """Remove ``path`` by renaming it to a unique trash name first, then deleting it."""
    trash = path.parent / tmp_name(path.name.lstrip("."), "trash")
    try:
        os.rename(path, trash)
    except FileNotFoundError:
        return
    except OSError:
        trash = path
    shutil.rmtree(trash, ignore_errors=True)
