"""One validation of modal data at the door of ``flexgage place`` and ``flexgage synth``.

Issue 15: zero modes, string-typed ``omega``, ``zeta`` longer than ``omega``, a JSON list as
sidecar, an integer ``disturbance_names``, NaN centroids gave tracebacks. Each case must end
with one line naming the file and the key, exit status 2, and no output folder.
"""

from __future__ import annotations

import numpy as np
import pytest
from rel_helpers import cli, modal_arrays, one_line_error, write_modal

from fem import load_modal


def _arr(**changes):
    a = modal_arrays()
    a.update(changes)
    return {k: v for k, v in a.items() if v is not None}


n, E = 3, 6
CASES = [
    ("zero modes", _arr(omega=np.zeros(0), zeta=np.zeros(0), strain_top=np.zeros((0, E, 3)),
                        strain_bottom=np.zeros((0, E, 3)), offtrack=np.zeros(0),
                        vcm_gain=np.zeros(0)), None, "no flexible modes"),
    ("string omega", _arr(omega=np.array(["6283", "15707", "37699"])), None,
     "omega has dtype <U5, expected real numbers"),
    ("complex omega", _arr(omega=np.array([1e3, 2e3, 3e3]) * (1 + 1j)), None,
     "omega has dtype complex128"),
    ("zeta longer", _arr(zeta=np.full(5, 0.02)), None, "zeta has shape (5,), expected (3,)"),
    ("NaN centroid", _arr(element_centroid=np.full((E, 3), np.nan)), None,
     "element_centroid contains NaN"),
    ("inf strain", _arr(strain_top=np.full((n, E, 3), np.inf)), None, "strain_top contains inf"),
    ("overflowing omega", _arr(omega=np.array([1e3, 1e200, 1e201])), None,
     "omega[2] = 1e+201 rad/s"),
    ("zero area", _arr(element_area=np.zeros(E)), None, "element_area must be > 0"),
    ("float ids", _arr(element_id=np.arange(E) + 0.5), None, "element_id has dtype float64"),
    ("numeric regions", _arr(element_region=np.arange(E)), None,
     "element_region has dtype int64, expected strings"),
    ("list sidecar", _arr(), "[1, 2, 3]", "must be a JSON object, got a list"),
    ("integer names", _arr(), '{"disturbance_names": 5}', "disturbance_names must be a list"),
    ("number names", _arr(disturbance_gain=np.ones((n, 1))), '{"disturbance_names": [5]}',
     "disturbance_names must be a list of strings"),
    ("bad head point", _arr(), '{"head_point": [0, "a", 0]}', "head_point must be 3 finite"),
    ("mm units", _arr(), '{"units": "mm"}', "units must be 'SI'"),
]


@pytest.mark.parametrize("arrays, sidecar, fragment", [c[1:] for c in CASES],
                         ids=[c[0] for c in CASES])
def test_rel_place_refuses_bad_modal_data(tmp_path, capsys, arrays, sidecar, fragment):
    path = write_modal(tmp_path / "modal.npz", arrays, sidecar)
    code, _, err = cli(["place", path, "--out", tmp_path / "out"], capsys)
    line = one_line_error(code, err, fragment)
    assert "modal" in line  # names the file
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("case", [0, 1, 3, 4, 10, 11], ids=[CASES[i][0] for i in (0, 1, 3, 4, 10, 11)])
def test_rel_synth_refuses_bad_modal_data(tmp_path, capsys, case):
    _, arrays, sidecar, fragment = CASES[case]
    path = write_modal(tmp_path / "modal.npz", arrays, sidecar)
    code, _, err = cli(["synth", path, "--gage", "1:top:0", "--out", tmp_path / "out"], capsys)
    one_line_error(code, err, fragment)
    assert not (tmp_path / "out").exists()


def test_rel_modal_data_paths_and_valid_input(tmp_path, capsys):
    """A folder is not "no such file"; a valid file with a UTF-8 BOM sidecar loads."""
    (tmp_path / "modal.npz").mkdir()
    code, _, err = cli(["place", tmp_path / "modal.npz", "--out", tmp_path / "o"], capsys)
    one_line_error(code, err, "is a folder, not a modal data file")
    code, _, err = cli(["place", tmp_path / "none.npz", "--out", tmp_path / "o"], capsys)
    one_line_error(code, err, "no such modal data file")
    p = write_modal(tmp_path / "ok.npz", modal_arrays(), '\ufeff{"units": "SI", "head_point": [0, 0, 0]}')
    data = load_modal(p)
    assert data.n_modes == 3 and data.meta["head_point"] == [0, 0, 0]
