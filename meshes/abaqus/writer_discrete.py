"""The discrete items of a :class:`fem.Model` as CalculiX cards (for :func:`.write_abaqus`):
point masses and rotary inertia (:func:`inertia_points`), springs, rigid bodies on ROT NODEs
or CalculiX knots, supports of rigid-body rotations."""

from __future__ import annotations

import numpy as np

from ..errors import MeshError
from .discrete import DISCRETE_UNITS
from .state import UNIT_SYSTEMS

__all__ = ["inertia_points", "KNOT_TILT_DEG", "DiscreteCards", "fmt_real"]


def fmt_real(x: float) -> str:
    """A real for a CalculiX data line: the shortest exact repr when it fits; CalculiX rejects
    fields over 20 characters, so longer numbers get 13 significant digits (<= 19 characters)."""
    text = repr(float(x))
    return text if len(text) <= 20 else f"{float(x):.12e}"


def inertia_points(mass: float, inertia: np.ndarray,
                   basis: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Six point masses that carry a rigid body's mass and rotary inertia exactly.

    CalculiX 2.20 has no rotary-inertia card. Rigidly attached point masses ``m_i`` at
    offsets ``r_i`` from the node have mass ``sum m_i``, first moment ``sum m_i r_i`` and
    inertia ``J = tr(S) I - S`` with the second moment ``S = sum m_i r_i r_i^T``, so
    ``S = tr(J)/2 I - J``. With ``S = Q diag(s) Q^T``, pairs ``m/6`` at ``+-sqrt(3 s_k/m) q_k``
    give mass ``m``, centroid at the node and ``S`` - hence ``J`` - exactly (the kinetic
    energy ``1/2 sum m_i |u + theta x r_i|^2 = 1/2 m |u|^2 + 1/2 theta^T J theta`` for
    small rotations). Realizable iff ``S >= 0``: each principal inertia at most the sum of
    the other two (true for every physical body).

    Parameters
    ----------
    mass : float
        kg, > 0.
    inertia : (3, 3) array
        kg m^2 about the node, model frame.
    basis : (3, 3) orthonormal array, optional
        Directions ``u_k`` (columns) of the pairs ``+-sqrt(3/m) S^(1/2) u_k`` (default: the
        principal axes); any basis gives the same ``S``.

    Returns
    -------
    masses : (6,) array, kg
    offsets : (6, 3) array, m

    Raises
    ------
    MeshError
        ``mass <= 0`` with a non-zero inertia, or an inertia no set of point masses has.

    Examples
    --------
    >>> J = np.diag([1.0, 2.0, 2.5]) * 1e-12
    >>> m, r = inertia_points(1e-6, J)
    >>> S = np.einsum("i,ij,ik->jk", m, r, r)
    >>> bool(np.allclose(np.trace(S) * np.eye(3) - S, J, rtol=1e-12, atol=0)), float(m.sum())
    (True, 1e-06)
    """
    J = np.asarray(inertia, dtype=float).reshape(3, 3)
    if not (np.isfinite(mass) and mass > 0):
        raise MeshError(f"rotary inertia needs a mass > 0 to be written as point masses, got {mass}")
    J = 0.5 * (J + J.T)
    S = 0.5 * np.trace(J) * np.eye(3) - J
    s, Q = np.linalg.eigh(S)
    scale = max(np.trace(J), 1e-300)
    if s.min() < -1e-12 * scale:
        raise MeshError(
            f"inertia with principal values {np.linalg.eigvalsh(J).tolist()} kg m^2 is not that "
            "of a body (a principal inertia exceeds the sum of the other two): no point masses have it")
    a = np.sqrt(np.clip(s, 0.0, None) * 3.0 / mass)
    if basis is None:
        R = Q * a  # columns a_k q_k
    else:  # any orthonormal basis u_k: r = +-sqrt(3/m) S^(1/2) u_k has the same S
        U = np.asarray(basis, dtype=float).reshape(3, 3)
        if not np.allclose(U.T @ U, np.eye(3), atol=1e-12):
            raise MeshError("inertia_points: basis must be orthonormal")
        R = (Q * a) @ Q.T @ U
    offsets = np.concatenate([R, -R], axis=1).T  # columns, then their negatives
    return np.full(6, mass / 6.0), offsets


#: Tilt (deg) of the ``*NORMAL`` that makes CalculiX generate a knot (normals within 0.5 deg
#: are merged by ccx): it only rotates the thickness direction of one solid at that node.
KNOT_TILT_DEG = 1.0


class DiscreteCards:
    """Cards of a model's point masses, springs and rigid bodies (see :func:`write_abaqus`).

    Each rigid body (grouped by master) gets a ROT NODE (new node) whose translations are the
    body's rotations and rigid-link ``*EQUATION`` s for its slaves, so a rotational spring is
    a SPRING1/SPRING2 on the ROT NODE and a support of the master's rotations is a
    ``*BOUNDARY`` on it. A rotational item on a node outside every rigid body
    gets a one-node rigid body (new REF NODE at the node). Rotary inertia: six MASS elements
    on new nodes of the body (:func:`inertia_points`).
    """

    def __init__(self, model, nid: np.ndarray, units: str, links: str = "rigid") -> None:
        self.nid = nid
        self.X = model.mesh.nodes
        self.fm, self.fk, self.fkr = DISCRETE_UNITS[units]
        self.next_id = int(nid.max()) + 1 if len(nid) else 1
        self.size = float(np.linalg.norm(np.ptp(self.X, axis=0))) if len(self.X) else 1.0
        self.size = self.size if self.size > 0 else 1.0
        self.aux_nodes: list[tuple[int, np.ndarray]] = []
        N = len(nid)
        self.master_of = np.full(N, -1, np.int64)  # node -> master node (itself for a master)
        self.bodies: dict[int, dict] = {}  # master node -> {"ref": id, "rot": id, "set": [ids]}
        for k, rb in enumerate(model.rigid_bodies):
            m = int(rb.master)
            if not 0 <= m < N:
                raise MeshError(f"write_abaqus: rigid body #{k}: master node {rb.master} does not exist")
            body = self._body(m, int(nid[m]))
            sl = np.unique(np.asarray(rb.slaves, dtype=np.int64).reshape(-1))
            sl = sl[sl != m]
            if np.any((sl < 0) | (sl >= N)):
                raise MeshError(f"write_abaqus: rigid body #{k}: slave node(s) "
                                f"{sl[(sl < 0) | (sl >= N)][:5].tolist()} do not exist")
            clash = sl[self.master_of[sl] >= 0]
            if clash.size:
                raise MeshError(f"write_abaqus: rigid body #{k}: node {int(nid[clash[0]])} already "
                                "belongs to another rigid body")
            self.master_of[sl] = m
            body["set"].extend(int(i) for i in nid[sl])
        self.pins: list[tuple[int, int]] = []  # (slave id, master id) translational ties
        if links not in ("rigid", "pin", "unchecked"):
            raise MeshError(f"write_abaqus: links must be 'rigid', 'pin' or 'unchecked', got {links!r}")
        self.knots: list[tuple[int, list[int]]] = []  # (master id, slave ids): knot links
        self.knot_nodes: set[int] = set()  # their node indices
        in_shell = np.zeros(N, bool)
        for kind in ("tri3", "quad4"):
            c = model.mesh.cells.get(kind)
            if c is not None and len(c):
                in_shell[np.asarray(c).ravel()] = True
        index = {int(i): k for k, i in enumerate(nid.tolist())}
        size = max(float(np.ptp(self.X, axis=0).max()) if N else 0.0, 1e-300)
        for m in list(self.bodies):
            idx = np.asarray([m] + [index[i] for i in self.bodies[m]["set"]])
            P = self.X[idx[in_shell[idx]]]
            if links == "unchecked" or len(P) and np.linalg.matrix_rank(P - P.mean(axis=0), tol=1e-9 * size) >= 2:
                continue
            if links == "rigid":
                if not in_shell[idx].all():
                    raise MeshError(
                        f"write_abaqus: the rigid body with master node {int(nid[m])} has its shell "
                        "nodes on one line and nodes outside the shells; CalculiX ties only the "
                        "translations of shell nodes, so the body could spin about that line. Pass "
                        "links='pin' to write such links as translational ties (pins), which the "
                        "model does not contain (a CalculiX-only approximation)")
                body = self.bodies.pop(m)
                self.aux_nodes = [a for a in self.aux_nodes if a[0] != body["rot"]]
                self.knots.append((int(nid[m]), list(dict.fromkeys(body["set"]))))
                self.knot_nodes.update(int(i) for i in idx)
                self.master_of[self.master_of == m] = -1
                continue
            body = self.bodies.pop(m)
            self.aux_nodes = [a for a in self.aux_nodes if a[0] != body["rot"]]
            self.pins += [(i, body["ref"]) for i in body["set"]]
            self.master_of[self.master_of == m] = -1
        self.pos = {int(i): x for i, x in zip(nid.tolist(), self.X)}
        self.fl = UNIT_SYSTEMS[units][0]
        self.elements: list[tuple[str, list[int], str]] = []  # (type, node ids, property line(s))
        for k, pm in enumerate(model.point_masses):
            n = int(pm.node)
            if not 0 <= n < N:
                raise MeshError(f"write_abaqus: point mass #{k}: node {pm.node} does not exist")
            J = np.asarray(pm.inertia, dtype=float)
            if not np.any(J):
                self.elements.append(("MASS", [int(nid[n])], fmt_real(pm.mass / self.fm)))
                continue
            mi, ri = self._inertia_points(k, n, float(pm.mass), J)
            body = self._rigid_at(n)
            for m_i, r_i in zip(mi, ri):
                if np.linalg.norm(r_i) <= 1e-5 * self.size:  # no lever: the mass sits on the node
                    self.elements.append(("MASS", [int(nid[n])], fmt_real(m_i / self.fm)))
                    continue
                i = self._new_node(self.X[n] + r_i)
                body["set"].append(i)
                self.elements.append(("MASS", [i], fmt_real(m_i / self.fm)))
        for k, spr in enumerate(model.springs):
            kk = np.asarray(spr.stiffness, dtype=float).reshape(-1)
            if kk.shape != (6,) or not np.all(np.isfinite(kk)) or np.any(kk < 0):
                raise MeshError(f"write_abaqus: spring #{k}: stiffness must be 6 finite values >= 0")
            ends = [spr.node_a] + ([] if spr.node_b is None else [spr.node_b])
            for e in ends:
                if not 0 <= int(e) < N:
                    raise MeshError(f"write_abaqus: spring #{k}: node {e} does not exist")
            for d in np.flatnonzero(kk):
                if d < 3:
                    pts = [(int(nid[int(e)]), d + 1) for e in ends]
                    val = kk[d] / self.fk
                else:
                    pts = [(self._rigid_at(int(e))["rot"], d - 2) for e in ends]
                    val = kk[d] / self.fkr
                if len(pts) == 1:
                    self.elements.append(("SPRING1", [pts[0][0]], f"{pts[0][1]}\n{fmt_real(val)}"))
                else:
                    self.elements.append(("SPRING2", [pts[0][0], pts[1][0]],
                                          f"{pts[0][1]}, {pts[1][1]}\n{fmt_real(val)}"))

    def _inertia_points(self, k: int, n: int, mass: float, J: np.ndarray):
        """:func:`inertia_points` with the pairs turned, if needed, so that no new node lands
        within the merge tolerance of :func:`meshes.read` of an existing node (a box-shaped
        body's principal offsets end exactly on its faces, where the sheet nodes are)."""
        from scipy.spatial import cKDTree

        tree = cKDTree(np.vstack([self.X] + [x[None] for _, x in self.aux_nodes]))
        tol = 1e-4 * self.size
        axis = np.array([1.0, 2.0, 3.0]) / np.sqrt(14.0)
        K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        for t in range(12):
            ang = 0.37 * t  # Rodrigues rotations about a generic axis; t = 0: principal axes
            U = None if t == 0 else np.eye(3) + np.sin(ang) * K + (1 - np.cos(ang)) * K @ K
            try:
                mi, ri = inertia_points(mass, J, U)
            except MeshError as exc:
                raise MeshError(f"write_abaqus: point mass #{k} at node {int(self.nid[n])}: {exc}") from None
            pts = self.X[n] + ri[np.linalg.norm(ri, axis=1) > 1e-5 * self.size]
            if not len(pts) or np.all(tree.query(pts)[0] > tol):
                return mi, ri
        raise MeshError(f"write_abaqus: point mass #{k} at node {int(self.nid[n])}: no placement of "
                        "its inertia masses clear of the existing nodes")

    def _new_node(self, x: np.ndarray) -> int:
        i = self.next_id
        self.next_id += 1
        self.aux_nodes.append((i, np.asarray(x, dtype=float)))
        if hasattr(self, "pos"):
            self.pos[i] = np.asarray(x, dtype=float)
        return i

    def _body(self, m: int, ref: int) -> dict:
        if m not in self.bodies:
            # the ROT NODE's position plays no role; one model size above the master keeps it
            # clear of the merge tolerance of meshes.read
            lift = np.array([0.0, 0.0, self.size])
            self.bodies[m] = {"ref": ref, "rot": self._new_node(self.X[m] + lift), "set": []}
            self.master_of[m] = m
        return self.bodies[m]

    def _rigid_at(self, n: int) -> dict:
        """The rigid body that node ``n`` moves with (a new one-node body if none)."""
        m = int(self.master_of[n])
        if m >= 0:
            return self.bodies[m]
        if n in self.knot_nodes:
            raise MeshError(f"write_abaqus: node {int(self.nid[n])} is on a rigid link written with "
                            "CalculiX knots, which carry no rotary inertia or rotational spring here")
        body = self._body(n, self._new_node(self.X[n]))  # new REF NODE at the node
        body["set"].append(int(self.nid[n]))
        return body

    def element_lines(self, first: int) -> list[str]:
        out: list[str] = []
        for k, (typ, nodes, _) in enumerate(self.elements):
            out += [f"*ELEMENT, TYPE={typ}, ELSET=D_{typ}_{k + 1}", ", ".join(map(str, [first + k, *nodes]))]
        return out

    def property_lines(self) -> list[str]:
        out: list[str] = []
        for k, (typ, _, prop) in enumerate(self.elements):
            card = "MASS" if typ == "MASS" else "SPRING"
            out += [f"*{card}, ELSET=D_{typ}_{k + 1}", *prop.split("\n")]
        eq: list[str] = []
        for body in self.bodies.values():
            ref, rot = body["ref"], body["rot"]
            for i in dict.fromkeys(body["set"]):
                if i == ref:
                    continue
                r = (self.pos[i] - self.pos[ref]) / self.fl
                # u_s - u_ref - theta x r = 0, theta = ROT NODE translations (linearized rigid body)
                for d, (j1, c1), (j2, c2) in ((1, (2, -r[2]), (3, r[1])), (2, (3, -r[0]), (1, r[2])),
                                              (3, (1, -r[1]), (2, r[0]))):
                    eq += ["4", f"{i}, {d}, 1.0, {ref}, {d}, -1.0", f"{rot}, {j1}, {fmt_real(c1)}, {rot}, {j2}, {fmt_real(c2)}"]
        for m_, slaves in self.knots:
            for i in slaves:
                r = (self.pos[i] - self.pos[m_]) / self.fl
                # u_s - u_m - theta_m x r = 0 and theta_s = theta_m on the knots' rotations
                for d, (j1, c1), (j2, c2) in ((1, (5, -r[2]), (6, r[1])), (2, (6, -r[0]), (4, r[2])),
                                              (3, (4, -r[1]), (5, r[0]))):
                    eq += ["4", f"{i}, {d}, 1.0, {m_}, {d}, -1.0", f"{m_}, {j1}, {fmt_real(c1)}, {m_}, {j2}, {fmt_real(c2)}"]
                eq += [x for d in (4, 5, 6) for x in ("2", f"{i}, {d}, 1.0, {m_}, {d}, -1.0")]
        for s_, m_ in self.pins:
            eq += [x for d in (1, 2, 3) for x in ("2", f"{s_}, {d}, 1.0, {m_}, {d}, -1.0")]
        if eq:
            out += ["*EQUATION", *eq]
        return out

    def normal_lines(self, mesh, eid: dict[str, np.ndarray]) -> list[str]:
        """``*NORMAL`` tilting one element's normal by ``KNOT_TILT_DEG`` at every knot-link node,
        which makes CalculiX expand the node twice and hence generate a knot (a node with
        rotations: the expanded nodes follow it rigidly)."""
        if not self.knot_nodes:
            return []
        out = ["*NORMAL"]
        for n in sorted(self.knot_nodes):
            for kind in ("quad4", "tri3"):
                conn = mesh.cells.get(kind)
                if conn is None or not len(conn):
                    continue
                rows = np.flatnonzero((conn == n).any(axis=1))
                if rows.size:
                    break
            row = int(rows[0])
            c = conn[row]
            P = self.X[c]
            nrm = np.cross(P[2] - P[0], P[-1] - P[1]) if kind == "quad4" else np.cross(P[1] - P[0], P[2] - P[0])
            nrm /= np.linalg.norm(nrm)
            t = P[1] - P[0]
            t -= (t @ nrm) * nrm
            t /= np.linalg.norm(t)
            a = np.radians(KNOT_TILT_DEG)
            v = np.cos(a) * nrm + np.sin(a) * t
            out.append(f"{int(eid[kind][row])}, {int(self.nid[n])}, {fmt_real(v[0])}, {fmt_real(v[1])}, {fmt_real(v[2])}")
        return out

    def split_supports(self, supports):
        """Supports without the rigid-body masters' rotations, and the ``*BOUNDARY`` lines
        that fix those rotations on the ROT NODEs."""
        out, bnd = [], []
        for nodes, dofs in supports:
            nodes = np.asarray(nodes, dtype=np.int64)
            rot = sorted(d for d in set(int(x) for x in dofs) if d >= 3)
            sl = nodes[(self.master_of[nodes] >= 0) & (self.master_of[nodes] != nodes)]
            if sl.size:
                raise MeshError(f"write_abaqus: support on node {int(self.nid[sl[0]])}, a rigid-body "
                                "slave; support the master instead")
            is_master = self.master_of[nodes] == nodes
            if rot and np.any(is_master):
                for m in nodes[is_master]:
                    body = self.bodies[int(m)]
                    bnd.append(f"{body['rot']}, {rot[0] - 2}, {rot[-1] - 2}" if rot == list(range(rot[0], rot[-1] + 1))
                               else "\n".join(f"{body['rot']}, {d - 2}, {d - 2}" for d in rot))
                    tr = sorted(d for d in set(int(x) for x in dofs) if d < 3)
                    if tr:
                        out.append((np.array([m]), tuple(tr)))
                out.append((nodes[~is_master], tuple(dofs)))
            else:
                out.append((nodes, tuple(dofs)))
        return out, [ln for b in bnd for ln in b.split("\n")]
