"""Third-party frequency decks through ``flexgage modes``, as a new user would run them.

Every shell and beam ``*FREQUENCY`` deck of CalculiX's own test suite (ccx 2.11, Debian package
``calculix-ccx-test``) plus Nastran decks from pyNastran's and MYSTRAN's test models, each with
that code's published result (ccx's ``.dat.ref``, MSC Nastran's ``.f06``). The decks are not in
this repository (CalculiX: GPL; the others are kept with them for one policy): CalculiX's come
from ``apt-get install calculix-ccx-test``; the Nastran decks are fetched from the URLs below
into ``--decks DIR`` (``DIR/pynastran/...``, ``DIR/mystran/...``).

Each deck is run as ``flexgage modes FILE --json out.json`` (a subprocess, as a user runs it) and
classed as

- ``solved``: exit 0 and every published flexible frequency matched within the deck's
  tolerance (2 %: the thin-shell bound of issue 10; ccx expands beams and shells into bricks);
- ``refused``: exit != 0 with one line ``flexgage: error: FILE:LINE: ...`` (or ``FILE, line N,
  CARD: ...``) for a deck whose physics flexgage does not have (``expect = "refuse"`` below
  says why, checked against the message);
- ``gap``: a correct one-line refusal of a deck that should solve;
- ``wrong``: anything else - solved with frequencies off the published ones, a traceback, a
  refusal without file and line.

Usage::

    python -m benchmarks.third_party_decks [--decks DIR] [--ccx-tests DIR] [--json out.json]

(from the repository root). Prints one line per deck and the count ``solved/refused/gap/wrong of
N``; decks that are not there are counted as missing and make the exit status 1.
"""

from __future__ import annotations

import argparse
import gzip
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CCX_TESTS = "/usr/share/doc/calculix-ccx-test/examples/test"
NOTES_DECKS = "/work/notes/issue-10-decks"
CCX_SRC = "Debian calculix-ccx-test 2.11 (CalculiX test suite, GPL), test/{name}"
PYN = "https://github.com/SteveDoyle2/pyNastran/blob/{commit}/models/{path}"
MYS = "https://github.com/MystranSolver/MYSTRAN_Validation/blob/{commit}/decks/{path}"

#: the corpus: every deck, where it comes from, what its code published, what flexgage should do
DECKS: list[dict] = [
    {"id": "ccx/boxprofile", "root": "ccx", "file": "boxprofile.inp", "ref": "dat.ref", "tol": 0.02,
     "expect": "solve", "about": "B32R cantilever, *BEAM GENERAL SECTION SECTION=BOX, static + frequency steps",
     "note": "mode 5 (torsion): flexgage 400.6 Hz = Bredt's closed form (J = 3 * 47^3 mm^4, 400.2 Hz); ccx 2.11 "
             "and 2.20 give 462.6/463.0, (462.6/400.6)^2 = 1.334 x the torsional stiffness - as if J were the "
             "polar moment I_y + I_z = 1.339 x Bredt's J (463.5 Hz), which overstates a closed thin-walled "
             "section's torsion; bending: ccx 2.11 31.66, 2.20 32.47, flexgage 32.13 = Euler-Bernoulli 32.12 Hz"},
    {"id": "ccx/simplebeampipe3", "root": "ccx", "file": "simplebeampipe3.inp", "ref": "dat.ref", "tol": 0.02,
     "expect": "solve", "about": "B32R cantilever, *BEAM GENERAL SECTION SECTION=PIPE"},
    {"id": "ccx/uprofile", "root": "ccx", "file": "uprofile.inp", "ref": "dat.ref", "tol": 0.02,
     "expect": "refuse", "reason": r"twists as an open section",
     "about": "B32R BOX with a 1e-4 wall (a U profile: open-section torsion with warping and a shear centre "
              "off the centroid); the deck lacks a *STEP after the frequency step (ccx 2.20 reports it after "
              "solving the frequency step and goes on; flexgage notes it)"},
    {"id": "ccx/shellf", "root": "ccx", "file": "shellf.inp", "ref": "dat.ref", "tol": 0.02,
     "expect": "refuse", "reason": r"NODAL THICKNESS",
     "about": "S8 cantilever plate, *NODAL THICKNESS without the section's NODAL THICKNESS parameter: ccx "
              "2.11 applies it (the published 19.2 kHz), ccx 2.20 and Abaqus do not (9.7 kHz)"},
    {"id": "ccx/shellf2", "root": "ccx", "file": "shellf2.inp", "ref": "dat.ref", "tol": 0.02,
     "expect": "refuse", "reason": r"NODAL THICKNESS", "about": "as shellf, distributed load"},
    {"id": "ccx/beamfsh1", "root": "ccx", "file": "beamfsh1.inp", "expect": "refuse", "reason": r"C3D20R",
     "about": "C3D20R solid beam with S8R shells"},
    {"id": "ccx/segmentbeam", "root": "ccx", "file": "segmentbeam.inp", "expect": "refuse", "reason": r"C3D20",
     "about": "C3D20 disk segment with B31 beams, cyclic symmetry"},
    {"id": "ccx/segmentbeam2", "root": "ccx", "file": "segmentbeam2.inp", "expect": "refuse", "reason": r"C3D20",
     "about": "as segmentbeam"},
    {"id": "pynastran/beam_modes", "root": "decks", "file": "pynastran/beam_modes/beam_modes.dat",
     "source": PYN.format(commit="d64f92a1ef5cf800e2b4c14aadb49ae8d6fd0b23", path="beam_modes/beam_modes.dat")
     + " + cbar_cbeam.blk @ c811c71b8124cc9daebeafe448ee951d576a2490",
     "ref": [456.6603, 456.6603, 2674.587, 2674.587, 3554.923, 4507.487, 6626.104, 6626.104, 11111.58,
             11111.58],
     "ref_source": "MSC Nastran 2005 f06 (models/beam_modes/beam_modes.f06, R E A L  E I G E N V A L U E S)",
     "tol": 0.02, "expect": "solve",
     "about": "SOL SEMODES, 9 CBAR + 1 CBEAM (PBARL/PBEAML ROD r=1, L=10), tip CONM2, INCLUDE, USET"},
    {"id": "mystran/EB-AQ3U2S004-GIV", "root": "decks", "file": "mystran/EB-AQ3U2S004-GIV.DAT",
     "source": MYS.format(commit="4ec8bcb5ef1e06984a22ed8ee4bcc28e6f0ce2ca", path="Benchmark/EB-AQ3U2S004-GIV.DAT"),
     "expect": "refuse", "reason": r"OMIT1",
     "about": "SOL 3, quarter of a simply supported thick plate, CQUAD4, WTMASS, Guyan reduction OMIT1"},
    {"id": "mystran/EB-AQ3U2S004-LANCZOS", "root": "decks", "file": "mystran/EB-AQ3U2S004-LANCZOS-MODE-2-DPB.DAT",
     "source": MYS.format(commit="4ec8bcb5ef1e06984a22ed8ee4bcc28e6f0ce2ca",
                          path="Benchmark/EB-AQ3U2S004-LANCZOS-MODE-2-DPB.DAT"),
     "expect": "refuse", "reason": r"PSHELL 1 with MID3 .* is thick",
     "about": "the same plate without OMIT1 (Lanczos); MYSTRAN DEBUG cards (output switches: skipped); "
              "T = 0.2 on a 1 x 1 quarter plate with PSHELL MID3 - a Mindlin plate, t/L = 0.2: beyond "
              "flexgage's Kirchhoff shells (refused by the PSHELL card)"},
]

_REFUSAL = re.compile(r"^flexgage: error: \S.*?(:\d+:|, line \d+)")


def ccx_reference(dat_ref: str) -> list[float]:
    """Frequencies (cycles/time) of the first ``E I G E N V A L U E   O U T P U T`` table of a
    ccx ``.dat`` file."""
    lines = dat_ref.splitlines()
    start = next(i for i, s in enumerate(lines) if "E I G E N V A L U E   O U T P U T" in s)
    out: list[float] = []
    for s in lines[start + 1:]:
        tok = s.split()
        if len(tok) >= 4 and tok[0].isdigit():
            out.append(float(tok[3]))
        elif out and not s.strip():
            break
    return out


def _read_text(path: Path) -> str:
    if path.exists():
        return path.read_text(errors="replace")
    gz = path.with_name(path.name + ".gz")
    with gzip.open(gz, "rt", errors="replace") as f:
        return f.read()


def stage(deck: dict, ccx_dir: Path, decks_dir: Path, work: Path) -> tuple[Path, list[float] | None]:
    """Copy (and un-gzip) one deck into ``work``; return its path and the published frequencies."""
    if deck["root"] == "ccx":
        dest = work / deck["id"].replace("/", "_") / deck["file"]
        dest.parent.mkdir(parents=True, exist_ok=True)
        dest.write_text(_read_text(ccx_dir / deck["file"]))
        ref = None
        if deck.get("ref") == "dat.ref":
            ref = ccx_reference(_read_text(ccx_dir / deck["file"].replace(".inp", ".dat.ref")))
        return dest, ref
    src = decks_dir / deck["file"]
    dest = work / deck["id"].replace("/", "_")
    shutil.copytree(src.parent, dest)
    return dest / src.name, deck.get("ref")


def classify(deck: dict, rc: int, stderr: str, result: dict | None, ref: list[float] | None) -> tuple[str, str]:
    """``(class, detail)`` of one run (see the module docstring)."""
    last = stderr.strip().splitlines()[-1] if stderr.strip() else ""
    if rc != 0:
        if not _REFUSAL.match(last) or "Traceback" in stderr:
            return "wrong", f"exit {rc}: {last[:160]}"
        if deck["expect"] == "refuse" and re.search(deck["reason"], last):
            return "refused", last[len("flexgage: error: "):][:160]
        return "gap", last[len("flexgage: error: "):][:160]
    if not ref:
        return "wrong", "solved, but the deck should be refused (no published result to compare)"
    f = result["frequencies_hz"][result["n_rigid"]:]
    if len(f) < len(ref):
        return "wrong", f"{len(f)} flexible modes, {len(ref)} published"
    err = [abs(a / b - 1) for a, b in zip(f, ref)]
    worst = max(range(len(err)), key=err.__getitem__)
    detail = (f"max |f/f_ref - 1| = {err[worst]:.2%} (mode {worst + 1}: {f[worst]:.6g} vs {ref[worst]:.6g} Hz); "
              f"first: {f[0]:.6g} vs {ref[0]:.6g}")
    return ("solved" if err[worst] <= deck["tol"] else "wrong"), detail


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--decks", default=os.environ.get("FLEXGAGE_THIRD_PARTY_DECKS", NOTES_DECKS))
    ap.add_argument("--ccx-tests", default=CCX_TESTS)
    ap.add_argument("--json", help="write the per-deck results here")
    args = ap.parse_args(argv)
    ccx_dir, decks_dir = Path(args.ccx_tests), Path(args.decks)
    rows, counts = [], {"solved": 0, "refused": 0, "gap": 0, "wrong": 0, "missing": 0}
    with tempfile.TemporaryDirectory(prefix="flexgage-decks-") as tmp:
        for deck in DECKS:
            try:
                path, ref = stage(deck, ccx_dir, decks_dir, Path(tmp))
            except (OSError, StopIteration) as e:
                print(f"{deck['id']:28s} MISSING  {e}", flush=True)
                rows.append({"id": deck["id"], "class": "missing", "detail": str(e)})
                counts["missing"] += 1
                continue
            out = path.with_suffix(".flexgage.json")
            t0 = time.perf_counter()
            p = subprocess.run([sys.executable, "-m", "flexgage", "modes", path.name, "--json", out.name],
                               cwd=path.parent, capture_output=True, text=True, timeout=900)
            dt = time.perf_counter() - t0
            result = json.loads(out.read_text()) if p.returncode == 0 and out.exists() else None
            cls, detail = classify(deck, p.returncode, p.stderr, result, ref)
            counts[cls] += 1
            rows.append({"id": deck["id"], "class": cls, "detail": detail, "seconds": round(dt, 2),
                         "expect": deck["expect"], "about": deck["about"],
                         "source": deck.get("source", CCX_SRC.format(name=deck["file"])), "note": deck.get("note", "")})
            print(f"{deck['id']:28s} {cls:8s} {dt:6.1f} s  {detail}", flush=True)
    n = len(DECKS)
    print(f"\n{counts['solved']} solved / {counts['refused']} refused / {counts['gap']} gap (refused, should "
          f"solve) / {counts['wrong']} wrong of {n}" + (f" ({counts['missing']} decks MISSING: not run)"
                                                        if counts["missing"] else "")
          + f"; load {os.getloadavg()[0]:.1f}")
    if args.json:
        Path(args.json).write_text(json.dumps({"counts": counts, "n": n, "decks": rows}, indent=1))
    return 1 if counts["missing"] else 0


if __name__ == "__main__":
    raise SystemExit(main())
