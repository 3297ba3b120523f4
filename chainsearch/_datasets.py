"""Where the shipped data (``datasets/`` beside the package) lives."""

from __future__ import annotations

from pathlib import Path

from chainsearch.exceptions import DataError

__all__ = ["datasets_dir", "dataset_path"]


def datasets_dir() -> Path:
    """The ``datasets/`` folder of this checkout."""
    return Path(__file__).resolve().parent.parent / "datasets"


def dataset_path(*parts: str) -> Path:
    """Path of a shipped data file, e.g. ``dataset_path("models", "two-viewpoints.yaml")``.

    Raises
    ------
    DataError
        If the file is not there (the package was installed without its data).
    """
    path = datasets_dir().joinpath(*parts)
    if not path.exists():
        raise DataError(f"shipped data {'/'.join(parts)!r}: no such file under {datasets_dir()}")
    return path
