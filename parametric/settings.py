"""The ``[parametric]`` table of a scenario: its keys and the config built from it."""

from dataclasses import dataclass

import numpy as np

from phasetumour.scenario.convert import LENGTH, POSITIVE, checked, integer, scenario_error
from phasetumour.scenario.schema import SHAPE_TABLE, Field
from phasetumour.scenario.validate import check_steps

#: Most vertices of the initial polygon: the shipped runs use at most 812; a billion
#: would not fit in memory, and 2**63 wrapped to an empty polygon.
MAX_VERTICES = 10**6
#: Most cut-cell grid cells across the polygon's bounding box in x or y, as many as the
#: phase field's finest quadtree level; far more overflowed the grid's shape (a
#: segmentation fault at h_bulk = 1e-300).
MAX_CELLS_ACROSS = 2**15
#: Most cut-cell grid cells across the bounding box along any axis in 3D: 2**10 cells of
#: h_bulk a side already make a box of a billion cells, whose geometry (a few hundred
#: bytes a cell) would not fit in memory; the paper's 3D run needs about 160.
MAX_CELLS_ACROSS_3D = 2**10
#: Most cells of the 3D box around the initial shape (the product over the axes): the
#: box is what :func:`parametric.cutcell3d.cut_cells` sections, 2**24 (16.8 million)
#: cells a few GB of geometry; the oblate spheroid on cells of 0.05 is 32 thousand.
MAX_BOX_CELLS_3D = 2**24
#: Subdivision levels of the initial icosphere in 3D (``10 * 4**level + 2`` vertices):
#: level 8 has 655 362 vertices, beyond what a step's linear solves afford.
MAX_LEVEL_3D = 8
#: Most cells of h_bulk between the origin and the polygon: the cut-cell geometry works
#: in coordinates relative to the grid and failed at 5e8 (a shape at x = 1e7, h_bulk =
#: 0.02); 5e7 gave the same pressure as at the origin.
MAX_CELLS_OUT = 2**20


@dataclass(frozen=True)
class ParametricConfig:
    """Discretisation of the front-tracking scheme (docs/design.md section 6).

    Attributes
    ----------
    dt : float
        Time step.
    vertices : int
        Number of polygon vertices at t = 0; their spacing is kept near the initial one.
        In 3D the initial surface is a geodesic sphere (scaled to an ellipsoid) of
        ``10 * 4**level + 2`` vertices, and the level is the one whose count is nearest
        to ``vertices`` by ratio (:func:`surface_level`: 162, 642, 2562, ... vertices at
        levels 2, 3, 4); remeshing keeps the count about constant.
    h_bulk : float
        Cell size of the Cartesian grid of the cut-cell pressure solve (in 3D a
        uniform grid of cubes).
    """

    dt: float
    vertices: int
    h_bulk: float


FIELDS = {
    "dt": Field(POSITIVE),
    "vertices": Field(checked(checked(integer, lambda n: n >= 8, "be >= 8"),
                              lambda n: n <= MAX_VERTICES, f"be <= {MAX_VERTICES}")),
    "h_bulk": Field(LENGTH),
}


def surface_level(vertices: int) -> int:
    """The icosphere level (``10 * 4**level + 2`` vertices) nearest to ``vertices`` by
    ratio, at most :data:`MAX_LEVEL_3D`."""
    counts = 10 * 4.0 ** np.arange(MAX_LEVEL_3D + 1) + 2
    return int(np.argmin(np.abs(np.log(counts / vertices))))


def check_grid(doc):
    """The cut-cell grid of the initial shape (a box around its conservative bounding
    boxes, in 2D or 3D) must be representable: not too many cells across (in 3D nor in
    all), not too far out."""
    p, init = doc.get("parametric"), doc["initial"]
    if p is None:
        return
    shape = SHAPE_TABLE[init["shape"]]
    pieces = shape.pieces(init)
    axes = range(len(pieces[0][1]))  # the pieces' half-widths: two in 2D, three in 3D
    lo = [min(c[axis] - half[axis] for c, half in pieces) for axis in axes]
    hi = [max(c[axis] + half[axis] for c, half in pieces) for axis in axes]
    h = p["h_bulk"]
    span, reach = max(b - a for a, b in zip(lo, hi)), max(abs(v) for v in lo + hi)
    across = MAX_CELLS_ACROSS if len(axes) == 2 else MAX_CELLS_ACROSS_3D
    if not span / h <= across:
        raise scenario_error(
            "parametric.h_bulk",
            f"the initial shape ({init['shape']} of {', '.join(shape.fields)}) spans "
            f"{span:.4g} {'in x or y' if len(axes) == 2 else 'along an axis'}, "
            f"{span / h:.4g} cells of h_bulk = {h!r}, more than "
            f"{across}",
        )
    cells = float(np.prod([(b - a) / h for a, b in zip(lo, hi)]))
    if len(axes) == 3 and not cells <= MAX_BOX_CELLS_3D:
        raise scenario_error(
            "parametric.h_bulk",
            f"the box around the initial shape ({init['shape']}) holds {cells:.4g} cells "
            f"of h_bulk = {h!r}, more than {MAX_BOX_CELLS_3D}: the 3D cut-cell geometry "
            "would not fit in memory",
        )
    key, size = shape.smallest(init)
    if not size >= h:
        raise scenario_error(
            f"initial.{key}",
            f"{size!r} is below one cut cell, parametric.h_bulk = {h!r}: the grid cannot "
            "resolve the initial shape",
        )
    if not reach / h <= MAX_CELLS_OUT:
        key = "initial.centers" if "centers" in init else "initial.center"
        raise scenario_error(
            key,
            f"the initial shape ({init['shape']} of {', '.join(shape.fields)}) reaches "
            f"{reach:.4g} from the origin, "
            f"{reach / h:.4g} cells of parametric.h_bulk = {h!r}, more than "
            f"{MAX_CELLS_OUT}: the cut-cell geometry loses its precision so far out",
        )


def check_surface(doc):
    """A 3D parametric run starts from one closed surface: a union of spheres is not
    one (as the 2D solver refuses a union of circles)."""
    if doc["solver"] != "parametric" or doc["dimension"] != 3:
        return
    shape = doc["initial"]["shape"]
    if shape not in ("sphere", "ellipsoid"):
        raise scenario_error(
            "initial.shape",
            f"{shape!r}: the 3D parametric solver starts from one closed surface "
            "(sphere or ellipsoid); a union of spheres is not one, use solver = "
            '"phase-field"')


def check_step_count(doc):
    check_steps(doc, "parametric")


def quick_overrides(scenario):
    """The ``--set`` overrides of ``paper --quick`` for the ``[parametric]`` table."""
    p = scenario.parametric
    return [f"parametric.dt={min(max(p.dt, 5e-3), 10 * p.dt)!r}",
            f"parametric.vertices={max(p.vertices // 2, min(p.vertices, 96))}",
            f"parametric.h_bulk={min(max(p.h_bulk, 0.1), 2 * p.h_bulk)!r}"]
