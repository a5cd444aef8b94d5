"""Store a :class:`meshes.Mesh` as ``.npz`` + JSON (no pickles) for the stage cache.

>>> import tempfile, numpy as np
>>> from meshes import Mesh
>>> m = Mesh(nodes=np.eye(3), cells={"tri3": [[0, 1, 2]]},
...          regions={"hinge": {"tri3": np.array([0])}}, node_sets={"clamp": np.array([0, 1])},
...          source="demo")
>>> p = Path(tempfile.mkdtemp()) / "mesh.npz"
>>> save_mesh(m, p)
>>> m2 = load_mesh(p)
>>> m2.regions["hinge"]["tri3"].tolist(), m2.node_sets["clamp"].tolist(), m2.source
([0], [0, 1], 'demo')
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from meshes import Mesh

__all__ = ["save_mesh", "load_mesh", "mesh_summary"]


def save_mesh(mesh: Mesh, path: Path) -> None:
    """Write ``mesh`` to ``path`` (.npz) and ``path.with_suffix('.index.json')``."""
    arrays: dict[str, np.ndarray] = {"nodes": mesh.nodes, "node_ids": np.asarray(mesh.node_ids)}
    index: dict = {"cells": [], "regions": [], "node_sets": [], "source": mesh.source,
                   "info": _jsonable(mesh.info)}
    for kind, conn in sorted(mesh.cells.items()):
        arrays[f"cells_{kind}"] = conn
        arrays[f"cell_ids_{kind}"] = np.asarray(mesh.cell_ids.get(kind, np.arange(1, len(conn) + 1)))
        index["cells"].append(kind)
    for i, (name, by_kind) in enumerate(sorted(mesh.regions.items())):
        kinds = []
        for kind, idx in sorted(by_kind.items()):
            arrays[f"region{i}_{kind}"] = np.asarray(idx, dtype=np.int64)
            kinds.append(kind)
        index["regions"].append([name, kinds])
    for i, (name, idx) in enumerate(sorted(mesh.node_sets.items())):
        arrays[f"nodeset{i}"] = np.asarray(idx, dtype=np.int64)
        index["node_sets"].append(name)
    with open(path, "wb") as f:
        np.savez(f, **arrays)
    path.with_suffix(".index.json").write_text(json.dumps(index, sort_keys=True, indent=1) + "\n")


def load_mesh(path: Path) -> Mesh:
    """Read what :func:`save_mesh` wrote."""
    index = json.loads(path.with_suffix(".index.json").read_text())
    with np.load(path, allow_pickle=False) as z:
        cells = {k: z[f"cells_{k}"] for k in index["cells"]}
        cell_ids = {k: z[f"cell_ids_{k}"] for k in index["cells"]}
        regions = {name: {k: z[f"region{i}_{k}"] for k in kinds}
                   for i, (name, kinds) in enumerate(index["regions"])}
        node_sets = {name: z[f"nodeset{i}"] for i, name in enumerate(index["node_sets"])}
        return Mesh(nodes=z["nodes"], cells=cells, regions=regions, node_sets=node_sets,
                    node_ids=z["node_ids"], cell_ids=cell_ids, source=index["source"],
                    info=index["info"])


def _jsonable(obj):
    try:
        return json.loads(json.dumps(obj, default=lambda o: o.tolist() if hasattr(o, "tolist") else str(o)))
    except (TypeError, ValueError):
        return {}


def mesh_summary(mesh: Mesh) -> dict:
    """Counts per cell kind, per region (cells and shell area, m^2) and per node set.

    >>> from meshes import Mesh
    >>> m = Mesh(nodes=[[0, 0, 0], [1e-3, 0, 0], [0, 1e-3, 0]], cells={"tri3": [[0, 1, 2]]},
    ...          regions={"hinge": {"tri3": np.array([0])}})
    >>> s = mesh_summary(m)
    >>> s["regions"]["hinge"]["cells"], round(s["regions"]["hinge"]["area_mm2"], 6)
    (1, 0.5)
    """
    conn, kind, _ = mesh.shell_cells()
    area = _shell_areas(mesh.nodes, conn, kind)
    regions = {}
    for name in sorted(mesh.regions):
        n_cells = int(sum(len(v) for v in mesh.regions[name].values()))
        idx = mesh.shell_region_index(name)
        regions[name] = {"cells": n_cells, "area_mm2": float(area[idx].sum() * 1e6)}
    lo, hi = mesh.nodes.min(axis=0), mesh.nodes.max(axis=0)
    return {
        "source": mesh.source,
        "nodes": int(mesh.n_nodes),
        "cells": {k: int(len(v)) for k, v in sorted(mesh.cells.items())},
        "shell_elements": int(len(conn)),
        "regions": regions,
        "node_sets": {k: int(len(v)) for k, v in sorted(mesh.node_sets.items())},
        "bounding_box_mm": [(lo * 1e3).tolist(), (hi * 1e3).tolist()],
        "info": _jsonable(mesh.info),
    }


def _shell_areas(nodes: np.ndarray, conn: np.ndarray, kind: np.ndarray) -> np.ndarray:
    """Areas of tri3/quad4 cells (quads as two triangles), m^2."""
    if len(conn) == 0:
        return np.zeros(0)
    p = nodes[np.where(conn < 0, conn[:, :1], conn)]  # (E, 4, 3); triangles repeat node 0
    a = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    b = 0.5 * np.linalg.norm(np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]), axis=1)
    return a + np.where(kind == 4, b, 0.0)
