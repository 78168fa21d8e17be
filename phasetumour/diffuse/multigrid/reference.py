"""The tree hierarchy as a pyamg ``MultilevelSolver``: the reference of the compiled
cycle, and the way to drive pyamg with it."""

import numpy as np
import scipy.sparse as sp
from pyamg.multilevel import MultilevelSolver
from pyamg.relaxation.smoothing import change_smoothers


def as_pyamg(multigrid):
    """A pyamg solver whose levels are those of ``multigrid`` (refreshed first).

    Inactive cells have zero rows in the interpolation; the restriction is
    ``omega`` times its transpose, the coarse operators are the multigrid's own (the
    Galerkin products with their flux scaled, :func:`.kernels.galerkin`), and the
    smoothers are forward then backward Gauss-Seidel, as in the compiled cycle.
    The levels are numbered colour by colour as stored, which is also the order pyamg
    sweeps in: level 0's unknowns are ``x[multigrid.hierarchy.permutation]``.
    """
    h = multigrid.hierarchy
    levels = []
    for lev in range(h.n_levels):
        indptr, indices = h.level_pattern(lev)
        n = h.sizes[lev]
        data = multigrid.data[h.nnz_offset[lev]:h.nnz_offset[lev + 1]]
        level = MultilevelSolver.Level()
        level.A = sp.csr_matrix((data.copy(), indices, indptr - indptr[0]), shape=(n, n))
        if lev < h.n_levels - 1:
            active = multigrid.active[h.cell_offset[lev]:h.cell_offset[lev + 1]]
            agg = h.level_aggregate(lev)
            P = sp.csr_matrix((active.astype(float), (np.arange(n), agg)),
                              shape=(n, h.sizes[lev + 1]))
            level.P = P
            level.R = (multigrid.omega * P.T).tocsr()
        levels.append(level)
    ml = MultilevelSolver(levels, coarse_solver="pinv")
    change_smoothers(ml, presmoother=("gauss_seidel", {"sweep": "forward"}),
                     postsmoother=("gauss_seidel", {"sweep": "backward"}))
    return ml
