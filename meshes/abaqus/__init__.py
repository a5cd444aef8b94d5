"""Abaqus/CalculiX input decks (``.inp``): reader and writer for shell models.

Every card is applied, skipped because it cannot change the modes of the ``*FREQUENCY``
step (loads, other steps, amplitudes, surfaces, output requests: listed in one note), or
refused with ``file:line`` and the card (docs/meshes.md has the full table):

========================  ==============================================================
``*HEADING``              title (ignored)
``*NODE [, NSET=]``       ``id, x, y[, z]``
``*ELEMENT, TYPE= [, ELSET=]``  S3, S3R, STRI3, US3 -> tri3; S4, S4R, S4R5 -> quad4; B31, B31H
                          -> line2; S8, S8R, S8R5, S9R5, S6, STRI65 split into facets; B32 ->
                          two B31; MASS, SPRING1, SPRING2 (``mesh.deck``)
``*NSET / *ELSET``        ids or set names (nested), ``GENERATE`` (first, last, step)
``*MATERIAL, NAME=``      with ``*ELASTIC`` (isotropic ``E, nu``) and ``*DENSITY``
``*SHELL SECTION``        ``ELSET=, MATERIAL= [, OFFSET=]``; data line: thickness
``*BEAM SECTION``         RECT, CIRC, PIPE, BOX, I, L, ARBITRARY with n1; ``*BEAM GENERAL SECTION``
``*BOUNDARY``             ``node|set, first[, last[, value]]`` or ``ENCASTRE``/``PINNED``
``*TRANSFORM``            node output frames (R, C)
``*MASS, *SPRING``        properties of the discrete elements
``*RIGID BODY``           ``NSET=, REF NODE= [, ROT NODE=]``
``*EQUATION``             terms ``node, dof, coefficient``: the rigid-link form of
                          :func:`write_abaqus` as rigid bodies, any other as a linear constraint
``*KINEMATIC COUPLING``   and ``*COUPLING`` + ``*KINEMATIC`` on a ``*SURFACE``: rigid links;
                          CalculiX's ``*DISTRIBUTING COUPLING`` (DCOUP3D): weighted means
``*NORMAL``               within 2 deg of the element normal (knot tilts), ignored with a note
``*STEP`` ... ``*END STEP``  one ``*FREQUENCY`` (``n[, f_min[, f_max]]``, Hz); other steps skipped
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
