"""Property-based tests: corrupted and random files fed to every reader.

The only allowed outcomes are a valid :class:`Mesh` (finite nodes, in-range connectivity,
non-degenerate cells, non-empty in-range sets: re-validating it changes nothing) or a
:class:`MeshError` - never another exception, never a hang (each read runs under a 60 s alarm
and hypothesis' 20 s deadline), and semantics-preserving edits (comments, blank space) give
exactly the same mesh.
"""

from __future__ import annotations

import copy
import os
import signal
from contextlib import contextmanager
from datetime import timedelta
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from meshes import Mesh, MeshError, read, validate, write_msh, write_vtu

# CI runs a fixed (derandomized) sample; FLEXGAGE_FUZZ_EXAMPLES=N runs N random examples
_N = int(os.environ.get("FLEXGAGE_FUZZ_EXAMPLES", "0"))
SETTINGS = dict(
    max_examples=_N or 40,
    deadline=timedelta(seconds=20),  # generous: CI machines are shared; hangs hit the alarm
    derandomize=not _N,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
    database=None,
)


@contextmanager
def _alarm(seconds: int = 60):
    def boom(signum, frame):  # pragma: no cover - only on a hang
        raise TimeoutError(f"reader hung for more than {seconds} s")

    old = signal.signal(signal.SIGALRM, boom)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def _check_valid(m: Mesh) -> None:
    assert isinstance(m, Mesh)
    assert m.nodes.ndim == 2 and m.nodes.shape[1] == 3 and np.isfinite(m.nodes).all()
    assert sum(len(c) for c in m.cells.values()) > 0
    for k, c in m.cells.items():
        assert c.size == 0 or (c.min() >= 0 and c.max() < m.n_nodes), k
        assert len(m.cell_ids[k]) == len(c)
    for name, by_kind in m.regions.items():
        assert sum(len(v) for v in by_kind.values()) > 0, name
        for k, rows in by_kind.items():
            assert len(rows) == 0 or (rows.min() >= 0 and rows.max() < len(m.cells[k]))
    for name, idx in m.node_sets.items():
        assert len(idx) > 0 and idx.min() >= 0 and idx.max() < m.n_nodes, name
    again = validate(copy.deepcopy(m))  # must pass unchanged
    assert again.info["merged_nodes"] == 0
    assert again.info.get("reoriented_cells", 0) == 0


def _read_or_mesh_error(path: Path) -> Mesh | None:
    with _alarm():
        try:
            m = read(path)
        except MeshError as e:
            assert str(e), "empty error message"
            return None
    _check_valid(m)
    return m


# ------------------------------------------------------------------------------------------
# seed files, one per reader
# ------------------------------------------------------------------------------------------

def _plate() -> Mesh:
    x, y = np.meshgrid(np.linspace(0, 3, 4), np.linspace(0, 1, 3))
    nodes = np.c_[x.ravel(), y.ravel(), 0.1 * x.ravel() ** 2]
    quads = np.array([[j * 4 + i, j * 4 + i + 1, (j + 1) * 4 + i + 1, (j + 1) * 4 + i]
                      for j in range(2) for i in range(2)])
    tris = np.array([[2, 3, 7], [2, 7, 6], [6, 7, 11], [6, 11, 10]])
    return Mesh(nodes, {"quad4": quads, "tri3": tris},
                regions={"a": {"quad4": np.arange(4)}, "b": {"tri3": np.arange(4)}},
                node_sets={"clamp": np.array([0, 4, 8])}, source="plate")


_BDF = """$ seed deck
BEGIN BULK
GRID    1               0.      0.      0.
GRID    2               1.      0.      0.
GRID    3               2.      0.      0.1
GRID    4               0.      1.      0.
GRID    5               1.      1.      0.
GRID    6               2.      1.      0.1
CQUAD4  11      1       1       2       5       4
CTRIA3  12      1       2       3       6
CTRIA3  13      1       2       6       5
PSHELL  1       7       .076    7
MAT1    7       1.93+5          .29     8.-9
SPC1    1       123456  1       THRU    4
ENDDATA
"""

_INP = """*HEADING
seed
*NODE
1, 0., 0., 0.
2, 1., 0., 0.
3, 1., 1., 0.
4, 0., 1., 0.
5, 2., 0., 0.
6, 2., 1., 0.
*ELEMENT, TYPE=S4, ELSET=PLATE
1, 1, 2, 3, 4
2, 2, 5, 6, 3
*NSET, NSET=CLAMP
1, 4
*MATERIAL, NAME=STEEL
*ELASTIC
210000., 0.3
*DENSITY
7.8e-9
*SHELL SECTION, ELSET=PLATE, MATERIAL=STEEL
0.05
"""


@pytest.fixture(scope="module")
def seeds(tmp_path_factory) -> dict[str, bytes]:
    import trimesh

    d = tmp_path_factory.mktemp("seeds")
    out: dict[str, bytes] = {}
    m = _plate()
    out["a22.msh"] = write_msh(m, d / "a22.msh", version="2.2").read_bytes()
    out["a41.msh"] = write_msh(m, d / "a41.msh", version="4.1").read_bytes()
    out["b41.msh"] = write_msh(m, d / "b41.msh", version="4.1", binary=True).read_bytes()
    out["m.vtu"] = write_vtu(m, d / "m.vtu").read_bytes()
    import meshio

    meshio.write(d / "a.vtu", meshio.Mesh(m.nodes, [("quad", m.cells["quad4"])]), binary=False)
    out["ascii.vtu"] = (d / "a.vtu").read_bytes()
    out["p.bdf"] = _BDF.encode()
    out["p.inp"] = _INP.encode()
    tm = trimesh.Trimesh(m.nodes, np.vstack([m.cells["tri3"], m.cells["quad4"][:, [0, 1, 2]],
                                             m.cells["quad4"][:, [0, 2, 3]]]), process=False)
    for suffix in ("stl", "obj", "ply"):
        tm.export(d / f"s.{suffix}")
        out[f"s.{suffix}"] = (d / f"s.{suffix}").read_bytes()
    tm.export(d / "a.stl", file_type="stl_ascii")
    out["ascii.stl"] = (d / "a.stl").read_bytes()
    return out


def test_mesh_seed_files_are_valid(seeds, tmp_path):
    for name, data in seeds.items():
        if name.endswith(".inp"):
            try:
                import meshes.abaqus  # noqa: F401
            except ImportError:
                continue
        p = tmp_path / name
        p.write_bytes(data)
        m = _read_or_mesh_error(p)
        assert m is not None, name


# ------------------------------------------------------------------------------------------
# mutations
# ------------------------------------------------------------------------------------------

_NUMBERS = [b"nan", b"inf", b"-inf", b"-1", b"0", b"1e308", b"-1e308", b"99999999", b"1.5-3",
            b"abc", b"", b"2147483648", b"-0", b"1e-320"]


@st.composite
def _mutated(draw, names):
    name = draw(st.sampled_from(names))
    kind = draw(st.sampled_from(["flip", "truncate", "delete_line", "dup_line", "number",
                                 "insert", "swap_lines"]))
    return name, kind, draw(st.randoms(use_true_random=False))


def _mutate(data: bytes, kind: str, rnd) -> bytes:
    if not data:
        return data
    if kind == "flip":
        b = bytearray(data)
        for _ in range(rnd.randint(1, 8)):
            b[rnd.randrange(len(b))] = rnd.randrange(256)
        return bytes(b)
    if kind == "truncate":
        return data[: rnd.randrange(len(data))]
    if kind == "insert":
        i = rnd.randrange(len(data))
        return data[:i] + bytes(rnd.randrange(256) for _ in range(rnd.randint(1, 16))) + data[i:]
    lines = data.split(b"\n")
    i = rnd.randrange(len(lines))
    if kind == "delete_line":
        del lines[i]
    elif kind == "dup_line":
        lines.insert(i, lines[i])
    elif kind == "swap_lines":
        j = rnd.randrange(len(lines))
        lines[i], lines[j] = lines[j], lines[i]
    elif kind == "number":
        toks = lines[i].split(b" ") if b"," not in lines[i] else lines[i].split(b",")
        sep = b" " if b"," not in lines[i] else b","
        k = rnd.randrange(len(toks))
        toks[k] = rnd.choice(_NUMBERS)
        lines[i] = sep.join(toks)
    return b"\n".join(lines)


_ALL = ["a22.msh", "a41.msh", "b41.msh", "m.vtu", "ascii.vtu", "p.bdf", "p.inp", "s.stl",
        "ascii.stl", "s.obj", "s.ply"]


@pytest.mark.parametrize("group", [["a22.msh", "a41.msh", "b41.msh"], ["m.vtu", "ascii.vtu"],
                                   ["p.bdf"], ["p.inp"], ["s.stl", "ascii.stl", "s.obj", "s.ply"]])
def test_mesh_corrupted_files_give_mesh_or_mesh_error(seeds, tmp_path, group):
    if group == ["p.inp"]:
        pytest.importorskip("meshes.abaqus")

    @settings(**SETTINGS)
    @given(_mutated(group))
    def run(case):
        name, kind, rnd = case
        data = _mutate(seeds[name], kind, rnd)
        p = tmp_path / f"fuzz_{name}"
        p.write_bytes(data)
        _read_or_mesh_error(p)

    run()


@pytest.mark.parametrize("suffix", [".msh", ".vtu", ".bdf", ".inp", ".stl", ".obj", ".ply", ".vtk"])
def test_mesh_random_bytes_give_mesh_error(tmp_path, suffix):
    if suffix == ".inp":
        pytest.importorskip("meshes.abaqus")

    @settings(**{**SETTINGS, "max_examples": 25})
    @given(st.one_of(st.binary(max_size=400),
                     st.text(alphabet="0123456789 .,-+eE$*\n\tGRIDCQUA", max_size=400).map(str.encode)))
    def run(data):
        p = tmp_path / f"random{suffix}"
        p.write_bytes(data)
        _read_or_mesh_error(p)

    run()


# ------------------------------------------------------------------------------------------
# semantics-preserving edits must not change the mesh
# ------------------------------------------------------------------------------------------

def _same(a: Mesh, b: Mesh) -> None:
    np.testing.assert_array_equal(a.nodes, b.nodes)
    for k in a.cells:
        np.testing.assert_array_equal(a.cells[k], b.cells[k])
    assert a.regions.keys() == b.regions.keys()
    assert a.node_sets.keys() == b.node_sets.keys()


@pytest.mark.parametrize("name,comment", [("p.bdf", b"$ a comment"), ("s.obj", b"# a comment"),
                                          ("p.inp", b"** a comment")])
def test_mesh_comments_and_blank_space_change_nothing(seeds, tmp_path, name, comment):
    if name.endswith(".inp"):
        pytest.importorskip("meshes.abaqus")
    base = tmp_path / name
    base.write_bytes(seeds[name])
    ref = read(base)

    @settings(**SETTINGS)
    @given(st.lists(st.tuples(st.integers(0, 10_000), st.sampled_from([comment, b"", b"   "])),
                    max_size=6))
    def run(edits):
        lines = seeds[name].split(b"\n")
        for pos, text in edits:
            at = pos % (len(lines) + 1)
            if name.endswith(".inp") and at == 0:
                at = 1  # keep *HEADING first
            lines.insert(at, comment if text == b"" and name.endswith(".inp") else text)
        p = tmp_path / f"edit_{name}"
        p.write_bytes(b"\n".join(lines))
        with _alarm():
            m = read(p)
        _same(ref, m)

    run()


def test_mesh_corrupted_bdf_through_the_fast_path(seeds, tmp_path, monkeypatch):
    """The same corruptions read by the vectorized GRID/CQUAD4/CTRIA3 path of large decks."""
    import meshes.nastran.tokens as tokens

    monkeypatch.setattr(tokens, "FAST_MIN_LINES", 0)

    @settings(**SETTINGS)
    @given(_mutated(["p.bdf"]))
    def run(case):
        name, kind, rnd = case
        p = tmp_path / "fuzz_fast.bdf"
        p.write_bytes(_mutate(seeds[name], kind, rnd))
        _read_or_mesh_error(p)

    run()
