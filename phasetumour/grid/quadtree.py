r"""The 2D face of :mod:`phasetumour.grid.tree`: a 2:1-balanced quadtree of square cells
on :math:`D = [-\mathrm{box}, \mathrm{box}]^2`, with the 2D signatures the phase-field
solver was written with (refinement rules of ``x, y``; positions ``i, j``).
"""

from .tree import MAX_LEVEL, Tree, build_tree, cell_size, level_for, uniform_tree
from .tree import from_leaves as _from_leaves

#: A quadtree is a tree of dimension 2.
Quadtree = Tree

__all__ = ["MAX_LEVEL", "Quadtree", "build_quadtree", "cell_size", "from_leaves",
           "level_for", "uniform_grid"]


def build_quadtree(box, base_level, max_level, rules):
    """Build a balanced quadtree; ``rules(x, y, h, level) -> bool array`` says which
    nodes of ``level`` (centres ``x, y``, size ``h``) to split (:func:`~.tree.build_tree`)."""
    return build_tree(box, base_level, max_level,
                      lambda centre, h, level: rules(centre[0], centre[1], h, level), dim=2)


def from_leaves(box, max_level, level, i, j):
    """The quadtree of the leaves ``(level, i, j)`` (:func:`~.tree.from_leaves`)."""
    return _from_leaves(box, max_level, level, (i, j))


def uniform_grid(box, level):
    """The quadtree of one level: a uniform Cartesian grid."""
    return uniform_tree(box, level, dim=2)
