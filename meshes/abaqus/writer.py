"""Writer of Abaqus/CalculiX decks that ``ccx`` and :func:`~meshes.abaqus.read_abaqus` both
solve: nodes, S3/S4 shells, sets, materials, shell sections, supports, discrete items
(:mod:`.writer_discrete`) and a ``*FREQUENCY`` step."""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np

from ..errors import MeshError
from .state import UNIT_SYSTEMS
from .writer_discrete import DiscreteCards, fmt_real

__all__ = ["write_abaqus"]


def _name(s: str) -> str:
    out = re.sub(r"[^A-Za-z0-9_]", "_", s)
    return out if out and out[0].isalpha() else f"S_{out}"


def _id_lines(ids: np.ndarray, per_line: int = 16) -> list[str]:
    ids = np.asarray(ids)
    return [", ".join(str(int(i)) for i in ids[k:k + per_line]) for k in range(0, len(ids), per_line)]


def write_abaqus(model_or_mesh, path: str | os.PathLike, n_modes: int | None = 10,
                 units: str = "m", heading: str = "written by flexgage",
                 element_type: str | None = None, links: str = "rigid") -> Path:
    """Write a deck that CalculiX (``ccx``) and :func:`read_abaqus` both solve.

    Parameters
    ----------
    model_or_mesh : fem.Model or Mesh
        A model (shell sections, supports) or a mesh with ``mesh.deck`` cards; a bare mesh
        gives geometry and sets only.
    path : output file
    n_modes : int or None
        ``*FREQUENCY`` count (None: no step).
    units : ``"m"`` or ``"mm"``
    element_type : ``{"quad4": "S4", "tri3": "S3"}`` overrides, e.g. ``"S4R"`` for quads.
    links : ``"rigid"``, ``"pin"`` or ``"unchecked"``
        How rigid bodies whose shell nodes lie on one line (e.g. two-node weld links) are
        written. CalculiX expands shells into solids whose nodes have no rotations, so the
        ROT NODE form would let such a body spin about its line. ``"rigid"`` (default) writes
        them exactly on CalculiX knots: a ``*NORMAL`` tilted by :data:`KNOT_TILT_DEG` on one
        element at each of their nodes makes ccx expand the node twice and generate a knot (a
        node with rotations), and ``*EQUATION`` s tie ``u_s = u_m + theta_m x r``,
        ``theta_s = theta_m`` on them; bodies with nodes outside the shells are refused.
        ``"pin"`` writes them as translational ties ``u_s = u_m`` (an approximation the model
        does not contain; not read back). ``"unchecked"`` uses the ROT NODE form (read back
        exactly; a mechanism in CalculiX).

    Discrete items of a model (exact mappings; docs/fem-modal.md):

    - point mass without inertia: a MASS element with ``*MASS``;
    - rotary inertia (no CalculiX 2.20 card): six MASS elements on new nodes rigidly attached
      to the node's body, with the mass, centroid and inertia tensor (:func:`inertia_points`);
    - rigid body: a new ROT NODE (its translations are the body rotation ``theta``) and per
      slave three ``*EQUATION`` s ``u_s - u_master - theta x (x_s - x_master) = 0``
      (linearized rigid body; CalculiX's ``*RIGID BODY`` on shell nodes leaves mechanisms);
    - spring on DOF ``d``: SPRING1 (to ground) or SPRING2; on a rotation, on the ROT NODE of
      the node's body (a one-node body is created for a node outside every body);
    - support of a body master's rotations: ``*BOUNDARY`` on its ROT NODE;
    - rigid body whose shell nodes are collinear: see ``links``.

    Raises
    ------
    MeshError
        Beam sections (CalculiX beams are expanded to bricks of RECT/CIRC/PIPE/BOX sections,
        no general A, I, J), shell offsets, overlapping regions under a section, an inertia
        no point masses have, a collinear rigid body with nodes off the shells (with
        ``links="rigid"``), rotary inertia or rotational springs on a knot link, supports on
        rigid-body slaves.
    """
    path = Path(path)
    fl, fs, fr = UNIT_SYSTEMS[units] if units in UNIT_SYSTEMS else (None, None, None)
    if fl is None:
        raise MeshError(f"write_abaqus: units must be 'm' or 'mm', got {units!r}")
    if hasattr(model_or_mesh, "shell_sections") and hasattr(model_or_mesh, "mesh"):
        model = model_or_mesh
        mesh = model.mesh
        if model.beam_sections:
            raise MeshError(
                "write_abaqus: the model has beam sections, which this writer does not export "
                "(CalculiX expands B31 beams into C3D20R bricks of a RECT/CIRC/PIPE/BOX section "
                "and has no general A, Iy, Iz, J section)")
        sections = [(reg, sec.material, sec.thickness) for reg, sec in model.shell_sections.items()]
        supports = [(np.asarray(s.nodes, dtype=np.int64), tuple(s.dofs)) for s in model.supports]
        boundaries = None
    else:
        mesh = model_or_mesh
        model = None
        deck = mesh.deck
        sections = []
        supports = []
        boundaries = deck.boundaries if deck is not None else []
        if deck is not None:
            for s in deck.shell_sections:
                if s.offset:
                    raise MeshError(f"write_abaqus: shell offset on {s.elset!r} is not exported")
                sections.append((s.elset, deck.materials[s.material], s.thickness))
    etype = {"quad4": "S4", "tri3": "S3", "line2": "B31"}
    if element_type:
        etype["quad4" if element_type.upper().startswith("S4") else "tri3"] = element_type.upper()
    nid = np.asarray(mesh.node_ids, dtype=np.int64)
    lines = ["*HEADING", heading, "*NODE"]
    X = mesh.nodes / fl
    lines += [f"{i}, {fmt_real(x)}, {fmt_real(y)}, {fmt_real(z)}" for i, (x, y, z) in zip(nid.tolist(), X.tolist())]
    disc = DiscreteCards(model, nid, units, links) if model is not None else None
    if disc is not None:
        lines += [f"{i}, {fmt_real(x / fl)}, {fmt_real(y / fl)}, {fmt_real(z / fl)}" for i, (x, y, z) in disc.aux_nodes]
    # element ids: keep the source ids when unique over all kinds, else renumber
    all_ids = np.concatenate([mesh.cell_ids[k] for k in mesh.cells]) if mesh.cells else np.zeros(0)
    renumber = len(np.unique(all_ids)) != len(all_ids)
    eid: dict[str, np.ndarray] = {}
    off = 0
    for kind in ("tri3", "quad4", "line2"):
        if kind in mesh.cells and len(mesh.cells[kind]):
            n = len(mesh.cells[kind])
            eid[kind] = np.arange(off + 1, off + n + 1) if renumber else mesh.cell_ids[kind]
            off += n
    written_regions = []
    for kind, conn in mesh.cells.items():
        if kind == "vertex" or len(conn) == 0:
            continue
        lines.append(f"*ELEMENT, TYPE={etype[kind]}, ELSET=ALL_{kind.upper()}")
        cn = nid[conn]
        lines += [", ".join(str(int(v)) for v in (e, *row)) for e, row in zip(eid[kind], cn)]
    if disc is not None:
        first = int(max((int(v.max()) for v in eid.values() if len(v)), default=0)) + 1
        lines += disc.element_lines(first)
    for reg, per in mesh.regions.items():
        ids = np.concatenate([eid[k][np.asarray(v)] for k, v in per.items() if k in eid and len(v)] or [np.zeros(0, int)])
        if ids.size == 0:
            continue
        lines.append(f"*ELSET, ELSET={_name(reg)}")
        lines += _id_lines(ids)
        written_regions.append(reg)
    for name, nodes in mesh.node_sets.items():
        if len(nodes) == 0 or name.upper() == "NALL":
            continue
        lines.append(f"*NSET, NSET={_name(name)}")
        lines += _id_lines(nid[np.asarray(nodes)])
    mats = {}
    for reg, mat, t in sections:
        if reg not in mesh.regions:
            raise MeshError(f"write_abaqus: section on unknown region {reg!r}")
        mats[mat.name] = mat
    for m in mats.values():
        lines += [f"*MATERIAL, NAME={_name(m.name)}", "*ELASTIC", f"{fmt_real(m.E / fs)}, {fmt_real(m.nu)}",
                  "*DENSITY", fmt_real(m.rho / fr)]
    for reg, mat, t in sections:
        lines += [f"*SHELL SECTION, ELSET={_name(reg)}, MATERIAL={_name(mat.name)}", fmt_real(t / fl)]
    bnd: list[str] = []
    if disc is not None:
        lines += disc.property_lines() + disc.normal_lines(mesh, eid)
        supports, bnd = disc.split_supports(supports)
    for k, (nodes, dofs) in enumerate(supports):
        if len(nodes) == 0:
            continue
        sname = f"SUPPORT_{k + 1}"
        lines.append(f"*NSET, NSET={sname}")
        lines += _id_lines(nid[nodes])
        d = sorted(set(int(x) for x in dofs))
        runs, start = [], d[0]
        for a, b in zip(d, d[1:] + [None]):
            if b != a + 1:
                runs.append((start, a))
                start = b
        bnd += [f"{sname}, {a + 1}, {b + 1}" for a, b in runs]
    for b in boundaries or []:
        tgt = b.target[1:] if b.target.startswith("#") else _name(b.target)
        v = b.value / fl if b.first_dof <= 3 else b.value
        bnd.append(f"{tgt}, {b.first_dof}, {b.last_dof}" + (f", {fmt_real(v)}" if b.value else ""))
    if bnd:
        lines += ["*BOUNDARY", *bnd]
    if n_modes is not None:
        lines += ["*STEP", "*FREQUENCY", f"{int(n_modes)}", "*NODE FILE", "U", "*END STEP"]
    text = "\n".join(lines) + "\n"
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)
    return path
