"""The analysis history of Abaqus/CalculiX decks: ``*STEP`` ... ``*END STEP``, ``*FREQUENCY``,
``*BOUNDARY``; steps, loads and output requests that do not change the modes of the frequency
step are skipped with a note; cards that would change them and are not supported are refused by
name."""

from __future__ import annotations

from ..errors import MeshError
from ..mesh import BoundaryCard
from .state import DeckState
from .tokens import Card, isnum, to_float, to_int

__all__ = ["HANDLERS"]

#: procedures of other steps: they do not change the *FREQUENCY step's modes (without PERTURBATION)
_OTHER_PROCEDURES = ("STATIC", "DYNAMIC", "MODAL DYNAMIC", "STEADY STATE DYNAMICS", "HEAT TRANSFER",
                     "COMPLEX FREQUENCY", "VISCO", "UNCOUPLED TEMPERATURE-DISPLACEMENT",
                     "COUPLED TEMPERATURE-DISPLACEMENT", "SENSITIVITY")
#: loads and their definitions (a loaded general step is remembered for PERTURBATION)
_LOADS = ("CLOAD", "DLOAD", "DSLOAD", "TEMPERATURE", "CFLUX", "DFLUX", "FILM", "RADIATE", "BASE MOTION",
          "CENTRIF")
#: output, solver and bookkeeping cards
_QUIET = ("NODE FILE", "EL FILE", "NODE PRINT", "EL PRINT", "OUTPUT", "NODE OUTPUT", "ELEMENT OUTPUT",
          "CONTACT FILE", "CONTACT PRINT", "CONTACT OUTPUT", "ENERGY PRINT", "SECTION PRINT", "RESTART",
          "MONITOR", "PREPRINT", "FILE FORMAT", "CONTROLS", "TIME POINTS", "AMPLITUDE",
          "MODAL DAMPING", "SELECT EIGENMODES", "PHYSICAL CONSTANTS", "VALUES", "DIAGNOSTICS",
          "OUTPUT CONTROLS", "RESTART FILE", "FACE PRINT", "SUBMODEL", "ELSET OUTPUT", "NODE RESPONSE")
#: cards that change the modal problem and are not supported, with why
_REFUSED = {
    "TIE": "tied surfaces are not supported (merge the meshes or use *EQUATION)",
    "CONTACT PAIR": "contact is not supported", "SURFACE INTERACTION": "contact is not supported",
    "BUCKLE": "buckling steps are not supported",
    "MPC": "*MPC is not supported (use *EQUATION or *RIGID BODY)",
    "PART": "parts and instances are not supported: write a flat input file (the assembly flattened)",
    "INSTANCE": "parts and instances are not supported: write a flat input file (the assembly flattened)",
    "ASSEMBLY": "parts and instances are not supported: write a flat input file (the assembly flattened)",
    "SOLID SECTION": "solid elements are not supported (flexgage solves shells and beams)",
    "SHELL GENERAL SECTION": "*SHELL GENERAL SECTION is not supported (use *SHELL SECTION)",
    "INITIAL CONDITIONS": "initial conditions (prestress) are not supported",
    "PRE-TENSION SECTION": "pre-tension is not supported", "MATRIX": "matrix input is not supported",
    "USER ELEMENT": "user elements are not supported", "SUBSTRUCTURE": "substructures are not supported",
}


def boundary(st: DeckState, card: Card) -> None:
    """``*BOUNDARY``: ``node|set, first[, last[, value]]`` or ``ENCASTRE``/``PINNED``."""
    bad = set(card.params) - {"OP"}
    if bad or card.params.get("OP", "MOD").upper() != "MOD":
        raise MeshError(f"{card.where()}: *BOUNDARY parameters {sorted(card.params)} not supported")
    for k, row in enumerate(card.data):
        toks = [t for t in row if t]
        if len(toks) < 2 or len(toks) > 4:
            raise MeshError(f"{card.where(k)}: *BOUNDARY: expected 'node|set, first[, last[, value]]'")
        tgt = toks[0]
        try:
            target = f"#{int(tgt)}"
        except ValueError:
            target = tgt
        word = toks[1].upper()
        if word in ("ENCASTRE", "PINNED"):
            a, b, v = 1, 6 if word == "ENCASTRE" else 3, 0.0
        elif not isnum(toks[1]):
            raise MeshError(f"{card.where(k)}: *BOUNDARY type {toks[1]!r} not supported "
                            "(use DOF numbers, ENCASTRE or PINNED)")
        else:
            a = to_int(toks[1], card, k, "first DOF")
            b = to_int(toks[2], card, k, "last DOF") if len(toks) >= 3 and toks[2] else a
            v = to_float(toks[3], card, k, "value") if len(toks) == 4 else 0.0
            if not (1 <= a <= b <= 6):
                raise MeshError(f"{card.where(k)}: *BOUNDARY: DOFs {a}..{b} not within 1..6")
            if a <= 3 and v != 0.0:
                v *= st.length
            if v != 0.0 and st.in_step and st.frequency_step is None:
                st.loaded_steps.append(card.where(k))  # an enforced displacement preloads
        st.boundaries.append((BoundaryCard(target, a, b, v), st.step, card.where(k)))


def step(st: DeckState, card: Card) -> None:
    """``*STEP [, PERTURBATION, NAME=, INC=]`` (linear: no NLGEOM)."""
    if st.in_step:
        raise MeshError(f"{card.where()}: *STEP inside a step (missing *END STEP)")
    bad = set(card.params) - {"PERTURBATION", "NAME", "NLGEOM", "INC", "AMPLITUDE", "UNSYMM",
                              "INCF", "THERMAL NETWORK", "SHOCK"}
    if bad:
        raise MeshError(f"{card.where()}: *STEP parameter(s) {sorted(bad)} not supported")
    st.in_step = True
    st.step += 1
    st.step_card = card


def _after_frequency(st: DeckState, card: Card, what: str) -> bool:
    """A step card outside a step after the *FREQUENCY step has ended (a missing *STEP in a later
    step): it cannot change the modes, which CalculiX has solved by then (it reports an error
    there and goes on) - noted, True. Elsewhere False (the caller refuses it)."""
    if st.in_step or st.frequency_step is None:
        return False
    st.note_skip(f"{what} after the *FREQUENCY step, outside a *STEP ({card.where()}: a missing *STEP?)")
    return True


def end_step(st: DeckState, card: Card) -> None:
    """``*END STEP``."""
    if not st.in_step:
        if _after_frequency(st, card, "*END STEP"):
            return
        raise MeshError(f"{card.where()}: *END STEP without *STEP")
    st.in_step = False


def frequency(st: DeckState, card: Card) -> None:
    """``*FREQUENCY``: ``n[, f_min[, f_max]]`` (Hz), one per deck."""
    if not st.in_step:
        raise MeshError(f"{card.where()}: *FREQUENCY outside a *STEP")
    st.n_frequency += 1
    if st.n_frequency > 1:
        raise MeshError(f"{card.where()}: only one *FREQUENCY step is supported")
    if st.step_card is not None and st.step_card.params.get("NLGEOM", "NO").upper() not in ("NO", ""):
        raise MeshError(f"{st.step_card.where()}: *STEP, NLGEOM on the *FREQUENCY step is not supported "
                        "(linear modal analysis)")
    st.frequency_step = st.step
    if "PERTURBATION" in st.step_card.params and st.loaded_steps:
        raise MeshError(f"{st.step_card.where()}: *FREQUENCY step with PERTURBATION after a loaded step "
                        f"({st.loaded_steps[0]}): the preload's stress stiffening is not supported")
    bad = set(card.params) - {"SOLVER", "STORAGE", "EIGENSOLVER", "NORMALIZATION", "GLOBAL", "CYCMPC"}
    if bad:
        raise MeshError(f"{card.where()}: *FREQUENCY parameter(s) {sorted(bad)} not supported")
    if not card.data:
        raise MeshError(f"{card.where()}: *FREQUENCY: missing data line (number of modes)")
    toks = card.data[0]
    cnt = to_int(toks[0], card, 0, "number of modes") if toks and toks[0] else None
    if cnt is not None and cnt < 1:
        raise MeshError(f"{card.where(0)}: *FREQUENCY: number of modes must be >= 1")
    lo = to_float(toks[1], card, 0, "lower frequency") if len(toks) > 1 and toks[1] else None
    hi = to_float(toks[2], card, 0, "upper frequency") if len(toks) > 2 and toks[2] else None
    if len(toks) > 3 and any(toks[3:]):
        st.notes.append(f"{card.where(0)}: *FREQUENCY shift/block entries ignored (solver settings)")
    st.deck.frequency = cnt
    if lo is not None or hi is not None:
        if lo is not None and hi is not None and hi <= lo:
            raise MeshError(f"{card.where(0)}: *FREQUENCY: upper frequency {hi} <= lower {lo}")
        st.deck.frequency_band = (lo, hi)


def other_procedure(st: DeckState, card: Card) -> None:
    """A step procedure other than *FREQUENCY (its loads do not change the modes)."""
    if not st.in_step:
        if _after_frequency(st, card, f"*{card.name}"):
            return
        raise MeshError(f"{card.where()}: *{card.name} outside a *STEP")
    st.note_skip(f"*{card.name} step")
    st.general_steps.append(card.where())


def load(st: DeckState, card: Card) -> None:
    """Loads (``*CLOAD``, ``*DLOAD``, ...): no effect on the modes; a loaded general step before the
    frequency step is remembered (a PERTURBATION frequency step after it is refused)."""
    st.note_skip(f"*{card.name}")
    if st.in_step and st.frequency_step is None:
        st.loaded_steps.append(card.where())


def quiet(st: DeckState, card: Card) -> None:
    """Output requests and solver controls: skipped with a note."""
    st.note_skip(f"*{card.name}")


def refused(st: DeckState, card: Card) -> None:
    raise MeshError(f"{card.where()}: *{card.name}: {_REFUSED[card.name]}")


HANDLERS = {"BOUNDARY": boundary, "STEP": step, "END STEP": end_step, "FREQUENCY": frequency,
            **{n: other_procedure for n in _OTHER_PROCEDURES}, **{n: load for n in _LOADS},
            **{n: quiet for n in _QUIET}, **{n: refused for n in _REFUSED}}
