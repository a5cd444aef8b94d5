"""Every card the readers know by name, checked in context (issue 10's proof): a card that
cannot change the modes is skipped and listed in the reader's note, leaving the deck's cards as
they were; a card that would change them and is not supported is refused with one line naming
file, line and card; an element family the solver lacks is refused with its count. The card
lists are the readers' own tables, so a card added to them is audited here too."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from meshes import MeshError, read
from meshes.abaqus import materials as abq_materials
from meshes.abaqus import steps as abq_steps
from meshes.nastran.cards import _REFUSED_CARDS, REFUSED_ELEMENTS, SKIPPED

DECKS = Path(__file__).parent / "decks"
NASTRAN = DECKS / "nastran" / "plate_femap.dat"
ABAQUS = DECKS / "abaqus" / "plate_s8r.inp"


def _nastran(tmp_path: Path, line: str) -> Path:
    shutil.copytree(DECKS / "nastran" / "include", tmp_path / "include", dirs_exist_ok=True)
    p = tmp_path / NASTRAN.name
    p.write_text(NASTRAN.read_text().replace("ENDDATA", line + "\nENDDATA"))
    return p


def _cards(mesh) -> tuple:
    """What the modes are built from: nodes, cells, the deck's section/boundary/mass cards."""
    d = mesh.deck

    def text(x) -> str:  # without the where= fields (the copy lives in another folder)
        return re.sub(r"where='[^']*'", "", repr(x))
    return (mesh.nodes.tobytes(), {k: v.tobytes() for k, v in mesh.cells.items()}, text(d.shell_sections),
            text(d.boundaries), text(getattr(d, "masses", None)), text(d.materials), d.frequency)


@pytest.fixture(scope="module")
def nastran_base():
    return _cards(read(NASTRAN))


@pytest.mark.parametrize("name", sorted(SKIPPED))
def test_nastran_skipped_card_is_noted_and_changes_nothing(tmp_path, nastran_base, name):
    mesh = read(_nastran(tmp_path, f"{name:8s}{99:8d}"))
    skipped = next(s for s in mesh.info["notes"] if s.startswith("cards that do not change the normal modes"))
    assert re.search(rf"\b{re.escape(name)}\b", skipped)
    assert _cards(mesh) == nastran_base


@pytest.mark.parametrize("name", sorted(_REFUSED_CARDS))
def test_nastran_refused_card_named_with_file_and_line(tmp_path, name):
    with pytest.raises(MeshError, match=rf"plate_femap\.dat, line \d+, {re.escape(name)}: "):
        read(_nastran(tmp_path, f"{name:8s}{99:8d}"))


@pytest.mark.parametrize("name", sorted(REFUSED_ELEMENTS))
def test_nastran_element_family_refused_with_its_count(tmp_path, name):
    deck = _nastran(tmp_path, f"{name:8s}{9001:8d}{1:8d}{1:8d}{2:8d}\n{name:8s}{9002:8d}{1:8d}{1:8d}{2:8d}")
    with pytest.raises(MeshError, match=rf"2 element\(s\) that flexgage does not solve: {re.escape(name)} x2 "
                                        rf"\(\S*plate_femap\.dat, line \d+, {re.escape(name)}\); supported: "):
        read(deck)


def test_nastran_unknown_card_refused(tmp_path):
    with pytest.raises(MeshError, match=r"plate_femap\.dat, line \d+, CFOO: unsupported card CFOO"):
        read(_nastran(tmp_path, "CFOO          99"))


# -- Abaqus / CalculiX --------------------------------------------------------------------
def _abaqus(tmp_path: Path, text: str) -> Path:
    p = tmp_path / ABAQUS.name
    p.write_text(text)
    return p


@pytest.fixture(scope="module")
def abaqus_base():
    return _cards(read(ABAQUS))


QUIET_IN_STEP = sorted(set(abq_steps._QUIET) | set(abq_steps._LOADS))


@pytest.mark.parametrize("name", QUIET_IN_STEP)
def test_abaqus_step_card_is_noted_and_changes_nothing(tmp_path, abaqus_base, name):
    text = ABAQUS.read_text().replace("*FREQUENCY\n6\n", f"*FREQUENCY\n6\n*{name}\n", 1)
    mesh = read(_abaqus(tmp_path, text))
    assert any(f"*{name}" in s for s in mesh.info["notes"])
    assert _cards(mesh) == abaqus_base


@pytest.mark.parametrize("name", sorted(abq_steps._OTHER_PROCEDURES))
def test_abaqus_other_step_is_noted_and_changes_nothing(tmp_path, abaqus_base, name):
    text = ABAQUS.read_text().replace("*STEP\n*FREQUENCY", f"*STEP\n*{name}\n*END STEP\n*STEP\n*FREQUENCY", 1)
    mesh = read(_abaqus(tmp_path, text))
    assert any(f"*{name} step" in s for s in mesh.info["notes"])
    assert _cards(mesh) == abaqus_base


@pytest.mark.parametrize("name", sorted(abq_materials._SKIPPED_MATERIAL))
def test_abaqus_material_option_is_noted_and_changes_nothing(tmp_path, abaqus_base, name):
    text = ABAQUS.read_text().replace("*DENSITY", f"*{name}\n1.\n*DENSITY", 1)
    mesh = read(_abaqus(tmp_path, text))
    assert any(f"*{name}" in s for s in mesh.info["notes"])
    assert _cards(mesh) == abaqus_base


@pytest.mark.parametrize("name", sorted(abq_steps._REFUSED))
def test_abaqus_refused_card_named_with_file_and_line(tmp_path, name):
    text = ABAQUS.read_text().replace("*STEP\n*FREQUENCY", f"*{name}\n*STEP\n*FREQUENCY", 1)
    with pytest.raises(MeshError, match=rf"plate_s8r\.inp:\d+: \*{re.escape(name)}: "):
        read(_abaqus(tmp_path, text))


def test_abaqus_unknown_card_refused(tmp_path):
    text = ABAQUS.read_text().replace("*STEP\n*FREQUENCY", "*FOO BAR\n*STEP\n*FREQUENCY", 1)
    with pytest.raises(MeshError, match=r"plate_s8r\.inp:\d+: unsupported card \*FOO BAR"):
        read(_abaqus(tmp_path, text))


def test_the_tables_do_not_overlap():
    """A card is either skipped or refused, never both (the dispatch table's last entry would win)."""
    assert not SKIPPED & set(_REFUSED_CARDS) and not SKIPPED & set(REFUSED_ELEMENTS)
    quiet = set(abq_steps._QUIET) | set(abq_steps._LOADS) | set(abq_steps._OTHER_PROCEDURES)
    assert not quiet & set(abq_steps._REFUSED)
    assert np.all([n.isupper() for n in quiet])
