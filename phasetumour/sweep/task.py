"""One run of a sweep as a picklable task, the function a worker process (local or
Dask) calls: reuse or run the scenario, then describe the run file.

The worker needs nothing from the client but the :class:`Task` (the scenario's text
and the absolute path of its run file), so the same function serves a
``ProcessPoolExecutor`` and a ``dask.distributed`` cluster whose workers see that path
(a shared directory). For workers that do not, a task with ``ship`` runs in a
temporary directory of the worker and returns the bytes of the run file and of its
XDMF in its row, which the client writes (:func:`store_shipped`).
"""

import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

__all__ = ["Task", "run_task", "reused_row", "failed_row", "store_shipped"]


@dataclass(frozen=True)
class Task:
    """What a worker needs to make one run: its name, its scenario's TOML text (as
    validated by the client), the absolute path of its run file, whether a finished
    identical file there may be reused, and how many threads its kernels may use
    (:func:`phasetumour.core.parallel.set_threads`; the runs of a sweep share the
    cores)."""

    name: str
    text: str
    path: str
    reuse: bool = True
    ship: bool = False
    threads: int = 1


def failed_row(task, reason):
    """The row of a run that made no usable file: its name and why."""
    return {"name": task.name, "ended": reason, "reused": False}


def reused_row(task):
    """The row of ``task`` if its file holds a finished run of the same settings (which
    is then not run again), else None; cheap enough for the client to ask of every run."""
    from ..core.reuse import finished
    from ..scenario import loads_scenario

    if not task.reuse:
        return None
    scenario = loads_scenario(task.text)
    previous = finished(task.path, scenario)
    return None if previous is None else describe(task, scenario, previous[2], True)


def run_task(task):
    """Reuse or run ``task`` and describe its file; returns one row (a dict): ``name``,
    ``ended`` (``done``, ``error: ...`` when the solver stopped it, ``refused: ...``,
    ``crashed: ...``, ``interrupted``), ``reused``, ``wall_seconds`` (the run file's),
    ``steps`` and the descriptors of :func:`phasetumour.analysis.summary.describe_run`.

    Nothing raises: a run that fails is a row that says why, so it cannot stop the others.
    """
    from ..core.parallel import set_threads

    set_threads(task.threads)
    if task.ship:
        folder = tempfile.mkdtemp(prefix="phasetumour-")
        try:
            path = Path(folder) / Path(task.path).name
            row = _run(task, str(path))
            # the XDMF beside it names the run file by its name, which the client keeps
            for key, file in (("file_bytes", path), ("xdmf_bytes", path.with_suffix(".xdmf"))):
                if file.is_file():
                    row[key] = file.read_bytes()
            return row
        finally:
            shutil.rmtree(folder, ignore_errors=True)
    return _run(task, task.path)


def _run(task, path):
    from ..core.errors import SimulationError, UserError
    from ..core.reuse import finished
    from ..scenario import loads_scenario
    from ..simulation import execute, prepare

    scenario = loads_scenario(task.text)
    # a shipping worker cannot see the client's files: the client asked already
    previous = finished(path, scenario) if task.reuse and not task.ship else None
    if previous is not None:
        ended, reused = previous[2], True
    else:
        reused = False
        try:
            job = prepare(scenario)
        except (ValueError, SimulationError) as exc:
            return failed_row(task, f"refused: {exc}")
        try:
            _, ended = execute(job, path, quiet=True)
        except (UserError, OSError) as exc:  # the file is another process's, or unwritable
            return failed_row(task, f"refused: {exc}")
        except KeyboardInterrupt:
            return failed_row(task, "interrupted")
        except Exception as exc:  # a bug in one run must not cost the other runs
            return failed_row(task, f"crashed: {type(exc).__name__}: {exc}")
    return describe(task, scenario, ended, reused, path)


def store_shipped(task, row):
    """Write the run file (and its XDMF) a shipping worker returned in ``row`` beside
    ``task.path``, each whole or not at all (a temporary name, then a rename); ``row``
    loses the bytes."""
    for key, path in (("file_bytes", Path(task.path)),
                      ("xdmf_bytes", Path(task.path).with_suffix(".xdmf"))):
        data = row.pop(key, None)
        if data is None:
            continue
        partial = path.with_name(path.name + ".part")
        partial.write_bytes(data)
        os.replace(partial, path)


def describe(task, scenario, ended, reused, path=None):
    """The row of a run whose file is written (at ``path``, by default the task's): how
    it ended and its descriptors."""
    from ..analysis.summary import describe_run
    from ..core.reuse import file_state

    path = task.path if path is None else path
    steps, seconds, _, _, _ = file_state(path, scenario)
    row = {"name": task.name, "ended": ended, "reused": reused, "wall_seconds": seconds,
           "steps": steps}
    try:
        return row | describe_run(path)
    except Exception as exc:  # a file the analysis cannot read still has its row
        return row | {"label": f"analysis failed: {type(exc).__name__}: {exc}"}
