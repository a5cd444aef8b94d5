"""The layout of the tree: no import cycle between the project's modules (counting imports
inside functions too), and the application's modules stay small (one job each)."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("meshes", "fem", "placement", "synthesis", "flexgage")


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for f in (ROOT / pkg).rglob("*.py"):
            name = ".".join(f.relative_to(ROOT).with_suffix("").parts)
            out[name.removesuffix(".__init__")] = f
    return out


def _graph(mods: dict[str, Path]) -> dict[str, set[str]]:
    """Module -> project modules it imports (a submodule's import of its own package's
    ``__init__`` is the normal way Python runs packages and is not an edge)."""
    def known(t: str) -> str:
        while t and t not in mods:
            t = t.rpartition(".")[0]
        return t

    graph: dict[str, set[str]] = {}
    for m, f in mods.items():
        edges = set()
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    base = m.split(".") if f.name == "__init__.py" else m.split(".")[:-1]
                    base = base[:len(base) - node.level + 1]
                    target = ".".join(base + ([node.module] if node.module else []))
                else:
                    target = node.module or ""
                names = [target] + [f"{target}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            else:
                continue
            edges |= {known(t) for t in names}
        graph[m] = {t for t in edges if t and t != m and not m.startswith(t + ".")}
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_app_no_import_cycles():
    mods = _modules()
    assert len(mods) > 100
    assert _cycles(_graph(mods)) == []


def test_app_cycle_finder_finds_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_app_application_modules_are_small():
    big = {str(f.relative_to(ROOT)): n for f in (ROOT / "flexgage").rglob("*.py")
           if (n := len(f.read_text().splitlines())) > 500}
    assert big == {}


def test_app_one_mat_writer():
    """One home for the .mat layout: only synthesis.export calls scipy.io.savemat (the design
    run, flexgage synth and the examples write controller.mat through it)."""
    users = set()
    for m, f in _modules().items():
        for node in ast.walk(ast.parse(f.read_text())):
            name = (node.attr if isinstance(node, ast.Attribute) else
                    node.id if isinstance(node, ast.Name) else
                    next((a.name for a in node.names if a.name == "savemat"), None)
                    if isinstance(node, ast.ImportFrom) else None)
            if name == "savemat":
                users.add(m)
    assert users == {"synthesis.export"}


def test_app_one_placement_schema_and_defaults():
    """``[placement]`` of the design file is the placement library's schema plus the run's
    switches, with the library's defaults: the default design's placement configuration is
    ``flexgage place``'s default (``load_config(None)``) but for what the run sets itself."""
    from flexgage.design import default_design
    from flexgage.schema import PLACEMENT_RUN, SCHEMA, SET_BY_THE_RUN
    from flexgage.stages import plan
    from placement.config import OPTIONS, load_config

    assert set(SCHEMA["placement"]) == set(PLACEMENT_RUN) | (set(OPTIONS) - set(SET_BY_THE_RUN))
    for k in set(OPTIONS) - set(SET_BY_THE_RUN):
        assert SCHEMA["placement"][k].check is OPTIONS[k].check, k
    run = next(t for t in plan(default_design()) if t.name == "placement").inputs["config"]
    place = load_config(None).to_dict()
    differ = {k for k in place if place[k] != run[k]}
    assert differ <= set(SET_BY_THE_RUN), {k: (place[k], run[k]) for k in differ}
