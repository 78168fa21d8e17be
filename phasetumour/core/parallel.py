r"""The cores: how many threads the compiled kernels use, and reductions that do not
depend on that number.

The hot kernels (the multigrid's sweeps, the projected SOR of the Allen-Cahn step, the
products and the assembly) run their loops with numba's ``prange`` on
``numba.get_num_threads()`` threads, all the cores by default. A sweep colour by
colour stays the same to the bit on any number of threads: no two cells of one colour
depend on each other. A sum does not: so the sums here add fixed blocks of ``BLOCK``
terms, each block on one thread in order, then the blocks in order, and a run gives the
same numbers on one core as on eight.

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


def set_threads(count):
    """Let the kernels use ``count`` threads (at least one, at most numba's pool)."""
    numba.set_num_threads(max(1, min(int(count), numba.config.NUMBA_NUM_THREADS)))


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
    from numba.np.ufunc import parallel
    return bool(getattr(parallel, "_is_initialized", True))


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
