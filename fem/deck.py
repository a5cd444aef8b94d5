"""Map the cards of a deck (:class:`meshes.DeckCards`, from an Abaqus/CalculiX or Nastran
reader) to a :class:`Model`.

Shell sections -> :class:`ShellSection` on the element set's region (per-element thickness,
offset and bending ratio where the deck gives them: Nastran T1-T4, ZOFFS, 12I/T^3; Abaqus
``OFFSET`` as ``-OFFSET * t``), beam sections -> :class:`BeamSection`, boundaries ->
:class:`Support` (prescribed values are the zero perturbation of a modal step, as in
CalculiX and Nastran), the frequency request -> the requested number of modes, the mass
option (Nastran COUPMASS) -> ``Model.mass``. Discrete items: :mod:`fem.deck_items` (neutral
cards) and :mod:`fem.deck_abaqus` (CalculiX MASS, SPRING, ROT NODEs, rigid-link equations).
"""

from __future__ import annotations

import numpy as np

from meshes import Mesh

from .deck_abaqus import abaqus_items
from .deck_items import deck_items
from .errors import FemError
from .model import BeamSection, Model, ShellSection, Support

__all__ = ["model_from_deck"]


def model_from_deck(mesh: Mesh, mass: str | None = None) -> tuple[Model, int | None]:
    """Model and requested mode count from a mesh read from a deck (Abaqus/CalculiX, Nastran).

    Parameters
    ----------
    mesh : Mesh
        With ``mesh.deck``.
    mass : ``"consistent"``, ``"lumped"`` or None
        Element mass matrices; None: the deck's (Nastran: PARAM,COUPMASS, lumped by default;
        Abaqus/CalculiX: consistent).

    Returns
    -------
    model : Model
    n_modes : int or None
        The count of ``*FREQUENCY`` (None when the deck has no frequency step).

    Raises
    ------
    FemError
        No deck cards, a section on an undefined/shell-less element set or with an undefined
        material, a shell offset, beam elements (``*BEAM SECTION`` is not supported), shells
        without a section, a boundary on an undefined node or node set; the message names
        the card and the set. Discrete cards: a spring joining different DOFs, a ``*BOUNDARY``
        on DOF 4-6 of a ROT NODE, a ROT NODE shared by two bodies, an ``*EQUATION`` other
        than the rigid-link form of :func:`meshes.abaqus.write_abaqus` (``file:line``); line
        elements without a beam section.

    Examples
    --------
    >>> import numpy as np
    >>> from meshes import BoundaryCard, DeckCards, Material, Mesh, ShellSectionCard
    >>> deck = DeckCards({"ST": Material("ST", 2e11, 0.3, 7800.0)},
    ...                  [ShellSectionCard("P", "ST", 1e-3)], [BoundaryCard("#1", 1, 6)], 5)
    >>> mesh = Mesh(np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0.]]),
    ...             {"quad4": [[0, 1, 2, 3]]}, regions={"P": {"quad4": np.array([0])}}, deck=deck)
    >>> model, n = model_from_deck(mesh)
    >>> n, model.supports[0].nodes.tolist(), model.supports[0].dofs
    (5, [0], (0, 1, 2, 3, 4, 5))
    """
    deck = mesh.deck
    src = mesh.source or "deck"
    if deck is None:
        raise FemError(f"{src}: no deck cards (materials, sections, boundaries); read an .inp file")
    sections = _shell_sections(mesh, deck, src)
    beams = _beam_sections(mesh, deck, src)
    id_to_index = {int(i): k for k, i in enumerate(mesh.node_ids)}
    rigid, rot_of, masses, springs = abaqus_items(deck, id_to_index, src, mesh.nodes)
    per_target: dict[str, set[int]] = {}
    for b in deck.boundaries:
        per_target.setdefault(b.target, set()).update(range(b.first_dof - 1, b.last_dof))
    supports = []
    for target, dofs in per_target.items():
        if target.startswith("#"):
            k = id_to_index.get(int(target[1:]))
            if k is None:
                raise FemError(f"{src}: *BOUNDARY on undefined node {target[1:]}")
            nodes = np.array([k], dtype=np.int64)
        else:
            if target not in mesh.node_sets:
                raise FemError(f"{src}: *BOUNDARY on undefined node set {target!r}")
            nodes = np.asarray(mesh.node_sets[target], dtype=np.int64)
        on_rot = np.array([int(n) in rot_of for n in nodes], dtype=bool)
        if on_rot.any():
            if any(d >= 3 for d in dofs):
                raise FemError(f"{src}: *BOUNDARY on DOF 4-6 of a ROT NODE (node set {target!r})")
            for n in nodes[on_rot]:
                supports.append(Support(nodes=np.array([rot_of[int(n)]]), dofs=tuple(sorted(d + 3 for d in dofs))))
            nodes = nodes[~on_rot]
        if len(nodes):
            supports.append(Support(nodes=nodes, dofs=tuple(sorted(dofs))))
    items = deck_items(deck, mesh.node_ids, src)
    items["point_masses"] = masses + items["point_masses"]
    items["rigid_bodies"] = rigid + items["rigid_bodies"]
    chosen = mass or getattr(deck, "mass", "consistent")
    if chosen not in ("consistent", "lumped"):
        raise FemError(f"mass must be 'consistent' or 'lumped', got {chosen!r}")
    model = Model(mesh=mesh, shell_sections=sections, beam_sections=beams, supports=supports,
                  springs=springs, mass=chosen, **items)
    return model, deck.frequency


def _shell_sections(mesh: Mesh, deck, src: str) -> dict[str, ShellSection]:
    sections: dict[str, ShellSection] = {}
    for card in deck.shell_sections:
        where = card.where or f"{src}: *SHELL SECTION, ELSET={card.elset}"
        if card.elset not in mesh.regions:
            raise FemError(f"{where}: undefined element set {card.elset!r}")
        if card.elset in sections:
            raise FemError(f"{where}: the element set {card.elset!r} has two sections")
        mat = deck.materials.get(card.material)
        if mat is None:
            raise FemError(f"{where}: undefined material {card.material!r}")
        if not (card.thickness > 0):
            raise FemError(f"{where}: thickness must be > 0, got {card.thickness}")
        idx = mesh.shell_region_index(card.elset)
        if len(idx) == 0:
            raise FemError(f"{where}: the set {card.elset!r} has no shell elements")
        t = card.thickness
        et = getattr(card, "element_thickness", None)
        if et is not None:
            et = np.asarray(et, float)
            if et.shape != (len(idx),):
                raise FemError(f"{where}: {len(et)} element thicknesses for {len(idx)} shells")
            t = np.where(np.isnan(et), card.thickness, et)
        offset = -card.offset * t if card.offset else 0.0  # Abaqus: nodes offset*t above the mid-surface
        eo = getattr(card, "element_offset", None)
        if eo is not None:
            offset = offset + np.asarray(eo, float)
        sections[card.elset] = ShellSection(thickness=t, material=mat, offset=offset,
                                            bending_ratio=getattr(card, "bending_ratio", 1.0),
                                            nsm=float(getattr(card, "nsm", 0.0)))
    conn, _, ids = mesh.shell_cells()
    covered = np.zeros(len(conn), dtype=bool)
    for reg in sections:
        covered[mesh.shell_region_index(reg)] = True
    if not covered.all():
        bad = ids[~covered][:10].tolist()
        raise FemError(f"{src}: shell elements {bad} have no shell section (*SHELL SECTION, PSHELL)")
    return sections


def _beam_sections(mesh: Mesh, deck, src: str) -> dict[str, BeamSection]:
    beams: dict[str, BeamSection] = {}
    for card in getattr(deck, "beam_sections", []):
        where = card.where or f"{src}: beam section on {card.elset!r}"
        if card.elset not in mesh.regions or "line2" not in mesh.regions[card.elset]:
            raise FemError(f"{where}: undefined element set {card.elset!r} (or no beam elements in it)")
        if card.elset in beams:
            raise FemError(f"{where}: the element set {card.elset!r} has two beam sections")
        mat = deck.materials.get(card.material)
        if mat is None:
            raise FemError(f"{where}: undefined material {card.material!r}")
        beams[card.elset] = BeamSection(mat, card.A, card.Iy, card.Iz, card.J, orientation=card.orientation,
                                        Iyz=card.Iyz, nsm=card.nsm, offset_a=card.offset_a,
                                        offset_b=card.offset_b, shear_y=getattr(card, "shear_y", 0.0),
                                        shear_z=getattr(card, "shear_z", 0.0),
                                        lumped_polar=getattr(card, "lumped_polar", False))
    lines = mesh.cells.get("line2")
    if lines is not None and len(lines):
        covered = np.zeros(len(lines), dtype=bool)
        for reg in beams:
            covered[np.asarray(mesh.regions[reg]["line2"], dtype=np.int64)] = True
        if not covered.all():
            ids = mesh.cell_ids["line2"][~covered][:5].tolist()
            raise FemError(f"{src}: beam elements {ids} have no beam section (*BEAM SECTION, PBAR, ...)")
    return beams



