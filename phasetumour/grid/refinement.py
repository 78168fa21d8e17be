r"""Where the grid must be fine: the refinement rules of docs/design.md §4.3.

Three target sizes: ``h_fine`` on the diffuse interface :math:`|\varphi| < 1` widened by a
buffer band, ``h_interior`` where :math:`\varphi = 1` and ``h_coarse`` where
:math:`\varphi = -1`. A rule is a callable ``rules(x, y, h, level) -> bool`` telling
:func:`~phasetumour.grid.quadtree.build_quadtree` which nodes to split.
"""

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from ..core.parallel import query_workers
from .morton import morton_key
from .neighbours import with_neighbours
from .quadtree import cell_size, level_for
from .tree import from_leaves as _from_leaves
from .tree import build_tree


@dataclass(frozen=True)
class Levels:
    """Levels of the three target sizes on a box (``coarse <= interior <= fine``) in
    ``dim`` dimensions."""

    box: float
    coarse: int
    interior: int
    fine: int
    dim: int = 2

    @classmethod
    def from_sizes(cls, box, h_fine, h_interior, h_coarse, dim=2):
        fine = level_for(box, h_fine)
        coarse = min(level_for(box, h_coarse), fine)
        interior = min(max(level_for(box, h_interior), coarse), fine)
        return cls(box=float(box), coarse=coarse, interior=interior, fine=fine, dim=dim)

    @property
    def h_fine(self):
        return cell_size(self.box, self.fine)


def _half_diagonal(h, dim):
    # h sqrt(d) / 2, written so that 2D gives the h / sqrt(2) of before to the bit
    return h / np.sqrt(4.0 / dim)


def shape_rules(levels, signed_distance, half_width):
    """Rules from the signed distance of the initial curve.

    A node is split towards ``h_fine`` if it may hold a point within ``half_width``
    (interface half-width plus buffer) of the curve, and towards ``h_interior`` if it
    may hold a point inside. Both tests are exact because ``|grad d| = 1``.
    """
    def rules(centre, h, level):
        d = signed_distance(*centre)
        reach = _half_diagonal(h, levels.dim)
        split = np.abs(d) < half_width + reach
        if level < levels.interior:
            split |= d > -reach
        return split
    return rules


#: Slack of the distance bounds that spare queries (times the box): far above the
#: rounding of centres and distances (1e-16 of the box), far below any cell.
BOUND_SLACK = 1e-9


def _inner_tree(levels, grid, inner):
    """KD-tree of the interior leaves' centres, one a cell of level ``interior - 1``.

    The interior rule asks nodes of levels below ``interior`` whether they hold an
    interior centre. A leaf of level ``interior`` or finer has its centre at least
    half its size inside every coarser node holding it, so the node holds it iff it
    holds the leaf's ancestor cell of level ``interior - 1``, and any one of the
    centres in that cell answers for all (at 84k cells 2976 of 27304). Coarser interior
    leaves, whose centres may lie on a node's side, are all kept.
    """
    if not inner.any():
        return None
    cells = np.flatnonzero(inner)
    if levels.interior >= 1:
        fine = grid.level[cells] >= levels.interior
        # the ancestors' keys, non-decreasing as the leaves are in Morton order
        shift = levels.dim * (grid.max_level - (levels.interior - 1))
        ancestor = grid.morton[cells[fine]] >> shift
        first = np.ones(ancestor.size, dtype=bool)
        first[1:] = ancestor[1:] != ancestor[:-1]
        cells = np.concatenate([cells[fine][first], cells[~fine]])
    return cKDTree(np.column_stack([c[cells] for c in grid.centre]))


def phase_rules(levels, grid, phi, buffer):
    """Rules from the phase field on the current grid.

    The fine band is every point within ``buffer`` of a cell with :math:`|\\varphi| < 1`;
    the interior is every cell with :math:`\\varphi = 1`.

    A node is split towards the band if its centre is nearer than ``reach`` to a band
    centre (the KD-tree's distance). Most nodes of the fine levels need no query: the
    band centre nearest to a node's parent (its witness) bounds the node's distance
    from above, and a bound below ``reach`` by :data:`BOUND_SLACK` decides the split as
    the query would (the query's distance is never above the witness's). The witness
    is handed down to the children of a node that was not asked.
    """
    band = np.abs(phi) < 1.0
    inner = phi >= 1.0
    dim = levels.dim
    h_band = grid.h[band].max() if band.any() else 0.0
    band_pts = np.column_stack([c[band] for c in grid.centre])
    band_tree = cKDTree(band_pts) if band.any() else None
    inner_tree = _inner_tree(levels, grid, inner)
    slack = BOUND_SLACK * levels.box
    known = {"level": None}  # the last level asked: its nodes' keys, sorted, and witnesses

    def band_split(centre, h, level, pts):
        reach = buffer + _half_diagonal(h, dim) + _half_diagonal(h_band, dim)
        position = tuple(np.rint((c + levels.box) / h - 0.5).astype(np.int64) for c in centre)
        key = morton_key(*position)
        witness = np.full(pts.shape[0], -1)
        if known["level"] == level - 1 and known["key"].size:
            parent = key >> dim  # the Z-order key of the parent's position
            at = np.minimum(np.searchsorted(known["key"], parent), known["key"].size - 1)
            witness = np.where(known["key"][at] == parent, known["witness"][at], -1)
        sure = witness >= 0
        near = band_pts[witness[sure]]
        bound = np.sqrt(sum((c[sure] - near[:, a]) ** 2 for a, c in enumerate(centre)))
        sure[sure] = bound < reach - slack
        ask = ~sure
        dist, found = band_tree.query(pts[ask], distance_upper_bound=reach,
                                      workers=query_workers())
        split = sure.copy()
        split[ask] = dist < reach
        witness[ask] = np.where(found < band_pts.shape[0], found, -1)
        if key.size > 1 and not np.all(key[1:] > key[:-1]):
            order = np.argsort(key)
            key, witness = key[order], witness[order]
        known.update(level=level, key=key, witness=witness)
        return split

    def rules(centre, h, level):
        split = np.zeros(centre[0].shape, bool)
        pts = np.column_stack(centre)
        if band_tree is not None:
            split = band_split(centre, h, level, pts)
        if level < levels.interior and inner_tree is not None:
            # A node holds an interior leaf iff that leaf's centre lies in it (asked of
            # the nodes not split yet: the others stay split either way).
            rest = ~split
            dist, _ = inner_tree.query(pts[rest], p=np.inf, distance_upper_bound=h / 2,
                                       workers=query_workers())
            split[rest] = dist < h / 2
        return split
    return rules


def grid_for_shape(levels, signed_distance, half_width):
    """Initial quadtree for a curve given by its signed distance."""
    return build_tree(levels.box, levels.coarse, levels.fine,
                      shape_rules(levels, signed_distance, half_width), levels.dim)


def grid_for_phase(levels, grid, phi, buffer):
    """Quadtree adapted to the phase field ``phi`` living on ``grid``."""
    return build_tree(levels.box, levels.coarse, levels.fine,
                      phase_rules(levels, grid, phi, buffer), levels.dim)


def grid_from_cells(levels, centre, h):
    """The tree whose leaves have centres ``centre`` (a tuple of ``dim`` arrays: x, y
    and in 3D z) and sizes ``h`` (a snapshot's): the grid that was, to the bit, or
    ``ValueError`` if they are not such leaves."""
    box = levels.box
    centre = tuple(np.asarray(c) for c in centre)
    dim = len(centre)
    level = np.rint(np.log2(2.0 * box / np.asarray(h))).astype(np.int64)
    size = 2.0 * box / np.left_shift(1, level)
    position = tuple(np.rint((c + box) / size - 0.5).astype(np.int64) for c in centre)
    fits = (level.size > 0 and level.min() >= 0 and level.max() <= levels.fine
            and np.array_equal(size, h)
            and all(np.array_equal(-box + (p + 0.5) * size, c)
                    for p, c in zip(position, centre))
            and np.isclose(np.sum(size ** dim), (2.0 * box) ** dim, rtol=1e-12, atol=0.0))
    if not fits:
        raise ValueError("the cells are not leaves of this scenario's tree")
    grid = _from_leaves(box, levels.fine, level, position)
    if not all(np.array_equal(a, c) for a, c in zip(grid.centre, centre)):
        raise ValueError("the cells are not in the order of this scenario's tree")
    return grid


#: Most dilation passes :func:`fine_margin` makes to find the leaves it measures.
MAX_HOPS = 16


def fine_margin(grid, levels, reach=np.inf):
    r"""Per leaf, distance from its centre to the nearest coarser-than-fine leaf's centre
    less that leaf's half-size.

    Zero on coarser leaves, infinite when the grid is uniformly fine, and infinite
    beyond ``reach`` (values between ``reach`` and infinity may be either): the
    simulation only asks whether a cell with :math:`|\varphi| < 1` is closer than a
    guard distance, and regrids then. Only the fine leaves a few faces from a coarser
    one are measured: a leaf with margin :math:`m` is at most :math:`m` from that
    leaf's region, so at most :math:`\lceil\sqrt d\, m / h\rceil + 1` fine faces away.
    Measured at 83k cells with the stepper's guard: 31 ms against 74 ms for every fine
    leaf.
    """
    fine = grid.level == levels.fine
    margin = np.full(grid.n_cells, np.inf)
    if fine.all():
        return margin
    margin[~fine] = 0.0
    measured = fine
    hops = np.ceil(np.sqrt(grid.dim) * reach / levels.h_fine) + 1
    if hops <= MAX_HOPS:  # else a dilation pass per hop costs more than it spares
        measured = fine & with_neighbours(grid.stencil, ~fine, int(hops))
    coarse_h = grid.h[~fine]
    tree = cKDTree(np.column_stack([c[~fine] for c in grid.centre]))
    dist, idx = tree.query(np.column_stack([c[measured] for c in grid.centre]),
                           distance_upper_bound=reach + coarse_h.max() / 2,
                           workers=query_workers())
    found = idx < coarse_h.size
    cells = np.flatnonzero(measured)
    margin[cells[found]] = dist[found] - coarse_h[idx[found]] / 2
    return margin
