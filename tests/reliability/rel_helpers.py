"""Small inputs and helpers shared by the reliability tests (issue 15's case catalogue)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
from designs import SMALL  # noqa: F401  (re-exported for the reliability tests)

REPO = Path(__file__).resolve().parents[2]


def cli(argv: list[str], capsys) -> tuple[int, str, str]:
    """Run ``flexgage ARGV`` in this process; (exit status, stdout, stderr)."""
    from flexgage.cli import main

    code = main([str(a) for a in argv])
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def one_line_error(code: int, err: str, *fragments: str) -> str:
    """Assert exit 2 with one ``flexgage: error:`` line holding ``fragments``; returns it."""
    assert code == 2, err
    assert "Traceback" not in err, err
    lines = [ln for ln in err.strip().splitlines() if ln.startswith("flexgage: error:")]
    assert len(lines) == 1, err
    for f in fragments:
        assert f in lines[0], lines[0]
    return lines[0]


def env() -> dict[str, str]:
    """Environment for a ``python -m flexgage`` subprocess running this tree."""
    e = dict(os.environ)
    e["PYTHONPATH"] = str(REPO) + os.pathsep + e.get("PYTHONPATH", "")
    e.pop("FLEXGAGE_CACHE", None)
    e.pop("FLEXGAGE_MAX_MEMORY", None)
    return e


def flexgage(*argv, **kw) -> subprocess.Popen:
    """Start ``python -m flexgage ARGV`` (stdout/stderr piped, text)."""
    return subprocess.Popen([sys.executable, "-m", "flexgage", *map(str, argv)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env(), **kw)


def modal_arrays(n: int = 3, E: int = 6, seed: int = 0) -> dict[str, np.ndarray]:
    """Arrays of a small, valid ``modal.npz`` (n modes, E elements)."""
    rng = np.random.default_rng(seed)
    return {
        "omega": 2 * np.pi * np.array([1000.0, 2500.0, 6000.0, 9000.0, 13000.0][:n]),
        "zeta": np.full(n, 0.02),
        "strain_top": rng.normal(size=(n, E, 3)),
        "strain_bottom": -rng.normal(size=(n, E, 3)),
        "element_centroid": rng.uniform(size=(E, 3)) * 1e-2,
        "element_area": np.full(E, 1e-8),
        "element_region": np.array(["hinge"] * E),
        "offtrack": rng.normal(size=n) * 1e-3,
        "vcm_gain": rng.normal(size=n) * 1e-2,
    }


def write_modal(path: Path, arrays: dict, sidecar: str | None = None) -> Path:
    """Write ``arrays`` as ``path`` (.npz) and, if given, the sidecar text (``.json``)."""
    with open(path, "wb") as f:
        np.savez(f, **arrays)
    if sidecar is not None:
        path.with_suffix(".json").write_text(sidecar)
    return path
