"""``python -m phasetumour sweep SWEEP.toml``: the runs of a parameter sweep and their table.

The sweep file (:mod:`phasetumour.sweep.plan`) is checked and expanded first, so a bad
file writes nothing. The runs go to ``DIR/runs/NAME.h5`` (``DIR`` is ``--out``, by default
``out/<sweep name>``) on a local pool of ``--workers`` processes (default: one per core)
or, with ``--scheduler ADDRESS``, on a running Dask cluster whose workers see ``DIR``
(or, with ``--return-files``, write in a temporary directory of their own and send each
file back to the client).
A file there that holds a finished run of the same settings (reached t_end, or stopped
by its solver) is reused, as ``paper`` does, so an interrupted sweep resumes
(``--rerun`` runs everything again). Then ``DIR/results.csv`` (and ``results.parquet``
with pyarrow) gets one row per run (:mod:`phasetumour.sweep.table`).

Exit status 0 when every run made its file (a run its solver stopped is a result: the
tissue vanished, the front reached the box), 1 when some run was refused or crashed
(the table says why, and so does one line per run on stderr), 2 for a bad sweep file or
option, 130 on Ctrl-C (the finished runs are kept and reused by the next invocation).
"""

import sys
import time
from collections import Counter
from pathlib import Path

from ..core.errors import UserError
from ..core.outputs import output_directory
from ..core.paths import sweep_path
from ..sweep.plan import load_sweep
from ..sweep.pool import connect, run_dask, run_local
from ..sweep.table import columns, rows_of, write_table
from ..sweep.task import Task, reused_row, store_shipped

__all__ = ["main", "FAILED"]

#: How the ``ended`` of a run that made no usable file begins.
FAILED = ("refused", "crashed", "interrupted")


def main(args):
    """The ``sweep`` command; returns the exit status."""
    if args.workers is not None and args.workers < 1:
        raise UserError(f"sweep: --workers must be >= 1, got {args.workers}")
    if args.return_files and not args.scheduler:
        raise UserError("sweep: --return-files is for a Dask cluster (--scheduler): the "
                        "local pool writes DIR itself")
    if args.workers is not None and args.scheduler:
        raise UserError("sweep: --workers is for the local pool: a Dask cluster given by "
                        "--scheduler has its own workers")
    path = sweep_path(args.file)
    if not path.is_file():
        raise UserError(f"{args.file}: no such sweep file")
    stem = path.stem
    out = Path(args.out) if args.out else Path("out") / stem
    sweep = load_sweep(path, out)
    client = connect(args.scheduler) if args.scheduler else None
    try:
        return _sweep(args, sweep, out, client)
    finally:
        if client is not None:
            client.close()


def _sweep(args, sweep, out, client):
    output_directory(out)
    output_directory(out / "runs")
    tasks = [Task(run.name, run.scenario.text, str(run.path.resolve()), reuse=not args.rerun,
                  ship=args.return_files) for run in sweep.runs]
    start = time.perf_counter()
    # the client asks for reuse, so that a finished sweep starts no pool nor cluster
    results = [reused_row(task) for task in tasks]
    todo = [k for k, row in enumerate(results) if row is None]
    where = f"Dask cluster at {args.scheduler}" if client else "local pool"
    if not args.quiet:
        print(f"sweep {sweep.name}: {len(tasks)} runs, {len(tasks) - len(todo)} reused, "
              f"{len(todo)} to run on the {where} -> {out}/runs", file=sys.stderr)
    try:
        if todo and client is not None:
            ran = run_dask([tasks[k] for k in todo], client, progress=not args.quiet)
        elif todo:
            ran = run_local([tasks[k] for k in todo], args.workers, progress=not args.quiet)
        for k, row in zip(todo, ran if todo else ()):
            store_shipped(tasks[k], row)
            results[k] = row
    except KeyboardInterrupt:
        print("phasetumour: interrupted; the finished runs are kept: run the sweep again "
              "to go on", file=sys.stderr)
        return 130
    seconds = time.perf_counter() - start
    written = write_table(rows_of(sweep, results, out), columns(sweep), out)
    failed = [r for r in results if r["ended"].startswith(FAILED)]
    reused = sum(1 for r in results if r.get("reused"))
    labels = Counter(r.get("label") for r in results if r.get("label"))
    print(f"wrote {', '.join(map(str, written))}: {len(results)} runs in {seconds:.1f} s, "
          f"{reused} reused, {len(failed)} failed; "
          + (", ".join(f"{k} {v}" for k, v in sorted(labels.items())) or "no labels"))
    for row in failed:
        print(f"phasetumour: {row['name']}: {row['ended']}", file=sys.stderr)
    if any(r["ended"] == "interrupted" for r in results):
        return 130
    return 1 if failed else 0
