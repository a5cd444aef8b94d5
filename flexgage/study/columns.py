"""The columns of a study table: each stage's summary outputs, flattened to scalars, and
the small expression language of objectives and constraints.

One row per variant: its inputs (the dotted design keys), ``status`` (``ok`` or
``failed``), ``failed_stage`` and ``reason`` (one line), then the outputs below. Each stage
contributes a *fragment* (a flat dict) computed from the stage's own JSON payloads -- the
data contracts of the results folder (``modes.json``, ``placement.json``,
``synthesis.json``) -- so a fragment is the same whether the stage ran or came from the
cache, and shared stages share it.

>>> modes_fragment({"frequencies_hz": [2600.0, 4550.0], "mode_labels": ["B1 (first bending)",
...                 "T1 (first torsion)"]})["f_T1_hz"]
4550.0
>>> evaluate("f_S1_hz - f_T1_hz", {"f_S1_hz": 13.4e3, "f_T1_hz": 4.6e3})
8800.0
"""

from __future__ import annotations

import ast
import math
import operator
import re
from typing import Any

from ..stages.synthesis_value import summary_keys

__all__ = ["OUTPUTS", "modes_fragment", "placement_fragment", "synthesis_fragment",
           "mesh_fragment", "output_names", "check_expression", "evaluate", "order_columns"]

#: Fixed output columns -> meaning (SI units unless the name says otherwise).
OUTPUTS: dict[str, str] = {
    "nodes": "mesh nodes",
    "shell_elements": "shell elements of the mesh",
    "n_modes": "flexible modes computed",
    "gage_element": "best gage: element id",
    "gage_region": "best gage: region",
    "gage_surface": "best gage: sheet surface",
    "gage_theta_deg": "best gage: angle, degrees",
    "gage_x_m": "best gage: element centroid x, m",
    "gage_y_m": "best gage: element centroid y, m",
    "gage_z_m": "best gage: element centroid z, m",
    "gage_criterion": "ranking criterion of the placement",
    "gage_cost": "best gage: value of the ranking criterion (LQG costs in m^2)",
    "gage_validity": "best gage: validity of Oldham's approximation, eq. 28 (>> 1: valid)",
    "required_resolution": "strain resolution the gage needs for its hardest mode, strain/nm",
    "hardest_mode": "the mode needing the finest gage resolution (1-based)",
    "pes_sigma_nm": "closed-loop PES sigma, nm",
    "pes_3sigma_nm": "closed-loop PES 3 sigma, nm",
    "pes_sigma_without_gages_nm": "PES sigma of the reference design without gage feedback, nm",
    "u_vcm_sigma_v": "VCM voltage sigma, V",
    "closed_loop_stable": "closed loop stable",
    "gain_margin_db": "VCM loop gain margin, dB",
    "phase_margin_deg": "VCM loop phase margin, degrees",
    "crossover_hz": "VCM loop gain crossover, Hz",
    "disk_margin_db": "VCM loop disk gain margin, dB",
    "max_sensitivity_db": "peak of the sensitivity function, dB",
    "synthesis_method": "controller synthesis method",
    **summary_keys(),  # the gage's worth: no gage / best gage / poor gage (synthesis stage)
}
_PATTERNS = (
    (re.compile(r"^f(\d+)_hz$"), "frequency of flexible mode N, Hz"),
    (re.compile(r"^f_([A-Z][a-z]*\d+)_hz$"), "frequency of the mode labelled e.g. T1, Hz"),
    (re.compile(r"^mode(\d+)$"), "label of flexible mode N (e.g. T1)"),
)
#: Leading columns of every table, before the inputs.
HEAD = ("variant",)
#: Columns after the inputs.
STATUS = ("status", "failed_stage", "reason")


def _short(label: str) -> str:
    """``"T1 (first torsion)"`` -> ``"T1"``."""
    return label.split(" ", 1)[0]


def mesh_fragment(summary: dict[str, Any]) -> dict[str, Any]:
    """Columns of the mesh stage from its ``mesh.json`` summary."""
    return {"nodes": summary.get("nodes"), "shell_elements": summary.get("shell_elements")}


def modes_fragment(info: dict[str, Any]) -> dict[str, Any]:
    """Columns of the modes stage from ``modes.json``: ``f1_hz``..., ``mode1``... and
    ``f_<label>_hz`` by mode type (B1, T1, S1...; the first mode of a label when the
    classifier gives two), so that a tolerance study follows T1 even when modes swap order."""
    f = info["frequencies_hz"]
    out: dict[str, Any] = {"n_modes": len(f)}
    for k, fk in enumerate(f):
        out[f"f{k + 1}_hz"] = float(fk)
    for k, lab in enumerate(info.get("mode_labels", [])):
        s = _short(lab)
        out[f"mode{k + 1}"] = s
        out.setdefault(f"f_{s}_hz", float(f[k]))
    return out


def placement_fragment(info: dict[str, Any], centroid: tuple[float, float, float] | None
                       ) -> dict[str, Any]:
    """Columns of the placement stage from ``placement.json`` (its ``best`` list and
    ``requirement``) and the best element's centroid (m)."""
    b = info["best"][0]
    rank_by = info.get("rank_by", "lqg_exact")
    req = info.get("requirement") or {}
    out = {"gage_element": int(b["element"]), "gage_region": b.get("region"),
           "gage_surface": b.get("surface"), "gage_theta_deg": float(b["theta_deg"]),
           "gage_criterion": rank_by, "gage_cost": _float(b.get(rank_by)),
           "gage_validity": _float(b.get("validity")),
           "required_resolution": _float(req.get("required_resolution")),
           "hardest_mode": req.get("hardest_mode")}
    if centroid is not None:
        out.update(gage_x_m=float(centroid[0]), gage_y_m=float(centroid[1]),
                   gage_z_m=float(centroid[2]))
    return out


def synthesis_fragment(info: dict[str, Any]) -> dict[str, Any]:
    """Columns of the synthesis stage from ``synthesis.json`` (results-folder layout, or
    the cache entry's with the figures under ``"figures"``)."""
    figs = info.get("figures", info)
    out = {"synthesis_method": info.get("method"),
           "pes_sigma_nm": _float(figs.get("pes_sigma_nm")),
           "pes_3sigma_nm": _float(figs.get("pes_3sigma_nm")),
           "pes_sigma_without_gages_nm": _float(figs.get("pes_sigma_without_gages_nm")),
           "u_vcm_sigma_v": _float(figs.get("u_vcm_sigma_v")),
           "closed_loop_stable": figs.get("closed_loop_stable"),
           "max_sensitivity_db": _float(figs.get("max_sensitivity_db")),
           **{k: _float(figs.get(k)) for k in summary_keys()}}
    margins = figs.get("margins") or []
    vcm = next((m for m in margins if m.get("loop") == "u_vcm"), margins[0] if margins else None)
    if vcm:
        out.update(gain_margin_db=_float(vcm.get("gain_margin_db")),
                   phase_margin_deg=_float(vcm.get("phase_margin_deg")),
                   crossover_hz=_float(vcm.get("gain_crossover_hz")),
                   disk_margin_db=_float(vcm.get("disk_gain_margin_db")))
    return out


def _float(v: Any) -> float | None:
    return None if v is None else float(v)


def output_names() -> str:
    """Text listing the output columns (for error messages)."""
    return ", ".join(list(OUTPUTS) + ["f<N>_hz", "f_<label>_hz (e.g. f_T1_hz)"])


def _known(name: str) -> bool:
    return name in OUTPUTS or any(p.match(name) for p, _ in _PATTERNS)


#: Outputs that are text (labels), not numbers: not usable in an objective or a constraint.
TEXT_OUTPUTS = ("gage_region", "gage_surface", "gage_criterion", "synthesis_method")
#: The stage computing each fixed output (the frequencies and mode labels: ``modes``).
OUTPUT_STAGE = {**dict.fromkeys(("nodes", "shell_elements"), "mesh"),
                **{k: "placement" for k in OUTPUTS if k.startswith("gage_")},
                "required_resolution": "placement", "hardest_mode": "placement",
                "n_modes": "modes"}


def output_stage(name: str) -> str:
    """The stage whose columns hold the output ``name`` (a known output)."""
    if name in OUTPUT_STAGE:
        return OUTPUT_STAGE[name]
    return "synthesis" if name in OUTPUTS else "modes"


# ----------------------------------------------------------------------------------------
# objective / constraint expressions: names of output columns, numbers, + - * / **, abs,
# min, max, log10, sqrt.
# ----------------------------------------------------------------------------------------
_BINOPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
           ast.Div: operator.truediv, ast.Pow: operator.pow}
_FUNCS = {"abs": abs, "min": min, "max": max, "log10": math.log10, "sqrt": math.sqrt}


def check_expression(text: str) -> list[str]:
    """The output names used by ``text``; ValueError naming what is not allowed."""
    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError:
        raise ValueError(f"{text!r} is not an expression") from None
    names: list[str] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Name):
            if node.id in _FUNCS:
                continue
            if not _known(node.id):
                raise ValueError(f"{node.id!r} is not an output; outputs are {output_names()}")
            if node.id in TEXT_OUTPUTS or _PATTERNS[2][0].match(node.id):
                raise ValueError(f"{node.id!r} is a text output (a label), not a number")
            names.append(node.id)
        elif isinstance(node, ast.Call):
            if not (isinstance(node.func, ast.Name) and node.func.id in _FUNCS):
                raise ValueError(f"{text!r}: only the functions {', '.join(_FUNCS)} are allowed")
        elif not isinstance(node, (ast.Expression, ast.BinOp, ast.UnaryOp, ast.Constant,
                                   ast.Load, ast.USub, ast.UAdd, *_BINOPS)):
            raise ValueError(f"{text!r}: {type(node).__name__} is not allowed")
    if not names:
        raise ValueError(f"{text!r} uses no output")
    return names


def evaluate(text: str, row: dict[str, Any]) -> float:
    """Value of the expression ``text`` on a table row; NaN when an output it uses is
    missing (a failed stage, a mode type not among the computed modes)."""

    def ev(node: ast.AST) -> float:
        if isinstance(node, ast.Expression):
            return ev(node.body)
        if isinstance(node, ast.Constant):
            return float(node.value)
        if isinstance(node, ast.Name):
            v = row.get(node.id)
            if v is None or isinstance(v, str):
                raise KeyError(node.id)
            return float(v)
        if isinstance(node, ast.UnaryOp):
            return -ev(node.operand) if isinstance(node.op, ast.USub) else ev(node.operand)
        if isinstance(node, ast.BinOp):
            return _BINOPS[type(node.op)](ev(node.left), ev(node.right))
        if isinstance(node, ast.Call):
            return float(_FUNCS[node.func.id](*[ev(a) for a in node.args]))
        raise ValueError(type(node).__name__)  # pragma: no cover - checked before

    try:
        v = ev(ast.parse(text, mode="eval"))
    except (KeyError, ZeroDivisionError, ValueError, OverflowError):
        return float("nan")
    return v if math.isfinite(v) else float("nan")


def order_columns(inputs: list[str], extra: list[str], rows: list[dict[str, Any]]) -> list[str]:
    """Deterministic column order: variant, the study's own columns (``extra``), inputs,
    status, the fixed outputs in :data:`OUTPUTS` order, then mode columns in natural order."""
    present: set[str] = set()
    for r in rows:
        present.update(r)
    cols = [c for c in HEAD] + [c for c in extra if c in present] + list(inputs) + list(STATUS)
    cols += [c for c in OUTPUTS if c in present]
    rest = sorted(present - set(cols), key=_natural)
    return cols + rest


def _natural(name: str) -> tuple:
    return tuple(int(t) if t.isdigit() else t for t in re.split(r"(\d+)", name))
