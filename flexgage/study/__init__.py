"""Design studies: parameter grids, space-filling samples, tolerance Monte Carlo and
optimization over the keys of a design file, run stage by stage on an executor (serial,
a process pool, or a Dask cluster) with the stage registry's keys as task keys.

>>> from flexgage.study import parse_study, run_study  # doctest: +SKIP

See ``docs/studies.md`` for the study file and the results.
"""

from __future__ import annotations

from .spec import Study, load_study, parse_study
from .run import StudyResult, run_study

__all__ = ["Study", "StudyResult", "load_study", "parse_study", "run_study"]
