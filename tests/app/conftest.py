"""The application tests' shared fixtures (the small design run, once per session)."""

from app_fixtures import small_copy, small_run

__all__ = ["small_copy", "small_run"]
