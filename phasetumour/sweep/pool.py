"""Where the runs of a sweep go: a local pool of worker processes, or a Dask cluster.

Both take the same picklable :func:`~.task.run_task` and give one row per task, in the
order of the tasks whatever the order they finish in; a worker that dies or raises
gives a ``crashed: ...`` row instead of stopping the sweep. A progress bar counts the
runs as they finish. No scheduling of our own: ``concurrent.futures`` or
``dask.distributed`` decides which worker takes which run.
"""

import dataclasses
import multiprocessing
import threading
import uuid
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures import as_completed as futures_completed

from tqdm import tqdm

from ..core.errors import UserError
from ..core.parallel import available_cores, pool_started
from .task import failed_row, run_task

__all__ = ["run_local", "connect", "run_dask", "default_workers"]


def default_workers():
    """One worker per core this process may use."""
    return available_cores()


def _collect(tasks, futures, completed, progress):
    """Rows of ``futures`` (one per task, same order) as ``completed`` yields them."""
    rows = [None] * len(tasks)
    index = {future: k for k, future in enumerate(futures)}
    with tqdm(total=len(tasks), unit="run", disable=not progress, dynamic_ncols=True) as bar:
        for future in completed(futures):
            k = index[future]
            try:
                rows[k] = future.result()
            except Exception as exc:  # the worker itself failed (killed, unpicklable)
                rows[k] = failed_row(tasks[k], f"crashed: {type(exc).__name__}: {exc}")
            bar.set_postfix_str(f"{tasks[k].name}: {rows[k]['ended'][:40]}", refresh=False)
            bar.update()
    return rows


def _context():
    """How the pool starts its workers. A fork starts one in a fraction of a second, but
    only a process of one thread may fork safely (a lock another thread holds stays
    held in the child), and only before numba has started its threads (GNU OpenMP
    stops a forked child that uses them); otherwise a fork server, started clean once
    with the solvers imported, forks the workers (spawn would import numba and the
    solvers in each)."""
    methods = multiprocessing.get_all_start_methods()
    if "fork" in methods and threading.active_count() == 1 and not pool_started():
        return multiprocessing.get_context("fork")
    if "forkserver" in methods:
        context = multiprocessing.get_context("forkserver")
        context.set_forkserver_preload(["phasetumour.simulation", "phasetumour.sweep.task"])
        return context
    return multiprocessing.get_context("spawn")


def run_local(tasks, workers=None, progress=True):
    """Run ``tasks`` on a ``ProcessPoolExecutor`` of ``workers`` processes (default:
    one per core), the cores shared out among them for the compiled kernels' threads."""
    workers = min(workers or default_workers(), max(len(tasks), 1))
    threads = max(1, available_cores() // workers)
    tasks = [dataclasses.replace(task, threads=threads) for task in tasks]
    with ProcessPoolExecutor(max_workers=workers, mp_context=_context()) as pool:
        futures = [pool.submit(run_task, task) for task in tasks]
        try:
            return _collect(tasks, futures, futures_completed, progress)
        except KeyboardInterrupt:
            for future in futures:
                future.cancel()
            raise


def connect(address):
    """A ``dask.distributed.Client`` of the scheduler at ``address``.

    Raises
    ------
    UserError
        When dask.distributed is not installed or the scheduler cannot be reached.
    """
    try:
        from dask.distributed import Client
    except ImportError:
        raise UserError("--scheduler: dask.distributed is not installed (pip install "
                        "'phasetumour[sweep]')") from None
    try:
        return Client(address, timeout="10s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise UserError(f"--scheduler {address}: cannot connect ({exc})") from None


def run_dask(tasks, client, progress=True):
    """Run ``tasks`` on the Dask cluster of ``client`` (:func:`connect`); its workers
    must import phasetumour and reach the tasks' paths. Each run's kernels use one
    thread (``Task.threads``): the cluster's parallelism is its runs."""
    from dask.distributed import as_completed

    token = uuid.uuid4().hex[:8]
    # a key of our own per run: a pure key would hand back a result another client
    # computed before the files changed
    futures = [client.submit(run_task, task, key=f"phasetumour-{task.name}-{token}",
                             pure=False, retries=0) for task in tasks]
    return _collect(tasks, futures, as_completed, progress)
