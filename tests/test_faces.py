"""The face and stencil kernels against the numpy and scipy versions they replaced: the
same arrays, in the same order, to the bit and the dtype."""

import numpy as np
import pytest
import scipy.sparse as sp

from phasetumour.grid.faces import leaf_at
from phasetumour.grid.tree import build_tree, uniform_tree


def reference_faces(level, position, morton, box, max_level):
    """Each leaf finds the leaves across its sides by a search of all the keys."""
    dim = len(position)
    h = 2.0 * box / np.left_shift(1, level)
    span = np.left_shift(1, max_level - level)
    n = 1 << max_level
    corner = tuple(p * span for p in position)
    leaf = np.arange(level.size)
    measure = h ** (dim - 1)
    a_list, b_list, len_list, dist_list, axis_list = [], [], [], [], []
    for axis in range(dim):
        for sign in (1, -1):
            step = span if sign == 1 else -1
            across = tuple(c + step if a == axis else c for a, c in enumerate(corner))
            inside = (across[axis] >= 0) & (across[axis] < n)
            c = leaf[inside]
            other = leaf_at(morton, *(q[inside] for q in across))
            jump = level[c] - level[other]
            same = (jump == 0) & (sign == 1)
            hanging = jump == 1
            for keep, dist in ((same, h[c]), (hanging, 1.5 * h[c])):
                lower, upper = (c[keep], other[keep]) if sign == 1 else (other[keep], c[keep])
                a_list.append(lower)
                b_list.append(upper)
                len_list.append(measure[c][keep])
                dist_list.append(dist[keep])
                axis_list.append(np.full(lower.size, axis, dtype=np.int8))
    return tuple(np.concatenate(x) for x in (a_list, b_list, len_list, dist_list, axis_list))


def reference_stencil(faces, n_cells):
    """scipy's COO-to-CSR conversion, columns sorted."""
    w = faces.transmissibility
    diag = np.arange(n_cells)
    rows = np.concatenate([faces.a, faces.b, diag])
    cols = np.concatenate([faces.b, faces.a, diag])
    weight = np.concatenate([w, w, np.zeros(n_cells)])
    csr = sp.coo_matrix((weight, (rows, cols)), shape=(n_cells, n_cells)).tocsr()
    csr.sort_indices()
    indptr = csr.indptr.astype(np.int64)
    indices = csr.indices.astype(np.int64)
    row_of = np.repeat(np.arange(n_cells), np.diff(indptr))
    return indptr, indices, csr.data, np.flatnonzero(indices == row_of)


def band(radius, width):
    def rules(centre, h, level):
        r = np.sqrt(sum(c * c for c in centre))
        return np.abs(r - radius) < width + h * np.sqrt(len(centre)) / 2
    return rules


def corner(centre, h, level):
    return (centre[0] + centre[-1] > 1.2) | (np.abs(centre[0]) < h)


TREES = [(uniform_tree, (1.0, 0)), (uniform_tree, (1.0, 3)), (uniform_tree, (1.5, 2, 3)),
         (build_tree, (1.0, 1, 9, band(0.5, 0.01))), (build_tree, (2.0, 2, 8, corner)),
         (build_tree, (1.0, 1, 6, band(0.6, 0.05), 3)), (build_tree, (1.0, 0, 5, corner, 3))]


@pytest.mark.parametrize("make, args", TREES)
def test_faces_and_stencil_are_those_of_the_numpy_and_scipy_versions(make, args):
    tree = make(*args)
    f = tree.faces
    expected = reference_faces(tree.level, tree.position, tree.morton, tree.box,
                               tree.max_level)
    for ours, theirs in zip((f.a, f.b, f.length, f.dist, f.axis), expected):
        assert ours.dtype == theirs.dtype and np.array_equal(ours, theirs)
    st = tree.stencil
    for ours, theirs in zip((st.indptr, st.indices, st.weight, st.diag),
                            reference_stencil(f, tree.n_cells)):
        assert ours.dtype == theirs.dtype and np.array_equal(ours, theirs)
