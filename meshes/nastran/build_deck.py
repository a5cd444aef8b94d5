"""The deck cards of a Nastran model (deck units, ``mesh.deck``): materials, shell and beam
sections, concentrated masses, springs, rigid elements, the selected SPC/MPC sets, the
eigenvalue request and the PARAMs WTMASS and COUPMASS."""

from __future__ import annotations

import numpy as np

from ..cards import (BeamSectionCard, BoundaryCard, DeckCards, DofSpringCard, InterpolationCard,
                     LinearConstraintCard, MassMatrixCard, Material, PointMassCard, RigidCard,
                     ShellSectionCard)
from ..errors import MeshError
from ..sections import SectionError, nastran_section
from .control import Control
from .properties import mat1_constants
from .state import NastranState

__all__ = ["deck_cards"]

#: PARAMs that cannot change the real normal modes here (output, solver and damping controls)
_QUIET_PARAMS = {"POST", "OGEOM", "GRDPNT", "PRTMAXIM", "AUTOSPC", "MAXRATIO", "BAILOUT", "G", "W3", "W4",
                 "NOCOMPS", "OUGCORD", "PRGPST", "RESVEC", "EPZERO", "LFREQ", "HFREQ", "DDRMM", "SRCOMPS",
                 "K6ROT", "SNORM", "LGDISP", "ALTRED", "MECHFIX", "OMID", "NASPRT", "POSTEXT", "PATVER",
                 "SPARSEDR", "SPARSEDM", "CURVPLOT", "NEWSEQ", "ASING", "INREL", "SOLADJC", "EST", "GEOMU"}
#: PARAMs that scale K or M: only their neutral value is accepted
_SCALING_PARAMS = {"CK1", "CK2", "CK3", "CM1", "CM2", "CP1", "CP2"}


def _blockdiag(F: np.ndarray) -> np.ndarray:
    L = np.zeros((6, 6))
    L[:3, :3] = L[3:, 3:] = F
    return L


def deck_cards(st: NastranState, control: Control, has_case_control: bool, grids, shell_rows: dict,
               line_regions: dict, shell_area: float = 0.0) -> tuple[DeckCards, dict[str, np.ndarray], list[str]]:
    """``(deck, node_sets, notes)`` of the read deck (see module docstring); ``shell_area`` (deck
    units^2) is the size against which a PSHELL with MID3 is checked (:data:`THIN`)."""
    deck = DeckCards()
    notes: list[str] = list(st.notes)
    mats: dict[int, Material] = {}
    agree: dict[int, bool] = {}  # MAT1: E, G, NU consistent

    def material(mid: int, where: str, shell: bool = False) -> Material:
        if mid not in st.materials:
            raise MeshError(f"{where}: material {mid} is not defined (MAT1)")
        if mid not in mats:
            v, w = st.materials[mid]
            E, G, nu, consistent = mat1_constants(v, w)
            if v["rho"] < 0:
                raise MeshError(f"{w}: negative density {v['rho']:g}")
            mats[mid] = Material(f"MAT1_{mid}", E, nu, float(v["rho"]), G if not np.isnan(v["G"]) else None)
            agree[mid] = consistent
        m = mats[mid]
        if shell and not agree[mid]:
            raise MeshError(f"{st.materials[mid][1]}: MAT1 {mid} has E, G and NU that disagree (G = {m.G:g}, "
                            f"E/(2(1+NU)) = {m.E / (2 * (1 + m.nu)):g}); isotropic shells need them consistent")
        return m

    _shell_sections(st, deck, shell_rows, material, notes, shell_area)
    _beam_sections(st, deck, grids, line_regions, material, notes)
    _discrete(st, deck, grids, notes)
    node_sets = _spcs(st, deck, control, has_case_control, grids, notes)
    _mpcs(st, deck, control, has_case_control, notes)
    _method(st, deck, control, has_case_control, notes)
    deck.materials = {m.name: m for m in mats.values()}
    deck.node_frames = dict(grids.frames)
    _params(st, deck, control, notes)
    if st.skipped:
        notes.append("cards that do not change the normal modes, skipped: "
                     + ", ".join(f"{k} x{v}" if v > 1 else k for k, v in sorted(st.skipped.items())))
    notes.extend(control.notes)
    return deck, node_sets, notes


# -- shells --------------------------------------------------------------------------------
#: largest thickness / size ratio at which a Kirchhoff plate stands for Nastran's Mindlin plate
#: (PSHELL with MID3): the size is the square root of the deck's shell area; at t/L = 1/20 the
#: transverse shear lowers a simply supported square plate's first frequency by about 1 %
#: (Mindlin's plate theory), more for the higher modes
THIN = 1.0 / 20.0


def _shell_sections(st, deck, shell_rows, material, notes, shell_area: float = 0.0) -> None:
    mid3 = 0
    for region, parts in shell_rows.items():
        pid = int(region.split("_")[1])
        sh0, sel0 = parts[0]
        where, eid0 = sh0.where(int(sel0[0])), int(sh0.eid[sel0[0]])
        if pid not in st.properties:
            raise MeshError(f"{where}: element {eid0} refers to property {pid}, which is not defined")
        card, p, pw = st.properties[pid]
        if card != "PSHELL":
            raise MeshError(f"{where}: element {eid0} refers to {card} {pid}; shells need a PSHELL")
        if not p["mid1"]:
            raise MeshError(f"{pw}: PSHELL {pid} without MID1 (a bending-only plate) is not supported")
        if p["mid2"] in (0, -1):
            raise MeshError(f"{pw}: PSHELL {pid} with MID2 {'blank (membrane only)' if not p['mid2'] else '-1 (plane strain)'}"
                            " is not supported; flexgage's shells bend (MID2 = MID1)")
        if p["mid4"]:
            raise MeshError(f"{pw}: PSHELL {pid} MID4 (membrane-bending coupling) is not supported")
        m1 = material(p["mid1"], pw, shell=True)
        ratio = float(p["ratio"])
        if not ratio > 0:
            raise MeshError(f"{pw}: PSHELL {pid} 12I/T**3 must be > 0")
        if p["mid2"] != p["mid1"]:
            m2 = material(p["mid2"], pw, shell=True)
            if not np.isclose(m2.nu, m1.nu, rtol=1e-6):
                raise MeshError(f"{pw}: PSHELL {pid}: MID2 {p['mid2']} has another Poisson ratio than MID1 "
                                f"{p['mid1']}; not supported")
            ratio *= m2.E / m1.E
        mid3 += bool(p["mid3"])
        T = p["t"]
        zo = np.concatenate([sh.zoffs[sel] for sh, sel in parts])
        tflag = np.concatenate([sh.tflag[sel] for sh, sel in parts])
        nk = max(sh.corners.shape[1] for sh, _ in parts)
        tc = np.full((len(zo), nk), np.nan)
        n = 0
        for sh, sel in parts:
            tc[n:n + len(sel), :sh.corners.shape[1]] = sh.corners[sel]
            n += len(sel)
        k_of = np.concatenate([np.full(len(sel), sh.corners.shape[1]) for sh, sel in parts])
        given = np.isfinite(tc).any(axis=1)
        t_el = np.full(len(zo), np.nan)
        bend = np.ones(len(zo))
        if given.any():
            rel = tflag == 1  # TFLAG 1: ratios of T, a blank one is 1
            full = np.where(np.isnan(tc), np.where(rel[:, None], 1.0, T), tc)
            full = np.where(rel[:, None], full * T, full)
            full = np.where(np.arange(nk)[None, :] < k_of[:, None], full, np.nan)
            sub = full[given]
            if not np.all(np.isfinite(sub[~np.isnan(sub)])) or np.any(sub[~np.isnan(sub)] <= 0) or (
                    np.isnan(T) and np.isnan(tc[given]).any()):
                raise MeshError(f"{pw}: PSHELL {pid}: corner thicknesses must be > 0 (and T given for blank ones)")
            t_el[given] = np.nanmean(sub, axis=1)
            bend[given] = np.nanmean(sub**3, axis=1) / t_el[given] ** 3  # bending of the corner-average thickness
        if np.isnan(T) and np.isnan(t_el).any():
            raise MeshError(f"{pw}: PSHELL {pid} without T, and elements without corner thicknesses")
        if not np.isnan(T) and not T > 0:
            raise MeshError(f"{pw}: PSHELL {pid} thickness must be > 0, got {T:g}")
        t_max = float(np.nanmax(t_el)) if np.isfinite(t_el).any() else float(T)
        if not np.isnan(T):
            t_max = max(t_max, float(T))
        if p["mid3"] and shell_area > 0 and t_max > THIN * np.sqrt(shell_area):
            raise MeshError(f"{pw}: PSHELL {pid} with MID3 (Nastran's plate with transverse shear flexibility) is "
                            f"thick: T = {t_max:g} is {t_max / np.sqrt(shell_area):.2g} of the model's size "
                            f"sqrt(shell area) = {np.sqrt(shell_area):.4g}; flexgage's Kirchhoff shells neglect "
                            f"the transverse shear, which changes these modes (thin shells only, t/L <= 1/20; with MID3 "
                            "blank Nastran's plate has no transverse shear flexibility either)")
        zo = np.where(np.isnan(zo), 0.0, zo)
        sec = ShellSectionCard(region, m1.name, float(T) if not np.isnan(T) else float(np.nanmean(t_el)),
                               element_thickness=t_el if np.isfinite(t_el).any() else None,
                               element_offset=zo if np.any(zo) else None,
                               bending_ratio=ratio if np.all(bend == 1) else ratio * bend,
                               nsm=float(p["nsm"]), where=pw)
        deck.shell_sections.append(sec)
    if mid3:
        notes.append(f"{mid3} PSHELL(s) with MID3: transverse shear flexibility neglected (Kirchhoff "
                     "plates: thin shells, t/L below about 1/20)")


# -- bars, beams, rods --------------------------------------------------------------------
#: open thin-walled PBARL/PBEAML shapes: their torsion involves warping and (but for I) a shear
#: centre off the centroid, which flexgage's beams do not model (noted)
OPEN_SHAPES = ("I", "T", "CHAN", "L")


def _beam_sections(st, deck, grids, line_regions, material, notes) -> None:
    shear, ignored, unknown_k, open_sections = 0, 0, set(), set()
    for region, ks in line_regions.items():
        rows = [st.lines[k] for k in ks]
        r0 = rows[0]
        card, p, pw = st.properties[r0.pid]
        allowed = {"CBAR": ("PBAR", "PBARL"), "CBEAM": ("PBEAM", "PBEAML", "PBAR", "PBARL"),
                   "CROD": ("PROD",), "CTUBE": ("PTUBE",), "CONROD": ("CONROD",)}
        for r in rows:
            if card not in allowed[r.card]:
                raise MeshError(f"{r.where}: {r.card} {r.eid} refers to {card} {r.pid}")
        mat = material(p["mid"], pw)
        rod = card in ("PROD", "PTUBE", "CONROD")
        if rod:
            A, Iy, Iz, Iyz, J = p["A"], 0.0, 0.0, 0.0, p["J"]
            K = (0.0, 0.0)
        elif card in ("PBAR", "PBEAM"):
            A, Iz, Iy, Iyz, J = p["A"], p["I1"], p["I2"], p["I12"], p["J"]
            K = p["K"] if not Iyz else (0.0, 0.0)  # MSC ignores K1, K2 when I12 != 0
            ignored += bool(Iyz and any(p["K"]))
        else:
            try:
                c = nastran_section(p["shape"], p["dims"])
            except SectionError as e:
                raise MeshError(f"{pw}: {card} {r0.pid}: {e}") from None
            A, Iz, Iy, Iyz, J = c.A, c.I1, c.I2, c.I12, c.J
            # MSC derives the shear factors from the shape (PBARL remark 4); ROD: 0.9 (MSC's
            # IFP9A message of the equivalent PBAR). Other shapes: not known here -> Euler-Bernoulli
            K = (0.9, 0.9) if p["shape"] == "ROD" else (0.0, 0.0)
            if p["shape"] != "ROD":
                unknown_k.add(f"{card} {p['shape']}")
            if p["shape"] in OPEN_SHAPES:
                open_sections.add(f"{card} {p['shape']}")
        if not rod and any(K):
            shear += 1
        if not A > 0:
            raise MeshError(f"{pw}: {card} {r0.pid}: area must be > 0")
        if not rod and not (Iy > 0 and Iz > 0):
            raise MeshError(f"{pw}: {card} {r0.pid}: I1 and I2 must be > 0 (a bar bends)")
        if J < 0:
            raise MeshError(f"{pw}: {card} {r0.pid}: J must be >= 0")
        n = len(rows)
        orient = np.zeros((n, 3))
        wa, wb = np.zeros((n, 3)), np.zeros((n, 3))
        for i, r in enumerate(rows):
            if rod:
                continue
            xa, xb = grids.position(r.grids[0], r.where), grids.position(r.grids[1], r.where)
            Fa, Fb = grids.frame(r.grids[0]), grids.frame(r.grids[1])
            if r.g0 is not None:
                if r.g0 in r.grids:
                    raise MeshError(f"{r.where}: {r.card} {r.eid}: G0 is one of its own grids")
                v = grids.position(r.g0, r.where) - xa
            else:
                v = r.vector if r.offt[0] == "B" else Fa @ r.vector
            for w, end, code, F in ((wa, r.wa, r.offt[1], Fa), (wb, r.wb, r.offt[2], Fb)):
                if code == "G":
                    w[i] = F @ end
                elif code == "B":
                    w[i] = end
            if "O" in r.offt[1:]:  # offsets in the element frame (x from GA to GB, y from v)
                ex = (xb - xa) / np.linalg.norm(xb - xa)
                ez = np.cross(ex, v)
                if np.linalg.norm(ez) <= 1e-12 * np.linalg.norm(v):
                    raise MeshError(f"{r.where}: {r.card} {r.eid}: orientation vector parallel to the axis")
                ez /= np.linalg.norm(ez)
                E = np.stack([ex, np.cross(ez, ex), ez], axis=1)
                if r.offt[1] == "O":
                    wa[i] = E @ r.wa
                if r.offt[2] == "O":
                    wb[i] = E @ r.wb
            orient[i] = v
        deck.beam_sections.append(BeamSectionCard(
            region, mat.name, float(A), float(Iy), float(Iz), float(J), orient if not rod else np.array([0, 0, 1.0]),
            Iyz=float(Iyz), nsm=float(p.get("nsm", 0.0)),
            offset_a=wa if np.any(wa) else None, offset_b=wb if np.any(wb) else None,
            shear_y=0.0 if rod else float(K[0] * A), shear_z=0.0 if rod else float(K[1] * A),
            lumped_polar=np.array([r.card == "CBEAM" for r in rows]), where=pw))
    if shear:
        notes.append(f"{shear} bar/beam propert(y/ies) with transverse shear flexibility (K1, K2 "
                     "shear area factors: Timoshenko beams)")
    if ignored:
        notes.append(f"{ignored} PBAR/PBEAM(s) with I12 != 0: K1, K2 ignored as Nastran does")
    if unknown_k:
        notes.append(f"transverse shear flexibility neglected for {', '.join(sorted(unknown_k))} (Nastran "
                     "derives shear factors from the section shape; Euler-Bernoulli here)")
    if open_sections:
        notes.append(f"open sections ({', '.join(sorted(open_sections))}): Saint-Venant torsion only - no warping "
                     "stiffness, the shear centre on the centroid (no bending-torsion coupling); torsion modes of "
                     "short open-section beams can differ from codes that model them")


# -- masses, springs, rigid elements --------------------------------------------------------
def _discrete(st, deck, grids, notes) -> None:
    for v, w in st.conm2:
        g = v["grid"]
        x = grids.position(g, w)
        I11, I21, I22, I31, I32, I33 = v["i"]
        J = np.array([[I11, -I21, -I31], [-I21, I22, -I32], [-I31, -I32, I33]])
        if v["cid"] == -1:
            off, F = v["x"] - x, np.eye(3)
        else:
            F = st.coords.frames(v["cid"], x, w)[0]
            off = F @ v["x"]
        Jb = F @ J @ F.T
        if np.linalg.eigvalsh(Jb).min() < -1e-9 * max(np.abs(Jb).max(), 1e-300):
            raise MeshError(f"{w}: CONM2 {v['eid']}: the inertia matrix is not positive semi-definite")
        deck.point_masses.append(PointMassCard(g, float(v["m"]), off, Jb, w))
    for v, w in st.conm1:
        x = grids.position(v["grid"], w)
        F = np.eye(3) if v["cid"] == 0 else st.coords.frames(v["cid"], x, w)[0]
        L = _blockdiag(F)
        deck.mass_matrices.append(MassMatrixCard(v["grid"], L @ v["M"] @ L.T, w))
    for v, w in st.celas:
        if "k" in v:
            k = v["k"]
        else:
            if v["pid"] not in st.properties or st.properties[v["pid"]][0] != "PELAS":
                raise MeshError(f"{w}: CELAS1 {v['eid']} refers to PELAS {v['pid']}, which is not defined")
            k = st.properties[v["pid"]][1]["k"]
        if k < 0:
            raise MeshError(f"{w}: CELAS {v['eid']}: negative stiffness {k:g} is not supported")
        rot = {d >= 3 for _, d in v["ends"]}
        if len(rot) != 1:
            raise MeshError(f"{w}: CELAS {v['eid']} joins a translation to a rotation")
        nodes, coef = [], []
        for j, (g, d) in enumerate(v["ends"]):
            grids.rows([g], w)
            c = np.zeros(6)
            c[3 * (d >= 3):3 * (d >= 3) + 3] = grids.frame(g)[:, d % 3]
            nodes.append(g)
            coef.append(c if j == 0 else -c)
        deck.dof_springs.append(DofSpringCard(float(k), nodes, np.array(coef), rot.pop(), w))
    for v, w in st.cbush:
        _cbush(st, deck, grids, v, w)
    for v, w in st.rigid:
        grids.rows([v["master"], *v["slaves"]], w)
        deck.rigid.append(RigidCard(v["master"], v["slaves"], tuple(int(c) - 1 for c in v["dofs"]), w))
    for v, w in st.rbe3:
        nodes, weights, comp = [], [], []
        for wt, cs, gs in v["groups"]:
            for g in gs:
                nodes.append(g)
                weights.append(wt)
                comp.append([str(i) in cs for i in (1, 2, 3)])
        grids.rows([v["ref"], *nodes], w)
        deck.interpolations.append(InterpolationCard(v["ref"], tuple(int(c) - 1 for c in v["refc"]), nodes,
                                                     np.array(weights), np.array(comp, bool), w))


def _cbush(st, deck, grids, v, w) -> None:
    if v["pid"] not in st.properties or st.properties[v["pid"]][0] != "PBUSH":
        raise MeshError(f"{w}: CBUSH {v['eid']} refers to PBUSH {v['pid']}, which is not defined")
    k = st.properties[v["pid"]][1]["k"]
    xa = grids.position(v["ga"], w)
    xb = grids.position(v["gb"], w) if v["gb"] is not None else xa
    d = xb - xa
    size = max(np.linalg.norm(d), 1e-300)
    if v["cid"] is not None:
        F = np.eye(3) if v["cid"] == 0 else st.coords.frames(v["cid"], xa, w)[0]
    else:
        if v["gb"] is None or np.linalg.norm(d) < 1e-4 * max(np.abs(grids.xyz).max(), 1e-300):
            raise MeshError(f"{w}: CBUSH {v['eid']}: coincident or grounded ends need a CID")
        if v["g0"] is not None:
            vec = grids.position(v["g0"], w) - xa
        elif v["vector"] is not None:
            vec = grids.frame(v["ga"]) @ v["vector"]
        else:
            if any(k[1:3]) or any(k[4:6]):
                raise MeshError(f"{w}: CBUSH {v['eid']}: lateral stiffness without an orientation (GO/X or CID)")
            vec = np.cross(d, [1.0, 0, 0]) if abs(d[0]) < 0.9 * size else np.cross(d, [0, 1.0, 0])
        ex = d / size
        ez = np.cross(ex, vec)
        if np.linalg.norm(ez) <= 1e-9 * np.linalg.norm(vec):
            raise MeshError(f"{w}: CBUSH {v['eid']}: orientation vector parallel to GA-GB")
        ez /= np.linalg.norm(ez)
        F = np.stack([ex, np.cross(ez, ex), ez], axis=1)
    if v["ocid"] == -1:
        p = xa + v["s"] * d
    else:
        off = v["soff"] if v["ocid"] == 0 else st.coords.vectors_to_basic(v["ocid"], v["soff"], xa, w)[0]
        p = xa + off
    ra, rb = p - xa, p - xb
    for i in range(6):
        if not k[i]:
            continue
        if k[i] < 0:
            raise MeshError(f"{w}: CBUSH {v['eid']}: negative stiffness K{i + 1} is not supported")
        e = F[:, i % 3]
        ca = np.concatenate([e, np.cross(ra, e)]) if i < 3 else np.concatenate([np.zeros(3), e])
        nodes, coef = [v["ga"]], [ca]
        if v["gb"] is not None:
            cb = np.concatenate([e, np.cross(rb, e)]) if i < 3 else np.concatenate([np.zeros(3), e])
            nodes.append(v["gb"])
            coef.append(-cb)
        deck.dof_springs.append(DofSpringCard(float(k[i]), nodes, np.array(coef), i >= 3, w))


# -- SPC, MPC, METHOD -----------------------------------------------------------------------
def _expand(sid: int, sets: dict, adds: dict, what: str, where: str, seen=()) -> list:
    if sid in seen:
        raise MeshError(f"{where}: {what}ADD {sid} includes itself")
    if sid in adds:
        out = []
        for s in adds[sid][0]:
            out += _expand(s, sets, adds, what, adds[sid][1], seen + (sid,))
        return out
    if sid not in sets:
        raise MeshError(f"{where}: {what} set {sid} is not defined")
    return list(sets[sid])


def _select(kind: str, chosen: int | None, ids: list[int], adds: dict, has_cc: bool, where: str,
            notes: list[str]) -> int | None:
    top = sorted(set(ids) - {s for v in adds.values() for s in v[0]})
    if chosen is not None:
        others = [s for s in top if s != chosen]
        if others:
            notes.append(f"{kind} set(s) {others} not selected by the case control ({kind} = {chosen}): "
                         "not applied, as in Nastran")
        return chosen
    if not top:
        return None
    if has_cc:
        notes.append(f"{kind} set(s) {top} not selected by the case control ({kind} = ...): not applied, as in Nastran")
        return None
    if len(top) == 1:
        notes.append(f"bulk data only: its one {kind} set {top[0]} is applied")
        return top[0]
    raise MeshError(f"{where}: {len(top)} {kind} sets ({', '.join(map(str, top))}) and no case control to "
                    f"select one; add a case control with '{kind} = n' and BEGIN BULK")


def _spcs(st, deck, control, has_cc, grids, notes) -> dict[str, np.ndarray]:
    node_sets: dict[str, np.ndarray] = {}
    entries: list[tuple[str, list[int], str, str]] = []
    ps = {}
    for k in np.flatnonzero(grids.ps != "").tolist():
        ps.setdefault(grids.ps[k], []).append(int(grids.ids[k]))
    for comp, ids in ps.items():
        entries.append((f"PS_{comp}", ids, comp, "GRID PS"))
    sid = _select("SPC", control.spc, list(st.spcs) + list(st.spcadd), st.spcadd, has_cc, st.src, notes)
    if sid is not None:
        for ids, comp, w in _expand(sid, st.spcs, st.spcadd, "SPC", control.where.get("SPC", st.src)):
            entries.append((f"SPC_{sid}_{comp}", ids, comp, w))
    for name, ids, comp, w in entries:
        idx = grids.rows(ids, w)
        node_sets[name] = np.unique(np.concatenate([node_sets.get(name, np.zeros(0, np.int64)), idx]))
    for name in node_sets:
        comp = [int(c) for c in name.split("_")[-1]]
        run = [comp[0]]
        for c in comp[1:]:
            if c == run[-1] + 1:
                run.append(c)
            else:
                deck.boundaries.append(BoundaryCard(name, run[0], run[-1]))
                run = [c]
        deck.boundaries.append(BoundaryCard(name, run[0], run[-1]))
    return node_sets


def _mpcs(st, deck, control, has_cc, notes) -> None:
    sid = _select("MPC", control.mpc, list(st.mpcs) + list(st.mpcadd), st.mpcadd, has_cc, st.src, notes)
    if sid is None:
        return
    for terms, w in _expand(sid, st.mpcs, st.mpcadd, "MPC", control.where.get("MPC", st.src)):
        (g1, c1, a1), rest = terms[0], terms[1:]
        deck.constraints.append(LinearConstraintCard((g1, c1), [(g, c, -a / a1) for g, c, a in rest], w))


def _method(st, deck, control, has_cc, notes) -> None:
    sid = control.method
    if sid is None:
        if len(st.methods) == 1 and not has_cc:
            sid = next(iter(st.methods))
        elif st.methods:
            if has_cc:
                notes.append(f"EIGRL/EIGR {sorted(st.methods)} not selected by METHOD: no mode request "
                             "(give the number of modes)")
            else:
                notes.append(f"{len(st.methods)} EIGRL/EIGR cards and no case control METHOD: no mode "
                             "request (give the number of modes)")
            return
        else:
            return
    if sid not in st.methods:
        raise MeshError(f"{control.where.get('METHOD', st.src)}: METHOD = {sid}, but there is no EIGRL/EIGR {sid}")
    nd, lo, hi, _ = st.methods[sid]
    deck.frequency = nd
    if lo is not None or hi is not None:
        deck.frequency_band = (lo, hi)


# -- PARAM ------------------------------------------------------------------------------------
def _params(st, deck, control, notes) -> None:
    values: dict[str, tuple[list[str], str]] = {}
    for name, vals, w in st.params + control.params:  # case control last: it wins
        values[name] = (vals, w)
    quiet: list[str] = []
    unknown: list[str] = []
    wtmass = 1.0
    deck.mass = "lumped"
    deck.mass_origin = "Nastran's default lumped mass (no PARAM,COUPMASS)"
    for name, (vals, w) in values.items():
        v = vals[0] if vals else ""
        if name == "WTMASS":
            try:
                wtmass = float(v.replace("D", "E"))
            except ValueError:
                raise MeshError(f"{w}: PARAM,WTMASS,{v}: not a number") from None
            if not wtmass > 0:
                raise MeshError(f"{w}: PARAM,WTMASS must be > 0")
        elif name == "COUPMASS":
            try:
                cm = int(float(v)) if v not in ("YES", "NO") else (1 if v == "YES" else -1)
            except ValueError:
                raise MeshError(f"{w}: PARAM,COUPMASS,{v}: not an integer") from None
            deck.mass = "consistent" if cm > 0 else "lumped"
            deck.mass_origin = f"PARAM,COUPMASS,{v} ({w})"
        elif name in _SCALING_PARAMS:
            try:
                ok = float(v.replace("D", "E")) == 1.0
            except ValueError:
                ok = False
            if not ok:
                raise MeshError(f"{w}: PARAM,{name},{v} scales the stiffness or mass matrices; not supported")
        elif name in _QUIET_PARAMS:
            quiet.append(name)
        else:
            unknown.append(f"{name} ({w})")
    if wtmass != 1.0:
        for m in deck.materials.values():
            m.rho *= wtmass
        for s in deck.shell_sections:
            s.nsm *= wtmass
        for b in deck.beam_sections:
            b.nsm *= wtmass
        for p in deck.point_masses:
            p.mass *= wtmass
            p.inertia = p.inertia * wtmass
        for mm in deck.mass_matrices:
            mm.matrix = mm.matrix * wtmass
        notes.append(f"PARAM,WTMASS,{wtmass:g} ({values['WTMASS'][1]}): every mass x {wtmass:g} "
                     f"(frequencies x {1 / np.sqrt(wtmass):.6g})")
    notes.append(f"mass matrix: {deck.mass} ({deck.mass_origin})")
    if quiet:
        notes.append("PARAMs without effect on these normal modes, skipped: " + ", ".join(sorted(quiet)))
    if unknown:
        notes.append("PARAMs flexgage does not interpret (solver/output controls in Nastran), skipped: "
                     + ", ".join(unknown))
