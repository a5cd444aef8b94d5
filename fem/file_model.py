"""A structural model from any file the readers take: a deck (its own sections, supports, mode
request) or a mesh with the sections given by the caller; and the frequency table of its modes
in the layout of CalculiX's ``.dat`` file.

>>> mat = material_from_text("stainless")
>>> mat.E, mat.nu, mat.rho
(193000000000.0, 0.29, 8000.0)
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np

from meshes import Material, Mesh, read

from .deck import model_from_deck
from .errors import FemError
from .model import Model, ShellSection, Support

__all__ = ["FileModel", "model_from_file", "model_from_mesh", "material_from_text", "frequency_table",
           "MATERIAL_PRESETS"]

#: Handbook values (SI: Pa, -, kg/m^3) of sheet metals and films used in flexures.
MATERIAL_PRESETS: dict[str, tuple[float, float, float]] = {
    "stainless": (193e9, 0.29, 8000.0),  # AISI 304 (ASM handbook)
    "steel": (200e9, 0.30, 7850.0),  # carbon steel
    "aluminium": (68.9e9, 0.33, 2700.0),  # 6061-T6
    "titanium": (113.8e9, 0.342, 4430.0),  # Ti-6Al-4V
    "copper": (117e9, 0.34, 8960.0),  # annealed copper
    "polyimide": (2.5e9, 0.34, 1420.0),  # Kapton HN film
}
MATERIAL_PRESETS["aluminum"] = MATERIAL_PRESETS["aluminium"]


class FileModel(NamedTuple):
    """A model read from a file: the model, the file's mode request (count, (f_min, f_max)
    in Hz or None) and the reader's notes."""

    model: Model
    n_modes: int | None
    band: tuple[float | None, float | None] | None
    notes: list[str]


def material_from_text(text: str) -> Material:
    """A preset name (:data:`MATERIAL_PRESETS`) or ``"E,nu,rho"`` in SI units."""
    key = text.strip().lower()
    if key in MATERIAL_PRESETS:
        E, nu, rho = MATERIAL_PRESETS[key]
        return Material(key, E, nu, rho)
    parts = [p for p in key.replace(" ", "").split(",") if p]
    try:
        E, nu, rho = (float(p) for p in parts)
    except ValueError:
        raise FemError(f"material {text!r}: use a preset ({', '.join(sorted(MATERIAL_PRESETS))}) or "
                       "'E,nu,rho' in Pa, -, kg/m^3") from None
    if not (E > 0 and -1 < nu < 0.5 and rho >= 0):
        raise FemError(f"material {text!r}: need E > 0, -1 < nu < 0.5, rho >= 0")
    return Material("material", E, nu, rho)


def model_from_file(path: str | Path, units: str = "m", *, thickness: float | None = None,
                    material: str | Material | None = None, clamp: list[str] | None = None,
                    mass: str | None = None) -> FileModel:
    """Read ``path`` (any format of :func:`meshes.read`) into a model.

    Parameters
    ----------
    path : deck (``.inp``, ``.bdf``, ``.dat``, ``.nas``, ``.blk``) or mesh (``.msh``, ``.vtu``, ...)
    units : length unit of the file (decks: their consistent unit system)
    thickness : m, shell thickness for a mesh (decks define their own)
    material : preset name, ``"E,nu,rho"`` or a :class:`Material`, for a mesh
    clamp : node sets whose six DOFs are fixed (added to a deck's supports)
    mass : ``"consistent"`` or ``"lumped"`` element mass (default: the deck's; meshes consistent)

    Raises
    ------
    FemError, MeshError
        The file cannot be read or modelled; sections given for a deck; a mesh without them.
    """
    mesh: Mesh = read(path, units=units)
    notes = list(mesh.info.get("notes", []))
    if mesh.deck is not None:
        if thickness is not None or material is not None:
            raise FemError(f"{path}: the deck defines its own sections; --thickness/--material are for meshes")
        model, n = model_from_deck(mesh, mass=mass)
        band = mesh.deck.frequency_band
    else:
        if thickness is None or material is None:
            raise FemError(f"{path}: a mesh without sections: give the thickness and the material")
        if not (np.isfinite(thickness) and thickness > 0):
            raise FemError(f"thickness must be > 0 (m), got {thickness}")
        if mesh.cells.get("line2") is not None and len(mesh.cells["line2"]):
            raise FemError(f"{path}: the mesh has line cells, which need beam sections (use a deck)")
        mat = material if isinstance(material, Material) else material_from_text(material)
        regions = [r for r in mesh.regions if len(mesh.shell_region_index(r))]
        conn = mesh.shell_cells()[0]
        if not len(conn):
            raise FemError(f"{path}: no shell cells")
        cover = np.zeros(len(conn), int)
        for r in regions:
            cover[mesh.shell_region_index(r)] += 1
        if (cover != 1).any():  # overlapping or partial groups: one section over every shell
            mesh.regions["all shells"] = {k: np.arange(len(mesh.cells[k])) for k in ("tri3", "quad4")
                                          if k in mesh.cells}
            regions = ["all shells"]
        model = Model(mesh, {r: ShellSection(thickness, mat) for r in regions}, mass=mass or "consistent")
        n, band = None, None
        notes.append(f"sections: {thickness:g} m of {mat.name} (E = {mat.E:g} Pa, nu = {mat.nu:g}, "
                     f"rho = {mat.rho:g} kg/m^3) on {', '.join(regions)}")
    for name in clamp or []:
        if name not in mesh.node_sets:
            raise FemError(f"{path}: no node set {name!r} to clamp; node sets are {sorted(mesh.node_sets)}")
        model.supports.append(Support(np.asarray(mesh.node_sets[name], dtype=np.int64)))
    inc = mesh.info.get("inconsistent_orientation_cells")
    if inc:
        notes.append(f"{inc} shell element(s) have normals opposite to their neighbours': solved as given "
                     "(each element's top surface is on its own normal's side)")
    if mesh.info.get("nonmanifold_edges"):
        notes.append(f"{mesh.info['nonmanifold_edges']} edge(s) joined by three or more shells (T-joints)")
    return FileModel(model, n, band, notes)


def model_from_mesh(mesh: Mesh, sections: dict[str, ShellSection] | None = None,
                    supports: list[Support] | None = None) -> Model:
    """The model of a mesh with the given shell sections and supports; a deck's mesh starts from
    its whole deck model (beams, masses, springs, rigid elements, node frames, mass option) and
    the given sections / supports replace the deck's (a design's ``geometry.file``).

    Raises
    ------
    FemError
        A mesh without a deck and without sections.
    """
    if mesh.deck is not None:
        model, _ = model_from_deck(mesh)
        if sections:
            model.shell_sections = dict(sections)
        if supports:
            model.supports = list(supports)
        return model
    if not sections:
        raise FemError(f"{mesh.source or 'mesh'}: no shell sections")
    return Model(mesh, dict(sections), supports=list(supports or []))


def frequency_table(frequencies_hz: np.ndarray, first_mode: int = 1) -> str:
    """The eigenvalue table of CalculiX's ``.dat`` file: mode number, eigenvalue (rad^2/s^2),
    circular frequency (rad/s) and frequency (Hz).

    >>> print(frequency_table(np.array([1.0])).splitlines()[-1])
          1   0.3947842E+02   0.6283185E+01   0.1000000E+01
    """
    f = np.asarray(frequencies_hz, float)
    w = 2 * np.pi * f
    rows = ["", "     E I G E N V A L U E   O U T P U T", "",
            " MODE NO    EIGENVALUE            FREQUENCY",
            "                           (RAD/TIME)      (CYCLES/TIME)", ""]
    for k, (wk, fk) in enumerate(zip(w, f)):
        rows.append(f"{k + first_mode:7d}   {_fortran_e(wk * wk)}   {_fortran_e(wk)}   {_fortran_e(fk)}")
    return "\n".join(rows)


def _fortran_e(x: float, digits: int = 7) -> str:
    """Fortran ``E14.7``-style text ``0.ddddddd E+ee`` (mantissa in [0.1, 1)), as CalculiX prints."""
    x = float(x)
    if x == 0 or not np.isfinite(x):
        return f"{0.0:.{digits}f}E+00" if x == 0 else f"{x}"
    e = int(np.floor(np.log10(abs(x)))) + 1
    m = round(abs(x) / 10.0**e, digits)
    if m >= 1.0:
        m, e = m / 10, e + 1
    sign = "-" if x < 0 else ""
    return f"{sign}{m:.{digits}f}E{e:+03d}"
