"""MATLAB .mat and JSON round trips of named controllers."""

import numpy as np
import pytest
import scipy.io

from synthesis import SynthesisError, hinfsyn, load_json, load_mat, save_json, save_mat, vcm_plant


@pytest.fixture(scope="module")
def controller():
    P, info = vcm_plant()
    K, CL, g, _ = hinfsyn(P, info.nmeas, info.ncon)
    return K, info


def test_mat_round_trip(tmp_path, controller):
    K, info = controller
    p = save_mat(tmp_path / "K.mat", K, units=info.units)
    raw = scipy.io.loadmat(p)
    for key in ("A", "B", "C", "D", "Ts", "InputName", "OutputName", "StateName", "InputUnit"):
        assert key in raw
    assert raw["A"].shape == (K.nstates, K.nstates) and float(raw["Ts"][0, 0]) == 0.0
    assert str(raw["InputName"][0, 0][0]) == "pes_meas" and str(raw["InputUnit"][0, 0][0]) == "m"
    K2 = load_mat(p)
    assert np.array_equal(K2.A, K.A) and np.array_equal(K2.D, K.D)
    assert K2.input_labels == K.input_labels and K2.output_labels == K.output_labels


def test_json_round_trip_discrete(tmp_path):
    import control as ct

    K = ct.ss([[0.5]], [[1.0, 2.0]], [[3.0]], [[0.0, 1.0]], 1e-4, inputs=["a", "b"], outputs=["u"])
    K2 = load_json(save_json(tmp_path / "K.json", K, method="h2"))
    assert K2.dt == 1e-4 and K2.input_labels == ["a", "b"]
    assert np.array_equal(K2.B, K.B)


def test_bad_files(tmp_path):
    bad = tmp_path / "bad.mat"
    bad.write_text("not a mat file")
    with pytest.raises(SynthesisError, match="bad.mat"):
        load_mat(bad)
    j = tmp_path / "k.json"
    j.write_text('{"A": [[1]], "B": [[1]], "C": [[1, 2]], "D": [[0]]}')
    with pytest.raises(SynthesisError, match="inconsistent shapes"):
        load_json(j)
