"""Node-block sparse assembly: element matrices summed into global K and M (CSR).

Global matrices are summed on the level of 6x6 node-pair blocks (DOF ``6 * node + d``,
d = ux uy uz rx ry rz): 36x fewer keys than a DOF-level COO assembly.  Two paths:

- :class:`ShellBlocks`, for the shell elements (most of a model): the block pattern of all
  shells is found once from the connectivity (one ``np.unique`` of the node-pair keys); each
  element chunk then sums its own duplicate blocks (a sparse indicator product, on the
  worker thread that computed the chunk) and the main thread adds the chunk's distinct blocks
  into the pattern's block arrays in chunk order (deterministic);
- :func:`block_csr`, for any list of node-pair blocks (beams, springs, point masses, and the
  shells' summed blocks when such items are present): one stable sort of the block keys and a
  sparse indicator product.

Both end in a BSR (block 6) -> CSR conversion without the entries that are exactly 0.0.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

__all__ = ["ShellBlocks", "block_csr", "element_blocks", "triplet_blocks"]


def element_blocks(conn: np.ndarray, Ke: np.ndarray, Me: np.ndarray):
    """Node-pair 6x6 blocks of element matrices.

    conn (E, nn), Ke/Me (E, 6 nn, 6 nn) -> block rows, block cols (E nn^2,) and the block
    data (E nn^2, 72): the 36 entries of the K block, then the 36 of the M block.
    """
    ne, nn = conn.shape
    br = np.broadcast_to(conn[:, :, None], (ne, nn, nn)).ravel()
    bc = np.broadcast_to(conn[:, None, :], (ne, nn, nn)).ravel()
    data = np.empty((ne, nn, nn, 2, 6, 6))
    data[:, :, :, 0] = Ke.reshape(ne, nn, 6, nn, 6).transpose(0, 1, 3, 2, 4)
    data[:, :, :, 1] = Me.reshape(ne, nn, 6, nn, 6).transpose(0, 1, 3, 2, 4)
    return br, bc, data.reshape(-1, 72)


def triplet_blocks(r: np.ndarray, c: np.ndarray, v: np.ndarray, mass: bool):
    """DOF-level triplets (few: springs, point masses) as one 6x6 block each."""
    B = np.zeros((len(r), 2, 6, 6))
    B[np.arange(len(r)), int(mass), r % 6, c % 6] = v
    return r // 6, c // 6, B.reshape(-1, 72)


def _to_csr(blocks: np.ndarray, ucol: np.ndarray, indptr: np.ndarray, n6: int) -> sp.csr_matrix:
    """(nu, 6, 6) blocks in BSR order -> (n6, n6) CSR without the exact 0.0 entries.

    Flat and axis-aligned facets leave most of a node block 0.0 (membrane and bending
    uncoupled, no mass between different translations: 52 % of K's and 73 % of M's entries
    on a folded 99k-DOF channel); every later product, reduction and factorization reads
    only the rest.
    """
    A = sp.bsr_matrix((blocks, ucol, indptr), shape=(n6, n6)).tocsr()
    A.eliminate_zeros()
    return A


def block_csr(parts, N: int) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """Sum node-pair blocks into K and M (6N, 6N) CSR.

    ``parts``: (block rows, block cols (B,), data (B, 72)) triplets as
    :func:`element_blocks`.  Duplicates are summed on the node-block level: one stable
    argsort of the block keys, a sparse indicator product summing the 6x6 blocks of K and M
    together, then a BSR (block 6) -> CSR conversion without the entries that are 0.0.
    """
    parts = [p for p in parts if len(p[0])]
    n6 = 6 * N
    if not parts:
        return sp.csr_matrix((n6, n6)), sp.csr_matrix((n6, n6))
    br = np.concatenate([np.asarray(p[0], np.int64) for p in parts])
    bc = np.concatenate([np.asarray(p[1], np.int64) for p in parts])
    key = br * N + bc
    order = np.argsort(key, kind="stable")
    ks = key[order]
    first = np.concatenate([[True], ks[1:] != ks[:-1]])
    uk = ks[first]
    nu, nb = uk.size, key.size
    inv = np.empty(nb, np.int64)
    inv[order] = np.cumsum(first) - 1
    # summation of duplicate blocks as one sparse (nu x nb) indicator times dense (nb x 72)
    S = sp.csr_matrix((np.ones(nb), (inv, np.arange(nb))), shape=(nu, nb))
    data = np.concatenate([p[2] for p in parts]) if len(parts) > 1 else parts[0][2]
    summed = S @ data  # (nu, 72)
    del data
    urow, ucol = uk // N, uk % N
    indptr = np.concatenate([[0], np.cumsum(np.bincount(urow, minlength=N))])
    return tuple(_to_csr(np.ascontiguousarray(summed[:, j:j + 36]).reshape(nu, 6, 6), ucol, indptr, n6)
                 for j in (0, 36))


class ShellBlocks:
    """Block pattern and block sums of the shell elements of a mesh.

    Parameters
    ----------
    conn : (E, 4) int
        Node indices of the shells (-1 pads triangles), :meth:`Mesh.shell_cells` order.
    kind : (E,) int
        3 or 4 corners.
    N : int
        Number of nodes.

    Use: :meth:`index` gives the pattern's block index of every node pair of a chunk of
    elements; :meth:`reduce` (on any thread) sums a chunk's element matrices over its
    duplicate blocks; :meth:`add` (one thread, chunks in a fixed order) adds them into the
    block sums; :meth:`matrices` returns K and M, or :meth:`parts` the block sums in the
    form of :func:`block_csr` to be summed with other items.
    """

    def __init__(self, conn: np.ndarray, kind: np.ndarray, N: int):
        self.N = N
        keys, self._sel = [], {}
        for nn in (3, 4):
            sel = np.flatnonzero(kind == nn)
            c = conn[sel, :nn].astype(np.int64)
            keys.append((c[:, :, None] * N + c[:, None, :]).ravel())
            self._sel[nn] = sel
        key = np.concatenate(keys)
        self.keys, inv = np.unique(key, return_inverse=True)
        inv = inv.ravel()
        n3 = self._sel[3].size * 9
        # block index (E_nn, nn, nn) per corner count, rows in the order of _sel[nn]
        self._inv = {3: inv[:n3].reshape(-1, 3, 3), 4: inv[n3:].reshape(-1, 4, 4)}
        nu = self.keys.size
        self.K = np.zeros((nu, 36))
        self.M = np.zeros((nu, 36))

    def chunks(self, size: int) -> list[tuple[int, np.ndarray, np.ndarray]]:
        """(nn, element indices (c,), block indices (c, nn, nn)) in chunks of ``size``."""
        return [(nn, sel[a:a + size], self._inv[nn][a:a + size])
                for nn in (3, 4) for sel in [self._sel[nn]] for a in range(0, sel.size, size)]

    @staticmethod
    def reduce(blocks: np.ndarray, Ke: np.ndarray, Me: np.ndarray):
        """Sum a chunk's element matrices over its duplicate blocks.

        blocks (c, nn, nn) pattern block indices, Ke/Me (c, 6 nn, 6 nn) -> distinct block
        indices (u,), K and M block sums (u, 36) (row-major 6x6), each summed in element
        order (a sparse (u, c nn^2) indicator times the (c nn^2, 36) blocks).
        """
        ne, nn = blocks.shape[:2]
        u, inv = np.unique(blocks.ravel(), return_inverse=True)
        nb = inv.size
        S = sp.csr_matrix((np.ones(nb), (inv.ravel(), np.arange(nb))), shape=(u.size, nb))
        return (u, *(S @ A.reshape(ne, nn, 6, nn, 6).transpose(0, 1, 3, 2, 4).reshape(nb, 36)
                     for A in (Ke, Me)))

    def add(self, reduced) -> None:
        """Add the output of :meth:`reduce` into the block sums (no duplicate indices)."""
        u, Ks, Ms = reduced
        self.K[u] += Ks
        self.M[u] += Ms

    def parts(self):
        """The block sums as one :func:`block_csr` part: rows, cols (nu,), data (nu, 72)."""
        return self.keys // self.N, self.keys % self.N, np.hstack([self.K, self.M])

    def matrices(self) -> tuple[sp.csr_matrix, sp.csr_matrix]:
        """K and M (6N, 6N) CSR of the shells alone."""
        N, nu = self.N, self.keys.size
        urow, ucol = self.keys // N, self.keys % N
        indptr = np.concatenate([[0], np.cumsum(np.bincount(urow, minlength=N))])
        return tuple(_to_csr(A.reshape(nu, 6, 6), ucol, indptr, 6 * N) for A in (self.K, self.M))
