"""Worked examples of the seeds, reproduced with flexgage's tools and labelled honestly.

Every module in this package defines::

    NAME: str                           # the example's command-line name (= module name)
    TITLE: str                          # one line for ``flexgage example --list``
    SEED: str                           # key of :data:`SEEDS` (default: the name's prefix)
    QUICK: dict                         # optional: run() keywords for ``--quick``
    def run(out_dir: pathlib.Path) -> dict

``run`` computes the example, writes ``results.json`` into ``out_dir`` (via
:func:`write_results`) and returns the same dictionary.  Modules are discovered with
:mod:`pkgutil` and must do no work at import time.

The labelling convention (every example, including new ones)
-------------------------------------------------------------
``results.json`` holds ``{"name", "title", "seed", "values": [record, ...], "counts", ...}``;
each record is made by :func:`value` and has the columns

``published``
    the value **exactly as the seed prints it** (never a corrected or re-derived number;
    None when the seed prints none); given as the printed strings (``"0.0039"``) it is also
    compared to its printed digits;
``recomputed`` and ``recomputed_reason``
    the corrected reference where the printed value is wrong, garbled or inconsistent with
    the seed's own data (the errata of REFERENCES.md, or new ones found while reproducing),
    with the reason; when present, the status compares with it;
``computed``
    flexgage's value, with ``note`` saying how (assumptions, reconstructed inputs);
``tolerance``
    the relative (and absolute) tolerance of "reproduced", default 1 % (approximate: 5 %),
    with its reason when it is not the default (e.g. half a unit of the last printed digit,
    reconstructed table entries);
``kind`` and ``status``
    ``kind`` is ``seed`` for a printed result of the seed: status ``reproduced`` /
    ``approximate`` / ``missed``.  ``analogue`` marks a seed's claim tested on a different
    structure (Oldham's study on the bundled suspension): ``agrees`` / ``differs``.  Values
    that are not seed results — ``input`` (a printed parameter used as input),
    ``round_trip``, ``self_check``, ``figure_reading``, ``code_parameter``, ``derived`` —
    are listed with status ``not counted`` and never counted as reproductions.

``counts`` tallies the statuses; ``flexgage example --all`` ends with these counts per seed.
An example may also write a report page (:func:`write_report`: the table above plus the
example's own sections and figures).

>>> "gawronski_modal" in example_names()
True
>>> value("x", 1.004, 1.0)["status"], value("x", 1.03, 1.0)["status"]
('reproduced', 'approximate')
>>> value("zeta", 0.003854, "0.0039")["status"]    # printed digits: |c - p| <= 5e-5
'reproduced'
>>> value("x", 2.0, kind="self_check")["status"]
'not counted'
"""

from __future__ import annotations

import importlib
import json
import math
import os
import pkgutil
import tempfile
from pathlib import Path
from typing import Any

from ._records import COUNTED, KINDS, agreement, count, plain, value

__all__ = ["SEEDS", "KINDS", "COUNTED", "agreement", "count", "example_names", "load_example",
           "run_example", "plain", "seed_of", "value", "write_report", "write_results"]

#: The seeds (``/work/shared/seeds`` index) an example can belong to.
SEEDS = {
    "oldham": "Oldham, Kon & Horowitz 2003: optimal strain sensor placement (seed 000)",
    "chen": "Chen, Lee & Venkataramanan: Hard Disk Drive Servo Systems (seed 001)",
    "gawronski": "Gawronski 2004: Advanced Structural Dynamics and Active Control (seed 002)",
    "conway": "Conway & Horowitz: guaranteed-cost track following (seed 003)",
    "ieej": "IEEJ HDD servo benchmark (T. Atsumi; MATLAB File Exchange 111515): plants, "
            "disturbances and provided controller from its published parameters",
}


def _modules() -> dict[str, str]:
    out = {}
    for info in pkgutil.iter_modules(__path__):
        if info.name.startswith("_"):
            continue
        out[info.name] = f"{__name__}.{info.name}"
    return out


def load_example(name: str):
    """Import the example module whose ``NAME`` (or module name) is ``name``."""
    mods = _modules()
    if name in mods:
        mod = importlib.import_module(mods[name])
        if getattr(mod, "NAME", name) == name:
            return mod
    for modname in mods.values():
        mod = importlib.import_module(modname)
        if getattr(mod, "NAME", None) == name:
            return mod
    raise KeyError(name)


def example_names() -> list[str]:
    """Sorted example names (module names; a module's NAME must match its file name)."""
    return sorted(_modules())


def seed_of(mod) -> str:
    """The seed key of an example module: its ``SEED``, else the prefix of its name."""
    return getattr(mod, "SEED", None) or str(getattr(mod, "NAME", "")).split("_")[0]


def write_results(out_dir: Path, name: str, title: str, values: list[dict],
                  extra: dict[str, Any] | None = None) -> dict:
    """Write ``results.json`` atomically into ``out_dir`` and return the dictionary
    (``name, title, seed, values, counts`` and the ``extra`` keys)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    seed = seed_of(load_example(name)) if name in _modules() else name.split("_")[0]
    res = {"name": name, "title": title, "seed": seed, "values": values, "counts": count(values)}
    if extra:
        res.update(extra)

    def _default(o):
        if hasattr(o, "tolist"):
            return o.tolist()
        if isinstance(o, float) and not math.isfinite(o):
            return str(o)
        raise TypeError(type(o).__name__)

    fd, tmp = tempfile.mkstemp(dir=out_dir, prefix=".results.", suffix=".json")
    with os.fdopen(fd, "w") as fh:
        json.dump(res, fh, indent=2, default=_default, sort_keys=False)
        fh.write("\n")
    os.replace(tmp, out_dir / "results.json")
    return res


def run_example(name: str, out_dir: Path, quick: bool = False) -> dict:
    """Run example ``name`` writing into ``out_dir`` (``results.json`` and, unless the example
    wrote its own, a plain ``report.html`` of its values); returns its results dictionary.

    ``quick``: run with the module's ``QUICK`` keyword arguments, if it defines them (an
    example whose full run takes long — Conway's design, tens of minutes — re-certifies its
    stored result instead); the results then carry ``"quick": {...}``."""
    mod = load_example(name)
    kw = dict(getattr(mod, "QUICK", {})) if quick else {}
    res = mod.run(Path(out_dir), **kw)
    if kw:
        res["quick"] = kw
        write_results(Path(out_dir), res["name"], res["title"], res["values"],
                      {k: v for k, v in res.items()
                       if k not in ("name", "title", "seed", "values", "counts")})
    if not (Path(out_dir) / "report.html").exists():
        write_report(Path(out_dir), res)
    return res


def _fmt(x, digits: int = 5) -> str:
    if x is None:
        return ""
    if isinstance(x, list):
        if len(x) > 12:
            return "[" + ", ".join(_fmt(v, digits) for v in x[:12]) + f", … ({len(x)})]"
        return "[" + ", ".join(_fmt(v, digits) for v in x) + "]"
    if isinstance(x, bool) or isinstance(x, str):
        return str(x)
    if isinstance(x, int):
        return str(x)
    return f"{x:.{digits}g}"


def write_report(out_dir: Path, res: dict, sections: list[dict] | None = None) -> Path:
    """Write ``report.html`` next to ``results.json``: the example's ``sections`` (each
    ``{"heading", "paragraphs": [...], "table": {"header", "rows"}, "figures": [{"file",
    "caption"}]}``, all optional but the heading), then every labelled value.  Returns the
    path."""
    from importlib import resources

    import jinja2

    env = jinja2.Environment(autoescape=True, undefined=jinja2.StrictUndefined)
    tpl = env.from_string(resources.files("flexgage").joinpath("templates/example.html")
                          .read_text("utf-8"))
    html = tpl.render(name=res["name"], title=res["title"],
                      seed_title=SEEDS.get(res.get("seed", ""), res.get("seed", "")),
                      counts=res.get("counts") or count(res["values"]), values=res["values"],
                      sections=sections or [], fmt=_fmt)
    out = Path(out_dir) / "report.html"
    fd, tmp = tempfile.mkstemp(dir=out_dir, prefix=".report.", suffix=".html")
    with os.fdopen(fd, "w", encoding="utf-8") as fh:
        fh.write(html)
    os.replace(tmp, out)
    return out
