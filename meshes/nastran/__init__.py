"""A small Nastran bulk-data reader: GRID, CTRIA3, CQUAD4, CBAR/CBEAM/CROD, PSHELL, MAT1, SPC1,
SPC, EIGRL.

meshio's Nastran reader drops the property and material cards, so flexgage reads decks itself.
Small-field (8-character), large-field (``GRID*``, 16-character) and free-field (comma
separated) cards are understood, with continuation lines (``+``/``*`` markers or blank first
field). Nastran real numbers such as ``7.85-9`` (= 7.85e-9) and ``1.+5`` are accepted.

Regions are named by property: ``PSHELL_<pid>`` for shells, ``PBAR_<pid>`` (etc.) for line
elements; each PSHELL becomes a :class:`~meshes.mesh.ShellSectionCard` for its region, each MAT1
a :class:`~meshes.mesh.Material` named ``MAT1_<mid>``. SPC1/SPC constraints become node sets
``SPC_<sid>_<components>`` with :class:`~meshes.mesh.BoundaryCard` s, EIGRL its
``frequency``/``frequency_band``. Values are in the deck's own (consistent) units; :func:`meshes.read`
converts them to SI.

Only the basic coordinate system (CP = CD = 0 or blank) is supported; anything else is an error.

>>> import pathlib, tempfile
>>> deck = '''BEGIN BULK
... GRID,1,,0.,0.,0.
... GRID,2,,1.,0.,0.
... GRID,3,,1.,1.,0.
... CTRIA3,10,7,1,2,3
... PSHELL,7,3,0.1
... MAT1,3,2.1+5,,0.3,7.85-9
... ENDDATA
... '''
>>> p = pathlib.Path(tempfile.mkdtemp()) / "t.bdf"
>>> _ = p.write_text(deck)
>>> m = read_nastran(p)
>>> m.regions["PSHELL_7"]["tri3"].tolist(), m.deck.shell_sections[0].thickness
([0], 0.1)
>>> m.deck.materials["MAT1_3"].rho
7.85e-09
"""

from .cards import HANDLERS
from .reader import read_nastran

__all__ = ["read_nastran", "HANDLERS"]
