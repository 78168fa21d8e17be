r"""A 2:1-balanced tree of squares (``dim = 2``, a quadtree) or cubes (``dim = 3``, an
octree) on :math:`D = [-\mathrm{box}, \mathrm{box}]^d`.

Cells of level :math:`\ell` have size :math:`h_\ell = 2\,\mathrm{box}/2^\ell`. The tree is
held as one sorted array of node keys per level, the Z-order key of the node's integer
position on its level's lattice (:func:`~phasetumour.grid.morton.morton_key`; a child's
key is its parent's followed by ``d`` offset bits); leaves are nodes without children.
Everything the kernels need is flattened into Morton-ordered leaf arrays and a face list
(:mod:`phasetumour.grid.faces`), so no Python object ever reaches numba and no array is
as large as the finest lattice. One code serves both dimensions: positions and centres
are tuples of ``dim`` arrays.
"""

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .colouring import greedy_colours, small_keys
from .faces import Faces, Stencil, build_faces, build_stencil
from .morton import (_distinct, morton_children, morton_key, morton_position, morton_step,
                     sorted_union)

#: Finest level a tree may have: Morton keys of 3 x 15 bits fit in an int64.
MAX_LEVEL = 15


def cell_size(box, level):
    """Size of a cell of ``level`` on the box of half-width ``box``."""
    return 2.0 * box / 2**level


def level_for(box, h):
    """The coarsest level whose cells are no larger than ``h``."""
    return max(0, int(np.ceil(np.log2(2.0 * box / h) - 1e-9)))


@dataclass(frozen=True)
class Tree:
    """Morton-ordered leaves of a balanced tree and their faces.

    Attributes
    ----------
    box : float
        Half-width of the domain.
    max_level : int
        Level of the finest cells allowed; Morton keys are taken at this level.
    level : ndarray of int64
        Level of each leaf.
    position : tuple of ndarray of int64
        Integer position ``(i, j)`` or ``(i, j, k)`` of each leaf on its level's lattice.
    centre : tuple of ndarray of float64
        Centre ``(x, y)`` or ``(x, y, z)`` of each leaf.
    h, area : ndarray of float64
        Size and measure (area in 2D, volume in 3D: :math:`h^d`) of each leaf.
    morton : ndarray of int64
        Z-order key of each leaf's lowest finest-level subcell (sorted).
    faces : Faces
        Every face between two leaves, hanging faces included.
    stencil : Stencil
        CSR adjacency (with the diagonal) built from ``faces``.
    colour : ndarray of int64
        Greedy colouring of the leaves (:mod:`phasetumour.grid.colouring`).
    """

    box: float
    max_level: int
    level: np.ndarray
    position: tuple
    centre: tuple
    h: np.ndarray
    area: np.ndarray
    morton: np.ndarray
    faces: Faces
    stencil: Stencil
    colour: np.ndarray

    @property
    def dim(self):
        return len(self.position)

    @property
    def n_cells(self):
        return self.level.size

    @property
    def volume(self):
        """The cells' measure, :math:`h^d` (``area`` by its 2D name)."""
        return self.area

    @property
    def i(self):
        return self.position[0]

    @property
    def j(self):
        return self.position[1]

    @property
    def k(self):
        return self.position[2]

    @property
    def x(self):
        return self.centre[0]

    @property
    def y(self):
        return self.centre[1]

    @property
    def z(self):
        return self.centre[2]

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
        mask = np.zeros(self.n_cells, dtype=bool)
        for p in self.position:
            mask |= (p == 0) | (p == n - 1)
        mask.flags.writeable = False  # shared by every caller on this grid
        return mask

    @cached_property
    def face_neighbours(self):
        """Per leaf, the leaves of its level across its faces (:func:`~phasetumour.grid.
        neighbours.face_table`), computed once per tree for the history row's stencils."""
        from .neighbours import face_table

        table = face_table(self.stencil, self.level, self.position)
        table.flags.writeable = False
        return table

    @cached_property
    def by_colour(self):
        """The cells colour by colour (colour 0 first), each colour in Morton order."""
        order = np.argsort(small_keys(self.colour), kind="stable")
        order.flags.writeable = False  # shared by every caller on this grid
        return order


def _refine(base_level, max_level, rules, dim):
    """Top-down refinement. ``rules(position, level) -> bool`` says which nodes to split;
    it sees the nodes of a level in Z-order, each decided on its own."""
    nodes = {base_level: np.arange(1 << (dim * base_level), dtype=np.int64)}
    current = nodes[base_level]
    for level in range(base_level, max_level):
        split = rules(morton_position(current, dim), level)
        current = morton_children(current[split], dim)
        nodes[level + 1] = current
        if current.size == 0:
            for deeper in range(level + 2, max_level + 1):
                nodes[deeper] = current
            break
    return nodes


def _balance(nodes, base_level, max_level, dim):
    """Add nodes until leaves sharing a face differ by at most one level.

    If a node exists at level l, the face neighbours of its parent must exist at
    level l-1 (with their siblings); sweeping from the finest level down enforces this
    everywhere. The base level holds every node already.
    """
    for level in range(max_level, base_level + 1, -1):
        if nodes[level].size == 0:
            continue
        parent = _distinct(nodes[level] >> dim)  # sorted, as the nodes are
        cells = [parent]
        for axis in range(dim):
            for sign in (1, -1):
                moved, inside = morton_step(parent, level - 1, dim, axis, sign)
                cells.append(moved[inside])
        # their families: the children of their parents, sorted as these are. The
        # shifted keys keep long sorted runs, which a stable sort (timsort) finds: on
        # the 90k keys of the finest level of an 84k-cell regrid 1.2 ms, against 4.6
        # ms for the default quicksort
        parents = np.sort(np.concatenate(cells) >> dim, kind="stable")
        required = morton_children(_distinct(parents), dim)
        nodes[level - 1] = sorted_union(nodes[level - 1], required)
    return nodes


def _leaves(nodes, base_level, max_level, dim):
    """Level and finest-level Z-order key of every leaf, sorted by key."""
    levels, keys = [], []
    for level in range(base_level, max_level + 1):
        k = nodes[level]
        if level < max_level and nodes[level + 1].size:
            # every node of the next level has its parent here
            leaf = np.ones(k.size, dtype=bool)
            leaf[np.searchsorted(k, _distinct(nodes[level + 1] >> dim))] = False
            k = k[leaf]
        keys.append(k << (dim * (max_level - level)))
        levels.append(np.full(k.size, level, dtype=np.int64))
    morton = np.concatenate(keys)
    order = np.argsort(morton, kind="stable")
    return np.concatenate(levels)[order], morton[order]


def build_tree(box, base_level, max_level, rules, dim=2):
    """Build a balanced tree.

    Parameters
    ----------
    box : float
        Half-width of the domain :math:`[-\\mathrm{box}, \\mathrm{box}]^d`.
    base_level, max_level : int
        Coarsest and finest levels allowed.
    rules : callable
        ``rules(centre, h, level) -> bool array``: split the nodes of ``level`` with
        centres ``centre`` (a tuple of ``dim`` coordinate arrays) and size ``h``.
    dim : int
        2 (a quadtree) or 3 (an octree).

    Returns
    -------
    Tree
    """
    if dim not in (2, 3):
        raise ValueError(f"dim must be 2 or 3, got {dim}")
    if not 0 <= base_level <= max_level <= MAX_LEVEL:
        raise ValueError(f"levels must satisfy 0 <= base {base_level} <= max {max_level} "
                         f"<= {MAX_LEVEL}")

    def split(position, level):
        h = cell_size(box, level)
        centre = tuple(-box + (p + 0.5) * h for p in position)
        return np.asarray(rules(centre, h, level), bool)

    # Nodes are held by Z-order key: a node's children follow from its key with no
    # sort, and the leaves come out in the Morton order of the tree.
    nodes = _balance(_refine(base_level, max_level, split, dim), base_level, max_level, dim)
    level, morton = _leaves(nodes, base_level, max_level, dim)
    shift = max_level - level
    position = tuple(p >> shift for p in morton_position(morton, dim))
    return _assemble(box, max_level, level, position, morton)


def from_leaves(box, max_level, level, position):
    """The tree whose leaves are the cells ``level`` at ``position`` (a tuple of
    ``dim`` integer arrays), in any order (they must tile the box and be 2:1 balanced,
    as the leaves of a built tree are): the same arrays, in the same Morton order, as
    the tree they came from."""
    level = np.asarray(level, dtype=np.int64)
    position = tuple(np.asarray(p, dtype=np.int64) for p in position)
    shift = max_level - level
    morton = morton_key(*(p << shift for p in position))
    order = np.argsort(morton, kind="stable")
    return _assemble(box, max_level, level[order], tuple(p[order] for p in position),
                     morton[order])


def _assemble(box, max_level, level, position, morton):
    """The tree of the leaves ``level`` at ``position``, sorted by their Z-order keys
    ``morton``."""
    h = 2.0 * box / np.left_shift(1, level)
    centre = tuple(-box + (p + 0.5) * h for p in position)
    faces = build_faces(level, position, morton, box, max_level)
    stencil = build_stencil(faces, level.size)
    return Tree(box=float(box), max_level=max_level, level=level, position=position,
                centre=centre, h=h, area=h ** len(position), morton=morton, faces=faces,
                stencil=stencil, colour=greedy_colours(stencil.indptr, stencil.indices))


def uniform_tree(box, level, dim=2):
    """The tree of one level: a uniform Cartesian grid."""
    return build_tree(box, level, level, lambda c, h, lev: np.zeros(c[0].shape, bool), dim)
