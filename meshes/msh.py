"""gmsh ``.msh`` files before meshio: a structural walk and the file's element numbers.

meshio (5.x) reads gmsh 2.2 and 4.1 files but drops the element tags and numbers nothing
itself; :func:`scan` walks the file first (bounded counts, duplicate node tags named) and
returns the tags in file order, which is meshio's cell order in both versions (4.1: entity
blocks in order; 2.2: runs of one element type in order), so that ``Mesh.cell_ids`` are the
numbers gmsh shows.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from typing import NamedTuple

from .errors import MeshError

__all__ = ["scan", "MshTags"]


class MshTags(NamedTuple):
    """The file's own numbers in meshio's order (file order), or None where the walk could not
    read them: ``elements`` (one per meshio cell), ``nodes`` (one per meshio point)."""

    elements: np.ndarray | None
    nodes: np.ndarray | None


def scan(path: Path) -> MshTags:
    """Walk the sections of a gmsh file before meshio reads it: reject absurd counts and node
    tags (a corrupted count could otherwise make the parser run for minutes or allocate
    gigabytes) and return the element tags in file order - meshio's cell order - or None where
    the walk stops short (an element type it does not know: meshio reports it).

    Returns
    -------
    MshTags
        The file's own element and node numbers (gmsh's tags), which meshio drops: (n,) int64
        arrays or None.
    """
    size = path.stat().st_size
    with open(path, "rb") as f:
        raw = f.read()
    if not raw.lstrip().startswith(b"$MeshFormat"):
        raise MeshError(f"{path}: not a gmsh file (no $MeshFormat header)")
    lines = raw.split(b"\n")
    try:
        version, binary = lines[1].split()[:2]
        v41 = float(version) >= 4
        binary = int(binary) != 0
    except (IndexError, ValueError):
        raise MeshError(f"{path}: malformed $MeshFormat line") from None
    tag_limit = max(10_000_000, 100 * size)
    if binary:
        return _binary(path, raw, v41, size, tag_limit)

    def ints(i: int, k: int | None = None) -> list[int]:
        if i >= len(lines):
            raise MeshError(f"{path}: file ends inside a section (line {i + 1})")
        try:
            vals = [int(t) for t in lines[i].split()[:k]]
        except ValueError:
            raise MeshError(f"{path}, line {i + 1}: expected integers, got {lines[i][:60]!r}") from None
        if any(v < 0 or v > tag_limit for v in vals):
            raise MeshError(f"{path}, line {i + 1}: count or tag {max(vals)} is out of range")
        return vals

    def need(i: int, n: int, what: str) -> None:
        if n > len(lines) - i:
            raise MeshError(f"{path}, line {i}: {what} declares {n} lines, but the file has only "
                            f"{len(lines) - i} left")

    tags: dict[int, int] = {}  # node tag -> line number (1-based)
    elements: list[np.ndarray] = []

    def element_tags(j: int, n: int) -> None:
        """The first integer of lines j .. j + n - 1."""
        try:
            elements.append(np.array([int(s.split(None, 1)[0]) for s in lines[j:j + n]], dtype=np.int64))
        except (IndexError, ValueError):
            bad = next(t for t in range(j, j + n) if not lines[t].split() or not lines[t].split()[0].isdigit())
            raise MeshError(f"{path}, line {bad + 1}: expected an element tag, got {lines[bad][:60]!r}") from None

    def node_tag(t: int) -> None:
        (tag,) = ints(t, 1) or [None]
        if tag is None:
            return
        if tag in tags:
            raise MeshError(f"{path}, line {t + 1}: node {tag} is defined twice (first on line "
                            f"{tags[tag]})")
        tags[tag] = t + 1

    i = 0
    while i < len(lines):
        head = lines[i].strip()
        if head == b"$Nodes":
            if v41:
                hdr = ints(i + 1, 4)
                if len(hdr) < 4:
                    raise MeshError(f"{path}, line {i + 2}: malformed $Nodes header")
                j = i + 2
                for _ in range(hdr[0]):
                    blk = ints(j, 4)
                    if len(blk) < 4:
                        raise MeshError(f"{path}, line {j + 1}: malformed node block header")
                    need(j + 1, 2 * blk[3], "a node block")
                    for t in range(j + 1, j + 1 + blk[3]):
                        node_tag(t)
                    j += 1 + 2 * blk[3]
                i = j
            else:
                (n,) = ints(i + 1, 1) or [0]
                need(i + 2, n, "$Nodes")
                for t in range(i + 2, i + 2 + n):
                    node_tag(t)
                i += 2 + n
            continue
        if head == b"$Elements":
            if v41:
                hdr = ints(i + 1, 4)
                if len(hdr) < 4:
                    raise MeshError(f"{path}, line {i + 2}: malformed $Elements header")
                j = i + 2
                for _ in range(hdr[0]):
                    blk = ints(j, 4)
                    if len(blk) < 4:
                        raise MeshError(f"{path}, line {j + 1}: malformed element block header")
                    need(j + 1, blk[3], "an element block")
                    element_tags(j + 1, blk[3])
                    j += 1 + blk[3]
                i = j
            else:
                (n,) = ints(i + 1, 1) or [0]
                need(i + 2, n, "$Elements")
                element_tags(i + 2, n)
                i += 2 + n
            continue
        if head in (b"$PhysicalNames", b"$Entities"):
            counts = ints(i + 1, 4 if head == b"$Entities" else 1)
            need(i + 2, sum(counts), head.decode())
        i += 1
    return MshTags(np.concatenate(elements) if elements else np.zeros(0, np.int64),
                   np.fromiter(tags, dtype=np.int64, count=len(tags)))


def _binary(path: Path, raw: bytes, v41: bool, size: int, tag_limit: int) -> MshTags:
    """Counts and element tags of a binary gmsh file (little-endian int32 / size_t as written
    by gmsh)."""
    def bad(what: str, value: int) -> MeshError:
        return MeshError(f"{path}: {what} {value} is out of range for a file of {size} bytes")

    elements: list[np.ndarray] = []
    nodes: list[np.ndarray] | None = []
    for section in (b"$Nodes\n", b"$Elements\n"):
        at = raw.find(section)
        if at < 0:
            continue
        pos = at + len(section)
        if not v41:
            end = raw.find(b"\n", pos)
            try:
                n = int(raw[pos:end])
            except ValueError:
                raise MeshError(f"{path}: malformed {section.strip().decode()} count") from None
            if n < 0 or n > size:
                raise bad(f"{section.strip().decode()} count", n)
            if section == b"$Elements\n" and _binary22_elements(raw, end + 1, n, elements) is None:
                return MshTags(None, _joined(nodes))
            if section == b"$Nodes\n":  # n x (int32 tag, 3 float64)
                if end + 1 + 28 * n <= len(raw):
                    nodes.append(np.frombuffer(raw, dtype=[("t", "<i4"), ("x", "<f8", 3)], count=n, offset=end + 1)
                                 ["t"].astype(np.int64))
                    if not np.array_equal(nodes[-1], np.arange(1, n + 1)):
                        raise MeshError(f"{path}: a binary gmsh 2.2 file with node tags other than 1..{n} "
                                        "(meshio reads only those): save it as gmsh 4.1 or ASCII")
                else:
                    nodes = None
            continue
        hdr = np.frombuffer(raw, dtype="<u8", count=4, offset=pos) if pos + 32 <= len(raw) else None
        if hdr is None:
            raise MeshError(f"{path}: file ends inside {section.strip().decode()}")
        n_blocks, n_items = int(hdr[0]), int(hdr[1])
        if n_blocks > size or n_items > size:
            raise bad(f"{section.strip().decode()} count", max(n_blocks, n_items))
        if section == b"$Nodes\n" and int(hdr[3]) > tag_limit:
            raise bad("largest node tag", int(hdr[3]))
        pos += 32
        for _ in range(n_blocks):  # block header: 3 x int32, size_t count
            if pos + 20 > len(raw):
                raise MeshError(f"{path}: file ends inside {section.strip().decode()}")
            dim, _tag, third = np.frombuffer(raw, dtype="<i4", count=3, offset=pos)
            count = int(np.frombuffer(raw, dtype="<u8", count=1, offset=pos + 12)[0])
            if count > size:
                raise bad("block size", count)
            pos += 20
            if section == b"$Nodes\n":
                if third:
                    raise MeshError(f"{path}: parametric node blocks are not supported")
                if nodes is not None and pos + 8 * count <= len(raw):
                    nodes.append(np.frombuffer(raw, dtype="<u8", count=count, offset=pos).astype(np.int64))
                else:
                    nodes = None
                pos += 8 * count + 8 * 3 * count  # tags, then coordinates (non-parametric)
            else:
                nodes_per = _GMSH_NODES.get(int(third))
                if nodes_per is None or pos + 8 * count * (1 + nodes_per) > len(raw):
                    return MshTags(None, _joined(nodes))  # unknown type or a short file: meshio reports it
                elements.append(np.frombuffer(raw, dtype="<u8", count=count * (1 + nodes_per), offset=pos)
                                .reshape(count, 1 + nodes_per)[:, 0].astype(np.int64))
                pos += 8 * count * (1 + nodes_per)
    return MshTags(np.concatenate(elements) if elements else np.zeros(0, np.int64), _joined(nodes))


def _joined(parts: list[np.ndarray] | None) -> np.ndarray | None:
    return None if parts is None else (np.concatenate(parts) if parts else np.zeros(0, np.int64))


def _binary22_elements(raw: bytes, pos: int, n: int, out: list) -> int | None:
    """Element tags of a binary gmsh 2.2 ``$Elements`` section of ``n`` elements from byte
    ``pos``: blocks of a header (type, count, number of tags: int32) and ``count`` rows of
    (tag, tags..., nodes...) int32. Returns the end position, None if the walk stops short."""
    done = 0
    while done < n:
        if pos + 12 > len(raw):
            return None
        etype, count, ntags = (int(v) for v in np.frombuffer(raw, dtype="<i4", count=3, offset=pos))
        nodes_per = _GMSH_NODES.get(etype)
        width = 1 + ntags + (nodes_per or 0)
        if nodes_per is None or count <= 0 or ntags < 0 or pos + 12 + 4 * count * width > len(raw):
            return None
        out.append(np.frombuffer(raw, dtype="<i4", count=count * width, offset=pos + 12)
                   .reshape(count, width)[:, 0].astype(np.int64))
        pos += 12 + 4 * count * width
        done += count
    return pos


#: nodes per gmsh element type (the types flexgage meets).
_GMSH_NODES = {1: 2, 2: 3, 3: 4, 4: 4, 5: 8, 6: 6, 7: 5, 8: 3, 9: 6, 10: 9, 11: 10, 15: 1, 16: 8,
               17: 20, 18: 15, 19: 13}
