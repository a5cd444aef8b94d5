"""CalculiX (ccx 2.20) cross-check of models with discrete items: point masses with rotary
inertia, springs on translations and rotations, rigid bodies (``meshes.abaqus.write_abaqus``).

How the deck carries them (docs/fem-modal.md, "CalculiX decks with discrete items"):
rotary inertia = six MASS elements rigidly attached to the body (exact); a rigid body =
linearized rigid-link ``*EQUATION``s ``u_s = u_ref + theta x r`` over a ROT NODE whose
translations are the body rotation ``theta`` (exact for the translations); rotational springs
= SPRING1/SPRING2 on the ROT NODE (exact). ccx expands S3/S4 shells into one layer of
C3D6/C3D8I solids whose nodes have no rotations, so the shell rotations at the slider's bond
nodes are not tied in ccx (they are in flexgage). The two-node laser welds (collinear: the ROT
NODE form would spin) are written on ccx knots (a 1 deg ``*NORMAL`` tilt makes ccx give the
node rotations) with ``u_s = u_m + theta_m x r``, ``theta_s = theta_m``: exact.

Measured (this file's models, 8 modes):

* plate with a rigid tip patch carrying 10 g with a full inertia tensor, rotational and
  translational ground springs, a node-to-node spring: ccx within 1.2 % of flexgage (ccx
  0.02-1.2 % lower). Without the rotary inertia the modes move by up to 16 %, without the
  rotational springs by up to 19 %: the 2 % tolerance catches a lost item.
* default suspension as built by ``fem.suspension_model``: flexgage 2591.9 4547.7 7935.1
  12675.3 13432.1 15485.0 16058.8 19179.7 Hz, ccx 2602.0 4556.1 7987.3 12693.9 13430.6
  15799.9 16358.4 19243.5 Hz: within 2.03 % (modes 6, 7: +2.0 %, +1.9 %; the others within
  0.7 %). ccx is the stiffer, as on the folded sections of test_fem_modal_ccx.py (the brick
  layer at the rail folds, the coarse bricks over the 25-50 um sheet, the rigid knots at the
  6 weld nodes). Tolerance 2.5 %; for scale, pinning the welds instead of making them rigid
  moves flexgage's modes by up to 3.3 % (mode 7), which the test also asserts (> 2 %).
* the same with pinned welds in both codes (flexgage: 1e10 N/m translational springs,
  converged to 1e-7 against 1e11): within 1.4 % (tolerance 2 %).
"""

from __future__ import annotations

import copy
import re
import subprocess

import numpy as np
import pytest
from external_tools import require_tool
from _fem_modal_helpers import plate_model

import fem
import meshes
from fem.deck import model_from_deck
from fem.errors import FemError
from fem.modal_analysis import modal_analysis
from meshes.abaqus import inertia_points, read_abaqus, write_abaqus
from meshes.errors import MeshError

K_PIN = 1e10  # N/m, translational weld ties in flexgage (the pins of links="pin")


def _ccx(deck) -> np.ndarray:
    exe = require_tool("ccx", "calculix-ccx")
    proc = subprocess.run([exe, "-i", deck.stem], cwd=deck.parent, capture_output=True, text=True,
                          env={"OMP_NUM_THREADS": "2", "PATH": "/usr/bin:/bin"}, timeout=300)
    dat = deck.parent / f"{deck.stem}.dat"
    assert proc.returncode == 0 and dat.is_file(), proc.stdout[-2000:] + proc.stderr[-2000:]
    text = dat.read_text()
    assert "E I G E N V A L U E   O U T P U T" in text, proc.stdout[-2000:]
    block = text.split("E I G E N V A L U E   O U T P U T")[1].split("P A R T I C I P")[0]
    rows = [ln.split() for ln in block.splitlines() if re.match(r"\s+\d+\s+[-+\d.]+E[-+]\d+", ln)]
    return np.array([float(r[3]) for r in rows])


def _tip_model(nx: int = 40, ny: int = 8) -> fem.Model:
    """Steel plate 100 x 20 x 1 mm clamped at x = 0; the last column of elements is rigid with
    a 10 g body (full inertia tensor) at an offset master node; springs to ground on uz, rx, rz
    and a node-to-node spring on uy from the master to the plate's mid-span edge."""
    base = plate_model(nx, ny, a=0.1, b=0.02, t=1e-3, E=200e9, nu=0.3, rho=8000.0)
    m = base.mesh
    X = np.vstack([m.nodes, [[0.11, 0.01, 0.005]]])
    mesh = meshes.Mesh(X, dict(m.cells), regions=m.regions, node_sets=m.node_sets, source="tip plate")
    master = len(X) - 1
    patch = np.flatnonzero(X[:master, 0] > 0.1 - 0.1 / nx - 1e-9)
    mid = int(np.flatnonzero(np.isclose(X[:, 0], 0.05) & np.isclose(X[:, 1], 0.0))[0])
    J = np.array([[2e-7, 3e-8, 0.0], [3e-8, 1e-7, 1e-8], [0.0, 1e-8, 2.5e-7]])  # kg m^2
    return fem.Model(mesh, base.shell_sections, supports=base.supports,
                     rigid_bodies=[fem.RigidBody(master, patch)],
                     point_masses=[fem.PointMass(master, 0.01, J)],
                     springs=[fem.Spring(master, None, np.array([0, 0, 1e3, 5.0, 0, 2.0])),
                              fem.Spring(master, mid, np.array([0, 1e4, 0, 0, 0, 0]))])


def test_ccx_discrete_items_agree(tmp_path):
    model = _tip_model()
    f = modal_analysis(model, n=8).frequencies_hz
    f_ccx = _ccx(write_abaqus(model, tmp_path / "tip.inp", n_modes=8))
    assert f_ccx.size == 8
    np.testing.assert_allclose(f_ccx, f, rtol=0.02)
    # the items matter far beyond the tolerance: the check would catch a lost inertia/spring
    no_j = copy.deepcopy(model)
    no_j.point_masses[0].inertia = np.zeros((3, 3))
    no_rot = copy.deepcopy(model)
    no_rot.springs[0].stiffness[3:] = 0.0
    for other in (no_j, no_rot):
        assert np.max(np.abs(modal_analysis(other, n=8).frequencies_hz / f - 1)) > 0.1


@pytest.mark.parametrize("units", ["m", "mm"])
def test_discrete_deck_roundtrip(tmp_path, units):
    model = _tip_model(12, 3)
    p = write_abaqus(model, tmp_path / "t.inp", n_modes=6, units=units)
    text = p.read_text()
    assert text.count("*MASS, ELSET=") == 6 and "*EQUATION" in text and "TYPE=SPRING2" in text
    back, n = model_from_deck(read_abaqus(p, units=units))
    assert n == 6 and len(back.rigid_bodies) == 1 and len(back.point_masses) == 6
    assert sum(pm.mass for pm in back.point_masses) == pytest.approx(0.01, rel=1e-12)
    f = modal_analysis(model, n=6).frequencies_hz
    np.testing.assert_allclose(modal_analysis(back, n=6).frequencies_hz, f, rtol=1e-9)
    # through meshes.read (node merging and validation, as `flexgage modes` reads decks)
    via_read, _ = model_from_deck(meshes.read(p, units=units))
    np.testing.assert_allclose(modal_analysis(via_read, n=6).frequencies_hz, f, rtol=1e-9)


def test_inertia_points_exact_and_refused():
    J = np.array([[2e-7, 3e-8, 0.0], [3e-8, 1e-7, 1e-8], [0.0, 1e-8, 2.5e-7]])
    m, r = inertia_points(0.01, J)
    np.testing.assert_allclose(m.sum(), 0.01, rtol=1e-15)
    np.testing.assert_allclose(m @ r, 0.0, atol=1e-20)  # centroid at the node
    S = np.einsum("i,ij,ik->jk", m, r, r)
    np.testing.assert_allclose(np.trace(S) * np.eye(3) - S, J, rtol=0, atol=1e-12 * np.trace(J))
    t = 0.7
    U = np.array([[np.cos(t), -np.sin(t), 0.0], [np.sin(t), np.cos(t), 0.0], [0.0, 0.0, 1.0]])
    m2, r2 = inertia_points(0.01, J, U)
    S2 = np.einsum("i,ij,ik->jk", m2, r2, r2)
    np.testing.assert_allclose(S2, S, rtol=0, atol=1e-12 * np.trace(J))
    assert not np.allclose(np.sort(np.abs(r2), axis=0), np.sort(np.abs(r), axis=0))
    with pytest.raises(MeshError, match="not that of a body"):
        inertia_points(1.0, np.diag([0.0, 0.0, 1.0]))  # Izz > Ixx + Iyy
    with pytest.raises(MeshError, match="mass > 0"):
        inertia_points(0.0, np.eye(3))


def test_writer_refusals(tmp_path):
    lever = _tip_model(4, 2)
    lever.rigid_bodies.append(fem.RigidBody(lever.mesh.n_nodes - 1, np.array([0])))  # off-sheet master
    lever.rigid_bodies[0].slaves = lever.rigid_bodies[0].slaves[1:]
    lever.rigid_bodies[0].master = 1
    lever.point_masses, lever.springs = [], []
    with pytest.raises(MeshError, match=r"one line and nodes outside the shells.*links='pin'"):
        write_abaqus(lever, tmp_path / "s.inp")
    bad = copy.deepcopy(_tip_model(4, 2))
    bad.point_masses[0].inertia = np.diag([0.0, 0.0, 1e-6])
    with pytest.raises(MeshError, match="point mass #0"):
        write_abaqus(bad, tmp_path / "b.inp")
    beam = copy.deepcopy(_tip_model(4, 2))
    beam.beam_sections = {"x": fem.BeamSection(beam.shell_sections["plate"].material, 1e-6, 1e-12, 1e-12, 2e-12)}
    with pytest.raises(MeshError, match="beam sections"):
        write_abaqus(beam, tmp_path / "c.inp")
    with pytest.raises(MeshError, match="links must be"):
        write_abaqus(_tip_model(4, 2), tmp_path / "d.inp", links="glue")


_BASE = ("*NODE\n1,0,0,0\n2,1,0,0\n3,1,1,0\n4,0,1,0\n5,2,0.5,0\n6,2,0.5,0\n"
         "*ELEMENT, TYPE=S4, ELSET=P\n1,1,2,3,4\n*MATERIAL, NAME=M\n*ELASTIC\n2e11, .3\n*DENSITY\n7800\n"
         "*SHELL SECTION, ELSET=P, MATERIAL=M\n0.01\n*BOUNDARY\n1, 1, 6\n4, 1, 6\n")


def _deck(tmp_path, extra: str):
    p = tmp_path / "d.inp"
    p.write_text(_BASE + extra)
    return p


def test_rigid_body_card_and_rot_node_springs(tmp_path):
    extra = ("*NSET, NSET=B\n2, 3\n*RIGID BODY, NSET=B, REF NODE=5, ROT NODE=6\n"
             "*ELEMENT, TYPE=SPRING1, ELSET=K\n10, 6\n*SPRING, ELSET=K\n2\n7.5\n"
             "*ELEMENT, TYPE=MASS, ELSET=PM\n11, 5\n*MASS, ELSET=PM\n0.25\n*BOUNDARY\n6, 3, 3\n")
    model, _ = model_from_deck(read_abaqus(_deck(tmp_path, extra)))
    (rb,) = model.rigid_bodies
    assert rb.master == 4 and sorted(rb.slaves.tolist()) == [1, 2]
    (sp,) = model.springs
    assert sp.node_a == 4 and sp.node_b is None and sp.stiffness.tolist() == [0, 0, 0, 0, 7.5, 0]
    assert model.point_masses[0].node == 4 and model.point_masses[0].mass == 0.25
    assert any(s.nodes.tolist() == [4] and s.dofs == (5,) for s in model.supports)


@pytest.mark.parametrize(
    "extra, match",
    [
        ("*ELEMENT, TYPE=MASS, ELSET=PM\n11, 5\n", r"d\.inp:\d+: MASS element 11 has no \*MASS"),
        ("*ELEMENT, TYPE=SPRING1, ELSET=K\n10, 5\n*SPRING, ELSET=K\n4\n1.0\n", r"d\.inp:\d+: \*SPRING: DOFs \[4\]"),
        ("*ELEMENT, TYPE=SPRING1, ELSET=K\n10, 5\n*SPRING, ELSET=K, NONLINEAR\n1\n1.0\n", r"d\.inp:\d+: \*SPRING parameter"),
        ("*ELEMENT, TYPE=SPRING2, ELSET=K\n10, 5, 9\n*SPRING, ELSET=K\n1, 1\n1.0\n", "undefined node 9"),
        ("*NSET, NSET=B\n2\n*RIGID BODY, NSET=B\n", r"d\.inp:\d+: \*RIGID BODY needs NSET= and REF NODE="),
        ("*MASS\n1.0\n", r"d\.inp:\d+: \*MASS without ELSET="),
        ("*EQUATION\n2\n5, 1, 1.0\n", r"d\.inp:\d+: \*EQUATION: expected 2 terms"),
        ("*NORMAL\n1, 2, 0.1, 0.0, 1.0\n", r"d\.inp:\d+: \*NORMAL of element 1 at node 2 is 5\.71 deg off"),
        ("*NORMAL\n1, 5, 0.0, 0.0, 1.0\n", r"d\.inp:\d+: \*NORMAL: node 5 is not a node of element 1"),
    ],
)
def test_discrete_reader_errors_name_file_and_line(tmp_path, extra, match):
    with pytest.raises(MeshError, match=match):
        read_abaqus(_deck(tmp_path, extra))


def test_foreign_equations_are_linear_constraints(tmp_path):
    """An *EQUATION that is not one of write_abaqus's rigid links is a linear constraint (the
    first term's DOF eliminated, as Abaqus and ccx do; checked against ccx in
    tests/meshes/test_mesh_abaqus_decks.py)."""
    pin = "*EQUATION\n2\n5, 1, 1.0, 2, 1, -1.0\n"
    model, _ = model_from_deck(read_abaqus(_deck(tmp_path, pin)))
    (c,) = model.constraints
    assert c.dependent[1] == 0 and [(d, v) for _, d, v in c.terms] == [(0, 1.0)]
    # a rigid-link equation whose lever does not match the node positions
    wrong = "*EQUATION\n4\n2, 1, 1.0, 5, 1, -1.0\n6, 2, -0.3, 6, 3, 0.0\n"
    wrong += "4\n2, 2, 1.0, 5, 2, -1.0\n6, 3, 1.0, 6, 1, 0.0\n4\n2, 3, 1.0, 5, 3, -1.0\n6, 1, 0.5, 6, 2, -1.0\n"
    with pytest.raises(FemError, match="do not match a rigid link"):
        model_from_deck(read_abaqus(_deck(tmp_path, wrong)))


def _pinned_welds(model: fem.Model) -> fem.Model:
    """The model with its one-slave rigid links (the welds) as translational ties."""
    out = copy.copy(model)
    out.rigid_bodies = [rb for rb in model.rigid_bodies if len(rb.slaves) > 1]
    out.springs = list(model.springs) + [
        fem.Spring(rb.master, int(rb.slaves[0]), np.array([K_PIN] * 3 + [0.0] * 3))
        for rb in model.rigid_bodies if len(rb.slaves) == 1]
    return out


@pytest.mark.slow
def test_default_suspension_agrees_with_calculix(tmp_path):
    model = fem.suspension_model(meshes.default_suspension())
    n = 8
    f_default = modal_analysis(model, n=n).frequencies_hz
    deck = write_abaqus(model, tmp_path / "susp.inp", n_modes=n)  # rigid welds on ccx knots
    f_ccx = _ccx(deck)
    assert f_ccx.size == n
    np.testing.assert_allclose(f_ccx, f_default, rtol=0.025)
    assert np.all(f_ccx > f_default * 0.998)  # the brick layer is the stiffer, never much softer
    # the deck is the model: it reads back to the same frequencies (through meshes.read, as
    # `flexgage modes` does: its node merging must leave the inertia masses alone - their
    # principal offsets from the slider centre end exactly on sheet nodes)
    back, _ = model_from_deck(meshes.read(deck))
    np.testing.assert_allclose(modal_analysis(back, n=n).frequencies_hz, f_default, rtol=1e-9)
    # welds as pins in both codes: the weld representation is not what agrees
    f_ccx_pin = _ccx(write_abaqus(model, tmp_path / "pin.inp", n_modes=n, links="pin"))
    f_pin = modal_analysis(_pinned_welds(model), n=n).frequencies_hz
    np.testing.assert_allclose(f_ccx_pin, f_pin, rtol=0.02)
    assert np.max(np.abs(f_pin / f_default - 1)) > 0.02  # pins are a different model
