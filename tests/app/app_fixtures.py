"""Fixtures shared by the application tests (the SMALL design run once per session)."""

import shutil
from pathlib import Path

import pytest
from designs import SMALL  # noqa: F401  (re-exported: test modules import it from here)

_RUNS: dict[str, tuple] = {}


@pytest.fixture(scope="session")
def small_run(tmp_path_factory):
    """(folder, RunResult) of the SMALL design run into ``folder / "res"``.

    Test modules import this fixture; the run itself happens once per session (cached in
    this module), however many modules use it.
    """
    if "small" not in _RUNS:
        from flexgage.design import load_design
        from flexgage.pipeline import run_design

        d = tmp_path_factory.mktemp("small")
        (d / "small.toml").write_text(SMALL)
        res = run_design(load_design(d / "small.toml"), d / "res", quiet=True)
        _RUNS["small"] = (d, res)
    return _RUNS["small"]


@pytest.fixture
def small_copy(small_run, tmp_path) -> Path:
    """A private copy of the small run's folder (design, results and cache)."""
    d, _ = small_run
    shutil.copytree(d, tmp_path / "w")
    return tmp_path / "w"
