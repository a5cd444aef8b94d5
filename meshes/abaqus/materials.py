"""Materials and sections of Abaqus/CalculiX decks: ``*MATERIAL`` (``*ELASTIC``, ``*DENSITY``;
options without effect on linear modes skipped with a note), ``*SHELL SECTION``, ``*BEAM
SECTION``, ``*BEAM GENERAL SECTION``, ``*ORIENTATION``, ``*TRANSFORM``."""

from __future__ import annotations

import numpy as np

from ..errors import MeshError
from ..mesh import Material, ShellSectionCard
from ..sections import ABAQUS_SHAPES
from .state import DeckState
from .tokens import Card, isnum, to_float, to_int

__all__ = ["HANDLERS"]

#: material options that do not change undamped linear modes
_SKIPPED_MATERIAL = ("DAMPING", "EXPANSION", "CONDUCTIVITY", "SPECIFIC HEAT", "PLASTIC", "CREEP",
                     "LATENT HEAT", "ELECTRICAL CONDUCTIVITY", "HEAT GENERATION", "DEPVAR")


def material(st: DeckState, card: Card) -> None:
    """``*MATERIAL, NAME=``: opens a material for ``*ELASTIC``/``*DENSITY``."""
    name = card.params.get("NAME")
    if not name:
        raise MeshError(f"{card.where()}: *MATERIAL without NAME=")
    st.material = Material(name=name, E=np.nan, nu=np.nan, rho=np.nan)
    st.deck.materials[name.upper()] = st.material


def _material_line(st: DeckState, card: Card) -> list[str]:
    if st.material is None:
        raise MeshError(f"{card.where()}: *{card.name} outside a *MATERIAL")
    if len(card.data) != 1:
        raise MeshError(f"{card.where()}: *{card.name}: exactly one data line expected "
                        "(temperature-dependent data is not supported)")
    return [t for t in card.data[0] if t]


def elastic(st: DeckState, card: Card) -> None:
    """``*ELASTIC`` (isotropic): ``E, nu``."""
    toks = _material_line(st, card)
    typ = card.params.get("TYPE", "ISOTROPIC").upper()
    if not (typ.startswith("ISO") and "ISOTROPIC".startswith(typ)):  # CalculiX also takes TYPE=ISO
        raise MeshError(f"{card.where()}: *ELASTIC, TYPE={typ} is not supported (isotropic only)")
    if len(toks) not in (2, 3):
        raise MeshError(f"{card.where(0)}: *ELASTIC: expected 'E, nu'")
    st.material.E = to_float(toks[0], card, 0, "E") * st.stress
    st.material.nu = to_float(toks[1], card, 0, "nu")


def density(st: DeckState, card: Card) -> None:
    """``*DENSITY``: ``rho``."""
    toks = _material_line(st, card)
    if len(toks) not in (1, 2):
        raise MeshError(f"{card.where(0)}: *DENSITY: expected 'rho'")
    st.material.rho = to_float(toks[0], card, 0, "density") * st.density


def shell_section(st: DeckState, card: Card) -> None:
    """``*SHELL SECTION, ELSET=, MATERIAL= [, OFFSET=] [, NODAL THICKNESS]``: thickness line (with
    ``NODAL THICKNESS`` the element thicknesses come from ``*NODAL THICKNESS``)."""
    bad = set(card.params) - {"ELSET", "MATERIAL", "OFFSET", "SECTION INTEGRATION", "ORIENTATION",
                              "POISSON", "TEMPERATURE", "DENSITY", "NODAL THICKNESS"}
    if bad:
        raise MeshError(f"{card.where()}: *SHELL SECTION parameter(s) {sorted(bad)} not supported "
                        "(composite)")
    if "ORIENTATION" in card.params:
        st.note_skip("*SHELL SECTION ORIENTATION= (no effect on isotropic materials)")
    if "ELSET" not in card.params or "MATERIAL" not in card.params:
        raise MeshError(f"{card.where()}: *SHELL SECTION needs ELSET= and MATERIAL=")
    nodal = "NODAL THICKNESS" in card.params
    if len(card.data) < 1 and not nodal:
        raise MeshError(f"{card.where()}: *SHELL SECTION: missing thickness line")
    toks = [t for t in card.data[0] if t] if card.data else []
    t = to_float(toks[0], card, 0, "thickness") * st.length if toks else np.nan
    if nodal:
        st.nodal_thickness_sections.append(len(st.deck.shell_sections))
    off_text = card.params.get("OFFSET", "0")
    off = float(off_text) if isnum(off_text) else {"SNEG": -0.5, "SPOS": 0.5}.get(off_text.upper())
    if off is None:
        raise MeshError(f"{card.where()}: *SHELL SECTION OFFSET={card.params['OFFSET']!r} not understood")
    st.deck.shell_sections.append(ShellSectionCard(card.params["ELSET"], card.params["MATERIAL"], t, off,
                                                   where=f"{card.where()}: *SHELL SECTION, ELSET={card.params['ELSET']}"))


def nodal_thickness(st: DeckState, card: Card) -> None:
    """``*NODAL THICKNESS``: ``node or node set, thickness`` lines (used by the ``*SHELL SECTION``s
    with ``NODAL THICKNESS``)."""
    for i, row in enumerate(card.data):
        toks = [t for t in row if t]
        if len(toks) != 2:
            raise MeshError(f"{card.where(i)}: *NODAL THICKNESS: expected 'node or node set, thickness'")
        t = to_float(toks[1], card, i, "thickness")
        if not t > 0:
            raise MeshError(f"{card.where(i)}: *NODAL THICKNESS: thickness must be > 0")
        st.nodal_thickness.append((toks[0], t * st.length, card.where(i)))


def material_option(st: DeckState, card: Card) -> None:
    """Material options without effect on the undamped linear modes (damping, expansion, heat,
    plasticity): skipped with a note."""
    if st.material is None:
        raise MeshError(f"{card.where()}: *{card.name} outside a *MATERIAL")
    st.note_skip(f"*{card.name}")


def beam_section(st: DeckState, card: Card) -> None:
    """``*BEAM SECTION, ELSET=, MATERIAL=, SECTION=`` (RECT, CIRC, PIPE, BOX, I, L): dimensions,
    then the n1 direction (default (0, 0, -1)) and an optional integration-point line."""
    _beam(st, card, general=False)


def beam_general_section(st: DeckState, card: Card) -> None:
    """``*BEAM GENERAL SECTION, ELSET=, SECTION=GENERAL [, DENSITY=]``: ``A, I11, I12, I22, J``
    (or a shape's dimensions), then n1, then ``E, G``; or, as CalculiX writes it, ``MATERIAL=``
    instead of the ``E, G`` line (e.g. ``SECTION=BOX`` or ``PIPE``)."""
    _beam(st, card, general=True)


def _beam(st: DeckState, card: Card, general: bool) -> None:
    allowed = {"ELSET", "SECTION", "MATERIAL", "POISSON", "TEMPERATURE", "ROTARY INERTIA", "DENSITY",
               "ZERO", "PINNED"}
    bad = set(card.params) - allowed
    if bad:
        raise MeshError(f"{card.where()}: *{card.name} parameter(s) {sorted(bad)} not supported")
    if not card.params.get("ELSET"):
        raise MeshError(f"{card.where()}: *{card.name} needs ELSET=")
    shape = card.params.get("SECTION", "GENERAL" if general else "").upper()
    if shape == "ARBITRARY":
        _arbitrary(st, card, general)
        return
    if shape not in ABAQUS_SHAPES and not (general and shape == "GENERAL"):
        raise MeshError(f"{card.where()}: *{card.name}, SECTION={shape or '(missing)'} is not supported; use "
                        f"{', '.join(ABAQUS_SHAPES)}" + (" or GENERAL" if general else ""))
    rows = [[t for t in r if t] for r in card.data]
    if not rows:
        raise MeshError(f"{card.where()}: *{card.name}: missing the section data line")
    n_dims = 5 if shape == "GENERAL" else ABAQUS_SHAPES[shape]
    vals = [to_float(t, card, 0, "section value") for t in rows[0]]
    if len(vals) != n_dims:
        raise MeshError(f"{card.where(0)}: *{card.name}, SECTION={shape}: expected {n_dims} values, got "
                        f"{len(vals)}")
    n1 = np.array([0.0, 0.0, -1.0])
    if len(rows) > 1:
        if len(rows[1]) != 3:
            raise MeshError(f"{card.where(1)}: *{card.name}: expected the n1 direction 'n1x, n1y, n1z'")
        n1 = np.array([to_float(t, card, 1, "n1 component") for t in rows[1]])
        if not np.linalg.norm(n1) > 0:
            raise MeshError(f"{card.where(1)}: *{card.name}: n1 is a zero vector")
    rec = {"elset": card.params["ELSET"], "shape": shape, "dims": vals, "n1": n1, "where": card.where()}
    if general and card.params.get("MATERIAL") and len(rows) < 3:
        general = False  # CalculiX's form: the material's E, nu, rho instead of an 'E, G' line
        rec["calculix_form"] = True
    elif general and card.params.get("MATERIAL"):
        raise MeshError(f"{card.where(2)}: *BEAM GENERAL SECTION with MATERIAL= and an 'E, G' line: give "
                        "one of them")
    if general:
        if len(rows) < 3 or len(rows[2]) < 2:
            raise MeshError(f"{card.where()}: *BEAM GENERAL SECTION: expected 'E, G' on the third data line "
                            "(or MATERIAL= as CalculiX writes it)")
        E, G = (to_float(t, card, 2, "E/G") for t in rows[2][:2])
        if not (E > 0 and G > 0):
            raise MeshError(f"{card.where(2)}: *BEAM GENERAL SECTION: E and G must be > 0")
        rho = to_float(card.params.get("DENSITY", "0"), card, None, "DENSITY")
        rec["material"] = Material(f"{card.params['ELSET']} (general section)", E * st.stress, E / (2 * G) - 1,
                                   rho * st.density, G * st.stress)
        if not -1 < rec["material"].nu < 0.5:
            raise MeshError(f"{card.where(2)}: *BEAM GENERAL SECTION: E/(2G) - 1 = {rec['material'].nu:g} is "
                            "not a Poisson ratio in (-1, 0.5)")
    else:
        if not card.params.get("MATERIAL"):
            raise MeshError(f"{card.where()}: *BEAM SECTION needs MATERIAL=")
        rec["material_name"] = card.params["MATERIAL"]
        if len(rows) > 3:
            raise MeshError(f"{card.where(3)}: *BEAM SECTION: too many data lines")
    st.beam_sections.append(rec)


def _arbitrary(st: DeckState, card: Card, general: bool) -> None:
    """``SECTION=ARBITRARY``: ``n, y1, z1, y2, z2, t12`` then ``y, z, t`` for each further
    segment (local 1, 2; deck lengths), then the n1 line (optional)."""
    if not card.params.get("MATERIAL"):
        raise MeshError(f"{card.where()}: *{card.name}, SECTION=ARBITRARY needs MATERIAL=")
    rows = [[t for t in r if t] for r in card.data]
    if not rows or len(rows[0]) != 6:
        raise MeshError(f"{card.where(0)}: *{card.name}, SECTION=ARBITRARY: expected 'number of segments, "
                        "y1, z1, y2, z2, t' on the first data line")
    n = to_int(rows[0][0], card, 0, "number of segments")
    if not 1 <= n <= 10_000 or len(rows) < n or len(rows) > n + 1:
        raise MeshError(f"{card.where(0)}: *{card.name}, SECTION=ARBITRARY: {n} segment(s) need {n} data lines "
                        f"(and the n1 line), got {len(rows)}")
    first = [to_float(x, card, 0, "section value") for x in rows[0][1:]]
    pts, thick = [first[0:2], first[2:4]], [first[4]]
    for k in range(1, n):
        if len(rows[k]) != 3:
            raise MeshError(f"{card.where(k)}: *{card.name}, SECTION=ARBITRARY: expected 'y, z, t'")
        y, z, t = (to_float(x, card, k, "section value") for x in rows[k])
        pts.append([y, z])
        thick.append(t)
    n1 = np.array([0.0, 0.0, -1.0])
    if len(rows) == n + 1:
        if len(rows[n]) != 3:
            raise MeshError(f"{card.where(n)}: *{card.name}: expected the n1 direction 'n1x, n1y, n1z'")
        n1 = np.array([to_float(x, card, n, "n1 component") for x in rows[n]])
        if not np.linalg.norm(n1) > 0:
            raise MeshError(f"{card.where(n)}: *{card.name}: n1 is a zero vector")
    st.beam_sections.append({"elset": card.params["ELSET"], "shape": "ARBITRARY", "points": pts, "thickness": thick,
                             "n1": n1, "where": card.where(), "material_name": card.params["MATERIAL"]})


def orientation(st: DeckState, card: Card) -> None:
    """``*ORIENTATION``: local material directions - no effect on isotropic materials (noted)."""
    st.note_skip("*ORIENTATION (no effect on isotropic materials)")


def transform(st: DeckState, card: Card) -> None:
    """``*TRANSFORM, NSET= [, TYPE=R|C]``: ``a1, a2, a3, b1, b2, b3`` - the nodes' output frames
    (R: x along a, y in the plane of a and b; C: cylindrical, z axis through the points a, b)."""
    bad = set(card.params) - {"NSET", "TYPE"}
    if bad or not card.params.get("NSET"):
        raise MeshError(f"{card.where()}: *TRANSFORM needs NSET= (and TYPE=R or C)")
    typ = card.params.get("TYPE", "R").upper()
    if typ not in ("R", "C"):
        raise MeshError(f"{card.where()}: *TRANSFORM, TYPE={typ} is not supported (R, C)")
    rows = [[t for t in r if t] for r in card.data]
    if len(rows) != 1 or len(rows[0]) != 6:
        raise MeshError(f"{card.where()}: *TRANSFORM: expected one line 'a1, a2, a3, b1, b2, b3'")
    ab = np.array([to_float(t, card, 0, "point coordinate") for t in rows[0]])
    st.transforms.append({"nset": card.params["NSET"], "type": typ, "a": ab[:3], "b": ab[3:],
                          "where": card.where()})


HANDLERS = {"MATERIAL": material, "ELASTIC": elastic, "DENSITY": density, "SHELL SECTION": shell_section,
            "BEAM SECTION": beam_section, "BEAM GENERAL SECTION": beam_general_section,
            "ORIENTATION": orientation, "TRANSFORM": transform, "NODAL THICKNESS": nodal_thickness,
            **{name: material_option for name in _SKIPPED_MATERIAL}}
