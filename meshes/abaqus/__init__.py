"""Abaqus/CalculiX input decks (``.inp``): reader and writer for shell models.

Supported cards (everything else is an error naming ``file:line`` and the card, because a
skipped card could change the physics):

========================  ==============================================================
``*HEADING``              title (ignored)
``*NODE [, NSET=]``       ``id, x, y[, z]``
``*ELEMENT, TYPE= [, ELSET=]``  S3, S3R -> tri3; S4, S4R -> quad4; B31 -> line2
``*NSET / *ELSET``        ids or set names (nested), ``GENERATE`` (first, last, step)
``*MATERIAL, NAME=``      with ``*ELASTIC`` (isotropic ``E, nu``) and ``*DENSITY``
``*SHELL SECTION``        ``ELSET=, MATERIAL= [, OFFSET=]``; data line: thickness
``*BOUNDARY``             ``node|set, first[, last[, value]]`` or ``ENCASTRE``/``PINNED``
``*ELEMENT, TYPE=MASS|SPRING1|SPRING2``  discrete elements (``mesh.deck``, not cells)
``*MASS, ELSET=``         mass of the set's MASS elements
``*SPRING, ELSET=``       linear: DOF line (``d`` or ``d1, d2``, 1..3), stiffness line
``*RIGID BODY``           ``NSET=, REF NODE= [, ROT NODE=]``
``*EQUATION``             terms ``node, dof, coefficient`` (``fem.deck`` maps the rigid-link
                          form that :func:`write_abaqus` writes; others are refused there)
``*NORMAL``               ``element, node, nx, ny, nz`` within 2 deg of the element normal
                          (the knot tilts of :func:`write_abaqus`); ignored with a note
``*STEP`` ... ``*END STEP``  with one ``*FREQUENCY`` (``n[, f_min[, f_max]]``, Hz)
``*NODE FILE``, ``*EL FILE``, ``*NODE PRINT``, ``*EL PRINT``, ``*OUTPUT``,
``*NODE OUTPUT``, ``*ELEMENT OUTPUT``  output requests: accepted, ignored
``*INCLUDE, INPUT=``      another file, relative to the including one
========================  ==============================================================

Layout: :mod:`.tokens` (cards, ``*INCLUDE``), :mod:`.cards` (one handler per card, the
dispatch table :data:`HANDLERS`), :mod:`.state` (the deck state the handlers fill),
:mod:`.discrete` (MASS, SPRING, rigid bodies, equations), :mod:`.build` (the mesh),
:mod:`.writer` and :mod:`.writer_discrete` (:func:`write_abaqus`).

Discrete cards go to ``mesh.deck`` (an :class:`AbaqusDeckCards`: ``masses``, ``springs``,
``rigid_bodies``, ``equations``, SI units); :func:`fem.deck.model_from_deck` turns them into
point masses, springs and rigid bodies. A ROT NODE's translations are its body's rotations
(CalculiX's convention), so a spring or boundary on a ROT NODE acts on rotations.

CalculiX's automatic sets ``NALL`` and ``EALL`` are available when not defined. Set names
are case-insensitive (as in Abaqus); a region keeps the spelling of its first definition.

Units: ``"m"`` (SI) or ``"mm"`` (the consistent mm-tonne-s-N-MPa system: lengths x 1e-3,
E x 1e6, density x 1e12); frequencies (Hz) are the same in both.

>>> import tempfile, os
>>> deck = '''*NODE
... 1, 0, 0, 0
... 2, 1, 0, 0
... 3, 1, 1, 0
... 4, 0, 1, 0
... *ELEMENT, TYPE=S4, ELSET=PLATE
... 1, 1, 2, 3, 4
... *MATERIAL, NAME=STEEL
... *ELASTIC
... 2e11, 0.3
... *DENSITY
... 7800
... *SHELL SECTION, ELSET=PLATE, MATERIAL=STEEL
... 0.01
... *BOUNDARY
... 1, 1, 6
... *STEP
... *FREQUENCY
... 4
... *END STEP
... '''
>>> d = tempfile.mkdtemp(); p = os.path.join(d, "a.inp"); _ = open(p, "w").write(deck)
>>> m = read_abaqus(p)
>>> m.cells["quad4"].tolist(), m.deck.frequency, m.deck.shell_sections[0].thickness
([[0, 1, 2, 3]], 4, 0.01)
"""

from .cards import ELEMENT_TYPES, HANDLERS
from .discrete import AbaqusDeckCards, MassCard, RigidBodyCard, SpringCard
from .reader import read_abaqus
from .writer import write_abaqus
from .writer_discrete import KNOT_TILT_DEG, inertia_points

__all__ = ["read_abaqus", "write_abaqus", "inertia_points", "ELEMENT_TYPES", "HANDLERS", "KNOT_TILT_DEG",
           "AbaqusDeckCards", "MassCard", "SpringCard", "RigidBodyCard"]
