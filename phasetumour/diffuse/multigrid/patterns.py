r"""CSR patterns of the hierarchy's levels: a level renumbered colour by colour, and the
pattern of the Galerkin product :math:`P^T A P` of a piecewise-constant interpolation.

Both were scipy sparse products (fancy indexing, ``P.T @ A @ P``, ``sort_indices``);
these kernels give the same arrays, to the index (scipy's versions are the references
of ``tests/test_patterns.py``), without the sparse-matrix machinery: a regrid builds
every level once. Patterns have sorted columns per row and no duplicate entries.
"""

import numpy as np

from ...core.jit import jit, unsigned
from ...grid.csr import sort_row


@jit
def _renumber(indptr, indices, perm, new, out_indptr, out_indices, out_entry, diag):
    for r in range(perm.size):
        new[unsigned(perm[r])] = r
    out_indptr[0] = 0
    m = 0
    for r in range(perm.size):
        old = perm[r]
        start = m
        for k in range(unsigned(indptr[old]), unsigned(indptr[old + 1])):
            out_indices[unsigned(m)] = new[unsigned(indices[k])]
            out_entry[unsigned(m)] = k
            m += 1
        sort_row(out_indices, out_entry, start, m)
        out_indptr[r + 1] = m
        diag[r] = -1
        for k in range(start, m):
            if out_indices[unsigned(k)] == r:
                diag[r] = k


def renumbered(indptr, indices, perm):
    """The CSR pattern with cell ``r`` the old cell ``perm[r]``, columns sorted: its
    ``indptr``, ``indices``, the old stored entry of every new one, the new number of
    every old cell, and the position of every row's diagonal entry (all int64;
    ``ValueError`` if a row has none)."""
    n = indptr.size - 1
    perm = np.ascontiguousarray(perm, dtype=np.int64)
    if perm.size != n:
        raise ValueError(f"a permutation of {n} cells has {perm.size}")
    new = np.empty(n, dtype=np.int64)
    out_indptr = np.empty(n + 1, dtype=np.int64)
    out_indices = np.empty(indices.size, dtype=np.int64)
    out_entry = np.empty(indices.size, dtype=np.int64)
    diag = np.empty(n, dtype=np.int64)
    _renumber(np.ascontiguousarray(indptr, dtype=np.int64),
              np.ascontiguousarray(indices, dtype=np.int64), perm, new, out_indptr,
              out_indices, out_entry, diag)
    if n and diag.min() < 0:
        raise ValueError("a row of the pattern has no diagonal entry")
    return out_indptr, out_indices, out_entry, new, diag


@jit
def _coarse(indptr, indices, aggregate, out_indptr, out_indices, seen):
    n = aggregate.size
    r = 0
    m = 0
    out_indptr[0] = 0
    for I in range(out_indptr.size - 1):
        start = m
        # the fine rows of aggregate I are one run (the aggregates are numbered in order)
        while r < n and aggregate[r] == I:
            for k in range(unsigned(indptr[r]), unsigned(indptr[r + 1])):
                C = aggregate[unsigned(indices[k])]
                if seen[unsigned(C)] != I:
                    seen[unsigned(C)] = I
                    q = m
                    while q > start and out_indices[unsigned(q - 1)] > C:
                        out_indices[unsigned(q)] = out_indices[unsigned(q - 1)]
                        q -= 1
                    out_indices[unsigned(q)] = C
                    m += 1
            r += 1
        out_indptr[I + 1] = m
    return m


def coarse_pattern(indptr, indices, aggregate, n_coarse):
    """``indptr``, ``indices`` (int64, sorted columns) of :math:`P^T A P` for the
    pattern of ``A`` and :math:`P_{iI} = 1` if ``aggregate[i] == I``: coarse entry
    ``(I, J)`` wherever a fine entry joins a cell of ``I`` to one of ``J``.

    The aggregates must be numbered in the order of their cells (``aggregate``
    non-decreasing, as :func:`~.hierarchy._coarsen` makes them), so each coarse row is
    gathered from one run of fine rows.
    """
    aggregate = np.ascontiguousarray(aggregate, dtype=np.int64)
    steps = np.diff(aggregate)
    if aggregate.size != indptr.size - 1 or (aggregate.size and (
            aggregate[0] != 0 or aggregate[-1] != n_coarse - 1 or steps.min(initial=0) < 0
            or steps.max(initial=0) > 1)):
        raise ValueError("the aggregates must number the cells' runs 0, 1, ... in order")
    out_indptr = np.empty(n_coarse + 1, dtype=np.int64)
    out_indices = np.empty(indices.size, dtype=np.int64)
    seen = np.full(n_coarse, -1, dtype=np.int64)
    m = _coarse(np.ascontiguousarray(indptr, dtype=np.int64),
                np.ascontiguousarray(indices, dtype=np.int64), aggregate, out_indptr,
                out_indices, seen)
    return out_indptr, out_indices[:m].copy()
