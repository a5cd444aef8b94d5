"""The ModalData contract and the Mohr projection (docs/architecture.md, Oldham eq. 38)."""

import numpy as np
import pytest

from fem import ModalData, ModalDataError, gage_strain, load_modal, save_modal


def _synthetic(n=3, E=5, seed=0):
    rng = np.random.default_rng(seed)
    return ModalData(
        omega=2 * np.pi * np.array([1e3, 3e3, 7e3])[:n],
        zeta=0.01,
        strain_top=rng.normal(size=(n, E, 3)),
        strain_bottom=rng.normal(size=(n, E, 3)),
        element_centroid=rng.normal(size=(E, 3)),
        element_area=np.full(E, 1e-8),
        element_region=["hinge"] * E,
        offtrack=rng.normal(size=n),
        disturbance_gain=rng.normal(size=(n, 2)),
        disturbance_names=["windage", "slider_force"],
        meta={"source": "synthetic"},
    )


def test_mohr_matches_rotation_of_strain_tensor():
    # Independent route: rotate the tensor [[ex, g/2], [g/2, ey]] and read the 11 component.
    rng = np.random.default_rng(1)
    s = rng.normal(size=(7, 3))
    theta = np.linspace(0, np.pi, 13)
    got = gage_strain(s, theta)
    for i, (ex, ey, g) in enumerate(s):
        T = np.array([[ex, g / 2], [g / 2, ey]])
        for j, t in enumerate(theta):
            d = np.array([np.cos(t), np.sin(t)])
            assert got[i, j] == pytest.approx(d @ T @ d, rel=1e-12, abs=1e-15)


def test_mohr_principal_extremes():
    ex, ey, g = 3e-6, -1e-6, 2e-6
    theta = np.radians(np.arange(0, 180, 0.01))
    eps = gage_strain(np.array([ex, ey, g]), theta)
    c, r = (ex + ey) / 2, np.hypot((ex - ey) / 2, g / 2)
    assert eps.max() == pytest.approx(c + r, rel=1e-7)
    assert eps.min() == pytest.approx(c - r, rel=1e-7)


def test_modal_roundtrip(tmp_path):
    md = _synthetic()
    path = save_modal(md, tmp_path / "modal.npz")
    back = load_modal(path)
    for k in ("omega", "zeta", "strain_top", "strain_bottom", "element_centroid", "offtrack", "disturbance_gain"):
        np.testing.assert_array_equal(getattr(back, k), getattr(md, k))
    assert list(back.element_region) == ["hinge"] * 5
    assert back.disturbance_names == ["windage", "slider_force"]
    assert back.meta["source"] == "synthetic"
    assert back.vcm_gain is None
    # deterministic bytes
    first = path.read_bytes()
    save_modal(md, path)
    assert path.read_bytes() == first


def test_modal_rejects_bad_shapes_and_values(tmp_path):
    md = _synthetic()
    with pytest.raises(ModalDataError, match="strain_top"):
        ModalData(**{**_kw(md), "strain_top": md.strain_top[:, :2]})
    with pytest.raises(ModalDataError, match="omega"):
        ModalData(**{**_kw(md), "omega": -md.omega})
    with pytest.raises(ModalDataError, match="NaN"):
        bad = md.strain_bottom.copy()
        bad[0, 0, 0] = np.nan
        ModalData(**{**_kw(md), "strain_bottom": bad})
    with pytest.raises(ModalDataError, match="no such"):
        load_modal(tmp_path / "missing.npz")
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(ModalDataError, match="junk.npz"):
        load_modal(tmp_path / "junk.npz")


def _kw(md):
    return dict(
        omega=md.omega, zeta=md.zeta, strain_top=md.strain_top, strain_bottom=md.strain_bottom,
        element_centroid=md.element_centroid, element_area=md.element_area,
        element_region=md.element_region,
    )
