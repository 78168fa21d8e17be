"""Cut-cell geometry (``parametric.cutcell``) against the divergence theorem and against the
shapely clipping of ``parametric.cutcell_shapely``."""

import numpy as np
import pytest

from parametric.curve import edge_lengths, edge_normals
from parametric.cutcell import cut_cells
from parametric.cutcell_shapely import cut_cells_shapely

from test_bulk import star

GRID_ALIGNED = {
    "L": (np.array([[0, 0], [1, 0], [1, 1], [0.5, 1], [0.5, 0.5], [0, 0.5]], float), 0.25),
    "steps": (np.array([[0.7, 0.3], [0.7, 0.4], [0.7, 0.9], [0.2, 0.9], [0.2, 0.7], [0.1, 0.7],
                        [0.1, 0.6], [0.0, 0.6], [0.0, 0.0], [0.5, 0.0], [0.5, 0.1], [0.7, 0.1]]),
              0.1),
}


def random_polygons(count, seed, snapped):
    """Random star-shaped polygons; ``snapped`` puts every vertex on the half-cell lattice,
    so that many edges lie on grid lines and many vertices on grid corners."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        n = rng.integers(5, 40)
        theta = np.sort(rng.uniform(0, 2 * np.pi, n))
        r = rng.uniform(0.3, 1.0, n)
        v = np.column_stack([r * np.cos(theta), r * np.sin(theta)])
        h = float(rng.choice([0.03, 0.05, 0.1, 0.125, 0.25]))
        if snapped:
            v = np.round(v / h * 2) * h / 2
            v = v[np.any(v != np.roll(v, 1, axis=0), axis=1)]
        yield v, h


def divergence_defect(geom, v):
    r"""Largest defect, in cells, of: total area and length; on every cell the divergence
    theorem with :math:`F = (x - x_C, 0)` and :math:`(0, y - y_C)`, exact for polygons."""
    h, c = geom.h, geom.piece_cell
    area = 0.5 * np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1])
    defects = [abs(geom.fraction.sum() * h * h - area) / h**2,
               abs(geom.piece_length.sum() - edge_lengths(v).sum()) / h]
    for axis, centre in ((0, geom.x), (1, geom.y)):
        pieces = np.bincount(c, geom.piece_length * (geom.piece_midpoint[:, axis] - centre[c])
                             * geom.piece_normal[:, axis], geom.n_cells)
        faces = 0.5 * h * h * geom.apertures[:, 2 * axis:2 * axis + 2].sum(axis=1)
        defects.append(np.abs(faces + pieces - geom.fraction * h * h).max() / h**2)
    return max(defects)


@pytest.mark.parametrize("method", [cut_cells, cut_cells_shapely])
@pytest.mark.parametrize("shape", ["star", "L", "steps"])
def test_cut_cell_geometry(shape, method):
    v, h = (star(500), 0.037) if shape == "star" else GRID_ALIGNED[shape]
    geom = method(v, h)
    assert divergence_defect(geom, v) < 1e-12
    assert (geom.fraction > 0).all() and (geom.fraction <= 1).all()
    # Pieces carry their edge's normal, and the barycentric weights rebuild the midpoint.
    assert np.allclose(geom.piece_normal, edge_normals(v)[geom.piece_edge])
    e = geom.piece_edge
    rebuilt = (geom.piece_weights[:, :1] * v[e] + geom.piece_weights[:, 1:]
               * v[(e + 1) % len(v)])
    assert np.allclose(rebuilt, geom.piece_midpoint, rtol=0, atol=1e-12)
    # Linear data is evaluated exactly at the pieces.
    lin = 2.0 * v[:, 0] - v[:, 1]
    mid = geom.piece_midpoint
    assert np.allclose(geom.vertex_data_at_pieces(lin), 2.0 * mid[:, 0] - mid[:, 1])


def same_cells(a, b):
    """Same kept cells, fractions and centroids (to round-off; a sliver's centroid, from
    its pieces, to 1e-3 cells: its moments are lost to round-off in the edge integrals)."""
    if a.n_cells != b.n_cells or (a.i != b.i).any() or (a.j != b.j).any():
        return False
    off = np.abs(a.centroid - b.centroid).max(axis=1) / a.h
    return (np.allclose(a.fraction, b.fraction, rtol=0, atol=1e-12)
            and (off[a.fraction >= 1e-6] < 1e-9).all() and (off < 1e-3).all())


def same_geometry(a, b):
    pieces = [sorted(zip(g.piece_cell, g.piece_edge, np.round(g.piece_length / g.h, 9)))
              for g in (a, b)]
    return (same_cells(a, b) and pieces[0] == pieces[1]
            and np.allclose(a.apertures, b.apertures, rtol=0, atol=1e-12))


def centroids_in_their_cells(geom):
    lo = geom.origin + geom.h * np.column_stack([geom.i, geom.j])
    return ((geom.centroid >= lo - 1e-12).all()
            and (geom.centroid <= lo + geom.h * (1 + 1e-12)).all())


@pytest.mark.parametrize("snapped", [False, True])
def test_matches_shapely_clipping(snapped):
    """Cell by cell the same cells, fractions, centroids, apertures and pieces as the
    shapely reference, wherever the reference itself satisfies the divergence theorem."""
    compared = 0
    for v, h in random_polygons(80, seed=3, snapped=snapped):
        try:
            reference = cut_cells_shapely(v, h)
        except ValueError:  # a snapped polygon that touches itself
            continue
        if divergence_defect(reference, v) > 1e-12:
            continue
        geom = cut_cells(v, h)
        assert same_geometry(geom, reference) and centroids_in_their_cells(geom)
        compared += 1
    assert compared >= 40


def test_conserves_on_degenerate_polygons():
    """Edges on grid lines and vertices on grid corners: the divergence theorem holds on
    every cell, and the cells match the shapely clipping's. (The clipping fails the theorem
    on some of these, by a quarter or half a cell: a face that lies partly on the
    boundary.)"""
    checked = 0
    for v, h in random_polygons(120, seed=4, snapped=True):
        try:
            geom = cut_cells(v, h)
        except ValueError:  # a snapped polygon that touches itself
            continue
        assert divergence_defect(geom, v) < 1e-12
        # the clipping's faces can be wrong here, its cells are not
        assert same_cells(geom, cut_cells_shapely(v, h)) and centroids_in_their_cells(geom)
        checked += 1
    assert checked >= 60


def test_a_sliver_cell_keeps_its_centroid_inside_it():
    """A notch whose tip dips 3e-9 cells below a grid line, under a tall column of tissue:
    the sliver's moments are differences of the column sums (round-off), so its centroid
    comes from its boundary pieces and lies at the tip."""
    h = 0.01
    line = -1.0 - h + round(1.0 / h + 1) * h  # the grid line nearest y = 0
    tip = np.array([0.003, line - 3e-9 * h])
    v = np.array([[-1, -1], [-0.6, -1], [-0.6, 0.5], tip, [0.6, 0.5], [0.6, 1], [-1, 1]])
    geom = cut_cells(v, h)
    assert centroids_in_their_cells(geom)
    k = np.argmin(geom.fraction)
    assert geom.fraction[k] < 1e-8
    assert np.abs(geom.centroid[k] - tip).max() < 1e-6 * h


def test_kernels_match_their_numpy_references():
    """The compiled sub-segments, apertures, moments and kept cells against the numpy
    functions of ``parametric.cutcell``, on polygons with and without edges along grid
    lines."""
    from parametric import cutcell, cutcell_kernels

    cases = [(star(300), 0.07), (star(97, centre=(0.31, -0.2)), 0.1)]
    cases += list(random_polygons(40, seed=7, snapped=False))
    cases += list(random_polygons(40, seed=8, snapped=True))
    cases += list(GRID_ALIGNED.values())
    h = 0.01  # the sliver of test_a_sliver_cell_keeps_its_centroid_inside_it
    tip = np.array([0.003, -1.0 - h + round(1.0 / h + 1) * h - 3e-9 * h])
    cases.append((np.array([[-1, -1], [-0.6, -1], [-0.6, 0.5], tip, [0.6, 0.5], [0.6, 1],
                            [-1, 1]]), h))
    slivers = 0
    for v, h in cases:
        try:
            v, h, origin, shape = cutcell.validated(v, h)
        except ValueError:
            continue
        q = (v - origin) / h
        q = np.where(np.abs(q - np.rint(q)) < cutcell.SNAP, np.rint(q), q)
        mine = cutcell_kernels.split(q, cutcell.TINY)
        theirs = cutcell._split(q)
        for a, b in zip(mine, theirs):
            assert a.shape == b.shape and np.array_equal(a, b)
        e, t0, t1, p0, p1 = theirs
        ci, cj = np.floor(0.5 * (p0 + p1)).astype(np.int64).T
        for a, b in zip(cutcell_kernels.moments(ci, cj, p0, p1, *shape),
                        cutcell._moments(ci, cj, p0, p1, shape)):
            assert np.abs(a - b).max() < 1e-13
        apertures = cutcell._apertures(q, shape)
        for a, b in zip(cutcell_kernels.apertures(q, *shape), apertures):
            assert a.shape == b.shape and np.abs(a - b).max() < 1e-13
        area, mx, my = cutcell._moments(ci, cj, p0, p1, shape)
        v = origin + h * q
        args = (e, t0, t1, p0, p1, area, mx, my)
        mine = cutcell_kernels.cells(v, origin[0], origin[1], h, *shape, *args,
                                     *(a.copy() for a in apertures), edge_normals(v),
                                     cutcell.SLIVER)
        theirs = cutcell._cells(v, origin, h, shape, *args, *(a.copy() for a in apertures),
                                edge_normals(v))
        for name, a, b in zip(cutcell.FIELDS, mine, theirs):
            assert a.shape == b.shape, name
            assert np.array_equal(a, b, equal_nan=True), name
        slivers += int((mine[4] < cutcell.SLIVER).any())
    assert slivers >= 1
