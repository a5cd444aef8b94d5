"""Modal data whose modes do not move the head off track at all (offtrack = 0: J = 0 for
every gage) is refused with one PlacementError, not numpy's "All-NaN slice" ValueError."""

import dataclasses

import numpy as np
import pytest

from placement.config import PlacementConfig
from placement.errors import PlacementError
from placement.run import run_placement
from placement.synthetic import synthetic_modal_data


def test_place_zero_offtrack_is_a_placement_error():
    data = synthetic_modal_data(n_modes=3, nx=8, ny=3)
    flat = dataclasses.replace(data, offtrack=np.zeros_like(data.offtrack))
    with pytest.raises(PlacementError, match="offtrack is 0 for every mode"):
        run_placement(flat, PlacementConfig(theta_deg=(0.0, 90.0)))
    run_placement(data, PlacementConfig(theta_deg=(0.0, 90.0)))  # the same data, moving: fine
