"""Issue 15's hostile-user catalogue, re-run end to end against a checkout: how many are clean?

``python tests/reliability/catalogue.py [--json OUT] [--only A1,B2]`` runs every case as a
user would (``python -m flexgage ...`` in a scratch folder, real signals, a small tmpfs for
the full disk when root may mount one) and prints one line per case: ``clean``, ``BROKEN``,
``poor`` or ``skipped`` with what was seen, then the counts. The cases are the ones issue 15 names
(its own list of 29 broken and 19 poor cases was not kept; every case it spells out is here,
plus the promises of its "What to build"), grouped by its classes:

- A  data loss: results folders, ``place``/``synth``/``modes`` outputs;
- B  corrupted cache entries (each kind of cached file) and a prune racing a run;
- C  modal data that gave tracebacks; D options and design values accepted or crashing;
- E  leftovers after errors, signals and a full disk; F messages naming the wrong problem.

A case is clean when the behaviour is the one the issue asks for: exit status 2 with one
``flexgage: error:`` line naming the key or file (no traceback), or a correct run; and every
file that was not flexgage's unchanged. It is ``poor`` when that promise holds but weakly: the
line does not name the option or key the user typed, or a refusal that should be immediate
took tens of seconds of CPU. Not a timed test (about 5 minutes on a quiet
machine); the same promises are tested case by case in ``tests/reliability/test_rel_*.py``.
Run it on a tree nobody edits meanwhile (a copy: ``git archive HEAD | tar -x -C DIR``): the
cache cases corrupt entries of a warm run made at the start, and stage keys hold the code.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(REPO))

import numpy as np  # noqa: E402
from rel_helpers import SMALL, env, modal_arrays, write_modal  # noqa: E402
from test_rel_messages import MSH, TRI  # noqa: E402

DECK = REPO / "meshes" / "data" / "cantilever_plate.inp"
PLACE_CFG = 'theta_step_deg = 30.0\ncriteria = ["lqg_exact", "lqg_approx"]\nvtu = false\nfigures = false\n'
CASES: list[tuple[str, str, Callable[[Path], tuple[bool | None, str]]]] = []


def case(cid: str, title: str):
    def deco(fn):
        CASES.append((cid, title, fn))
        return fn
    return deco


# -- helpers ------------------------------------------------------------------------------
class Result:
    def __init__(self, rc: int, out: str, err: str) -> None:
        self.rc, self.out, self.err = rc, out, err

    @property
    def last(self) -> str:
        lines = self.err.strip().splitlines()
        return lines[-1] if lines else ""


def fg(cwd: Path, *argv, timeout: float = 600, pre: str | None = None) -> Result:
    """``python -m flexgage ARGV`` in ``cwd`` (``pre``: Python run before main, e.g. a patch)."""
    if pre is None:
        cmd = [sys.executable, "-m", "flexgage", *map(str, argv)]
    else:
        code = f"import sys\n{pre}\nfrom flexgage.cli import main\nsys.exit(main({[str(a) for a in argv]!r}))"
        cmd = [sys.executable, "-c", code]
    try:
        r = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, env=env(), timeout=timeout)
    except subprocess.TimeoutExpired:
        return Result(-1, "", f"no answer after {timeout:.0f} s")
    return Result(r.returncode, r.stdout, r.stderr)


def one_line(r: Result, *fragments: str) -> tuple[bool, str]:
    """Exit 2, no traceback, exactly one error line (``flexgage: error:``, or argparse's
    ``flexgage CMD: error:``), holding every fragment."""
    errs = [ln for ln in r.err.splitlines() if re.match(r"flexgage( [a-z]+)?: error:", ln)]
    ok = (r.rc == 2 and "Traceback" not in r.err and len(errs) == 1
          and all(f.lower() in errs[0].lower() for f in fragments))
    seen = errs[0] if errs else (r.last or f"exit {r.rc}")
    return ok, f"exit {r.rc}: {seen[:150]}"


def graded(r: Result, must: tuple[str, ...] = (), name: tuple[str, ...] = ()) -> tuple[bool | str, str]:
    """:func:`one_line` with ``must``; ``"poor"`` when that holds but the line does not name
    ``name`` (the option or key the user typed), the promise kept with a weak message."""
    ok, seen = one_line(r, *must)
    if ok and not one_line(r, *must, *name)[0]:
        return "poor", seen
    return ok, seen


def snapshot(folder: Path) -> dict[str, str]:
    """Relative path -> SHA-256 of every file below ``folder`` (links followed once)."""
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def no_results(folder: Path) -> bool:
    """Nothing of a results folder in ``folder``: absent, or only the stage cache (which a
    run fills as stages finish, by design: the next run continues from it)."""
    return not folder.exists() or all(p.name == ".flexgage-cache" for p in folder.iterdir())


def leftovers(folder: Path) -> list[str]:
    return [p.name for p in folder.rglob("*") if ".tmp" in p.name and ".flexgage-cache" not in p.parts]


_WARM: dict[str, Path] = {}


def warm(tmp: Path) -> Path:
    """A results folder of the small design, with its cache (computed once)."""
    if "W" not in _WARM:
        root = Path(tempfile.mkdtemp(prefix="catalogue-warm-"))
        (root / "small.toml").write_text(SMALL)
        r = fg(root, "-q", "run", "small.toml", "--out", "W")
        if r.rc != 0:
            raise RuntimeError(f"the small design does not run: {r.last}")
        _WARM["W"] = root
    dst = tmp / "W"
    if dst.exists():
        return dst
    shutil.copytree(_WARM["W"] / "W", dst, symlinks=True)
    shutil.copy(_WARM["W"] / "small.toml", tmp / "small.toml")
    return dst


def modal(tmp: Path, sidecar: str | None = None, **changes) -> Path:
    a = modal_arrays()
    a.update(changes)
    (tmp / "p.toml").write_text(PLACE_CFG)
    return write_modal(tmp / "modal.npz", {k: v for k, v in a.items() if v is not None}, sidecar)


def synth(m: Path, out: Path | str, *extra) -> list:
    return ["synth", m, "--gage", "1:top:0", "--method", "h2", "--arm-length", "0.02",
            "--out", out, *extra]


# -- A: data loss -------------------------------------------------------------------------
@case("A1", "a folder holding someone's manifest.json is not taken for results")
def _(t):
    d = t / "app"
    d.mkdir()
    (d / "manifest.json").write_text('{"name": "my-app", "version": 3}\n')
    (d / "index.html").write_text("<h1>mine</h1>")
    before = snapshot(d)
    (t / "small.toml").write_text(SMALL)
    ok, seen = one_line(fg(t, "run", "small.toml", "--out", d, "--stage", "mesh"),
                        "not a flexgage results folder")
    return ok and snapshot(d) == before, seen


@case("A2", "a rerun keeps the user's my_notes.txt in the results folder")
def _(t):
    w = warm(t)
    (w / "my_notes.txt").write_text("mine")
    r = fg(t, "-q", "run", "small.toml", "--out", w)
    return r.rc == 0 and (w / "my_notes.txt").read_text() == "mine", f"exit {r.rc} {r.last[:100]}"


@case("A3", "the design's own mesh file inside the results folder survives reruns")
def _(t):
    (t / "R").mkdir()
    shutil.copy(DECK, t / "R" / "plate.inp")
    (t / "f.toml").write_text('[geometry]\nkind = "file"\nfile = "R/plate.inp"\n'
                              "[placement]\nenabled = false\n[synthesis]\nenabled = false\n")
    r1 = fg(t, "-q", "run", "f.toml", "--out", "R", "--force")
    r2 = fg(t, "-q", "run", "f.toml", "--out", "R", "--force")
    same = (t / "R" / "plate.inp").read_bytes() == DECK.read_bytes()
    return r1.rc == 0 and r2.rc == 0 and same, f"exits {r1.rc}/{r2.rc}, mesh kept: {same}"


@case("A4", "--out on a web app (index.html, src/app.js, manifest.json): nothing deleted, even with --force")
def _(t):
    d = t / "site"
    (d / "src").mkdir(parents=True)
    (d / "index.html").write_text("<html></html>")
    (d / "src" / "app.js").write_text("console.log(1)")
    (d / "manifest.json").write_text('{"short_name": "app"}')
    before = snapshot(d)
    (t / "small.toml").write_text(SMALL)
    ok1, seen = one_line(fg(t, "run", "small.toml", "--out", d, "--stage", "mesh"), "not a flexgage")
    ok2, seen2 = one_line(fg(t, "run", "small.toml", "--out", d, "--stage", "mesh", "--force"),
                          "manifest.json", "not written by flexgage")
    return ok1 and ok2 and snapshot(d) == before, f"{seen} | --force: {seen2}"


@case("A5", "a symlinked --out is followed, not replaced by a folder")
def _(t):
    w = warm(t)
    target = t / "target"
    w.rename(target)
    (t / "link").symlink_to(target)
    r = fg(t, "-q", "run", "small.toml", "--out", "link")
    ok = r.rc == 0 and (t / "link").is_symlink() and (target / "report.html").is_file()
    return ok, f"exit {r.rc}, still a link: {(t / 'link').is_symlink()}"


@case("A6", "place --out P does not overwrite the user's P/placement.csv")
def _(t):
    m = modal(t)
    (t / "P").mkdir()
    (t / "P" / "placement.csv").write_text("my table\n")
    a = one_line(fg(t, "place", m, "--config", "p.toml", "--out", "P"), "not a flexgage")
    b = one_line(fg(t, "place", m, "--config", "p.toml", "--out", "P", "--overwrite"),
                 "placement.csv", "not written by flexgage")
    return a[0] and b[0] and (t / "P" / "placement.csv").read_text() == "my table\n", b[1]


@case("A7", "synth --out S does not overwrite the user's S/controller.mat")
def _(t):
    m = modal(t)
    (t / "S").mkdir()
    (t / "S" / "controller.mat").write_bytes(b"mine")
    a = one_line(fg(t, *synth(m, "S")), "not a flexgage")
    b = one_line(fg(t, *synth(m, "S", "--overwrite")), "controller.mat", "not written by flexgage")
    return a[0] and b[0] and (t / "S" / "controller.mat").read_bytes() == b"mine", b[1]


@case("A8", "modes --json onto the user's file is refused (--overwrite replaces it)")
def _(t):
    (t / "f.json").write_text('{"mine": 1}')
    ok, seen = one_line(fg(t, "modes", DECK, "--json", "f.json"), "not written by flexgage", "--overwrite")
    return ok and (t / "f.json").read_text() == '{"mine": 1}', seen


@case("A9", "an edited result is not silently replaced by a rerun")
def _(t):
    w = warm(t)
    (w / "modes.json").write_text('{"my": "edit"}')
    ok, seen = one_line(fg(t, "run", "small.toml", "--out", w), "modes.json", "changed")
    return ok and (w / "modes.json").read_text() == '{"my": "edit"}', seen


@case("A10", "example --out onto a folder with the user's report.html: refused, nothing touched")
def _(t):
    d = t / "mine"
    d.mkdir()
    (d / "report.html").write_text("<p>my report</p>")
    a = one_line(fg(t, "example", "chen_rpt", "--out", d), "not a flexgage", "--overwrite")
    b = one_line(fg(t, "example", "chen_rpt", "--out", d, "--overwrite"), "report.html",
                 "not written by flexgage")
    return a[0] and b[0] and snapshot(d) == {"report.html": hashlib.sha256(b"<p>my report</p>").hexdigest()}, b[1]


@case("A11", "cache prune --all with --cache pointed at a user's folder deletes nothing of theirs")
def _(t):
    home = t / "home"
    (home / "photos").mkdir(parents=True)
    (home / "photos" / "a.jpg").write_bytes(b"jpg")
    (home / "notes.txt").write_text("mine")
    before = snapshot(home)
    r = fg(t, "cache", "prune", "--cache", home, "--all")
    return r.rc == 0 and snapshot(home) == before and (home / "photos").is_dir(), \
        f"exit {r.rc}: {r.out.strip().splitlines()[-1:] or r.last}"


# -- B: cache -----------------------------------------------------------------------------
def _corrupt(t: Path, stage: str, rel: str, edit: Callable[[Path], None], result: str) -> tuple[bool, str]:
    w = warm(t)
    want = (w / result).read_bytes()
    entry = next((w / ".flexgage-cache").glob(f"{stage}-*"))
    edit(entry / rel)
    r = fg(t, "run", "small.toml", "--out", w)
    said = next((ln for ln in r.err.splitlines() if "is not used" in ln), "")
    ok = r.rc == 0 and "Traceback" not in r.err and said and (w / result).read_bytes() == want
    return bool(ok), f"exit {r.rc}: {said.strip()[:120] or r.last[:120]}"


def _replace(old: str, new: str) -> Callable[[Path], None]:
    def edit(p: Path) -> None:
        text = p.read_text()
        assert old in text, (p, old)
        p.write_text(text.replace(old, new, 1))
    return edit


@case("B1", "an edited cached modes.json frequency is not served")
def _(t):
    w = warm(t)
    f0 = json.loads((w / "modes.json").read_text())["frequencies_hz"][0]
    return _corrupt(t, "modes", "modes.json", _replace(json.dumps(f0), "9999.0"), "modes.json")


@case("B2", "an edited cached best gage is not served")
def _(t):
    def edit(p: Path) -> None:
        d = json.loads(p.read_text())
        d["summary"]["best"][0]["element"] = 7
        p.write_text(json.dumps(d))
    return _corrupt(t, "placement", "stage.json", edit, "report.html")


@case("B3", "a cached PNG replaced by garbage is not served")
def _(t):
    def garbage(p: Path) -> None:
        for f in sorted(p.glob("*.png"))[:1]:
            f.write_bytes(os.urandom(500))
    return _corrupt(t, "report", "figs", garbage, "report.html")


@case("B4", "a key removed from a cached JSON is a miss, not a traceback")
def _(t):
    def drop(p: Path) -> None:
        d = json.loads(p.read_text())
        d.pop("frequencies_hz")
        p.write_text(json.dumps(d))
    return _corrupt(t, "modes", "modes.json", drop, "modes.json")


@case("B5", "a truncated cached modal.npz is a miss")
def _(t):
    return _corrupt(t, "modes", "modal.npz", lambda p: p.write_bytes(p.read_bytes()[:100]), "modal.npz")


@case("B6", "a deleted entry.json is a miss")
def _(t):
    return _corrupt(t, "synthesis", "entry.json", lambda p: p.unlink(), "synthesis.json")


@case("B7", "a prune racing a run: the run succeeds, no traceback, nothing torn")
def _(t):
    w = warm(t)
    proc = subprocess.Popen([sys.executable, "-m", "flexgage", "-q", "run", "small.toml", "--out",
                             str(w), "--force"], cwd=t, env=env(), stderr=subprocess.PIPE, text=True)
    prunes = 0
    while proc.poll() is None:
        fg(t, "-q", "cache", "prune", "--out", w, "--all")
        prunes += 1
    err = proc.stderr.read()
    return proc.returncode == 0 and "Traceback" not in err, f"exit {proc.returncode} after {prunes} prunes"


# -- C: modal data ------------------------------------------------------------------------
def _bad_modal(t: Path, command: str, fragment: str, sidecar: str | None = None, **changes):
    m = modal(t, sidecar, **changes)
    argv = (["place", m, "--config", "p.toml", "--out", "o"] if command == "place" else synth(m, "o"))
    ok, seen = one_line(fg(t, *argv), fragment)
    return ok and not (t / "o").exists(), seen


E = 6
_ZERO = dict(omega=np.zeros(0), zeta=np.zeros(0), strain_top=np.zeros((0, E, 3)),
             strain_bottom=np.zeros((0, E, 3)), offtrack=np.zeros(0), vcm_gain=np.zeros(0))
for _cid, _cmd, _title, _frag, _side, _chg in [
    ("C1", "place", "modal data with zero modes", "no flexible modes", None, _ZERO),
    ("C2", "place", "string-typed omega", "omega has dtype", None, {"omega": np.array(["6283", "15707", "37699"])}),
    ("C3", "place", "zeta longer than omega", "zeta has shape", None, {"zeta": np.full(5, 0.02)}),
    ("C4", "place", "a JSON list as sidecar", "must be a JSON object", "[1, 2, 3]", {}),
    ("C5", "synth", "an integer disturbance_names", "disturbance_names must be a list", '{"disturbance_names": 5}', {}),
    ("C6", "place", "NaN centroids (place)", "NaN", None, {"element_centroid": np.full((E, 3), np.nan)}),
    ("C7", "synth", "NaN centroids (synth)", "NaN", None, {"element_centroid": np.full((E, 3), np.nan)}),
]:
    case(_cid, f"{_title}: one line naming it")(
        lambda t, c=_cmd, f=_frag, s=_side, ch=_chg: _bad_modal(t, c, f, s, **ch))


# -- D: options and design values ---------------------------------------------------------
def _synth_option(t: Path, fragment: str, *extra) -> tuple[bool, str]:
    m = modal(t)
    ok, seen = one_line(fg(t, *synth(m, "o", *extra)), fragment)
    return ok and not (t / "o").exists(), seen


case("D1", "synth --method periodic --iterations 0")(
    lambda t: _synth_option(t, "--iterations", "--method", "periodic", "--iterations", "0"))
case("D2", "synth --method periodic --samples 0")(
    lambda t: _synth_option(t, "--samples", "--method", "periodic", "--samples", "0"))
case("D3", "synth --modes -1")(lambda t: _synth_option(t, "--modes", "--modes", "-1"))
case("D4", "synth --vcm-weight -1")(lambda t: _synth_option(t, "--vcm-weight", "--vcm-weight", "-1"))


def _design(t: Path, text: str, fragment: str, *extra, timeout: float = 600,
            slow: float | None = None) -> tuple[bool | str, str]:
    """A design run refused with one line holding ``fragment``, nothing written; ``"poor"``
    when the refusal took more than ``slow`` seconds (CPU of the run, not the load's wait)."""
    (t / "d.toml").write_text(text)
    t0, c0 = time.perf_counter(), os.times()
    ok, seen = one_line(fg(t, "run", "d.toml", "--out", "o", *extra, timeout=timeout), fragment)
    c1 = os.times()
    cpu = (c1.children_user - c0.children_user) + (c1.children_system - c0.children_system)
    ok = ok and no_results(t / "o")
    if ok and slow is not None and cpu > slow:
        ok = "poor"
    return ok, f"{seen} ({time.perf_counter() - t0:.0f} s, {cpu:.0f} s CPU)"


@case("D5", "a density of 1e-300 is refused naming the material's density")
def _(t):
    shutil.copy(DECK, t / "plate.inp")
    text = (t / "plate.inp").read_text().replace("*DENSITY\n8000.0", "*DENSITY\n1e-300")
    (t / "plate.inp").write_text(text)
    return _design(t, '[geometry]\nkind = "file"\nfile = "plate.inp"\n[placement]\nenabled = false\n'
                      "[synthesis]\nenabled = false\n", "density")


case("D6", "theta_step_deg = 1e-9 refused by the memory estimate, at once")(
    lambda t: _design(t, SMALL.replace("theta_step_deg = 10.0", "theta_step_deg = 1e-9"),
                      "theta_step_deg", timeout=120, slow=20))


@case("D7", "a mesh beyond memory is refused with the estimate, not a MemoryError")
def _(t):
    return _design(t, SMALL.replace("element_size = 0.5e-3", "element_size = 0.05e-3")
                   .replace("hinge_element_size = 0.25e-3", "hinge_element_size = 0.05e-3")
                   .replace("flexure_element_size = 0.15e-3", "flexure_element_size = 0.05e-3"),
                   "memory", "--max-memory", "200M", timeout=300)


case("D8", "[materials] with the suspension generator is an error, not ignored")(
    lambda t: _design(t, SMALL + "[materials.steel]\nE = 2e11\nnu = 0.3\nrho = 7800.0\n", "materials"))
case("D9", "a 1 nm hinge is refused with the reason, quickly")(
    lambda t: _design(t, SMALL.replace("[modes]", "hinge_thickness = 1e-9\n[modes]"), "softer",
                      timeout=180, slow=30))
case("D10", "modes.count = 0 is refused")(lambda t: _design(t, "[modes]\ncount = 0\n", "modes.count"))


@case("D11", "place --config with theta_step_deg = 1e-9 refused before allocating")
def _(t):
    m = modal(t)
    (t / "p.toml").write_text("theta_step_deg = 1e-9\n")
    ok, seen = one_line(fg(t, "place", m, "--config", "p.toml", "--out", "o", timeout=120),
                        "theta_step_deg")
    return ok and not (t / "o").exists(), seen


@case("D12", "--timeout stops a run with one line and nothing written")
def _(t):
    (t / "small.toml").write_text(SMALL)
    ok, seen = one_line(fg(t, "run", "small.toml", "--out", "o", "--timeout", "1"), "time limit")
    return ok and no_results(t / "o") and leftovers(t) == [], seen


@case("D13", "modes DECK --out (an option of the design mode) is refused")
def _(t):
    return one_line(fg(t, "modes", DECK, "--out", "o"), "--out")


for _cid, _argv, _opt in [
    ("D14", ["modes", DECK, "--n", "0"], "--n"),
    ("D15", ["modes", DECK, "--f-max", "-1"], "--f-max"),
    ("D16", ["modes", DECK, "--zeta", "nan"], "--zeta"),
    ("D17", ["modes", "plate.msh", "--thickness", "-1e-4", "--material", "steel", "--n", "2"], "--thickness"),
    ("D18", ["sweep", "d.toml", "s.toml", "--workers", "0"], "--workers"),
]:
    case(_cid, f"{' '.join(map(str, _argv[:1] + _argv[2:]))}: one line naming {_opt}")(
        lambda t, a=_argv, o=_opt: graded(fg(t, *a), name=(o, "must be")))


def _deck_design(t: Path, card: str, value: str, fragment: str) -> tuple[bool | str, str]:
    text = DECK.read_text()
    assert card in text
    (t / "plate.inp").write_text(text.replace(card, value))
    return _design(t, '[geometry]\nkind = "file"\nfile = "plate.inp"\n[placement]\nenabled = false\n'
                      "[synthesis]\nenabled = false\n", fragment)


case("D19", "a deck in mm-tonne-s read as metres (rho = 8e-9) refused by a design run")(
    lambda t: _deck_design(t, "*DENSITY\n8000.0", "*DENSITY\n8e-9", "density"))
case("D20", "a shell thicker than its part (a thickness in mm given in m) refused")(
    lambda t: _deck_design(t, "MATERIAL=steel\n0.05", "MATERIAL=steel\n50.0", "thick"))
case("C8", "modal frequencies that overflow (omega = 1e200): one line naming omega")(
    lambda t: _bad_modal(t, "place", "omega", None, omega=np.array([1e200, 2e200, 3e200])))


# -- E: leftovers -------------------------------------------------------------------------
_KILL_ON_PROGRESS = ("import os, signal\nfrom flexgage import progress\n"
                     "progress.Progress.update = lambda self, *a, **k: os.kill(os.getpid(), signal.SIG{0})")


@case("E1", "Ctrl-C during place leaves the previous results as they were")
def _(t):
    m = modal(t)
    assert fg(t, "place", m, "--config", "p.toml", "--out", "P").rc == 0
    before = snapshot(t / "P")
    r = fg(t, "place", m, "--config", "p.toml", "--out", "P", pre=_KILL_ON_PROGRESS.format("INT"))
    return r.rc == 130 and snapshot(t / "P") == before and leftovers(t) == [], f"exit {r.rc}"


@case("E2", "an error while place writes leaves nothing partial")
def _(t):
    m = modal(t)
    pre = ("import errno\nfrom placement import report\n"
           "def boom(*a, **k):\n    raise OSError(errno.EIO, 'I/O error')\nreport.write_json = boom")
    r = fg(t, "place", m, "--config", "p.toml", "--out", "P", pre=pre)
    return r.rc == 2 and not (t / "P").exists() and leftovers(t) == [], f"exit {r.rc}: {r.last[:100]}"


@case("E3", "SIGTERM during synth leaves nothing partial")
def _(t):
    m = modal(t)
    pre = ("import os, signal\nfrom flexgage import figures\nreal = figures.synthesis_figures\n"
           "def f(*a, **k):\n    for x in real(*a, **k):\n        yield x\n"
           "        os.kill(os.getpid(), signal.SIGTERM)\nfigures.synthesis_figures = f")
    r = fg(t, *synth(m, "S"), pre=pre)
    return r.rc == 143 and not (t / "S").exists() and leftovers(t) == [], f"exit {r.rc}"


@case("E4", "a full disk under place: nothing partial, the message names the file")
def _(t):
    if os.geteuid() != 0 or not shutil.which("mount"):
        return None, "needs root to mount a small tmpfs"
    disk = t / "disk"
    disk.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(disk)],
                      capture_output=True, check=False).returncode != 0:
        return None, "cannot mount a tmpfs here"
    try:
        m = modal(t, None, **{k: v for k, v in modal_arrays(E=3000).items()})
        (t / "p.toml").write_text("theta_step_deg = 5.0\n")
        ok, seen = one_line(fg(t, "place", m, "--config", "p.toml", "--out", disk / "P"),
                            "No space left", str(disk / "P"))
        return ok and list(disk.iterdir()) == [], seen
    finally:
        subprocess.run(["umount", "-l", str(disk)], check=False)


@case("E5", "SIGTERM to a running `flexgage run`: status 143, no temporary folder left")
def _(t):
    (t / "small.toml").write_text(SMALL)
    proc = subprocess.Popen([sys.executable, "-m", "flexgage", "run", "small.toml", "--out", "R"],
                            cwd=t, env=env(), stderr=subprocess.PIPE, text=True)
    for line in proc.stderr:
        if line.startswith("modes"):
            proc.send_signal(signal.SIGTERM)
            break
    proc.communicate(timeout=120)
    return proc.returncode == 143 and no_results(t / "R") and leftovers(t) == [], \
        f"exit {proc.returncode}, left {leftovers(t)}"


@case("E6", "a dead run's .R.tmp-PID is removed by the next run")
def _(t):
    w = warm(t)
    dead = t / f".W.tmp-{2**22 + 12345}"
    dead.mkdir()
    (dead / "report.html").write_text("half")
    r = fg(t, "-q", "run", "small.toml", "--out", w)
    return r.rc == 0 and not dead.exists(), f"exit {r.rc}, leftover still there: {dead.exists()}"


@case("E7", "SIGTERM during modes --json/--modal writes no file")
def _(t):
    pre = ("import os, signal\nimport fem.modal_analysis as ma\nreal = ma.solve_modes\n"
           "def s(*a, **k):\n    os.kill(os.getpid(), signal.SIGTERM)\n    return real(*a, **k)\n"
           "ma.solve_modes = s")
    r = fg(t, "modes", DECK, "--json", "f.json", "--modal", "m.npz", pre=pre)
    return r.rc == 143 and sorted(p.name for p in t.iterdir()) == [], f"exit {r.rc}"


# -- F: messages --------------------------------------------------------------------------
@case("F1", "a folder given as modal data is 'a folder', not 'no such file'")
def _(t):
    (t / "modal.npz").mkdir()
    return one_line(fg(t, "place", "modal.npz", "--out", "o"), "is a folder")


@case("F2", "a duplicate node id in a .msh is called a duplicate")
def _(t):
    (t / "dup.msh").write_text(MSH.format(dup=2))
    return one_line(fg(t, "modes", "dup.msh", "--thickness", "1e-4", "--material", "steel",
                       "--n", "2"), "node 2 is defined twice")


@case("F3", "a garbage STL is a bad file, not a missing module")
def _(t):
    (t / "g.stl").write_bytes(np.random.default_rng(1).bytes(300))
    ok, seen = one_line(fg(t, "modes", "g.stl", "--thickness", "1e-4", "--material", "steel",
                           "--n", "2"), "g.stl")
    return ok and "module" not in seen, seen


@case("F4", "a NaN coordinate is called NaN")
def _(t):
    (t / "nan.inp").write_text(TRI.replace("2, 1, 0, 0", "2, NaN, 0, 0"))
    return one_line(fg(t, "modes", "nan.inp", "--n", "2"), "NaN")


@case("F5", "a deck with a UTF-8 byte-order mark is read")
def _(t):
    shutil.copy(DECK, t / "plate.inp")
    (t / "plate.inp").write_bytes(b"\xef\xbb\xbf" + DECK.read_bytes())
    r = fg(t, "modes", "plate.inp")
    return r.rc == 0 and "Invalid" not in r.err, f"exit {r.rc}: {r.last[:100]}"


@case("F6", "an unreadable deck: the message names the path")
def _(t):
    setpriv = shutil.which("setpriv")
    if os.geteuid() == 0 and setpriv is None:
        return None, "root reads every file and setpriv is missing"
    os.chmod(t, 0o755)
    (t / "secret.inp").write_text(TRI)
    (t / "secret.inp").chmod(0)
    caps = "-dac_override,-dac_read_search"
    pre = [setpriv, "--bounding-set", caps, "--inh-caps", caps] if os.geteuid() == 0 else []
    r = subprocess.run([*pre, sys.executable, "-m", "flexgage", "modes", str(t / "secret.inp")],
                       capture_output=True, text=True, env=env(), timeout=300, check=False)
    return one_line(Result(r.returncode, r.stdout, r.stderr), str(t / "secret.inp"))


@case("F8", "--cache, --out or --json through a file: one line naming it, before any work")
def _(t):
    (t / "small.toml").write_text(SMALL)
    (t / "f").write_text("x")
    t0 = time.perf_counter()
    a = one_line(fg(t, "run", "small.toml", "--out", "R", "--cache", "f"), "cache folder", "--cache")
    b = one_line(fg(t, "run", "small.toml", "--out", "f/R"), "f is a file", "--out")
    c = one_line(fg(t, "modes", DECK, "--json", "f/x.json"), "--json", "is not a folder")
    quick = time.perf_counter() - t0 < 120  # refused at the door: no mesh, no solve
    return a[0] and b[0] and c[0] and quick and not (t / "R").exists(), f"{a[1]} | {b[1]} | {c[1]}"


@case("F9", "a design file with a UTF-8 byte-order mark is read")
def _(t):
    (t / "bom.toml").write_bytes(b"\xef\xbb\xbf" + SMALL.encode())
    r = fg(t, "-q", "run", "bom.toml", "--out", "R", "--stage", "mesh")
    return r.rc == 0 and "Invalid" not in r.err, f"exit {r.rc}: {r.last[:100]}"


@case("F10", "a folder given as the design file is 'a folder', not 'no such file'")
def _(t):
    (t / "d.toml").mkdir()
    return one_line(fg(t, "run", "d.toml"), "is a folder")


@case("F11", "place --config: a folder is 'a folder', a byte-order mark is read")
def _(t):
    m = modal(t)
    (t / "cfg").mkdir()
    a = one_line(fg(t, "place", m, "--config", "cfg", "--out", "o"), "is a folder")
    (t / "bom.toml").write_bytes(b"\xef\xbb\xbf" + PLACE_CFG.encode())
    r = fg(t, "-q", "place", m, "--config", "bom.toml", "--out", "P")
    return a[0] and r.rc == 0, f"{a[1]} | bom: exit {r.rc} {r.last[:80]}"


case("F12", "synth --gage 1:top:nan: the angle named, not 'plant matrix C contains NaN'")(
    lambda t: _synth_option(t, "the angle THETA", "--gage", "2:top:nan"))


@case("F7", "a missing design file is named")
def _(t):
    return one_line(fg(t, "run", "nope.toml"), "nope.toml")


# -- driver -------------------------------------------------------------------------------
def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", help="write the verdicts to this file")
    ap.add_argument("--only", help="comma-separated case ids")
    args = ap.parse_args(argv)
    only = set(args.only.split(",")) if args.only else None
    rows = []
    t_all = time.perf_counter()
    for cid, title, fn in CASES:
        if only and cid not in only:
            continue
        with tempfile.TemporaryDirectory(prefix=f"catalogue-{cid}-") as tmp:
            t0 = time.perf_counter()
            try:
                ok, seen = fn(Path(tmp))
            except Exception as exc:  # the case itself could not be set up or checked
                ok, seen = False, f"catalogue error: {type(exc).__name__}: {exc}"
        verdict = ("skipped" if ok is None else "poor" if ok == "poor" else "clean" if ok
                   else "BROKEN")
        rows.append({"id": cid, "case": title, "verdict": verdict, "seen": seen,
                     "seconds": round(time.perf_counter() - t0, 1)})
        print(f"{cid:<4} {verdict:<7} {title}\n     {seen}", flush=True)
    for root in _WARM.values():
        shutil.rmtree(root, ignore_errors=True)
    n = {v: sum(r["verdict"] == v for r in rows) for v in ("clean", "BROKEN", "poor", "skipped")}
    print(f"\n{n['clean']} of {len(rows)} clean, {n['BROKEN']} broken, {n['poor']} poor, "
          f"{n['skipped']} skipped "
          f"({time.perf_counter() - t_all:.0f} s; load {os.getloadavg()[0]:.1f})")
    if args.json:
        Path(args.json).write_text(json.dumps({"cases": rows, "counts": n}, indent=2) + "\n")
    return 0 if n["BROKEN"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
