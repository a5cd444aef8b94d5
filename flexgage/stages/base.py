"""Building blocks of the stage registry: :class:`Stage`, the read-only :class:`DesignView`
and the stage key.

A stage is a pure function of two things: the JSON-able ``inputs`` its :attr:`Stage.inputs`
resolves from the design (exactly the arguments of its library calls: the resolved
``PlacementConfig``, the plant specification, the mesh and model parameters) and the values
of the stages it :attr:`~Stage.needs` or :attr:`~Stage.uses`. Its cache key
(:func:`stage_key`) is the SHA-256 of those inputs, the keys of those upstream stages, the
source of the code it runs and the versions of the third-party libraries under it. Because
:attr:`Stage.compute` never sees the design, it cannot depend on anything the key does not
cover; because :attr:`Stage.inputs` sees the design only through a :class:`DesignView` that
raises on keys the stage did not declare in :attr:`Stage.reads`, the declaration is complete.

>>> from flexgage.design import default_design
>>> v = DesignView(default_design(), ("modes.count",), stage="demo")
>>> v["modes.count"]
8
>>> v["modes.damping"]
Traceback (most recent call last):
...
flexgage.stages.base.UndeclaredKeyError: stage 'demo' reads modes.damping but declares only modes.count
>>> sorted(v.accessed)
['modes.count']
"""

from __future__ import annotations

import copy
import functools
import hashlib
import importlib.metadata
import importlib.util
import platform
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..design import Design, canonical_json, sha256_text

__all__ = ["Stage", "DesignView", "UndeclaredKeyError", "stage_key", "source_fingerprint",
           "environment_fingerprint", "KEY_VERSION"]

#: Bumped when the layout of the key itself changes (invalidates every entry once).
KEY_VERSION = "flexgage-stage-key-2"

#: Third-party distributions whose versions are part of every stage key (a new scipy can
#: move an eigenvalue; a new matplotlib changes a PNG; the sparse backends the modal solver's
#: "auto" picks from, :mod:`fem.factor`).
ENVIRONMENT = ("numpy", "scipy", "control", "matplotlib", "gmsh", "meshio", "cvxpy", "clarabel",
               "trimesh", "scikit-sparse", "pypardiso")


class UndeclaredKeyError(LookupError):
    """A stage read a design key that it did not declare (a bug in the stage, not a user
    error: it ends with a traceback)."""


@dataclass(frozen=True, kw_only=True)
class Stage:
    """One stage of the design run.

    Attributes
    ----------
    name : str
        ``mesh``, ``modes``, ``placement``, ``synthesis`` or ``report``.
    needs : tuple of str
        Upstream stages whose values :attr:`compute` requires; without them the stage is
        not run.
    reads : tuple of str
        Design keys the stage may read, dotted (``"placement.w"``) or whole tables
        (``"modes"``); anything else raises :class:`UndeclaredKeyError`.
    inputs : callable ``(DesignView) -> dict``
        The exact, JSON-able arguments of the stage's library calls, resolved from the design
        (defaults applied, units converted, files hashed). Hashed into the key.
    compute : callable ``(inputs, upstream, progress) -> value``
        Runs the libraries. ``upstream`` maps the names in :attr:`needs` and :attr:`uses`
        to their values (``None`` for a ``uses`` stage that is disabled or not run);
        ``progress`` is a :class:`flexgage.progress.Progress`.
    save : callable ``(value, folder) -> None``
        Writes the value into a cache entry folder (``.npz`` without pickles, JSON, text,
        PNG, VTU).
    load : callable ``(folder) -> value``
        Reads a cache entry; the pipeline always continues with the loaded value, so a
        fresh run and a cached one see the same data.
    section : callable ``(value) -> dict`` or None
        The data of the stage's report sections by section id (numbers and text, no
        markup; rendered by :mod:`flexgage.report` with autoescaping).
    uses : tuple of str
        Optional upstream stages (their keys are hashed; ``""`` when absent).
    code : tuple of str
        Packages and modules whose source is part of the key (the stage's own module is
        always included).
    enabled : callable ``(DesignView) -> bool`` or None
        Whether the design switches the stage on (None: always).
    check : callable ``(DesignView, value) -> None`` or None
        Cheap validation of the design against the value (e.g. region names against the
        mesh), run on fresh and cached values alike; raises :class:`~flexgage.errors.DesignError`.
        It sees the design through a view of :attr:`check_reads`.
    check_reads : tuple of str
        Design keys :attr:`check` may read. They enter no key: a check cannot change the
        value, only refuse the design.
    publish : callable ``(value, upstream, results, options) -> None`` or None
        Copies the stage's files into the results folder (``options``: the ``[output]``
        table).
    imports : tuple of str
        Modules :attr:`compute` imports that take long to import (python-control and
        scipy.signal: 1.2 s CPU). When the stage will be computed, the design run imports
        them on a background thread while the stage before it computes
        (:func:`flexgage.pipeline.prefetch`); they change no result and enter no key.
    """

    name: str
    needs: tuple[str, ...]
    reads: tuple[str, ...]
    inputs: Callable[[DesignView], dict[str, Any]]
    compute: Callable[[dict[str, Any], Mapping[str, Any], Any], Any]
    save: Callable[[Any, Path], None]
    load: Callable[[Path], Any]
    section: Callable[[Any], dict[str, Any]] | None = None
    uses: tuple[str, ...] = ()
    code: tuple[str, ...] = ()
    enabled: Callable[[DesignView], bool] | None = None
    check: Callable[[DesignView, Any], None] | None = None
    check_reads: tuple[str, ...] = ()
    publish: Callable[..., None] | None = None
    module: str = ""
    imports: tuple[str, ...] = ()

    @property
    def upstream(self) -> tuple[str, ...]:
        """``needs`` then ``uses``: the stages whose keys enter this stage's key."""
        return self.needs + self.uses


class DesignView:
    """Read-only access to the design keys a stage declared.

    ``view["table.key"]`` returns a deep copy of the value (so a stage cannot change the
    design); ``view["table"]`` the whole table; ``view["materials", name]`` a key path whose
    parts may contain dots. Every access is recorded in
    :attr:`accessed` (the dependency test uses it).
    """

    def __init__(self, design: Design, reads: tuple[str, ...], stage: str = "?") -> None:
        self._design = design
        self._reads = tuple(reads)
        self.stage = stage
        self.accessed: set[str] = set()

    def _declared(self, dotted: str) -> bool:
        return any(dotted == r or dotted.startswith(r + ".") for r in self._reads)

    def __getitem__(self, key: str | tuple[str, ...]) -> Any:
        parts = tuple(key) if isinstance(key, tuple) else tuple(key.split("."))
        dotted = ".".join(parts)
        if not self._declared(dotted):
            raise UndeclaredKeyError(f"stage {self.stage!r} reads {dotted} but declares only "
                                     + ", ".join(self._reads))
        value: Any = self._design.data
        for part in parts:
            value = value[part]
        self.accessed.add(dotted)
        return copy.deepcopy(value)

    def path(self, dotted: str) -> Path:
        """A file name of the design (e.g. ``geometry.file``) resolved against the design
        file's folder."""
        return self._design.resolve(self[dotted])


@functools.lru_cache(maxsize=None)
def source_fingerprint(*names: str) -> str:
    """SHA-256 over the source of packages (every file below them, ``__pycache__`` excluded)
    and single modules, by import name.

    >>> len(source_fingerprint("fem", "flexgage.stages.base")) == 64
    True
    """
    h = hashlib.sha256()
    for name in names:
        spec = importlib.util.find_spec(name)
        if spec is None:
            raise ModuleNotFoundError(f"stage code {name!r} is not importable")
        h.update(name.encode() + b"\0")
        if spec.submodule_search_locations:
            for root in spec.submodule_search_locations:
                for p in sorted(Path(root).rglob("*")):
                    if p.is_file() and "__pycache__" not in p.parts and p.suffix != ".pyc":
                        h.update(p.relative_to(root).as_posix().encode() + b"\0")
                        h.update(hashlib.sha256(p.read_bytes()).digest())
        else:
            h.update(hashlib.sha256(Path(spec.origin).read_bytes()).digest())
    return h.hexdigest()


@functools.lru_cache(maxsize=None)
def environment_fingerprint() -> str:
    """Python version and the versions of :data:`ENVIRONMENT`, as one string."""
    parts = [f"python={platform.python_version()}"]
    for dist in ENVIRONMENT:
        try:
            parts.append(f"{dist}={importlib.metadata.version(dist)}")
        except importlib.metadata.PackageNotFoundError:
            parts.append(f"{dist}=none")
    return ";".join(parts)


def stage_key(stage: Stage, inputs: Mapping[str, Any], upstream_keys: Mapping[str, str]) -> str:
    """The cache key of ``stage``: SHA-256 of its inputs, the keys of its upstream stages
    (``""`` for an absent ``uses`` stage), its code and the library versions."""
    return sha256_text(
        KEY_VERSION, stage.name, canonical_json(dict(inputs)),
        *[f"{n}={upstream_keys.get(n, '')}" for n in stage.upstream],
        # every stage stores its entry through flexgage.serialize (byte-stable JSON and PNG)
        source_fingerprint(*stage.code, "flexgage.stages.base", "flexgage.serialize", stage.module),
        environment_fingerprint(),
    )
