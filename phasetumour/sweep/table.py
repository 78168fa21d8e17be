"""The results table of a sweep: one row per run, as CSV (and Parquet when pyarrow can
be imported).

Columns: ``name``; the swept keys (dotted, e.g. ``model.alpha``); the model's ``Q``,
``alpha``, ``beta``, ``gamma`` and the ``solver`` of every run (``model.Q``, ...),
swept or not; ``ended``, ``reused``, ``wall_seconds``, ``steps``, ``t_end``; the shape
descriptors of :data:`phasetumour.analysis.summary.DESCRIPTORS` (``label`` among them);
``file``, the run file relative to the table. A run that made no file has empty
descriptors.
"""

import csv
from pathlib import Path

from ..analysis.summary import DESCRIPTORS
from .plan import toml_value

__all__ = ["columns", "rows_of", "write_table", "read_table", "FIXED"]

#: Columns every table has besides the swept keys and the descriptors.
MODEL = ("model.Q", "model.alpha", "model.beta", "model.gamma", "solver")
FIXED = ("ended", "reused", "wall_seconds", "steps", "t_end")


def columns(sweep):
    """The table's columns for ``sweep``, in order (see the module's docstring)."""
    swept = list(sweep.axes)
    return (["name"] + swept + [k for k in MODEL if k not in swept] + list(FIXED)
            + list(DESCRIPTORS) + ["file"])


def _cell(value):
    if isinstance(value, list):
        return toml_value(value)
    return value


def rows_of(sweep, results, directory):
    """The table's rows (dicts by column) of the runs of ``sweep`` with the rows
    ``results`` of :func:`~.task.run_task` (same order); files relative to ``directory``."""
    rows = []
    for run, result in zip(sweep.runs, results):
        s = run.scenario
        row = {"name": run.name, **{k: _cell(v) for k, v in run.values.items()},
               "model.Q": s.model["Q"], "model.alpha": s.model["alpha"],
               "model.beta": s.model["beta"], "model.gamma": s.model["gamma"],
               "solver": s.solver, "t_end": s.output.t_end}
        row |= {k: v for k, v in result.items() if k != "name"}
        if Path(run.path).is_file():
            row["file"] = Path(run.path).resolve().relative_to(Path(directory).resolve()).as_posix()
        rows.append(row)
    return rows


def write_table(rows, names, directory):
    """Write ``directory/results.csv`` (and ``results.parquet`` when pyarrow is
    importable); returns the paths written."""
    directory = Path(directory)
    path = directory / "results.csv"
    with open(path, "w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=names, extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: _text(row.get(k)) for k in names})
    written = [path]
    try:
        import pyarrow
        import pyarrow.parquet
    except ImportError:
        return written
    try:
        table = pyarrow.table({k: _column([row.get(k) for row in rows]) for k in names})
        pyarrow.parquet.write_table(table, directory / "results.parquet")
    except pyarrow.ArrowException as exc:  # the CSV is the table; Parquet is a convenience
        print(f"phasetumour: warning: results.parquet not written ({exc})")
        return written
    return written + [directory / "results.parquet"]


def _text(value):
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)  # round-trips
    return str(value)


def _column(values):
    """One Parquet column: booleans, integers or floats when every value present is one
    (``None`` where absent), else the text of each."""
    present = [v for v in values if v is not None]
    for kind in (bool, int):
        if present and all(type(v) is kind for v in present):
            return values
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in present):
        return [None if v is None else float(v) for v in values]
    return [None if v is None else _text(v) for v in values]


def _parse(text):
    if text == "":
        return None
    if text in ("True", "False"):
        return text == "True"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def read_table(path):
    """The rows of a results CSV as dicts, numbers as numbers (``None`` where empty).

    Raises
    ------
    ValueError
        When a row has more or fewer cells than the header (not such a table).
    """
    with open(path, newline="", encoding="utf-8") as f:
        lines = list(csv.reader(f))
    if not lines:
        return []
    header = lines[0]
    for number, cells in enumerate(lines[1:], 2):
        if len(cells) != len(header):
            raise ValueError(f"line {number} has {len(cells)} cells, the header "
                             f"{len(header)}")
    return [{k: _parse(v) for k, v in zip(header, cells)} for cells in lines[1:]]
