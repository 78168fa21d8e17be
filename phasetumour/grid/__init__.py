"""Adaptive quadtree grid: construction, faces, refinement rules and transfer."""

from .faces import Faces, Stencil
from .quadtree import Quadtree, build_quadtree, cell_size, level_for, uniform_grid
from .tree import Tree, build_tree, uniform_tree

__all__ = ["Faces", "Stencil", "Quadtree", "Tree", "build_quadtree", "build_tree",
           "cell_size", "level_for", "uniform_grid", "uniform_tree"]
