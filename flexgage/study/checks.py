"""Checks of a study file beyond its key schema, made before any work: the values of a grid
axis, the number of variants, and that an optimization's objective and constraints are
outputs the study computes.

>>> check_values('parameters."x"', "logspace", [400, 500, 3], [1e400, 1e450, 1e500], "float")
Traceback (most recent call last):
...
flexgage.errors.DesignError: parameters."x".logspace = [400, 500, 3]: gives values that are not finite numbers (inf)
"""

from __future__ import annotations

import math
from typing import Any

from ..errors import DesignError
from ..schema import _show
from .columns import check_expression, output_stage
from .keys import NUMERIC

__all__ = ["check_axis", "check_values", "check_size", "check_outputs_reached", "extremes",
           "plan_checks", "MAX_VARIANTS"]

#: The most variants a study may have: the variants are listed and checked up front
#: (about 9 ms each for a suspension geometry, 2026-12-25), so a mistyped count of a grid
#: axis (``linspace = [a, b, 100000000]``) is refused rather than spending hours checking.
MAX_VARIANTS = 100_000
STAGE_ORDER = ("mesh", "modes", "placement", "synthesis")


def check_axis(where: str, axis: str, spec: list[Any]) -> None:
    """A ``linspace``/``logspace``/``geomspace`` axis ``[start, stop, n]`` (shape checked by
    the caller): finite ends and at most :data:`MAX_VARIANTS` values, before they are made."""
    if not all(math.isfinite(x) for x in spec[:2]):
        raise DesignError(f"{where}.{axis} = {_show(spec)}: the ends must be finite numbers")
    if spec[2] > MAX_VARIANTS:
        raise DesignError(f"{where}.{axis} = {_show(spec)}: {spec[2]} values; a study has at "
                          f"most {MAX_VARIANTS} variants")


def check_values(where: str, axis: str, spec: list[Any], values: list[Any], kind: str) -> None:
    """The values of a grid axis: finite numbers when made by a spacing (``logspace =
    [400, 500, 3]`` overflows), integers for an integer key given by ``values``."""
    if axis != "values":
        bad = [x for x in values if not math.isfinite(x)]
        if bad:
            raise DesignError(f"{where}.{axis} = {_show(spec)}: gives values that are not finite "
                              f"numbers ({bad[0]:g})")
    elif kind == "int":
        bad = [x for x in values if isinstance(x, bool) or not isinstance(x, int)]
        if bad:
            raise DesignError(f"{where}.values: the key is an integer; got {_show(bad[0])}")


def check_size(study: Any) -> None:
    """At most :data:`MAX_VARIANTS` variants (a grid's product of axis lengths, a sample's
    ``n`` or its Saltelli design's ``n (d + 2)``; an optimization's at most ``maxiter + 1``
    generations of ``popsize`` x keys, or ``max_evaluations``)."""
    opts, ps = study.options, study.parameters
    if study.kind == "grid":
        lens = [len(p.values) for p in ps]
        n = math.prod(lens) if opts["combine"] == "product" else max(lens)
        what = "parameters: the grid has " + (" x ".join(map(str, lens)) + " = "
                                              if opts["combine"] == "product" else "") + str(n)
    elif study.kind in ("sample", "montecarlo"):
        sobol = study.kind == "sample" and opts["sobol_indices"]
        n = opts["n"] * (len(ps) + 2) if sobol else opts["n"]
        what = f"study.n = {opts['n']} gives {n}"
    elif study.method == "nelder-mead":
        n = opts["max_evaluations"]
        what = f"study.max_evaluations = {n} allows {n}"
    else:
        n = (opts["maxiter"] + 1) * max(5, opts["popsize"] * len(ps))
        what = f"study.maxiter = {opts['maxiter']} with popsize = {opts['popsize']} gives up to {n}"
    if n > MAX_VARIANTS:
        raise DesignError(f"{what} variants; a study has at most {MAX_VARIANTS} (split it)")


def check_outputs_reached(study: Any) -> None:
    """Every output of the objective and of the constraints is computed by a stage the
    study runs: up to ``study.through``, and enabled in the design (a PES objective with
    ``through = "modes"`` or ``synthesis.enabled = false`` would make every design NaN)."""
    from ..stages import plan

    through = study.options["through"]
    ran = {t.name for t in plan(study.design, stop_after=through) if t.status == "run"}
    exprs = [("study.objective", study.options["objective"])]
    exprs += [(f"constraints[{i}].output", c.output) for i, c in enumerate(study.constraints)]
    for where, text in exprs:
        for name in check_expression(text):
            stage = output_stage(name)
            if stage in ran:
                continue
            why = (f'study.through = "{through}" stops before it'
                   if STAGE_ORDER.index(stage) > STAGE_ORDER.index(through)
                   else f"the design does not run it ({stage}.enabled = false?)")
            raise DesignError(f"{where} = {_show(text)}: {name} is computed by the {stage} "
                              f"stage; {why}")


def extremes(p: Any, points: list[dict[str, Any]]) -> list[Any]:
    """The values of ``p`` to check on their own: every distinct value of a non-numeric
    key, else the smallest and largest value the study can give."""
    if p.values is not None:
        vals = list(p.values)
    elif p.bounds is not None:
        vals = list(p.bounds)
    else:
        lo, hi = p.distribution.support()
        vals = [v for v in (lo, hi) if math.isfinite(v)]
        vals += [pt[p.name] for pt in points] if not math.isfinite(lo) or not math.isfinite(hi) else []
    if p.key.kind in NUMERIC and vals:
        vals = [min(vals), max(vals)]
        if p.key.kind == "int":
            vals = [int(round(v)) for v in vals]
    uniq: list[Any] = []
    for v in vals:
        if v not in uniq:
            uniq.append(v)
    return uniq


def plan_checks(study: Any, design: Any) -> None:
    """The checks the design run makes before any work (:func:`flexgage.stages.plan`:
    suspension parameters, mesh file, placement configuration)."""
    from ..stages import plan

    plan(design, stop_after=study.options["through"])
