"""Adaptive quadtree grid: construction, faces, refinement rules and transfer."""

from .faces import Faces, Stencil
from .quadtree import Quadtree, build_quadtree, cell_size, level_for, uniform_grid

__all__ = ["Faces", "Stencil", "Quadtree", "build_quadtree", "cell_size", "level_for",
           "uniform_grid"]
