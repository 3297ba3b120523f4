"""Where the shipped data lives: one locator for an installed wheel and a source checkout alike.

An installed wheel carries the data that the package reads at run time inside the package, in
``chainsearch/_data`` (the build copies it there from the repository's ``datasets/``; see
``datasets/README.md`` for which files, and why). A source checkout has no ``_data``: the data is
the repository's own ``datasets/`` folder, beside the package. Both are found from the package's
location through `importlib.resources`, never from the working directory, and never from a
top-level ``datasets`` folder of ``site-packages`` (another widely installed package has that name).
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

from chainsearch.exceptions import DataError

__all__ = ["datasets_dir", "dataset_path", "REPOSITORY_ONLY"]

#: Files of the repository's ``datasets/`` that a wheel does not carry (the package never reads them at run
#: time; the training scripts and the tests do): the labelled pairs that the shipped parameters were fitted on.
REPOSITORY_ONLY = frozenset({("pairs", "training-pairs.csv"), ("pairs", "floor-pairs.csv")})


def _package() -> Path:
    package = files("chainsearch")
    if not isinstance(package, Path):  # a zip import: the data must be a folder on disk
        raise DataError(f"chainsearch is imported from {package!r}, not from a folder; its shipped data needs "
                        "an installed (unzipped) package")
    return package


def datasets_dir() -> Path:
    """The folder that holds the shipped data.

    Returns
    -------
    pathlib.Path
        ``chainsearch/_data`` in an installed wheel, the repository's ``datasets/`` in a source checkout.

    Raises
    ------
    DataError
        If neither is there (an installation that lost its data), naming both places looked at.
    """
    package = _package()
    installed = package / "_data"
    if installed.is_dir():
        return installed
    checkout = package.parent
    if (checkout / "pyproject.toml").is_file() and (checkout / "datasets" / "README.md").is_file():
        return checkout / "datasets"
    raise DataError(f"chainsearch's shipped data is missing: neither {installed} (an installed wheel) nor "
                    f"{checkout / 'datasets'} (a source checkout) is there; reinstall chainsearch "
                    "(pip install --force-reinstall chainsearch)")


def dataset_path(*parts: str) -> Path:
    """Path of a shipped data file, e.g. ``dataset_path("models", "two-viewpoints.yaml")``.

    Raises
    ------
    DataError
        If the file is not there; for a file that only the source repository holds, saying so.
    """
    folder = datasets_dir()
    path = folder.joinpath(*parts)
    if not path.exists():
        if tuple(parts) in REPOSITORY_ONLY:
            raise DataError(f"shipped data {'/'.join(parts)!r}: kept in chainsearch's source repository "
                            f"(datasets/{'/'.join(parts)}), not in the installed package; use a clone of the "
                            "repository for it")
        raise DataError(f"shipped data {'/'.join(parts)!r}: no such file under {folder}")
    return path
