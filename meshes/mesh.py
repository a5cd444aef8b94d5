"""The project's mesh value: nodes, cells by kind, named regions and node sets.

Every reader in :mod:`meshes` returns a :class:`Mesh` in SI units (metres). Lengths are
converted once, at the reader.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .cards import DeckCards, Material, ShellSectionCard, BoundaryCard  # noqa: F401  (re-exported)
from .errors import MeshError

#: Cell kinds understood by the project and their node counts.
CELL_KINDS: dict[str, int] = {"tri3": 3, "quad4": 4, "line2": 2, "vertex": 1}

#: Shell kinds, in the order in which :meth:`Mesh.shell_cells` numbers them.
SHELL_KINDS: tuple[str, ...] = ("tri3", "quad4")


@dataclass
class Mesh:
    """A mesh in SI units.

    Attributes
    ----------
    nodes : (N, 3) float array
        Node coordinates, m.
    cells : dict[str, (n, k) int array]
        Connectivity by kind (``"tri3"``, ``"quad4"``, ``"line2"``, ``"vertex"``) as 0-based
        row indices into ``nodes``.
    regions : dict[str, dict[str, int array]]
        Named cell sets: region name -> cell kind -> row indices into ``cells[kind]``.
    node_sets : dict[str, int array]
        Named node sets (0-based indices into ``nodes``).
    node_ids : (N,) int array
        The node numbers of the source file (1-based for most formats), for messages.
    cell_ids : dict[str, (n,) int array]
        The element numbers of the source file, per kind (gmsh's element tags, the decks'
        element ids); no number is shared by two shell/beam kinds (``meshes.validate``), the
        facets of a split element share their parent's. Kinds given without ids are numbered on
        from the largest id given, in ``CELL_KINDS`` order.
    source : str
        File the mesh came from (or a description such as ``"suspension()"``).
    deck : DeckCards or None
        Material, section, boundary and frequency cards (Abaqus/CalculiX and Nastran decks).
    info : dict
        Reader notes (e.g. ``{"merged_nodes": 3}``), reported to the user.
    """

    nodes: np.ndarray
    cells: dict[str, np.ndarray]
    regions: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    node_sets: dict[str, np.ndarray] = field(default_factory=dict)
    node_ids: np.ndarray | None = None
    cell_ids: dict[str, np.ndarray] = field(default_factory=dict)
    source: str = ""
    deck: DeckCards | None = None
    info: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.nodes = np.ascontiguousarray(self.nodes, dtype=float)
        if self.nodes.ndim != 2 or self.nodes.shape[1] != 3:
            raise MeshError(f"{self.source or 'mesh'}: nodes must be (N, 3), got {self.nodes.shape}")
        cells = {}
        for kind, conn in self.cells.items():
            if kind not in CELL_KINDS:
                raise MeshError(f"{self.source or 'mesh'}: unknown cell kind {kind!r}")
            conn = np.asarray(conn, dtype=np.int64).reshape(-1, CELL_KINDS[kind])
            cells[kind] = conn
        self.cells = cells
        if self.node_ids is None:
            self.node_ids = np.arange(1, len(self.nodes) + 1)
        # kinds without ids: numbered on from the largest id given, in CELL_KINDS order, so
        # that an element number is unique across kinds (docs/architecture.md, element_id)
        start = max((int(np.max(v)) for v in self.cell_ids.values() if len(v)), default=0)
        for kind in CELL_KINDS:
            if kind in self.cells and kind not in self.cell_ids:
                self.cell_ids[kind] = np.arange(start + 1, start + 1 + len(self.cells[kind]))
                start += len(self.cells[kind])

    @property
    def n_nodes(self) -> int:
        return len(self.nodes)

    def shell_cells(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """All shell cells in one numbering (tri3 block first, then quad4).

        Returns
        -------
        conn : (E, 4) int array
            Node indices; for triangles the 4th column is -1.
        kind : (E,) int array
            3 for tri3, 4 for quad4.
        ids : (E,) int array
            Source-file element numbers.
        """
        blocks, kinds, ids = [], [], []
        for name in SHELL_KINDS:
            conn = self.cells.get(name)
            if conn is None or len(conn) == 0:
                continue
            k = CELL_KINDS[name]
            padded = np.full((len(conn), 4), -1, dtype=np.int64)
            padded[:, :k] = conn
            blocks.append(padded)
            kinds.append(np.full(len(conn), k, dtype=np.int64))
            ids.append(self.cell_ids[name])
        if not blocks:
            return np.zeros((0, 4), np.int64), np.zeros(0, np.int64), np.zeros(0, np.int64)
        return np.vstack(blocks), np.concatenate(kinds), np.concatenate(ids)

    def shell_region_index(self, region: str) -> np.ndarray:
        """Indices of a region's shell cells in the :meth:`shell_cells` numbering."""
        if region not in self.regions:
            raise MeshError(
                f"{self.source or 'mesh'}: no region {region!r}; regions are {sorted(self.regions)}"
            )
        out, offset = [], 0
        for name in SHELL_KINDS:
            n = len(self.cells.get(name, ()))
            idx = self.regions[region].get(name)
            if idx is not None and n:
                out.append(offset + np.asarray(idx, dtype=np.int64))
            offset += n
        return np.concatenate(out) if out else np.zeros(0, np.int64)
