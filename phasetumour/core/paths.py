"""Where the shipped scenario files are: the one module that knows the source layout."""

from pathlib import Path

#: The repository's ``runs/`` directory of scenario files, beside the package in a source
#: checkout or an editable install (issue 15 makes them package data).
SHIPPED_RUNS = Path(__file__).resolve().parents[2] / "runs"
