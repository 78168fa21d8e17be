"""Where the shipped scenario files are: the one module that knows the source layout.

The scenario files live in the repository's top-level ``runs/``; the package reaches them
as its data directory ``phasetumour/runs`` (a link to ``../runs`` in a source checkout,
copied into the wheel by ``pip install .``), so a non-editable install finds them from
any directory.
"""

from importlib.resources import files
from pathlib import Path

#: The shipped scenario files (a real directory: the package is never run from a zip).
SHIPPED_RUNS = Path(str(files("phasetumour") / "runs"))


#: The shipped sweep files (``python -m phasetumour sweep NAME``).
SHIPPED_SWEEPS = SHIPPED_RUNS / "sweeps"


def _shipped(file, folder):
    """``file`` if it exists, else the file of that name (``merging`` or
    ``merging.toml``) in ``folder``, else ``file`` unchanged (its loader then names it as
    missing)."""
    path = Path(file)
    if path.exists() or path.parent != Path("."):
        return path
    shipped = folder / (path.name if path.suffix == ".toml" else f"{path.name}.toml")
    return shipped if shipped.is_file() else path


def scenario_path(file):
    """``file``, or the shipped scenario of that name (:func:`_shipped`)."""
    return _shipped(file, SHIPPED_RUNS)


def sweep_path(file):
    """``file``, or the shipped sweep of that name (:func:`_shipped`)."""
    return _shipped(file, SHIPPED_SWEEPS)
