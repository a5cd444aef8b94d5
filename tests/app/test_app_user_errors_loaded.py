"""A refused input is reported without importing the libraries it did not use: the CLI
classifies a raised exception by the error classes of the modules already loaded
(``flexgage.errors.user_errors(loaded_only=True)``); ``synthesis`` (python-control) is not
imported to print ``flexgage place``'s one line."""

import subprocess
import sys

from flexgage.errors import user_errors

_PROBE = """
import sys
from flexgage.cli import main
rc = main(["place", sys.argv[1], "--out", sys.argv[2]])
print(rc, "synthesis" in sys.modules, "control" in sys.modules)
"""


def test_place_refusal_does_not_import_synthesis(tmp_path):
    p = subprocess.run([sys.executable, "-c", _PROBE, str(tmp_path / "missing.npz"), str(tmp_path / "out")],
                       capture_output=True, text=True, env={"FLEXGAGE_DRAW_WORKER": "0", **_env()})
    assert p.stdout.split() == ["2", "False", "False"], p.stdout + p.stderr
    assert p.stderr.strip().splitlines() == [f"flexgage: error: {tmp_path / 'missing.npz'}: no such modal data file"]


def test_loaded_only_is_the_full_set_once_the_modules_are_loaded():
    import fem.errors  # noqa: F401  (the full set: every library's errors loaded)
    import meshes.errors  # noqa: F401
    import placement.errors  # noqa: F401
    import synthesis.errors  # noqa: F401

    assert set(user_errors(loaded_only=True)) == set(user_errors())
    names = {c.__name__ for c in user_errors()}
    assert names == {"DesignError", "MeshError", "FemError", "PlacementError", "SynthesisError", "OSError"}


def _env():
    import os

    return {k: v for k, v in os.environ.items() if k != "FLEXGAGE_DRAW_WORKER"}
