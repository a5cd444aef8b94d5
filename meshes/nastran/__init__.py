"""Nastran decks (``.bdf``, ``.dat``, ``.nas``, ``.blk``): executive and case control, bulk data.

Every bulk card is applied, skipped because it cannot change the normal modes (listed in one
note: loads, output, damping, tables, ...), or refused with ``file, line n, CARD`` - no card that
changes stiffness, mass or constraints is dropped. Small-field, large-field (``GRID*``) and
free-field cards with continuations; Nastran reals (``7.85-9``); ``INCLUDE`` anywhere.

Layout: :mod:`.deckfile` (the deck's parts, includes), :mod:`.control` (SOL, SPC/MPC/METHOD
selection), :mod:`.tokens` (fields, numbers), :mod:`.cards` (the dispatch table
:data:`HANDLERS` and the geometry cards), :mod:`.elements`, :mod:`.properties`,
:mod:`.constraints`, :mod:`.coords` (CORD1*/CORD2*), :mod:`.build` and :mod:`.build_deck`.

Regions are named by property: ``PSHELL_<pid>`` for shells, ``PBAR_<pid>``, ``PBARL_<pid>``,
``PBEAM_<pid>``, ``PBEAML_<pid>``, ``PROD_<pid>``, ``PTUBE_<pid>``, ``CONROD_<eid>`` for line
elements; materials ``MAT1_<mid>``; the selected SPC set's node sets ``SPC_<sid>_<components>``
(and ``PS_<components>`` for GRID PS). Values stay in the deck's consistent units;
:func:`meshes.read` converts them to SI. See docs/meshes.md for every card.

>>> import pathlib, tempfile
>>> deck = '''BEGIN BULK
... GRID,1,,0.,0.,0.
... GRID,2,,1.,0.,0.
... GRID,3,,1.,1.,0.
... CTRIA3,10,7,1,2,3
... PSHELL,7,3,0.1,3
... MAT1,3,2.1+5,,0.3,7.85-9
... ENDDATA
... '''
>>> p = pathlib.Path(tempfile.mkdtemp()) / "t.bdf"
>>> _ = p.write_text(deck)
>>> m = read_nastran(p)
>>> m.regions["PSHELL_7"]["tri3"].tolist(), m.deck.shell_sections[0].thickness, m.deck.mass
([0], 0.1, 'lumped')
>>> m.deck.materials["MAT1_3"].rho
7.85e-09
"""

from .cards import HANDLERS, REFUSED_ELEMENTS, SKIPPED
from .reader import read_nastran

__all__ = ["read_nastran", "HANDLERS", "SKIPPED", "REFUSED_ELEMENTS"]
