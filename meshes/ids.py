"""Deck ids -> 0-based row indices, vectorized (node and element numbers of decks)."""

from __future__ import annotations

import numpy as np

__all__ = ["IdIndex"]


class IdIndex:
    """Lookup of deck ids in an id array (rows in the array's order).

    >>> ix = IdIndex(np.array([10, 3, 7]))
    >>> ix.find(np.array([7, 10, 5])).tolist(), 3 in ix
    ([2, 0, -1], True)
    """

    def __init__(self, ids: np.ndarray) -> None:
        self.ids = np.asarray(ids, dtype=np.int64).reshape(-1)
        self.order = np.argsort(self.ids, kind="stable")
        self.sorted = self.ids[self.order]

    def __len__(self) -> int:
        return len(self.ids)

    def __contains__(self, i: int) -> bool:
        return bool(self.find(np.array([i]))[0] >= 0)

    def find(self, ids) -> np.ndarray:
        """Row of each id (same shape), -1 where the id is not defined."""
        a = np.asarray(ids, dtype=np.int64)
        if not len(self.sorted):
            return np.full(a.shape, -1, np.int64)
        pos = np.clip(np.searchsorted(self.sorted, a), 0, len(self.sorted) - 1)
        hit = self.sorted[pos] == a
        return np.where(hit, self.order[pos], -1)

    def duplicates(self) -> np.ndarray:
        """Positions (in the id array) of ids already defined earlier in the array, ascending."""
        s = self.sorted
        same = np.flatnonzero(s[1:] == s[:-1]) + 1
        return np.sort(self.order[same])
