"""The study file (``study.toml``): which design keys vary, how, and what is computed.

::

    [study]
    kind = "montecarlo"        # grid | sample | montecarlo | optimize
    n = 64
    seed = 1

    [parameters."geometry.suspension.hinge_thickness"]
    distribution = "normal"    # mean = the design's value unless given
    tolerance = 0.03           # +-3 % = +-3 sigma (``sigmas``)

Every check happens before any work (:func:`parse_study`): unknown tables and keys of the
study file, unknown design keys (with the allowed ones), values of the wrong type, a
parameter whose extreme value the design schema refuses on its own (an impossible range:
a negative thickness, ``modes.count = 0``), a combination the schema refuses. A combination
of geometry parameters that cannot be built (a window wider than its hinge) is not an
error of the study: that variant becomes a failed row with the generator's reason.
The schema is in ``docs/studies.md``.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..design import Design
from ..schema import Key, _atleast, _nonneg, _positive, _show, _table
from ..errors import DesignError
from . import sampling
from .columns import check_expression
from .keys import NUMERIC, DesignKey, base_tables, design_key, variant_design
from .checks import (check_axis, check_outputs_reached, check_size, check_values, extremes,
                     plan_checks)
from ..where import STUDY_TABLES, locate

__all__ = ["Study", "Parameter", "Constraint", "parse_study", "load_study", "KINDS"]

KINDS = ("grid", "sample", "montecarlo", "optimize")
METHODS = {"grid": ("",), "sample": ("lhs", "sobol", "halton", "random"),
           "montecarlo": ("random", "lhs", "sobol", "halton"),
           "optimize": ("differential_evolution", "nelder-mead")}

STUDY = {
    "kind": Key("str", "grid", "what the study does", choices=KINDS),
    "combine": Key("str", "product", "grid: full factorial or the i-th values together",
                   choices=("product", "zip")),
    "method": Key("str", "", "sampler (sample, montecarlo) or optimizer (optimize); default: "
                  "lhs, random, differential_evolution"),
    "n": Key("int", 0, "sample, montecarlo (required): number of points (with sobol_indices: "
             "base samples, giving n (d + 2) variants for d keys)", check=_atleast(1)),
    "seed": Key("int", 0, "seed of the sampler / optimizer", check=_nonneg),
    "sobol_indices": Key("bool", False, "sample: the Saltelli design, for Sobol' indices"),
    "objective": Key("str", "", "optimize: the output (or expression of outputs) to optimize"),
    "sense": Key("str", "minimize", "optimize: minimize or maximize", choices=("minimize", "maximize")),
    "maxiter": Key("int", 10, "optimize: generations (DE) or iterations (Nelder-Mead)",
                   check=_atleast(1)),
    "popsize": Key("int", 5, "optimize, DE: population = popsize x parameters", check=_atleast(1)),
    "tol": Key("float", 0.01, "optimize: relative convergence tolerance", check=_positive),
    "max_evaluations": Key("int", 200, "optimize, Nelder-Mead: designs evaluated at most",
                           check=_atleast(1)),
    "keep_results": Key("bool", False, "also write each successful variant's full results "
                        "folder (the design run's, with report.html) to variants/NNNN/"),
    "through": Key("str", "synthesis", "last stage run per variant",
                   choices=("mesh", "modes", "placement", "synthesis")),
}
GRID_AXIS = ("values", "linspace", "logspace", "geomspace")
GRID_PARAM = dict.fromkeys(GRID_AXIS)  # checked by _parameter (values may be of any type)
RANGE_PARAM = {
    "bounds": Key("floats", [], "[low, high]", length=2),
    "scale": Key("str", "linear", "linear or log spacing within the bounds", choices=("linear", "log")),
}
MC_PARAM = {
    "distribution": Key("str", "normal", "tolerance distribution",
                        choices=("normal", "uniform", "truncnorm")),
    "mean": Key("optfloat", None, "mean (default: the design's value)"),
    "std": Key("optfloat", None, "standard deviation", check=_positive),
    "low": Key("optfloat", None, "lower limit (uniform, truncnorm)"),
    "high": Key("optfloat", None, "upper limit (uniform, truncnorm)"),
    "tolerance": Key("optfloat", None, "relative tolerance: the band mean x (1 +- t), which "
                     "is `sigmas` standard deviations wide for normal and truncnorm, and the "
                     "range of uniform", check=_positive),
    "sigmas": Key("float", 3.0, "standard deviations in the tolerance band", check=_positive),
}
PARAM_TABLE = {"grid": GRID_PARAM, "sample": RANGE_PARAM, "optimize": RANGE_PARAM,
               "montecarlo": MC_PARAM}
CONSTRAINT = {
    "output": Key("str", "", "output (or expression of outputs) constrained"),
    "min": Key("optfloat", None, "lower limit"),
    "max": Key("optfloat", None, "upper limit"),
}


@dataclass(frozen=True)
class Parameter:
    """One varied design key and how it varies (exactly one of the fields below is set)."""

    key: DesignKey
    values: tuple[Any, ...] | None = None           # grid
    bounds: tuple[float, float] | None = None       # sample, optimize
    log: bool = False
    distribution: sampling.Distribution | None = None  # montecarlo

    @property
    def name(self) -> str:
        return self.key.name

    def from_unit(self, u: np.ndarray) -> list[Any]:
        """Values for unit samples ``u`` (n,) (integers rounded for integer keys)."""
        if self.distribution is not None:
            x = self.distribution.ppf(u)
        else:
            x = sampling.scale_unit(u, *self.bounds, log=self.log)
        if self.key.kind == "int":
            return [int(round(v)) for v in x]
        return [float(v) for v in x]

    def describe(self) -> str:
        if self.values is not None:
            return ", ".join(_show(v) for v in self.values)
        if self.distribution is not None:
            return self.distribution.describe()
        lo, hi = self.bounds
        return f"[{lo:.6g}, {hi:.6g}]" + (" (log)" if self.log else "")


@dataclass(frozen=True)
class Constraint:
    """``min <= output <= max`` on an output expression (optimization)."""

    output: str
    min: float | None
    max: float | None

    def violation(self, value: float) -> float:
        """0 when satisfied, else the distance to the limit (inf for NaN)."""
        if not math.isfinite(value):
            return math.inf
        lo = 0.0 if self.min is None else max(0.0, self.min - value)
        hi = 0.0 if self.max is None else max(0.0, value - self.max)
        return lo + hi


@dataclass
class Study:
    """A validated study.

    ``points`` holds the input values of each variant for grid, sample and Monte Carlo
    studies (optimizations make theirs as they go); ``tags`` per variant the study's own
    columns (``block``/``base`` of the Saltelli design); ``infeasible`` maps a variant index
    to the reason its geometry cannot be built (known before any work).
    """

    kind: str
    options: dict[str, Any]
    parameters: list[Parameter]
    design: Design
    constraints: list[Constraint] = field(default_factory=list)
    points: list[dict[str, Any]] = field(default_factory=list)
    tags: list[dict[str, Any]] = field(default_factory=list)
    infeasible: dict[int, str] = field(default_factory=dict)
    path: Path | None = None
    text: str = ""

    @property
    def method(self) -> str:
        return self.options["method"]

    @property
    def names(self) -> list[str]:
        return [p.name for p in self.parameters]

    def design_of(self, values: dict[str, Any]) -> Design:
        """The validated design of one variant (input values by dotted key)."""
        keys = {p.key: values[p.name] for p in self.parameters}
        return variant_design(self.design, self._base, keys)

    _base: dict[str, Any] = field(default_factory=dict, repr=False)


def load_study(path: str | Path, design: Design) -> Study:
    """Read and validate a study file against ``design``."""
    p = Path(path)
    if not p.is_file():
        raise DesignError(f"{p}: " + ("is a folder, not a study file; give the .toml file"
                                      if p.is_dir() else "no such study file"))
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise DesignError(f"{p}: not a UTF-8 text file") from None
    return parse_study(text.removeprefix("\ufeff"), design, p)  # a BOM skipped, as in designs


def _flatten(where: str, raw: Any, prefix: str = "") -> dict[str, dict]:
    """``[parameters."a.b"]`` and ``[parameters.a.b]`` alike -> {"a.b": table}."""
    if not isinstance(raw, dict):
        raise DesignError(f"{where}: expected a table, got {type(raw).__name__}")
    out: dict[str, dict] = {}
    words = set(GRID_AXIS) | set(RANGE_PARAM) | set(MC_PARAM)
    for k, v in raw.items():
        name = f"{prefix}{k}"
        if not isinstance(v, dict):
            raise DesignError(f"{where}.{name}: expected a table such as "
                              f"[parameters.\"{name}\"] values = [...]")
        if words & set(v) or not any(isinstance(x, dict) for x in v.values()):
            out[name] = v
        else:
            out.update(_flatten(where, v, name + "."))
    return out


def parse_study(text: str, design: Design, path: str | Path | None = None) -> Study:
    """Parse and validate a study file's text against ``design`` (before any work).

    Raises
    ------
    DesignError
        One line naming the study file and the key.
    """
    where = str(path) if path else "study"
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:  # its message says "(at line L, column C)"
        raise DesignError(f"{where}: not valid TOML ({exc})") from None
    try:
        study = _parse(raw, design)
    except DesignError as exc:
        raise DesignError(locate(str(exc), text, where, STUDY_TABLES)) from None
    study.path = Path(path) if path else None
    study.text = text
    return study


def _parse(raw: dict[str, Any], design: Design) -> Study:
    for t in raw:
        if t not in ("study", "parameters", "constraints"):
            raise DesignError(f"unknown table [{t}]; allowed are constraints, parameters, study")
    opts = _table("study", STUDY, raw.get("study", {}))
    kind = opts["kind"]
    methods = METHODS[kind]
    if not opts["method"]:
        opts["method"] = methods[0]
    elif opts["method"] not in methods:
        raise DesignError(f"study.method = {_show(opts['method'])}: for kind = {_show(kind)} "
                          "allowed are " + ", ".join(_show(m) for m in methods if m))
    raw_st = raw.get("study", {})
    for k, kinds in (("n", ("sample", "montecarlo")), ("combine", ("grid",)),
                     ("sobol_indices", ("sample",)),
                     *[(k, ("optimize",)) for k in ("objective", "sense", "maxiter", "popsize",
                                                    "tol", "max_evaluations")]):
        if k in raw_st and kind not in kinds:
            raise DesignError(f"study.{k} is not used by kind = {_show(kind)}")
    if kind in ("sample", "montecarlo") and "n" not in raw_st:
        raise DesignError(f"study.n is required for kind = {_show(kind)}")
    specs = _flatten("parameters", raw.get("parameters", {}))
    if not specs:
        raise DesignError("no [parameters.\"KEY\"] table: name at least one design key to vary")
    params = [_parameter(kind, name, spec, design) for name, spec in specs.items()]
    study = Study(kind, opts, params, design, _base=base_tables(design))
    if kind == "optimize":
        _optimize_checks(study, raw.get("constraints", []))
    elif "constraints" in raw:
        raise DesignError("[[constraints]] is only used by kind = \"optimize\"")
    check_size(study)
    _check_ranges(study)
    if kind != "optimize":
        _make_points(study)
        _check_points(study)
    return study


def _parameter(kind: str, name: str, spec: dict, design: Design) -> Parameter:
    where = f"parameters.\"{name}\""
    try:
        key = design_key(design, name)
    except DesignError as exc:
        raise DesignError(f"{where}: {exc}") from None
    schema = PARAM_TABLE[kind]
    for k in spec:
        if k not in schema:
            raise DesignError(f"unknown key {where}.{k} for kind = {_show(kind)}; allowed are "
                              + ", ".join(schema))
    t = _table(where, schema, spec) if kind != "grid" else dict(spec)
    if kind == "grid":
        given = [k for k in GRID_AXIS if k in spec]
        if len(given) != 1:
            raise DesignError(f"{where}: give exactly one of {', '.join(GRID_AXIS)}")
        axis = given[0]
        v = spec[axis]
        if not isinstance(v, list) or not v:
            raise DesignError(f"{where}.{axis}: expected a non-empty array")
        if axis != "values":
            if key.kind not in NUMERIC:
                raise DesignError(f"{where}.{axis}: {name} is not a number; use values = [...]")
            if (len(v) != 3 or any(isinstance(x, bool) or not isinstance(x, (int, float)) for x in v)
                    or not isinstance(v[2], int) or v[2] < 1):
                raise DesignError(f"{where}.{axis} = {_show(v)}: expected [start, stop, n] "
                                  "with an integer n >= 1")
            if axis == "geomspace" and not (v[0] > 0 and v[1] > 0):
                raise DesignError(f"{where}.geomspace = {_show(v)}: the ends must be > 0")
            check_axis(where, axis, v)
        vals = sampling.grid_axis({axis: v})
        check_values(where, axis, v, vals, key.kind)
        if key.kind == "int":
            if any(float(x) != int(x) for x in vals):
                raise DesignError(f"{where}: {name} is an integer key; the axis gives "
                                  + ", ".join(f"{x:g}" for x in vals))
            vals = [int(x) for x in vals]
        return Parameter(key, values=tuple(vals))
    if key.kind not in NUMERIC:
        raise DesignError(f"{where}: {name} is a {key.kind}; kind = {_show(kind)} varies numbers "
                          "(use a grid with values = [...])")
    if kind in ("sample", "optimize"):
        if not t["bounds"]:
            raise DesignError(f"{where}.bounds = [low, high] is required for kind = {_show(kind)}")
        lo, hi = t["bounds"]
        if not lo < hi:
            raise DesignError(f"{where}.bounds = {_show(t['bounds'])}: low must be < high")
        if t["scale"] == "log" and lo <= 0:
            raise DesignError(f"{where}.bounds = {_show(t['bounds'])}: scale = \"log\" needs low > 0")
        return Parameter(key, bounds=(lo, hi), log=t["scale"] == "log")
    if key.kind != "float":
        raise DesignError(f"{where}: {name} is an integer; tolerances are for continuous keys")
    return Parameter(key, distribution=_distribution(where, t, float(key.nominal)))


def _distribution(where: str, t: dict, nominal: float) -> sampling.Distribution:
    kind = t["distribution"]
    mean = nominal if t["mean"] is None else t["mean"]
    tol, std, lo, hi = t["tolerance"], t["std"], t["low"], t["high"]
    if tol is not None and (std is not None or lo is not None or hi is not None):
        raise DesignError(f"{where}: tolerance excludes std, low and high")
    if tol is not None and mean == 0:
        raise DesignError(f"{where}.tolerance is relative to the mean, which is 0; give std or low/high")
    band = None if tol is None else tol * abs(mean)
    if kind == "uniform":
        if std is not None:
            raise DesignError(f"{where}.std: not used by distribution = \"uniform\"")
        if band is not None:
            lo, hi = mean - band, mean + band
        if lo is None or hi is None:
            raise DesignError(f"{where}: distribution = \"uniform\" needs low and high, or tolerance")
        if not lo < hi:
            raise DesignError(f"{where}: low = {lo!r} must be < high = {hi!r}")
        return sampling.Distribution("uniform", mean=(lo + hi) / 2, low=lo, high=hi)
    if band is not None:
        std = band / t["sigmas"]
    if std is None:
        raise DesignError(f"{where}: distribution = {_show(kind)} needs std or tolerance")
    if kind == "normal":
        if lo is not None or hi is not None:
            raise DesignError(f"{where}: low/high truncate the normal: use distribution = \"truncnorm\"")
        return sampling.Distribution("normal", mean=mean, std=std)
    if band is not None:
        lo, hi = mean - band, mean + band
    lo = mean - t["sigmas"] * std if lo is None else lo
    hi = mean + t["sigmas"] * std if hi is None else hi
    if not lo < hi:
        raise DesignError(f"{where}: low = {lo!r} must be < high = {hi!r}")
    if not lo <= mean <= hi:
        raise DesignError(f"{where}: the mean {mean!r} lies outside [low, high] = [{lo!r}, {hi!r}]")
    return sampling.Distribution("truncnorm", mean=mean, std=std, low=lo, high=hi)


def _optimize_checks(study: Study, constraints: Any) -> None:
    opts = study.options
    if not opts["objective"]:
        raise DesignError("study.objective is required for kind = \"optimize\" (e.g. \"pes_sigma_nm\")")
    try:
        check_expression(opts["objective"])
    except ValueError as exc:
        raise DesignError(f"study.objective: {exc}") from None
    if not isinstance(constraints, list):
        raise DesignError("constraints: expected an array of tables [[constraints]]")
    for i, c in enumerate(constraints):
        t = _table(f"constraints[{i}]", CONSTRAINT, c)
        if not t["output"]:
            raise DesignError(f"constraints[{i}].output is required")
        try:
            check_expression(t["output"])
        except ValueError as exc:
            raise DesignError(f"constraints[{i}].output: {exc}") from None
        if t["min"] is None and t["max"] is None:
            raise DesignError(f"constraints[{i}]: give min, max or both")
        if t["min"] is not None and t["max"] is not None and not t["min"] <= t["max"]:
            raise DesignError(f"constraints[{i}]: min must be <= max")
        study.constraints.append(Constraint(t["output"], t["min"], t["max"]))
    check_outputs_reached(study)
    if study.constraints and study.method == "nelder-mead":
        raise DesignError("constraints need method = \"differential_evolution\" (Nelder-Mead "
                          "handles bounds only)")


def _check_ranges(study: Study) -> None:
    """Each parameter's extreme values, alone on the base design: the schema and the cheap
    input checks of the design run must accept them (an impossible range otherwise)."""
    from ..errors import USER_ERRORS

    points: list[dict[str, Any]] = []
    if study.kind == "montecarlo":
        _make_points(study)
        points = study.points
    for p in study.parameters:
        for v in extremes(p, points):
            try:
                plan_checks(study, variant_design(study.design, study._base, {p.key: v}))
            except USER_ERRORS as exc:
                raise DesignError(f"parameters.\"{p.name}\": the value {_show(v)} is impossible: "
                                  f"{exc}") from None


def _make_points(study: Study) -> None:
    """The input values of every variant (grid, sample, montecarlo)."""
    ps, opts = study.parameters, study.options
    study.points, study.tags = [], []
    if study.kind == "grid":
        axes = [list(p.values) for p in ps]
        if opts["combine"] == "zip" and len({len(a) for a in axes}) > 1:
            raise DesignError("study.combine = \"zip\" needs axes of equal length; lengths are "
                              + ", ".join(f"{p.name}: {len(a)}" for p, a in zip(ps, axes)))
        for combo in sampling.combine(axes, opts["combine"]):
            study.points.append(dict(zip(study.names, combo)))
            study.tags.append({})
        return
    n, d, method = opts["n"], len(ps), opts["method"]
    if method == "sobol" and 2 ** (n.bit_length() - 1) != n:
        raise DesignError(f"study.n = {n}: the Sobol' sequence needs a power of 2 "
                          f"(e.g. {2 ** n.bit_length()})")
    if study.kind == "sample" and opts["sobol_indices"]:
        u2 = sampling.unit_samples(method, n, 2 * d, opts["seed"])
        u, blocks, base = sampling.saltelli_blocks(u2)
        study.tags = [{"block": b, "base": int(j)} for b, j in zip(blocks, base)]
    else:
        u = sampling.unit_samples(method, n, d, opts["seed"])
        study.tags = [{} for _ in range(n)]
    cols = [p.from_unit(u[:, i]) for i, p in enumerate(ps)]
    study.points = [dict(zip(study.names, vals)) for vals in zip(*cols)]


def _check_points(study: Study) -> None:
    """Every variant through the schema (a combination it refuses is an error of the study)
    and the cheap geometry checks (a combination that cannot be built is a failed row)."""
    from ..errors import USER_ERRORS

    for i, pt in enumerate(study.points):
        try:
            d = study.design_of(pt)
        except DesignError as exc:
            shown = ", ".join(f"{k} = {_show(v)}" for k, v in pt.items())
            raise DesignError(f"variant {i} ({shown}): {exc}") from None
        try:
            plan_checks(study, d)
        except USER_ERRORS as exc:
            study.infeasible[i] = str(exc).splitlines()[0]


def schema_markdown() -> str:
    """The key tables of ``docs/studies.md`` (generated from the schema; a test checks that
    the document contains them verbatim)."""
    from ..schema import key_table

    def table(head: str, keys: dict[str, Key]) -> list[str]:
        return key_table(head, keys, blank=(None, ""))

    lines = table("`[study]`", STUDY)
    lines += ["#### `[parameters.\"KEY\"]` of a grid\n",
              "Exactly one of: `values = [...]` (any type the key takes), "
              "`linspace = [start, stop, n]`, `logspace = [start_exp, stop_exp, n]` (base-10 "
              "exponents, as numpy and MATLAB), `geomspace = [start, stop, n]` (end values).", ""]
    lines += table("`[parameters.\"KEY\"]` of a sample or an optimization", RANGE_PARAM)
    lines += table("`[parameters.\"KEY\"]` of a Monte Carlo study", MC_PARAM)
    lines += table("`[[constraints]]` of an optimization", CONSTRAINT)
    return "\n".join(lines)
