"""Nastran CQUAD8/CTRIA6 go through the splitter that serves Abaqus S8/S6 (checked against ccx
in test_mesh_abaqus_decks): the same 8-node (6-node) mesh written as a Nastran deck and as an
Abaqus deck gives the same modes to round-off; a CQUAD8 cantilever plate's first frequency
lies between the beam value (E) and the plate-strip value (E / (1 - nu^2)) of
``1.8751^2 / (2 pi a^2) sqrt(E' t^2 / (12 rho))``."""

from __future__ import annotations

import numpy as np
import pytest

from fem.deck import model_from_deck
from fem.modal_analysis import modal_analysis
from meshes import MeshError, read

E, NU, RHO, T = 2.0e11, 0.3, 7850.0, 2.0e-3
A, B, NX, NY = 0.2, 0.1, 8, 4  # a cantilever plate clamped along x = 0


def _quad8_mesh():
    """Nodes on the (2 NX + 1) x (2 NY + 1) grid without the element centres; 8-node quads."""
    ids, xyz = {}, []
    for j in range(2 * NY + 1):
        for i in range(2 * NX + 1):
            if i % 2 and j % 2:
                continue
            ids[i, j] = len(xyz) + 1
            xyz.append((A * i / (2 * NX), B * j / (2 * NY), 0.0))
    quads = []
    for j in range(NY):
        for i in range(NX):
            c = [(2 * i, 2 * j), (2 * i + 2, 2 * j), (2 * i + 2, 2 * j + 2), (2 * i, 2 * j + 2)]
            m = [(2 * i + 1, 2 * j), (2 * i + 2, 2 * j + 1), (2 * i + 1, 2 * j + 2), (2 * i, 2 * j + 1)]
            quads.append([ids[p] for p in c + m])
    clamped = [ids[0, j] for j in range(2 * NY + 1)]
    return np.array(xyz), quads, clamped


def _nastran(path, xyz, elems, clamped, card="CQUAD8"):
    lines = ["SOL 103", "CEND", "SPC = 1", "METHOD = 1", "BEGIN BULK", "PARAM,COUPMASS,1",
             "EIGRL,1,,,6", f"MAT1,1,{E},,{NU},{RHO}", f"PSHELL,1,1,{T},1"]
    lines += [f"GRID,{k + 1},,{x:.10g},{y:.10g},{z:.10g}" for k, (x, y, z) in enumerate(xyz)]
    for e, g in enumerate(elems):
        if card == "CQUAD8":
            lines += [f"CQUAD8,{e + 1},1," + ",".join(map(str, g[:6])), "," + ",".join(map(str, g[6:]))]
        else:
            lines.append(f"CTRIA6,{e + 1},1," + ",".join(map(str, g)))
    lines += [f"SPC1,1,123456,{g}" for g in clamped] + ["ENDDATA"]
    path.write_text("\n".join(lines) + "\n")
    return path


def _abaqus(path, xyz, elems, clamped, typ="S8"):
    lines = ["*NODE"] + [f"{k + 1}, {x:.10g}, {y:.10g}, {z:.10g}" for k, (x, y, z) in enumerate(xyz)]
    lines.append(f"*ELEMENT, TYPE={typ}, ELSET=PLATE")
    lines += [f"{e + 1}, " + ", ".join(map(str, g)) for e, g in enumerate(elems)]
    lines += ["*NSET, NSET=ROOT"] + [str(g) for g in clamped]
    lines += ["*MATERIAL, NAME=ST", "*ELASTIC", f"{E}, {NU}", "*DENSITY", f"{RHO}",
              "*SHELL SECTION, ELSET=PLATE, MATERIAL=ST", f"{T}", "*BOUNDARY", "ROOT, 1, 6",
              "*STEP", "*FREQUENCY", "6", "*END STEP"]
    path.write_text("\n".join(lines) + "\n")
    return path


def _freqs(path):
    mesh = read(path)
    model, n = model_from_deck(mesh)
    return modal_analysis(model, n=n, check=False).frequencies_hz, mesh


def test_cquad8_equals_abaqus_s8_and_leissa(tmp_path):
    xyz, quads, clamped = _quad8_mesh()
    fn, mesh = _freqs(_nastran(tmp_path / "p.bdf", xyz, quads, clamped))
    fa, _ = _freqs(_abaqus(tmp_path / "p.inp", xyz, quads, clamped))
    np.testing.assert_allclose(fn, fa, rtol=1e-9)
    assert any("CQUAD8 element(s) split into four linear facets" in s for s in mesh.info["notes"])
    assert len(np.unique(mesh.cell_ids["quad4"])) == len(quads)  # facets keep their parent's id
    f_beam = 1.8751**2 / (2 * np.pi * A**2) * np.sqrt(E * T**2 / (12 * RHO))
    assert f_beam * 0.995 < fn[0] < f_beam / np.sqrt(1 - NU**2) * 1.005


def test_ctria6_equals_abaqus_stri65(tmp_path):
    xyz, quads, clamped = _quad8_mesh()
    # two 6-node triangles per quad through the corner diagonal 1-3 needs a mid-diagonal node
    xyz = list(map(tuple, xyz))
    tris = []
    for q in quads:
        c1, c3 = np.array(xyz[q[0] - 1]), np.array(xyz[q[2] - 1])
        xyz.append(tuple((c1 + c3) / 2))
        d = len(xyz)
        tris += [[q[0], q[1], q[2], q[4], q[5], d], [q[0], q[2], q[3], d, q[6], q[7]]]
    xyz = np.array(xyz)
    fn, mesh = _freqs(_nastran(tmp_path / "t.bdf", xyz, tris, clamped, card="CTRIA6"))
    fa, _ = _freqs(_abaqus(tmp_path / "t.inp", xyz, tris, clamped, typ="STRI65"))
    np.testing.assert_allclose(fn, fa, rtol=1e-9)
    assert len(np.unique(mesh.cell_ids["tri3"])) == len(tris)


def test_cquad8_blank_midside_grid_is_refused(tmp_path):
    xyz, quads, clamped = _quad8_mesh()
    p = _nastran(tmp_path / "b.bdf", xyz, quads, clamped)
    text = p.read_text()
    first = next(s for s in text.splitlines() if s.startswith("CQUAD8,1,"))
    fields = first.split(",")
    fields[7] = ""  # G5 blank
    (tmp_path / "c.bdf").write_text(text.replace(first, ",".join(fields), 1))
    with pytest.raises(MeshError, match=r"c.bdf, line \d+, CQUAD8.*1: blank mid-side grids"):
        read(tmp_path / "c.bdf")
