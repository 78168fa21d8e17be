r"""A 2:1-balanced quadtree of square cells on :math:`D = [-\mathrm{box}, \mathrm{box}]^2`.

Cells of level :math:`\ell` have size :math:`h_\ell = 2\,\mathrm{box}/2^\ell`. The tree is held
as one sorted array of node keys per level (``key = i * 2**level + j``); leaves are
nodes without children. Everything the kernels need is flattened into Morton-ordered
leaf arrays and a face list (:mod:`phasetumour.grid.faces`), so no Python object ever
reaches numba.
"""

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .colouring import greedy_colours
from .faces import Faces, Stencil, build_faces, build_stencil
from .morton import morton_key


def cell_size(box, level):
    """Size of a cell of ``level`` on the box of half-width ``box``."""
    return 2.0 * box / 2**level


def level_for(box, h):
    """The coarsest level whose cells are no larger than ``h``."""
    return max(0, int(np.ceil(np.log2(2.0 * box / h) - 1e-9)))


@dataclass(frozen=True)
class Quadtree:
    """Morton-ordered leaves of a balanced quadtree and their faces.

    Attributes
    ----------
    box : float
        Half-width of the square domain.
    max_level : int
        Level of the finest cells allowed; Morton keys are taken at this level.
    level, i, j : ndarray of int64
        Level and integer position of each leaf.
    x, y, h, area : ndarray of float64
        Centre, size and area of each leaf.
    morton : ndarray of int64
        Z-order key of each leaf's lower-left finest-level subcell (sorted).
    faces : Faces
        Every face between two leaves, hanging faces included.
    stencil : Stencil
        CSR adjacency (with the diagonal) built from ``faces``.
    colour : ndarray of int64
        Greedy colouring of the leaves (:mod:`phasetumour.grid.colouring`): leaves that
        share a face have different colours.
    """

    box: float
    max_level: int
    level: np.ndarray
    i: np.ndarray
    j: np.ndarray
    x: np.ndarray
    y: np.ndarray
    h: np.ndarray
    area: np.ndarray
    morton: np.ndarray
    faces: Faces
    stencil: Stencil
    colour: np.ndarray

    @property
    def n_cells(self):
        return self.level.size

    @property
    def span(self):
        """Number of finest-level subcells along one side of each leaf."""
        return np.left_shift(1, self.max_level - self.level)

    def on_boundary(self):
        """Mask of leaves touching the boundary of the box (computed once per grid)."""
        return self._boundary

    @cached_property
    def _boundary(self):
        n = np.left_shift(1, self.level)
        mask = (self.i == 0) | (self.j == 0) | (self.i == n - 1) | (self.j == n - 1)
        mask.flags.writeable = False  # shared by every caller on this grid
        return mask

    @cached_property
    def by_colour(self):
        """The cells colour by colour (colour 0 first), each colour in Morton order."""
        order = np.argsort(self.colour, kind="stable")
        order.flags.writeable = False  # shared by every caller on this grid
        return order


def _decode(keys, level):
    n = 1 << level
    return keys // n, keys % n


def _families(i, j, level):
    """Keys of the four siblings of every cell (i, j) at ``level``, unique and sorted."""
    if level == 0:
        return np.zeros(min(np.size(i), 1), dtype=np.int64)
    n = 1 << level
    # the distinct parents first: a quarter of the keys to make unique
    parents = np.unique((i >> 1) * (n >> 1) + (j >> 1))
    i0, j0 = 2 * (parents // (n >> 1)), 2 * (parents % (n >> 1))
    keys = np.concatenate([(i0 + di) * n + (j0 + dj) for di in (0, 1) for dj in (0, 1)])
    return np.sort(keys)


def _children(keys, level):
    i, j = _decode(keys, level)
    return _families(2 * i, 2 * j, level + 1)


def _refine(base_level, max_level, rules):
    """Top-down refinement. ``rules(i, j, level) -> bool`` says which nodes to split."""
    n = 1 << base_level
    nodes = {base_level: np.arange(n * n, dtype=np.int64)}
    current = nodes[base_level]
    for level in range(base_level, max_level):
        i, j = _decode(current, level)
        split = rules(i, j, level)
        current = _children(current[split], level) if split.any() else current[:0]
        nodes[level + 1] = current
        if current.size == 0:
            for deeper in range(level + 2, max_level + 1):
                nodes[deeper] = current
            break
    return nodes


def _balance(nodes, base_level, max_level):
    """Add nodes until leaves sharing a face differ by at most one level.

    If a node exists at level l, the face neighbours of its parent must exist at
    level l-1; sweeping from the finest level down enforces this everywhere.
    """
    for level in range(max_level, base_level, -1):
        if nodes[level].size == 0:
            continue
        pi, pj = _decode(nodes[level], level)
        pi, pj = pi // 2, pj // 2
        n = 1 << (level - 1)
        ci = np.concatenate([pi, pi + 1, pi - 1, pi, pi])
        cj = np.concatenate([pj, pj, pj, pj + 1, pj - 1])
        inside = (ci >= 0) & (ci < n) & (cj >= 0) & (cj < n)
        required = _families(ci[inside], cj[inside], level - 1)
        nodes[level - 1] = np.union1d(nodes[level - 1], required)
    return nodes


def _leaves(nodes, base_level, max_level):
    levels, keys = [], []
    for level in range(base_level, max_level + 1):
        k = nodes[level]
        if level < max_level and nodes[level + 1].size:
            i, j = _decode(k, level)
            first_child = (2 * i) * (1 << (level + 1)) + 2 * j
            pos = np.searchsorted(nodes[level + 1], first_child)
            pos = np.minimum(pos, nodes[level + 1].size - 1)
            k = k[nodes[level + 1][pos] != first_child]
        keys.append(k)
        levels.append(np.full(k.size, level, dtype=np.int64))
    return np.concatenate(levels), np.concatenate(keys)


def build_quadtree(box, base_level, max_level, rules):
    """Build a balanced quadtree.

    Parameters
    ----------
    box : float
        Half-width of the domain :math:`[-\\mathrm{box}, \\mathrm{box}]^2`.
    base_level, max_level : int
        Coarsest and finest levels allowed.
    rules : callable
        ``rules(x, y, h, level) -> bool array``: split the nodes of ``level`` with centres
        ``(x, y)`` and size ``h``.

    Returns
    -------
    Quadtree
    """
    if not 0 <= base_level <= max_level <= 15:
        raise ValueError(f"levels must satisfy 0 <= base {base_level} <= max {max_level} <= 15")

    def split(i, j, level):
        h = cell_size(box, level)
        return np.asarray(rules(-box + (i + 0.5) * h, -box + (j + 0.5) * h, h, level), bool)

    nodes = _balance(_refine(base_level, max_level, split), base_level, max_level)
    level, keys = _leaves(nodes, base_level, max_level)
    i, j = _decode(keys, level)
    return from_leaves(box, max_level, level, i, j)


def from_leaves(box, max_level, level, i, j):
    """The quadtree whose leaves are the cells ``(level, i, j)``, in any order (they
    must tile the box and be 2:1 balanced, as the leaves of a built tree are): the same
    arrays, in the same Morton order, as the tree they came from."""
    level, i, j = (np.asarray(a, dtype=np.int64) for a in (level, i, j))
    shift = max_level - level
    morton = morton_key(i << shift, j << shift)
    order = np.argsort(morton, kind="stable")
    level, i, j, morton = level[order], i[order], j[order], morton[order]
    h = 2.0 * box / np.left_shift(1, level)
    x, y = -box + (i + 0.5) * h, -box + (j + 0.5) * h
    faces = build_faces(level, i, j, morton, box, max_level)
    stencil = build_stencil(faces, level.size)
    return Quadtree(box=float(box), max_level=max_level, level=level, i=i, j=j, x=x, y=y,
                    h=h, area=h * h, morton=morton, faces=faces, stencil=stencil,
                    colour=greedy_colours(stencil.indptr, stencil.indices))


def uniform_grid(box, level):
    """The quadtree of one level: a uniform Cartesian grid."""
    return build_quadtree(box, level, level, lambda x, y, h, lev: np.zeros(x.shape, bool))
