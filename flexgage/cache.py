"""Content-hash cache of stage results.

Each entry is a folder ``<root>/<stage>-<key[:20]>/`` holding the stage's files and an
``entry.json`` with the full key. Entries are written into a temporary folder and renamed
into place, so an interrupted stage never leaves a half entry that a later run would trust.
The key of a stage is computed by the stage registry (:func:`flexgage.stages.base.stage_key`:
the SHA-256 of the stage's resolved inputs, the keys of the stages it consumes, its source
code and the library versions), so editing any of them invalidates the entry.

Only ``.npz`` (loaded with ``allow_pickle=False``), JSON, CSV, VTU and PNG files are stored.

>>> import tempfile
>>> c = Cache(Path(tempfile.mkdtemp()))
>>> c.get("modes", "ab" * 32) is None
True
>>> e = c.put("modes", "ab" * 32, lambda d: (d / "x.json").write_text("{}"))
>>> c.get("modes", "ab" * 32) == e, sorted(p.name for p in e.iterdir())
(True, ['entry.json', 'x.json'])
"""

from __future__ import annotations

import json
import os
import shutil
import time
from collections.abc import Callable
from pathlib import Path

__all__ = ["Cache"]

#: Entries kept per stage after pruning (the most recently used ones).
KEEP_PER_STAGE = 2


class Cache:
    """A folder of stage-result entries keyed by content hash."""

    def __init__(self, root: Path) -> None:
        self.root = Path(root)

    def _dir(self, stage: str, key: str) -> Path:
        return self.root / f"{stage}-{key[:20]}"

    def get(self, stage: str, key: str) -> Path | None:
        """The entry folder of ``(stage, key)``, or None on a miss."""
        d = self._dir(stage, key)
        meta = d / "entry.json"
        try:
            if json.loads(meta.read_text())["key"] != key:
                return None
        except (OSError, ValueError, KeyError):
            return None
        now = time.time()
        os.utime(meta, (now, now))
        return d

    def put(self, stage: str, key: str, write: Callable[[Path], object]) -> Path:
        """Create the entry by calling ``write(folder)``; returns the entry folder."""
        self.root.mkdir(parents=True, exist_ok=True)
        final = self._dir(stage, key)
        tmp = self.root / f".{final.name}.tmp-{os.getpid()}"
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir()
        try:
            write(tmp)
            (tmp / "entry.json").write_text(json.dumps({"stage": stage, "key": key}) + "\n")
            shutil.rmtree(final, ignore_errors=True)
            os.replace(tmp, final)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        return final

    def prune(self, keep: int = KEEP_PER_STAGE) -> None:
        """Keep the ``keep`` most recently used entries of every stage."""
        if not self.root.is_dir():
            return
        by_stage: dict[str, list[tuple[float, Path]]] = {}
        for d in self.root.iterdir():
            meta = d / "entry.json"
            if d.name.startswith(".") or not meta.is_file():
                if d.name.startswith(".") and d.is_dir():
                    shutil.rmtree(d, ignore_errors=True)  # a dead temporary entry
                continue
            stage = d.name.rsplit("-", 1)[0]
            by_stage.setdefault(stage, []).append((meta.stat().st_mtime, d))
        for entries in by_stage.values():
            entries.sort(reverse=True)
            for _, d in entries[keep:]:
                shutil.rmtree(d, ignore_errors=True)
