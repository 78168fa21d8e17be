r"""The cores: how many threads the compiled kernels use, and reductions that do not
depend on that number.

The hot kernels (the multigrid's sweeps, the projected SOR of the Allen-Cahn step, the
products and the assembly) run their loops with numba's ``prange`` on
``numba.get_num_threads()`` threads, all the cores by default. A sweep colour by
colour stays the same to the bit on any number of threads: no two cells of one colour
depend on each other. A sum does not: so the sums here add fixed blocks of ``BLOCK``
terms, each block on one thread in order, then the blocks in order, and a run gives the
same numbers on one core as on eight.

The threads only pay on a core of their own. With one other busy process on the two
cores here, a step at epsilon = 0.01 took 88.7 ms on two threads against 31.5 ms on
one (a parallel region waits for its slowest thread, and a thread that has lost its
core waits for a time slice), while on an idle machine it took 24.4 ms against 32.7
ms. So a run does not trust either: :class:`ThreadTuner` times a few steps on the other
count now and then and keeps the faster. The results are the same either way.

Loops shorter than ``PARALLEL_MIN`` run on the calling thread: starting a parallel
region costs a few microseconds (2.6-3.8 us measured with the OpenMP layer), the time
of a sweep over a couple of thousand cells. :func:`twin` compiles one loop both ways.

A kernel's loop body is written out in the loop, not in a helper called per row: numba
passes each array argument of a call with its reference count, and a Gauss-Seidel row
through a helper took 3-4 times as long as written inline, inlined or not (measured on
82k cells: 1.13 against 3.16 with ``inline="always"`` and 4.83 without, in products).

numba's cache does not see a change of these constants from another module: after
editing them, delete the ``__pycache__`` folders (or set ``NUMBA_CACHE_DIR``).
"""

import contextlib
import os
import time
import types

import numba
import numpy as np
from numba import prange

from .jit import jit, unsigned

#: Terms per block of a reduction (:func:`dot`).
BLOCK = 4096
#: Fewer iterations than this and a loop stays on one thread.
PARALLEL_MIN = 4096


def available_cores():
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


#: Set by :func:`fix_threads`: the count the user chose, which no tuner changes.
fixed = None


def set_threads(count):
    """Let the kernels use ``count`` threads (at least one, at most numba's pool)."""
    numba.set_num_threads(max(1, min(int(count), numba.config.NUMBA_NUM_THREADS)))


def check_thread_count(count):
    """``ValueError`` naming a count outside 1 to numba's pool (``NUMBA_NUM_THREADS``)."""
    most = numba.config.NUMBA_NUM_THREADS
    if not 1 <= count <= most:
        raise ValueError(f"must lie in 1..{most} (NUMBA_NUM_THREADS = {most}), got {count}")


def fix_threads(count):
    """The kernels on exactly ``count`` threads for the rest of the process, whatever
    the machine's load (``--threads``); see :func:`check_thread_count`."""
    global fixed
    check_thread_count(count)
    set_threads(count)
    fixed = count


def release_threads():
    """Undo :func:`fix_threads`: all of numba's threads, tuned again."""
    global fixed
    fixed = None
    set_threads(numba.config.NUMBA_NUM_THREADS)


def query_workers():
    """Threads for scipy's KD-tree queries: the kernels' own count, so that the tuner
    and ``--threads`` hold for them too (a query's answer does not depend on it)."""
    return numba.get_num_threads()


@contextlib.contextmanager
def threads(count):
    """The kernels on ``count`` threads inside the block, as before after it."""
    before = numba.get_num_threads()
    set_threads(count)
    try:
        yield
    finally:
        numba.set_num_threads(before)


def twin(func):
    """``func``, whose loops are ``prange``, compiled twice: on the calling thread (where
    ``prange`` is ``range``) and on all threads. Two functions, so that numba caches
    each under its own name."""
    serial = jit(func)
    copy = types.FunctionType(func.__code__, func.__globals__, func.__name__ + "_parallel",
                              func.__defaults__, func.__closure__)
    copy.__qualname__ = func.__qualname__ + "_parallel"
    copy.__module__, copy.__doc__ = func.__module__, func.__doc__
    return serial, jit(copy, parallel=True)


def pool_started():
    """Whether numba has started its threads in this process (after which a fork may
    not use them: GNU OpenMP does not survive a fork)."""
    from numba.np.ufunc import parallel as numba_parallel

    # private to numba (tests/test_sweep.py notices a rename); unknown counts as started
    return bool(getattr(numba_parallel, "_is_initialized", True))


class ThreadTuner:
    """Tracker: the kernels on all the threads or on one, whichever makes the steps
    faster, asked again and again as the run goes (the machine's load changes).

    After ``first`` steps, and then after a period that doubles up to ``longest`` steps
    each time the count in use wins, ``trial`` steps run on the other count; their
    median time is compared with that of the ``trial`` steps before them, and the other
    count is kept if it is faster by a tenth. Nothing changes where numba has one
    thread (``NUMBA_NUM_THREADS=1``) or the count was fixed (:func:`fix_threads`), and
    the count of before the run is set back at its end. ``choices`` records (step,
    threads) at every switch.
    """

    def __init__(self, trial=4, first=10, longest=640, clock=time.perf_counter):
        self.trial, self.first, self.longest, self.clock = trial, first, longest, clock
        self.choices = []

    def start(self, state, n_steps):
        self.before = numba.get_num_threads()
        self.current = self.before
        self.period = self.first
        self._times, self._tried, self._trying = [], [], False
        self._last = self.clock()

    def step(self, state):
        now = self.clock()
        seconds, self._last = now - self._last, now
        if self.before == 1 or fixed is not None:
            return
        if self._trying:
            self._tried.append(seconds)
            if len(self._tried) == self.trial:
                self._decide(state)
            return
        self._times.append(seconds)
        if len(self._times) >= self.period:
            # the next step runs on the other count
            self._trying = True
            numba.set_num_threads(self._other)

    @property
    def _other(self):
        return 1 if self.current > 1 else self.before

    def _decide(self, state):
        tried = float(np.median(self._tried))
        kept = float(np.median(self._times[-self.trial:]))
        if tried < 0.9 * kept:
            self.current = self._other
            self.period = self.first
            self.choices.append((state.step, self.current))
        else:
            self.period = min(2 * self.period, self.longest)
        numba.set_num_threads(self.current)
        self._times, self._tried, self._trying = [], [], False

    def finish(self, state, reason):
        numba.set_num_threads(self.before)


@jit
def n_blocks(n):
    """Blocks of :data:`BLOCK` terms that cover ``n``."""
    return (n + BLOCK - 1) // BLOCK


def _block_dots(a, b, n, partial):
    for blk in prange(partial.size):
        s = 0.0
        for i in range(unsigned(blk * BLOCK), unsigned(min(n, (blk + 1) * BLOCK))):
            s += a[i] * b[i]
        partial[blk] = s


_block_dots_serial, _block_dots_parallel = twin(_block_dots)


@jit
def dot(a, b, n):
    r""":math:`\sum_{i<n} a_i b_i`, block by block (the same on any number of threads)."""
    partial = np.empty(n_blocks(n))
    if n < PARALLEL_MIN:
        _block_dots_serial(a, b, n, partial)
    else:
        _block_dots_parallel(a, b, n, partial)
    s = 0.0
    for blk in range(partial.size):
        s += partial[blk]
    return s
