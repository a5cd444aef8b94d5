"""The gmsh geometry and mesh of the parametric suspension (:func:`build_mesh`): the base
plate, hinge with window, tapered load beam with formed rails, and the welded gimbal flexure
with its tongue, built with OpenCASCADE in millimetres and meshed into tri3/quad4 shells with
the node sets the model needs (clamp, dimple contact points, weld spots). Frame and
conventions: :mod:`meshes.suspension`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .mesh import Mesh
from .suspension_parameters import SuspensionParameters, _err, _weld_points, _width_at

__all__ = ["REGIONS", "build_mesh"]

#: Shell regions of the suspension mesh.
REGIONS: tuple[str, ...] = ("baseplate", "hinge", "loadbeam", "rails", "flexure", "tongue")


def build_mesh(p: SuspensionParameters) -> tuple[Mesh, dict[str, Any]]:
    import gmsh

    mm = 1e3  # geometry is built in millimetres (better conditioned for OCC tolerances)
    own = not gmsh.isInitialized()
    if own:
        from .gmsh_init import initialize

        initialize(gmsh)  # keeps the signal handlers
    gmsh.option.setNumber("General.Terminal", 0)
    name = f"flexgage_suspension_{id(p)}"
    gmsh.model.add(name)
    try:
        return _gmsh_geometry(gmsh, p, mm)
    finally:
        gmsh.model.remove()
        if own:
            gmsh.finalize()


def _gmsh_geometry(gmsh: Any, p: SuspensionParameters, mm: float) -> tuple[Mesh, dict[str, Any]]:
    occ = gmsh.model.occ
    P = {k: v * mm for k, v in p.to_dict().items() if k not in ("youngs_modulus", "poisson_ratio",
                                                                  "density", "slider_density",
                                                                  "dimple_stiffness",
                                                                  "air_bearing_vertical",
                                                                  "air_bearing_pitch",
                                                                  "air_bearing_roll",
                                                                  "mesh_refinement")}
    xd = P["dimple_x"]
    x_bp1 = P["baseplate_front"]
    x0 = x_bp1 + P["hinge_length"]
    x_tip = xd + P["loadbeam_tip_overhang"]
    x_rs = x0 + P["rail_start_offset"]
    x_re = xd - P["rail_end_gap"]
    zf = -P["dimple_height"]

    def w(x: float) -> float:
        return _width_at(p, x / mm) * mm

    # base plate with the clamped boss land
    bp = occ.addRectangle(-P["baseplate_rear"], -P["baseplate_width"] / 2, 0,
                          P["baseplate_rear"] + x_bp1, P["baseplate_width"])
    boss = occ.addDisk(0, 0, 0, P["boss_radius"], P["boss_radius"])
    # hinge with window
    hw = P["hinge_width"]
    hinge = occ.addRectangle(x_bp1, -hw / 2, 0, P["hinge_length"], hw)
    wx0 = x_bp1 + (P["hinge_length"] - P["window_length"]) / 2
    window = occ.addRectangle(wx0, -P["window_width"] / 2, 0, P["window_length"], P["window_width"])
    hinge_cut, _ = occ.cut([(2, hinge)], [(2, window)])
    # tapered load beam, outline split where the rails start and end
    xs = [x0, x_rs, x_re, x_tip]
    lower = [occ.addPoint(x, -w(x) / 2, 0) for x in xs]
    upper = [occ.addPoint(x, w(x) / 2, 0) for x in xs]
    ring = lower + upper[::-1]
    lines = [occ.addLine(ring[i], ring[(i + 1) % len(ring)]) for i in range(len(ring))]
    loop = occ.addCurveLoop(lines)
    lb = occ.addPlaneSurface([loop])
    rail_base = [lines[1], lines[5]]
    rails = []
    for ln in rail_base:
        out = occ.extrude([(1, ln)], 0, 0, P["rail_height"])
        rails += [t for (d, t) in out if d == 2]
    # flexure (z = -dimple_height): frame with opening, and the tongue
    fw = P["flexure_width"]
    x_open0 = xd - P["opening_rear"]
    x_open1 = xd + P["gimbal_front"]
    x_f0 = x_open0 - P["flexure_body_length"]
    x_f1 = x_open1 + P["crossbar_width"]
    outer = occ.addRectangle(x_f0, -fw / 2, zf, x_f1 - x_f0, fw)
    inner_w = fw - 2 * P["outrigger_width"]
    opening = occ.addRectangle(x_open0, -inner_w / 2, zf, x_open1 - x_open0, inner_w)
    frame, _ = occ.cut([(2, outer)], [(2, opening)])
    tw = P["tongue_width"]
    tongue = occ.addRectangle(x_open1 - P["tongue_length"], -tw / 2, zf, P["tongue_length"], tw)

    sheet_in = [(2, bp), (2, boss)] + hinge_cut + [(2, lb)] + [(2, r) for r in rails]
    flex_in = frame + [(2, tongue)]
    out, out_map = occ.fragment(sheet_in + flex_in, [])
    occ.synchronize()

    def children(dimtags: list[tuple[int, int]]) -> set[int]:
        tags: set[int] = set()
        for dt in dimtags:
            tags |= {t for (d, t) in out_map[(sheet_in + flex_in).index(dt)] if d == 2}
        return tags

    s_boss = children([(2, boss)])
    s_bp = children([(2, bp)]) | s_boss
    s_bp_only = s_bp - s_boss
    s_hinge = children(hinge_cut)
    s_lb = children([(2, lb)])
    s_rails = children([(2, r) for r in rails])
    s_tongue = children([(2, tongue)])
    s_flex = children(frame) - s_tongue
    region_surfs = {
        "baseplate": s_bp_only | s_boss,
        "hinge": s_hinge - s_bp,
        "loadbeam": s_lb - s_hinge - s_bp,
        "rails": s_rails,
        "flexure": s_flex,
        "tongue": s_tongue,
    }

    # points to embed: dimple (load beam and tongue), welds (load beam and flexure)
    def embed(x: float, y: float, z: float, surfs: set[int]) -> int:
        pt = occ.addPoint(x, y, z)
        occ.synchronize()
        host = None
        for s in surfs:
            xmin, ymin, zmin, xmax, ymax, zmax = gmsh.model.getBoundingBox(2, s)
            if xmin - 1e-9 <= x <= xmax + 1e-9 and ymin - 1e-9 <= y <= ymax + 1e-9 and abs(z - zmin) < 1e-6:
                if gmsh.model.isInside(2, s, [x, y, z]):
                    host = s
                    break
        if host is None:
            raise _err("dimple_x", f"internal point ({x:g}, {y:g}, {z:g}) mm lies on no surface")
        gmsh.model.mesh.embed(0, [pt], 2, host)
        return pt

    dimple_lb = embed(xd, 0.0, 0.0, region_surfs["loadbeam"])
    dimple_tg = embed(xd, 0.0, zf, region_surfs["tongue"])
    welds = []
    for xw, yw in _weld_points(p):
        a = embed(xw * mm, yw * mm, 0.0, region_surfs["loadbeam"])
        b = embed(xw * mm, yw * mm, zf, region_surfs["flexure"])
        welds.append((a, b))

    # element sizes per surface boundary point: coarse first, fine regions override
    r = p.mesh_refinement
    h = P["element_size"] / r
    h_hinge = P["hinge_element_size"] / r
    h_flex = P["flexure_element_size"] / r
    gmsh.option.setNumber("Mesh.MeshSizeMax", h)
    gmsh.option.setNumber("Mesh.MeshSizeMin", 0.2 * min(h_hinge, h_flex))
    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 1)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 1)
    gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)

    def pts(surfs: set[int]) -> list[tuple[int, int]]:
        return gmsh.model.getBoundary([(2, s) for s in surfs], combined=False, oriented=False,
                                      recursive=True)

    gmsh.model.mesh.setSize(gmsh.model.getEntities(0), h)
    gmsh.model.mesh.setSize(pts(region_surfs["rails"]), min(h, P["rail_height"] / (2 * r)))
    gmsh.model.mesh.setSize(pts(region_surfs["hinge"]), h_hinge)
    flex_pts = pts(region_surfs["flexure"] | region_surfs["tongue"])
    gmsh.model.mesh.setSize(flex_pts, h_flex)
    gmsh.model.mesh.setSize([(0, dimple_tg)] + [(0, b) for _, b in welds], h_flex)
    gmsh.model.mesh.setSize([(0, dimple_lb)] + [(0, a) for a, _ in welds], min(h, 2 * h_flex))
    gmsh.option.setNumber("Mesh.Algorithm", 8)
    gmsh.option.setNumber("Mesh.RecombineAll", 1)
    gmsh.option.setNumber("Mesh.RecombinationAlgorithm", 1)
    gmsh.option.setNumber("Mesh.Smoothing", 5)
    gmsh.option.setNumber("General.NumThreads", 1)
    gmsh.option.setNumber("Mesh.RandomSeed", 1)
    gmsh.model.mesh.generate(2)

    # ---- extract ----------------------------------------------------------------------------
    tags, coords, _ = gmsh.model.mesh.getNodes()
    coords = coords.reshape(-1, 3) / mm
    index = np.full(int(tags.max()) + 1, -1, dtype=np.int64)
    index[tags] = np.arange(len(tags))
    cells: dict[str, list[np.ndarray]] = {"tri3": [], "quad4": []}
    region_rows: dict[str, dict[str, list[np.ndarray]]] = {k: {"tri3": [], "quad4": []} for k in REGIONS}
    counts = {"tri3": 0, "quad4": 0}
    for reg in REGIONS:
        for s in sorted(region_surfs[reg]):
            etypes, _, enodes = gmsh.model.mesh.getElements(2, s)
            for et, en in zip(etypes, enodes):
                kind = {2: "tri3", 3: "quad4"}.get(int(et))
                if kind is None:
                    raise _err("element_size", f"gmsh produced unexpected element type {et}")
                conn = index[np.asarray(en, dtype=np.int64).reshape(-1, 3 if kind == "tri3" else 4)]
                cells[kind].append(conn)
                region_rows[reg][kind].append(np.arange(counts[kind], counts[kind] + len(conn)))
                counts[kind] += len(conn)

    def node_of(pt: int) -> int:
        t, _, _ = gmsh.model.mesh.getNodes(0, pt)
        return int(index[int(t[0])])

    clamp = set()
    for s in s_boss:
        t, _, _ = gmsh.model.mesh.getNodes(2, s, includeBoundary=True)
        clamp |= set(index[t.astype(np.int64)].tolist())
    extra = {
        "dimple_loadbeam": node_of(dimple_lb),
        "dimple_tongue": node_of(dimple_tg),
        "welds": [(node_of(a), node_of(b)) for a, b in welds],
        "clamp": np.array(sorted(clamp), dtype=np.int64),
    }
    conn_all = {k: (np.vstack(v) if v else np.zeros((0, 3 if k == "tri3" else 4), np.int64)) for k, v in cells.items()}
    regions = {
        reg: {k: np.concatenate(v) for k, v in rows.items() if v} for reg, rows in region_rows.items()
    }
    return _compact(coords, conn_all, regions, extra)


def _compact(coords, conn_all, regions, extra):
    used = np.zeros(len(coords), bool)
    for c in conn_all.values():
        used[c.ravel()] = True
    new = np.cumsum(used) - 1
    coords = coords[used]
    conn_all = {k: new[c] for k, c in conn_all.items()}
    extra = dict(extra)
    extra["dimple_loadbeam"] = int(new[extra["dimple_loadbeam"]])
    extra["dimple_tongue"] = int(new[extra["dimple_tongue"]])
    extra["welds"] = [(int(new[a]), int(new[b])) for a, b in extra["welds"]]
    extra["clamp"] = new[extra["clamp"]]
    # orient normals: flat cells +z; rails inwards (consistent with the fold: a sheet with
    # normal +z whose edge is folded up to +z has its normal pointing to the centre line)
    for kind, conn in conn_all.items():
        x = coords[conn]
        n = np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0])
        c = x.mean(axis=1)
        flat = np.abs(n[:, 2]) > 0.5 * np.linalg.norm(n, axis=1)
        want = np.where(flat, np.sign(n[:, 2]), -np.sign(n[:, 1]) * np.sign(c[:, 1]))
        flip = want < 0
        conn[flip] = conn[flip][:, ::-1]
    mesh = Mesh(nodes=coords, cells=conn_all, regions=regions, source="suspension()")
    nt = len(conn_all["tri3"])
    mesh.cell_ids = {"tri3": np.arange(1, nt + 1), "quad4": np.arange(nt + 1, nt + 1 + len(conn_all["quad4"]))}
    return mesh, extra
