"""Nastran coordinate systems: ``CORD1R/C/S`` (by three grid points) and ``CORD2R/C/S`` (by
three points in a reference system), positions (GRID ``CP``) and displacement frames (GRID
``CD``) in the basic system.

A system has an origin ``o`` and axes ``R`` (columns x, y, z in basic): A is the origin, B lies
on the z axis, C in the x-z plane; ``z = (B - A)/|B - A|``, ``y = z x (C - A)`` normalized,
``x = y x z``. Coordinates: rectangular (x, y, z); cylindrical (r, theta [deg], z); spherical
(r, theta [deg] from z, phi [deg]). The displacement frame of a point is (x, y, z), (e_r,
e_theta, e_z) or (e_r, e_theta, e_phi) at that point (MSC Nastran Quick Reference Guide,
CORD2C/CORD2S); on a cylindrical or spherical axis (r = 0) theta = 0 (and phi = 0) are used.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import MeshError

__all__ = ["CoordSystems"]


@dataclass
class _Def:
    cid: int
    kind: str  # "R", "C", "S"
    form: int  # 1: three grids; 2: three points in rid
    ref: int  # rid (form 2)
    pts: np.ndarray  # (3, 3) A, B, C (form 2) or grid ids (form 1)
    where: str


class CoordSystems:
    """The coordinate systems of a deck, resolved on demand (chains, cycle checks)."""

    def __init__(self) -> None:
        self.defs: dict[int, _Def] = {}
        self.done: dict[int, tuple[str, np.ndarray, np.ndarray]] = {0: ("R", np.zeros(3), np.eye(3))}
        self._busy: set[int] = set()
        self.grid_position = None  # callable(grid id) -> basic xyz, set by the builder

    def add(self, cid: int, kind: str, form: int, ref: int, pts, where: str) -> None:
        if cid <= 0:
            raise MeshError(f"{where}: coordinate system id must be > 0, got {cid}")
        if cid in self.defs:
            raise MeshError(f"{where}: coordinate system {cid} is defined twice")
        self.defs[cid] = _Def(cid, kind, form, ref, np.asarray(pts, float), where)

    def get(self, cid: int, where: str) -> tuple[str, np.ndarray, np.ndarray]:
        """(kind, origin, axes) of system ``cid``."""
        if cid in self.done:
            return self.done[cid]
        d = self.defs.get(cid)
        if d is None:
            raise MeshError(f"{where}: coordinate system {cid} is not defined")
        if cid in self._busy:
            raise MeshError(f"{d.where}: coordinate system {cid} is defined through itself")
        self._busy.add(cid)
        try:
            if d.form == 2:
                A, B, C = self.to_basic(d.ref, d.pts, d.where)
            else:
                if self.grid_position is None:  # pragma: no cover - set before any lookup
                    raise MeshError(f"{d.where}: grid positions are not available")
                A, B, C = (self.grid_position(int(g), d.where) for g in d.pts)
        finally:
            self._busy.discard(cid)
        z = B - A
        xz = C - A
        scale = max(np.linalg.norm(z), np.linalg.norm(xz), 1e-300)
        y = np.cross(z, xz)
        if np.linalg.norm(z) <= 1e-12 * scale or np.linalg.norm(y) <= 1e-9 * scale**2:
            raise MeshError(f"{d.where}: the points of coordinate system {cid} are coincident or collinear")
        z = z / np.linalg.norm(z)
        y = y / np.linalg.norm(y)
        x = np.cross(y, z)
        self.done[cid] = (d.kind, A, np.stack([x, y, z], axis=1))
        return self.done[cid]

    def to_basic(self, cid: int, xyz: np.ndarray, where: str) -> np.ndarray:
        """Basic coordinates of points (n, 3) given in system ``cid``."""
        xyz = np.asarray(xyz, float).reshape(-1, 3)
        if cid == 0:
            return xyz.copy()
        kind, o, R = self.get(cid, where)
        a, b, c = xyz.T
        if kind == "C":
            t = np.radians(b)
            loc = np.stack([a * np.cos(t), a * np.sin(t), c], axis=1)
        elif kind == "S":
            t, p = np.radians(b), np.radians(c)
            loc = np.stack([a * np.sin(t) * np.cos(p), a * np.sin(t) * np.sin(p), a * np.cos(t)], axis=1)
        else:
            loc = xyz
        return o + loc @ R.T

    def frames(self, cid: int, basic: np.ndarray, where: str) -> np.ndarray:
        """Displacement frames (n, 3, 3) (columns = axes in basic) of system ``cid`` at points
        ``basic`` (n, 3)."""
        basic = np.asarray(basic, float).reshape(-1, 3)
        n = len(basic)
        if cid == 0:
            return np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
        kind, o, R = self.get(cid, where)
        if kind == "R":
            return np.broadcast_to(R, (n, 3, 3)).copy()
        loc = (basic - o) @ R
        th = np.arctan2(loc[:, 1], loc[:, 0])
        ct, st = np.cos(th), np.sin(th)
        zero, one = np.zeros(n), np.ones(n)
        if kind == "C":
            er = np.stack([ct, st, zero], 1)
            et = np.stack([-st, ct, zero], 1)
            ez = np.stack([zero, zero, one], 1)
            axes = np.stack([er, et, ez], 2)
        else:
            rho = np.hypot(loc[:, 0], loc[:, 1])
            pol = np.arctan2(rho, loc[:, 2])  # theta from z
            cp, sp_ = np.cos(pol), np.sin(pol)
            er = np.stack([sp_ * ct, sp_ * st, cp], 1)
            e_t = np.stack([cp * ct, cp * st, -sp_], 1)
            e_p = np.stack([-st, ct, zero], 1)
            axes = np.stack([er, e_t, e_p], 2)
        return np.einsum("ij,njk->nik", R, axes)

    def vectors_to_basic(self, cid: int, vec: np.ndarray, at_basic: np.ndarray, where: str) -> np.ndarray:
        """Components (n, 3) along the axes of ``cid`` at points ``at_basic`` -> basic vectors."""
        F = self.frames(cid, at_basic, where)
        return np.einsum("nij,nj->ni", F, np.asarray(vec, float).reshape(-1, 3))
