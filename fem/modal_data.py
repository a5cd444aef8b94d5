"""``ModalData``: the contract between ``fem`` and ``placement``/``synthesis`` (docs/architecture.md).

Saved as ``modal.npz`` (arrays only, no pickles) plus a JSON sidecar ``modal.json`` with
units, source file hash, frame, head and pivot points and disturbance names.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ModalDataError
from .files import atomic_write
from .mohr import gage_strain

__all__ = ["ModalData", "load_modal", "save_modal"]

_FRAME = (
    "x along the suspension from base plate to slider, y lateral (off-track), "
    "z normal to the sheet away from the disk"
)


#: Plausible range of structural natural frequencies, Hz: outside it the data is in other
#: units or numerically meaningless (omega**4 of 1e75 rad/s already overflows).
F_MIN_HZ = 1e-6
F_MAX_HZ = 1e9


def _numeric(name: str, value: Any, integer: bool = False) -> np.ndarray:
    """``value`` as a float (or integer) array, or a ``ModalDataError`` naming ``name``.

    Strings, objects, booleans and complex numbers are refused (a ``.npz`` written by
    another tool with string-typed frequencies must not be parsed silently).
    """
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise ModalDataError(f"ModalData: {name} is not an array ({exc})") from None
    if arr.dtype.kind == "O":
        try:
            arr = np.asarray(arr.tolist(), dtype=float)
        except (TypeError, ValueError):
            raise ModalDataError(f"ModalData: {name} holds non-numbers") from None
    kinds = "iu" if integer else "iuf"
    if arr.dtype.kind == "f" and integer and np.all(np.isfinite(arr)) and np.all(arr == np.round(arr)):
        return arr.astype(np.int64)
    if arr.dtype.kind not in kinds:
        want = "integers" if integer else "real numbers"
        raise ModalDataError(f"ModalData: {name} has dtype {arr.dtype}, expected {want}")
    return arr if integer else arr.astype(float)


@dataclass
class ModalData:
    """Modal data of a flexible structure (SI units).

    Attributes
    ----------
    omega : (n,) float
        Natural frequencies of the flexible modes, rad/s, ascending.
    zeta : (n,) float
        Modal damping ratios.
    strain_top, strain_bottom : (n, E, 3) float
        Surface strains (eps_x, eps_y, gamma_xy) per unit mass-normalized modal coordinate,
        in the element sheet frame aligned with the model axes (docs/architecture.md).
    element_centroid : (E, 3) float
        Element centroids, m.
    element_area : (E,) float
        Element areas, m^2.
    element_region : (E,) str
        Region name of every element.
    element_id : (E,) int
        Source element numbers (default 1..E).
    element_normal : (E, 3) float or None
        Outward (top) unit normal of every element.
    offtrack : (n,) float or None
        Head off-track (y) displacement per unit modal coordinate, m.
    vcm_gain : (n,) float or None
        Modal participation of the VCM input (base rotation about the actuator pivot), per
        rad/s^2: the modal force per unit base angular acceleration.
    disturbance_gain : (n, l) float or None
        Modal participation of each named disturbance pattern.
    disturbance_names : list[str]
        Names of the ``l`` disturbance patterns.
    meta : dict
        JSON sidecar content: ``units``, ``source``, ``source_sha256``, ``frame``,
        ``head_point``, ``pivot`` and anything else worth recording.
    """

    omega: np.ndarray
    zeta: np.ndarray
    strain_top: np.ndarray
    strain_bottom: np.ndarray
    element_centroid: np.ndarray
    element_area: np.ndarray
    element_region: np.ndarray
    element_id: np.ndarray | None = None
    element_normal: np.ndarray | None = None
    offtrack: np.ndarray | None = None
    vcm_gain: np.ndarray | None = None
    disturbance_gain: np.ndarray | None = None
    disturbance_names: list[str] = field(default_factory=list)
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.omega = _numeric("omega", self.omega).reshape(-1)
        n = self.omega.size
        zeta = _numeric("zeta", self.zeta)
        if zeta.ndim > 1 or zeta.size not in (1, n):
            raise ModalDataError(
                f"ModalData: zeta has shape {zeta.shape}, expected ({n},) or a scalar")
        self.zeta = np.broadcast_to(zeta.reshape(-1), (n,)).copy()
        self.strain_top = _numeric("strain_top", self.strain_top)
        self.strain_bottom = _numeric("strain_bottom", self.strain_bottom)
        self.element_centroid = _numeric("element_centroid", self.element_centroid)
        self.element_area = _numeric("element_area", self.element_area).reshape(-1)
        region = np.asarray(self.element_region)
        if region.dtype.kind not in "US" and not (region.dtype.kind == "O" and all(
                isinstance(r, str) for r in region.reshape(-1))):
            raise ModalDataError(
                f"ModalData: element_region has dtype {region.dtype}, expected strings")
        self.element_region = region.astype(str).reshape(-1)
        E = self.element_area.size
        if self.element_id is None:
            self.element_id = np.arange(1, E + 1)
        ids = _numeric("element_id", self.element_id, integer=True)
        self.element_id = ids.astype(np.int64).reshape(-1)
        for name in ("element_normal", "offtrack", "vcm_gain", "disturbance_gain"):
            value = getattr(self, name)
            if value is not None:
                setattr(self, name, _numeric(name, value))
        if isinstance(self.disturbance_names, (str, bytes)) or not isinstance(
                self.disturbance_names, (list, tuple)) or not all(
                isinstance(x, str) for x in self.disturbance_names):
            raise ModalDataError(
                f"ModalData: disturbance_names must be a list of strings, got "
                f"{self.disturbance_names!r}")
        self.disturbance_names = list(self.disturbance_names)
        if not isinstance(self.meta, dict):
            raise ModalDataError(
                f"ModalData: meta must be a JSON object (dict), got {type(self.meta).__name__}")
        self._check()

    # -- validation -------------------------------------------------------------------
    def _check(self) -> None:
        """Shapes, finiteness and physical sense of every field (the one validation of
        modal data: ``flexgage place``, ``flexgage synth`` and the design run all build a
        ``ModalData``)."""
        n, E = self.omega.size, self.element_area.size

        def shape(name: str, value: np.ndarray | None, expected: tuple[int, ...]) -> None:
            if value is not None and np.shape(value) != expected:
                raise ModalDataError(
                    f"ModalData: {name} has shape {np.shape(value)}, expected {expected}"
                )

        if n == 0:
            raise ModalDataError(
                "ModalData: no flexible modes (omega is empty); placement and synthesis need "
                "at least one")
        if E == 0:
            raise ModalDataError("ModalData: no elements (element_area is empty)")
        shape("strain_top", self.strain_top, (n, E, 3))
        shape("strain_bottom", self.strain_bottom, (n, E, 3))
        shape("element_centroid", self.element_centroid, (E, 3))
        shape("element_region", self.element_region, (E,))
        shape("element_id", self.element_id, (E,))
        shape("element_normal", self.element_normal, (E, 3))
        shape("offtrack", self.offtrack, (n,))
        shape("vcm_gain", self.vcm_gain, (n,))
        if self.disturbance_gain is not None:
            if self.disturbance_gain.ndim != 2 or self.disturbance_gain.shape[0] != n:
                raise ModalDataError(
                    f"ModalData: disturbance_gain has shape {self.disturbance_gain.shape}, "
                    f"expected ({n}, l)"
                )
            if self.disturbance_names and len(self.disturbance_names) != self.disturbance_gain.shape[1]:
                raise ModalDataError(
                    "ModalData: disturbance_names has "
                    f"{len(self.disturbance_names)} names for {self.disturbance_gain.shape[1]} columns"
                )
        elif self.disturbance_names:
            raise ModalDataError(
                f"ModalData: disturbance_names {self.disturbance_names} given without "
                "disturbance_gain")
        for name in ("omega", "zeta", "strain_top", "strain_bottom", "element_centroid",
                     "element_area", "element_normal", "offtrack", "vcm_gain",
                     "disturbance_gain"):
            value = getattr(self, name)
            if value is not None and not np.all(np.isfinite(value)):
                bad = np.argwhere(~np.isfinite(np.asarray(value)))[0].tolist()
                what = "NaN" if np.isnan(np.asarray(value)[tuple(bad)]) else "inf"
                raise ModalDataError(f"ModalData: {name} contains {what} (at index {bad})")
        if np.any(self.omega <= 0):
            bad = np.flatnonzero(self.omega <= 0)
            raise ModalDataError(
                f"ModalData: omega must be > 0 (flexible modes only); modes {bad.tolist()} are not"
            )
        f = self.omega / (2 * np.pi)
        if f.max() > F_MAX_HZ or f.min() < F_MIN_HZ:
            k = int(np.argmax(f)) if f.max() > F_MAX_HZ else int(np.argmin(f))
            raise ModalDataError(
                f"ModalData: omega[{k}] = {self.omega[k]:.6g} rad/s ({f[k]:.6g} Hz) is outside "
                f"[{F_MIN_HZ:g}, {F_MAX_HZ:g}] Hz, not a structural mode (units? rad/s expected)")
        if np.any(self.zeta < 0):
            raise ModalDataError("ModalData: zeta must be >= 0")
        if np.any(self.element_area <= 0):
            k = int(np.flatnonzero(self.element_area <= 0)[0])
            raise ModalDataError(
                f"ModalData: element_area must be > 0; element {int(self.element_id[k])} has "
                f"{self.element_area[k]:g} m^2")


    # -- convenience --------------------------------------------------------------------
    @property
    def n_modes(self) -> int:
        return self.omega.size

    @property
    def n_elements(self) -> int:
        return self.element_area.size

    @property
    def frequencies_hz(self) -> np.ndarray:
        """Natural frequencies, Hz."""
        return self.omega / (2.0 * np.pi)

    def strain(self, surface: str) -> np.ndarray:
        """(n, E, 3) strains of ``surface`` (``"top"`` or ``"bottom"``)."""
        if surface == "top":
            return self.strain_top
        if surface == "bottom":
            return self.strain_bottom
        raise ModalDataError(f"surface must be 'top' or 'bottom', got {surface!r}")

    def gage_strain(self, surface: str, theta: np.ndarray | float) -> np.ndarray:
        """Modal gage strains by Mohr projection (Oldham eq. 38): (n, E, T) or (n, E)."""
        return gage_strain(self.strain(surface), theta)

    def select_modes(self, index: np.ndarray | slice) -> "ModalData":
        """A copy restricted to some modes."""
        pick = lambda a: None if a is None else np.asarray(a)[index]  # noqa: E731
        return ModalData(
            omega=self.omega[index],
            zeta=self.zeta[index],
            strain_top=self.strain_top[index],
            strain_bottom=self.strain_bottom[index],
            element_centroid=self.element_centroid,
            element_area=self.element_area,
            element_region=self.element_region,
            element_id=self.element_id,
            element_normal=self.element_normal,
            offtrack=pick(self.offtrack),
            vcm_gain=pick(self.vcm_gain),
            disturbance_gain=pick(self.disturbance_gain),
            disturbance_names=list(self.disturbance_names),
            meta=dict(self.meta),
        )


_ARRAYS = (
    "omega",
    "zeta",
    "strain_top",
    "strain_bottom",
    "element_centroid",
    "element_area",
    "element_region",
    "element_id",
    "element_normal",
    "offtrack",
    "vcm_gain",
    "disturbance_gain",
)


def _sidecar(path: Path) -> Path:
    return path.with_suffix(".json")


def file_sha256(path: str | os.PathLike) -> str:
    """SHA-256 hex digest of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def save_modal(data: ModalData, path: str | os.PathLike) -> Path:
    """Write ``data`` to ``path`` (``.npz``) and its JSON sidecar (same stem, ``.json``).

    Both files are written atomically; the output is deterministic (no timestamps).
    Returns the ``.npz`` path.
    """
    path = Path(path)
    if path.suffix != ".npz":
        path = path.with_suffix(".npz")
    arrays = {k: getattr(data, k) for k in _ARRAYS if getattr(data, k) is not None}

    def write_npz(tmp: str) -> None:
        with open(tmp, "wb") as f:  # deflated: the bundled suspension's 1.65 -> 1.27 MB
            np.savez_compressed(f, **arrays)

    atomic_write(path, write_npz)
    meta = {"units": "SI", "frame": _FRAME, **data.meta, "disturbance_names": list(data.disturbance_names)}
    text = json.dumps(meta, indent=2, sort_keys=True, default=_json_default) + "\n"
    atomic_write(_sidecar(path), lambda tmp: Path(tmp).write_text(text))
    return path


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    raise TypeError(f"not JSON serializable: {type(obj).__name__}")


#: Sidecar keys with a fixed type (anything else is recorded as given).
_SIDECAR_TYPES: dict[str, tuple[type, ...]] = {
    "units": (str,), "source": (str,), "source_sha256": (str,), "frame": (str,),
    "head_point": (list,), "pivot": (list,), "disturbance_names": (list,),
}


def _read_sidecar(side: Path) -> dict[str, Any]:
    """The JSON sidecar as a dict, checked against :data:`_SIDECAR_TYPES`."""
    try:
        meta = json.loads(side.read_text(encoding="utf-8-sig"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ModalDataError(f"{side}: invalid JSON ({exc})") from None
    except OSError as exc:
        raise ModalDataError(f"{side}: cannot be read ({exc.strerror})") from None
    if not isinstance(meta, dict):
        raise ModalDataError(f"{side}: must be a JSON object, got a {type(meta).__name__}")
    for key, types in _SIDECAR_TYPES.items():
        if key in meta and not isinstance(meta[key], types):
            raise ModalDataError(
                f"{side}: {key} must be a {types[0].__name__}, got {meta[key]!r}")
    for key in ("head_point", "pivot"):
        v = meta.get(key)
        if v is not None and (len(v) != 3 or not all(
                isinstance(x, (int, float)) and not isinstance(x, bool) and np.isfinite(x)
                for x in v)):
            raise ModalDataError(f"{side}: {key} must be 3 finite numbers (m), got {v!r}")
    if meta.get("units", "SI") != "SI":
        raise ModalDataError(f"{side}: units must be 'SI', got {meta['units']!r}")
    return meta


def load_modal(path: str | os.PathLike) -> ModalData:
    """Read a ``modal.npz`` (and its JSON sidecar if present) into a validated ``ModalData``.

    Raises
    ------
    ModalDataError
        Missing file, missing required arrays, wrong shapes, NaN/inf; the message names the
        file and the key.
    """
    path = Path(path)
    if path.is_dir():
        raise ModalDataError(f"{path}: is a folder, not a modal data file (modal.npz)")
    if not path.is_file():
        raise ModalDataError(f"{path}: no such modal data file")
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except OSError as exc:
        raise ModalDataError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    except Exception as exc:  # zipfile/pickle/format errors all mean "not a modal.npz"
        raise ModalDataError(f"{path}: not a readable .npz file ({exc})") from None
    required = ("omega", "zeta", "strain_top", "strain_bottom", "element_centroid", "element_area", "element_region")
    missing = [k for k in required if k not in arrays]
    if missing:
        raise ModalDataError(f"{path}: missing required arrays {missing}")
    unknown = sorted(set(arrays) - set(_ARRAYS))
    if unknown:
        raise ModalDataError(f"{path}: unknown arrays {unknown}; allowed are {list(_ARRAYS)}")
    meta: dict[str, Any] = {}
    side = _sidecar(path)
    if side.is_file():
        meta = _read_sidecar(side)
    names = meta.pop("disturbance_names", [])
    try:
        return ModalData(**arrays, disturbance_names=names, meta=meta)
    except ModalDataError as exc:
        raise ModalDataError(f"{path}: {exc}") from None
