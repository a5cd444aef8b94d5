"""Modal analysis of a :class:`Model` and its :class:`ModalData` (docs/architecture.md "Modal data").

``modal_analysis(model, n=..., f_max=...)`` assembles the model (:func:`fem.assemble`),
solves the modes (:func:`fem.modal.solve_modes`), attaches modal damping, and
:meth:`ModalAnalysis.to_modal_data` builds the arrays placement and synthesis use.

Conventions of the input gains (all per unit mass-normalized modal coordinate ``q_i``,
whose equation is ``q_i'' + 2 zeta_i omega_i q_i' + omega_i^2 q_i = b_i u``):

* ``offtrack[i]``: y displacement of the head point (rigidly attached to ``head_node``:
  ``u_head = u + theta x r``, ``r = head_point - x_head_node``) in mode ``i``, m. With a VCM
  input it is the displacement *relative to the rotating base*; the total off-track is
  ``psi (x_head - x_pivot) + sum_i offtrack_i q_i`` for a base rotation ``psi``.
* ``vcm_gain[i] = b_i = -phi_i^T M r`` (kg^1/2 m per rad/s^2): the modal force per unit
  base angular acceleration ``psi''`` about the z axis through ``pivot``. ``r`` is the
  influence vector of a unit base rotation (rigid rotation field ``ez x (x - pivot)``,
  ``theta_z = 1``, when every support belongs to the base; otherwise the quasi-static
  field ``r_f = -K_ff^-1 K_fb r_b`` with the other supports held). ``M`` is the consistent
  mass including the coupling to the moving support DOFs. A positive ``psi''`` (counter-
  clockwise seen from +z) accelerates the base to +y at the head side, so the inertial
  modal force on a mode whose head moves +y is negative.
* ``disturbance_gain[i, j] = phi_i^T F_j`` (kg^-1/2, i.e. N per unit pattern amplitude per
  unit modal mass): a lateral (y) force of 1 N at the head point (``head_lateral_force``,
  added whenever a head point is defined) and the patterns passed in ``disturbances``
  (:class:`Pressure` of 1 Pa normal to the sheet on a region, :class:`PointForce`).
"""

from __future__ import annotations

import hashlib
import os
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse.linalg as spla

from .assembly import System, assemble, full_matrices
from .conditioning import check_conditioning, check_materials, check_thickness
from .damping import modal_damping
from .errors import FemError
from .facets import merge_facets
from .modal import ModalResult, solve_modes
from .modal_data import ModalData
from .model import Model
from .resources import DEFAULT_MODES_ESTIMATE, modal_bytes, require_memory
from .strain import shell_geometry, surface_strain

__all__ = ["ModalAnalysis", "PointForce", "Pressure", "modal_analysis"]


@dataclass(frozen=True)
class Pressure:
    """Uniform pressure (1 Pa, along the top normal) on the shell elements of ``region``."""

    region: str


@dataclass(frozen=True)
class PointForce:
    """Unit force along ``direction`` at ``point`` (m), rigidly attached to ``node``
    (None: the head node and head point of the model)."""

    direction: tuple[float, float, float] = (0.0, 1.0, 0.0)
    node: int | None = None
    point: tuple[float, float, float] | None = None


@dataclass
class ModalAnalysis:
    """Result of :func:`modal_analysis`.

    Attributes
    ----------
    model : Model
    system : System
        The assembled reduced system.
    modes : ModalResult
        All computed modes (rigid-body modes included), reduced DOFs.
    zeta : (m,) float
        Damping ratio of every computed mode (0 for rigid-body modes).
    timings : dict
        ``assembly``, ``eigen`` (solve_modes total) and its phases, seconds.
    """

    model: Model
    system: System
    modes: ModalResult
    zeta: np.ndarray
    disturbances: dict[str, Any] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def frequencies_hz(self) -> np.ndarray:
        return self.modes.frequencies_hz

    @property
    def n_rigid(self) -> int:
        return self.modes.n_rigid

    @property
    def flexible(self) -> np.ndarray:
        """Indices of the flexible (non-rigid) modes."""
        return np.flatnonzero(np.abs(self.modes.eigenvalues) >= self.modes.rigid_threshold)

    def nodal_shapes(self, index: np.ndarray | None = None) -> np.ndarray:
        """(N, 6, m) nodal displacements/rotations of the selected modes (default: all)."""
        phi = self.modes.shapes if index is None else self.modes.shapes[:, index]
        return self.system.expand(phi)

    # -- gains ----------------------------------------------------------------------------
    def _point_gain(self, U: np.ndarray, node: int, point: np.ndarray, direction: np.ndarray) -> np.ndarray:
        """Displacement along ``direction`` of ``point`` rigidly attached to ``node``: (m,)."""
        r = np.asarray(point, float) - self.model.mesh.nodes[node]
        u = U[node, :3, :] + np.cross(U[node, 3:, :].T, r).T
        return direction @ u

    def _head(self) -> tuple[int, np.ndarray] | None:
        m = self.model
        if m.head_point is None:
            return None
        if m.head_node is None:
            raise FemError("model.head_point is set but model.head_node is not")
        node = int(m.head_node)
        if not 0 <= node < m.mesh.n_nodes:
            raise FemError(f"model.head_node {node} is not a node index (0..{m.mesh.n_nodes - 1})")
        return node, np.asarray(m.head_point, float).reshape(3)

    def _load(self, pattern) -> np.ndarray:
        """Full nodal load (N, 6) of a disturbance pattern."""
        model = self.model
        N = model.mesh.n_nodes
        F = np.zeros((N, 6))
        if isinstance(pattern, Pressure):
            idx = model.mesh.shell_region_index(pattern.region) if pattern.region in model.mesh.regions else None
            if idx is None or idx.size == 0:
                raise FemError(f"disturbance Pressure: region {pattern.region!r} has no shell elements")
            geo = shell_geometry(model)
            conn, kind, _ = model.mesh.shell_cells()
            # area share per corner (exact consistent load for triangles and parallelograms)
            for nn in (3, 4):
                sel = idx[kind[idx] == nn]
                if sel.size:
                    f = (geo.areas[sel] / nn)[:, None] * geo.normals[sel]  # (e, 3)
                    for c in range(nn):
                        np.add.at(F[:, :3], conn[sel, c], f)
            return F
        if isinstance(pattern, PointForce):
            if pattern.node is None:
                head = self._head()
                if head is None:
                    raise FemError("disturbance PointForce without node needs model.head_point")
                node, point = head
            else:
                node = int(pattern.node)
                point = model.mesh.nodes[node] if pattern.point is None else np.asarray(pattern.point, float)
            d = np.asarray(pattern.direction, float)
            r = point - model.mesh.nodes[node]
            F[node, :3] += d
            F[node, 3:] += np.cross(r, d)
            return F
        raise FemError(f"unknown disturbance pattern {pattern!r}; use Pressure or PointForce")

    def _vcm_gain(self, phi: np.ndarray) -> np.ndarray | None:
        model = self.model
        if model.pivot is None:
            return None
        if not model.supports:
            raise FemError("model.pivot is set but the model has no supports (no base to rotate)")
        p = np.asarray(model.pivot, float).reshape(3)
        X = model.mesh.nodes
        N = len(X)
        rfull = np.zeros((N, 6))
        rfull[:, 0] = -(X[:, 1] - p[1])
        rfull[:, 1] = X[:, 0] - p[0]
        rfull[:, 5] = 1.0
        # the unreduced matrices of the assembly (a second assembly cost 0.26 s CPU on the
        # bundled suspension), else assembled here
        Kf, Mf = self.system.full if self.system.full is not None else full_matrices(model)[:2]
        sup = np.zeros(6 * N, bool)
        for s in model.supports:
            nodes = np.asarray(s.nodes, dtype=np.int64)
            sup[(6 * nodes[:, None] + np.asarray(s.dofs)[None, :]).ravel()] = True
        base = sup.copy()
        if model.base_nodes is not None:
            bn = np.zeros(N, bool)
            bn[np.asarray(model.base_nodes, dtype=np.int64)] = True
            base &= np.repeat(bn, 6)
        T = self.system.T
        r = rfull.reshape(-1)
        if np.array_equal(base, sup):
            rtot = r  # rigid rotation of everything
        else:
            rb = np.where(base, r, 0.0)
            rhs = -(T.T @ (Kf @ rb))
            try:
                rq = spla.splu(self.system.K.tocsc()).solve(rhs)
            except RuntimeError:
                raise FemError("vcm_gain: the model is not fully supported by its base and "
                               "other supports (singular stiffness)") from None
            rtot = T @ rq + rb
        return -(phi.T @ (T.T @ (Mf @ rtot)))

    # -- ModalData ----------------------------------------------------------------------------
    def to_modal_data(self, source: str | None = None, at: str = "centroid") -> ModalData:
        """Flexible modes as :class:`ModalData` (docs/architecture.md "Modal data"; gains as in the module doc)."""
        idx = self.flexible
        if idx.size == 0:
            raise FemError("to_modal_data: no flexible modes were computed (only rigid-body modes)")
        phi = self.modes.shapes[:, idx]
        U = self.system.expand(phi)  # (N, 6, m)
        top, bot = surface_strain(self.model, U, at=at)
        geo = shell_geometry(self.model)
        kinds = self.model.mesh.shell_cells()[1]  # facets of a split element share id and kind
        if len(np.unique(np.asarray(geo.ids, np.int64) * 16 + kinds)) != len(geo.ids):
            if at != "centroid":
                raise FemError("to_modal_data: elements split into facets report centroid strains only")
            top, bot, geo = merge_facets(top, bot, geo, kinds)
        offtrack = None
        head = self._head()
        names: list[str] = []
        cols: list[np.ndarray] = []
        if head is not None:
            node, point = head
            offtrack = self._point_gain(U, node, point, np.array([0.0, 1.0, 0.0]))
            names.append("head_lateral_force")
            cols.append(offtrack.copy())  # reciprocity: phi^T F = y displacement at the head
        for name, pat in self.disturbances.items():
            F = self._load(pat)
            names.append(name)
            cols.append(phi.T @ self.system.reduce_load(F))
        vcm = self._vcm_gain(phi)
        src = source or self.model.mesh.source
        meta: dict[str, Any] = {
            "units": "SI",
            "source": src,
            "n_rigid": int(self.n_rigid),
            "n_dof": int(self.system.n_free),
            "frequencies_hz_all": self.frequencies_hz.tolist(),
            "sturm_check": self.modes.sturm.as_dict() if self.modes.sturm else None,
            "vcm_gain_convention": "b_i = -phi_i^T M r, modal force per rad/s^2 of base rotation "
                                   "about +z through the pivot; offtrack relative to the base",
            "disturbance_units": "modal force per 1 N (forces) or 1 Pa (pressures)",
        }
        if src and os.path.isfile(src):
            h = hashlib.sha256()
            with open(src, "rb") as f:
                for chunk in iter(lambda: f.read(1 << 20), b""):
                    h.update(chunk)
            meta["source_sha256"] = h.hexdigest()
        if head is not None:
            meta["head_point"] = head[1].tolist()
            meta["head_node"] = int(head[0])
        if self.model.pivot is not None:
            meta["pivot"] = np.asarray(self.model.pivot, float).tolist()
        return ModalData(
            omega=self.modes.omega[idx],
            zeta=self.zeta[idx],
            strain_top=top,
            strain_bottom=bot,
            element_centroid=geo.centroids,
            element_area=geo.areas,
            element_region=geo.regions,
            element_id=geo.ids,
            element_normal=geo.normals,
            offtrack=offtrack,
            vcm_gain=vcm,
            disturbance_gain=np.column_stack(cols) if cols else None,
            disturbance_names=names,
            meta=meta,
        )


def _dof_nodes(T) -> np.ndarray:
    """Node of every reduced DOF (the row of its unit entry in ``T``), for the ordering."""
    Tc = T.tocsc()
    n = Tc.shape[1]
    cols = np.repeat(np.arange(n), np.diff(Tc.indptr))
    best = np.full(n, np.iinfo(np.int64).max)
    unit = Tc.data == 1.0
    np.minimum.at(best, cols[unit], Tc.indices[unit])
    missing = best == np.iinfo(np.int64).max
    if missing.any():
        np.minimum.at(best, cols, Tc.indices)
    return best // 6


def modal_analysis(model: Model, n: int | None = None, f_max: float | None = None,
                   damping=0.0, disturbances: dict[str, Any] | None = None,
                   **solver_options) -> ModalAnalysis:
    """Assemble ``model`` and compute its lowest modes.

    Parameters
    ----------
    model : Model
    n, f_max : mode count (rigid-body modes included) and/or band limit (Hz), as in
        :func:`fem.modal.solve_modes`.
    damping : float | Rayleigh | DampingTable | (n_flexible,) array
        Modal damping of the flexible modes (:func:`fem.damping.modal_damping`).
    disturbances : dict name -> Pressure | PointForce, optional
        Extra disturbance patterns for :meth:`ModalAnalysis.to_modal_data`.
    **solver_options : passed to :func:`fem.modal.solve_modes` (sigma, dense_below, check, ...)

    Returns
    -------
    ModalAnalysis
    """
    t0 = time.perf_counter()
    n_dof = 6 * model.mesh.n_nodes
    require_memory(modal_bytes(n_dof, n or DEFAULT_MODES_ESTIMATE),
                   f"the modal analysis of {model.mesh.n_nodes:,} nodes ({n_dof:,} DOFs)",
                   "use a coarser mesh (larger element sizes)")
    check_materials(model)  # rho = 1e-300: named, not a singular solve (any unit system)
    check_thickness(model)  # a thickness in mm given in m: named, not a solid block solved
    check_conditioning(model)  # a 1 nm hinge: refused with the reason, not minutes of solve
    system = assemble(model, keep_full=model.pivot is not None)  # the VCM gain needs them
    t1 = time.perf_counter()
    solver_options.setdefault("dof_groups", _dof_nodes(system.T))
    modes = solve_modes(system.K, system.M, n=n, f_max=f_max, **solver_options)
    t2 = time.perf_counter()
    zeta = np.zeros(modes.n_modes)
    flex = np.abs(modes.eigenvalues) >= modes.rigid_threshold
    zeta[flex] = modal_damping(modes.omega[flex], damping)
    dist = dict(disturbances or {})
    for name, pat in dist.items():
        if not isinstance(pat, (Pressure, PointForce)):
            raise FemError(f"disturbance {name!r}: expected Pressure or PointForce, got {type(pat).__name__}")
        if isinstance(pat, Pressure) and pat.region not in model.mesh.regions:
            raise FemError(f"disturbance {name!r}: no region {pat.region!r}; regions are "
                           f"{sorted(model.mesh.regions)}")
    timings = {"assembly": t1 - t0, "eigen": t2 - t1, **{f"eigen_{k}": v for k, v in modes.timings.items()}}
    return ModalAnalysis(model=model, system=system, modes=modes, zeta=zeta,
                         disturbances=dist, timings=timings)

