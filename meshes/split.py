"""Quadratic elements as linear ones through their mid-side nodes (Abaqus S8/S8R/S9R5/S6/STRI65
and B32; Nastran CQUAD8/CTRIA6).

- 3-node line (end, mid, end) -> two 2-node lines;
- 6-node triangle (corners 1-3, mid-sides 4 = 12, 5 = 23, 6 = 31) -> four triangles (1 4 6),
  (4 2 5), (6 5 3), (4 5 6);
- 8-node quadrilateral (corners 1-4, mid-sides 5 = 12, 6 = 23, 7 = 34, 8 = 41) -> four
  quadrilaterals around a centre node at the serendipity centre
  ``x_c = -1/4 sum(corners) + 1/2 sum(mid-sides)`` (the element's own centre point);
- 9-node quadrilateral: the same with node 9 as the centre.

Every facet keeps its parent's orientation (node order) and id, so strains can be reported per
original element.

>>> conn = np.array([[1, 2, 3, 4, 5, 6, 7, 8]])
>>> xyz = {i: p for i, p in zip(range(1, 9), [(0, 0, 0), (2, 0, 0), (2, 2, 0), (0, 2, 0),
...                                           (1, 0, 0), (2, 1, 0), (1, 2, 0), (0, 1, 0)])}
>>> kind, facets, parent, new_ids, new_xyz = split_elements("quad8", conn, lambda ids: np.array([xyz[i] for i in ids], float), 100)
>>> kind, facets.tolist()[0], parent.tolist(), new_ids.tolist(), new_xyz.tolist()
('quad4', [1, 5, 100, 8], [0, 0, 0, 0], [100], [[1.0, 1.0, 0.0]])
"""

from __future__ import annotations

import numpy as np

__all__ = ["split_elements", "SPLITS"]

#: split -> (linear kind, deck nodes per element, facets per element)
SPLITS = {"line3": ("line2", 3, 2), "tri6": ("tri3", 6, 4), "quad8": ("quad4", 8, 4), "quad9": ("quad4", 9, 4)}

_FACETS = {
    "line3": [[0, 1], [1, 2]],
    "tri6": [[0, 3, 5], [3, 1, 4], [5, 4, 2], [3, 4, 5]],
    "quad8": [[0, 4, 8, 7], [4, 1, 5, 8], [8, 5, 2, 6], [7, 8, 6, 3]],  # 8 = the centre
}
_FACETS["quad9"] = _FACETS["quad8"]


def split_elements(split: str, conn: np.ndarray, coords, next_id: int):
    """``(kind, facets, parent, new_ids, new_xyz)`` of quadratic elements ``conn`` (n, nn) of deck
    node ids: facet connectivity (n k, m) in deck ids, the parent row of each facet, and the new
    centre nodes of 8-node quadrilaterals (ids from ``next_id``, coordinates from ``coords(ids)``
    (n, 3) in the deck's units)."""
    kind, nn, k = SPLITS[split]
    conn = np.asarray(conn, dtype=np.int64).reshape(-1, nn)
    n = len(conn)
    new_ids = np.zeros(0, np.int64)
    new_xyz = np.zeros((0, 3))
    full = conn
    if split == "quad8":
        X = coords(conn.ravel()).reshape(n, 8, 3)
        new_xyz = -0.25 * X[:, :4].sum(axis=1) + 0.5 * X[:, 4:].sum(axis=1)
        new_ids = next_id + np.arange(n, dtype=np.int64)
        full = np.hstack([conn, new_ids[:, None]])
    idx = np.asarray(_FACETS[split])
    facets = full[:, idx].reshape(n * k, idx.shape[1])
    return kind, facets, np.repeat(np.arange(n), k), new_ids, new_xyz
