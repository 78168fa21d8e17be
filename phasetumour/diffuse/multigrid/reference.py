"""The tree hierarchy as a pyamg ``MultilevelSolver``: the reference of the compiled
cycle, and the way to drive pyamg with it."""

import numpy as np
import scipy.sparse as sp
from pyamg.multilevel import MultilevelSolver
from pyamg.relaxation.smoothing import change_smoothers


def as_pyamg(multigrid):
    """A pyamg solver whose levels are those of ``multigrid`` (refreshed first).

    Inactive cells have zero rows in the interpolation; the restriction is
    ``omega`` times its transpose, the coarse operators are the Galerkin products, and
    the smoothers are forward then backward Gauss-Seidel, as in the compiled cycle.
    Every level is permuted to its sweep order (red then black), since pyamg sweeps in
    the order of the rows: level 0's unknowns are ``x[h.level_order(0)]``.
    """
    h = multigrid.hierarchy
    levels = []
    for lev in range(h.n_levels):
        indptr, indices = h.level_pattern(lev)
        n = h.sizes[lev]
        data = multigrid.data[h.nnz_offset[lev]:h.nnz_offset[lev + 1]]
        level = MultilevelSolver.Level()
        order = h.level_order(lev)
        A = sp.csr_matrix((data.copy(), indices, indptr - indptr[0]), shape=(n, n))
        level.A = A[order][:, order].tocsr()
        if lev < h.n_levels - 1:
            active = multigrid.active[h.cell_offset[lev]:h.cell_offset[lev + 1]]
            agg = h.level_aggregate(lev)
            P = sp.csr_matrix((active.astype(float), (np.arange(n), agg)),
                              shape=(n, h.sizes[lev + 1]))
            P = P[order][:, h.level_order(lev + 1)].tocsr()
            level.P = P
            level.R = (multigrid.omega * P.T).tocsr()
        levels.append(level)
    ml = MultilevelSolver(levels, coarse_solver="pinv")
    change_smoothers(ml, presmoother=("gauss_seidel", {"sweep": "forward"}),
                     postsmoother=("gauss_seidel", {"sweep": "backward"}))
    return ml
