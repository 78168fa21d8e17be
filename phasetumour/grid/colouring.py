"""Greedy colouring of a cell graph: no two cells of one colour share a face.

Gauss-Seidel over the cells one colour after the other then updates, within a colour,
cells that do not depend on each other (no stall on the previous update, and the order
inside a colour is immaterial), and after a forward sweep from zero the equations of the
last colour hold exactly. In Morton order the greedy colouring of a uniform patch is the
red-black checkerboard; level jumps may add a third or fourth colour.
"""

import numpy as np

from ..core.jit import jit


@jit
def greedy_colours(indptr, indices):
    """The smallest colour (0, 1, ...) not taken by an earlier neighbour, cell by cell."""
    n = indptr.size - 1
    colour = np.full(n, -1, dtype=np.int64)
    for i in range(n):
        used = 0
        for k in range(indptr[i], indptr[i + 1]):
            c = colour[indices[k]]
            if c >= 0:
                used |= 1 << c
        c = 0
        while used & (1 << c):
            c += 1
        colour[i] = c
    return colour


def small_keys(key):
    """``key`` (non-negative integers) as uint8 when they fit: numpy sorts 8-bit keys
    stably by radix, in the same order as the int64 merge sort (measured at 84k cells:
    0.3 ms against 1.7-2.0 ms for by_colour). A greedy colouring of a 2:1 tree has a
    few colours."""
    if key.size and key.max() < 256:
        return key.astype(np.uint8)
    return key


def sweep_order(colour):
    """Cells colour by colour, the largest class last (its residual is the one a
    forward sweep from zero leaves exactly zero), each class in its given order; and
    where each class starts in that order, with the number of cells at the end (the
    last class starts at ``starts[-2]``)."""
    if colour.size == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(1, dtype=np.int64)
    counts = np.bincount(colour)
    rank = np.empty(counts.size, dtype=np.int64)
    rank[np.argsort(counts, kind="stable")] = np.arange(counts.size)
    key = rank[colour]
    order = np.argsort(small_keys(key), kind="stable").astype(np.int64)
    starts = np.concatenate([[0], np.cumsum(np.sort(counts))]).astype(np.int64)
    return order, starts


@jit
def in_colour_runs(order, mask, colour):
    """The cells of ``mask`` in the order ``order`` (``order[mask[order]]``) and where
    each run of one colour starts among them, with their number at the end; ``order``
    sorts the cells by colour (:attr:`~phasetumour.grid.tree.Tree.by_colour`), so each
    colour is one run. One pass, into room for every cell."""
    cells = np.empty(order.size, dtype=np.int64)
    starts = np.empty(order.size + 1, dtype=np.int64)
    count = 0
    runs = 0
    last = -1
    for r in range(order.size):
        c = order[r]
        if mask[c]:
            if count == 0 or colour[c] != last:
                starts[runs] = count
                runs += 1
                last = colour[c]
            cells[count] = c
            count += 1
    starts[runs] = count
    return cells[:count], starts[:runs + 1]
