r"""Drawing one 3D snapshot (an octree run): the zero surface of :math:`\varphi` seen down
an axis, and the section by the plane :math:`z = 0`.

These are the panels of the paper's ``fig_phase_3d``. The surface is drawn as matplotlib's
:class:`~mpl_toolkits.mplot3d.art3d.Poly3DCollection` under an orthographic projection,
so that a view down an axis is the shape's true outline, and lit by a light source
(Lambert shading) through the smooth normals of marching cubes: the triangles' own
normals follow the lattice and would show it as a pattern of facets. The
section is a 2D snapshot (:func:`section`): the octree leaves that the plane crosses tile
the square as quadtree leaves do, so the 2D panels (:mod:`.panels`) draw its zero contour,
its pressure on its own cells and, on request, those cells. A 3D parametric snapshot
(:mod:`.triangulated`) is drawn the same way: its front is the surface, and its section a
2D parametric snapshot (the front's curves on the plane and the cut cells crossed).
"""

import numpy as np
from matplotlib.colors import LightSource, to_rgba
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from ..core.runfile import Snapshot
from ..grid.raster3d import band_window_3d, plane_section
from ..grid.surface import zero_surface
from . import panels
from .triangulated import front_section, front_surface, is_triangulated

#: (elevation, azimuth) of the camera for a view down each axis: down x the screen shows
#: y to the right and z up, down y it shows x to the right and z up
VIEWS = {"x": (0.0, 0.0), "y": (0.0, -90.0)}

TISSUE_COLOUR = "#d9694a"  # the red end of panels.PHI_CMAP, lit

#: A light per view, fixed to the data: from above and to the side of the camera (a
#: light behind the shape would leave the faces seen in shadow)
LIGHTS = {"x": LightSource(azdeg=65.0, altdeg=35.0), "y": LightSource(azdeg=155.0, altdeg=35.0)}

#: Brightness of a face turned away from the light, as a fraction of the lit colour
AMBIENT = 0.3

#: Finest cells across the band that a drawn surface resolves (marching cubes' step is
#: chosen to keep at most about this many): measured, the spheroid (1, 0.5, 1) at
#: h = 1/32 drew as 6.4k triangles in 0.2 s, at h = 1/64 as 11k in 0.4 s.
DRAWN_CELLS = 64


def section(snapshot, z0=0.0):
    """The snapshot cut by the plane ``z = z0``, as a 2D phase-field snapshot (``x``,
    ``y``, ``h``, ``phi``, ``u`` of the crossed leaves; for a parametric one
    :func:`.triangulated.front_section`), kept in the snapshot's cache."""
    key = ("section", float(z0))
    cut = snapshot.cache.get(key)
    if cut is None and is_triangulated(snapshot):  # the 3D parametric solver's
        cut = snapshot.cache[key] = front_section(snapshot, z0)
    if cut is None:
        s = snapshot
        x, y, h, phi = plane_section(s["x"], s["y"], s["z"], s["h"], s["phi"], z0)
        u = plane_section(s["x"], s["y"], s["z"], s["h"], s["u"], z0)[3]
        cut = snapshot.cache[key] = Snapshot(snapshot.t, {"x": x, "y": y, "h": h,
                                                          "phi": phi, "u": u})
    return cut


def drawing_step(snapshot, box, cells=DRAWN_CELLS):
    """Marching cubes' step for drawing: the band's widest extent in finest cells over
    ``cells``, at least 1."""
    if is_triangulated(snapshot):
        return 1  # the front is drawn as it is
    s = snapshot
    window = band_window_3d(s["x"], s["y"], s["z"], s["h"], s["phi"], box)
    if window is None:
        return 1
    widest = max(window[1] - window[0], window[3] - window[2], window[5] - window[4])
    return max(1, int(np.ceil(widest / cells)))


def surface(snapshot, box, step_size=1):
    """The zero surface of a snapshot (:func:`phasetumour.grid.surface.zero_surface`),
    traced once per step size and kept in the snapshot's cache."""
    key = ("surface", int(step_size))
    found = snapshot.cache.get(key)
    if found is None and is_triangulated(snapshot):
        found = snapshot.cache[key] = front_surface(snapshot)
    if found is None:
        s = snapshot
        found = snapshot.cache[key] = zero_surface(s["x"], s["y"], s["z"], s["h"], s["phi"],
                                                   box, step_size)
    return found


def cube_limits(surfaces, box, margin=0.1):
    """Intervals ``(xlim, ylim, zlim)`` of one common length that hold every surface,
    plus a margin: with equal lengths the two views share one scale."""
    points = [s.vertices for s in surfaces if not s.empty]
    if not points:
        return ((-(box or 1.0), box or 1.0),) * 3
    p = np.vstack(points)
    lo, hi = p.min(axis=0), p.max(axis=0)
    half = 0.5 * (hi - lo).max() * (1 + margin) + 1e-3
    if box is not None:  # None: a front-tracking run has no box
        half = min(half, box)
    return tuple((float(c) - half, float(c) + half) for c in 0.5 * (lo + hi))


def shaded_colours(surf, light, colour=TISSUE_COLOUR, ambient=AMBIENT):
    """RGBA per triangle of ``surf``: ``colour`` times ``ambient + (1 - ambient) max(0,
    n.l)``, with ``n`` the mean of the triangle's vertex normals and ``l`` the direction
    towards ``light``."""
    normal = surf.normals[surf.triangles].sum(axis=1)
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-300)
    lit = np.clip(normal @ np.asarray(light.direction), 0.0, 1.0)
    rgba = np.tile(to_rgba(colour), (len(lit), 1))
    rgba[:, :3] *= (ambient + (1.0 - ambient) * lit)[:, None]
    return rgba


def draw_surface(ax, surf, view, limits, title):
    """The shaded surface ``surf`` on the 3D axis ``ax``, seen down the axis ``view``
    (``"x"`` or ``"y"``), within ``limits`` (:func:`cube_limits`)."""
    if not surf.empty:
        polygons = surf.vertices[surf.triangles]
        colours = shaded_colours(surf, LIGHTS[view])
        # edges coloured as their faces close the seams between triangles; antialiased,
        # they blended into a net of darker lines
        ax.add_collection3d(Poly3DCollection(polygons, facecolors=colours, edgecolors=colours,
                                             linewidths=0.1, antialiased=False))
    else:
        ax.text2D(0.5, 0.5, "no tissue", ha="center", va="center", transform=ax.transAxes)
    elev, azim = VIEWS[view]
    ax.view_init(elev=elev, azim=azim)
    ax.set_proj_type("ortho")
    ax.set_xlim(*limits[0])
    ax.set_ylim(*limits[1])
    ax.set_zlim(*limits[2])
    ax.set_box_aspect((1, 1, 1), zoom=1.25)
    # down an axis its own ticks and label pile up at one point of the screen
    for name in "xyz":
        getattr(ax, f"set_{name}label")("" if name == view else name, fontsize=7,
                                        labelpad=-8)
    getattr(ax, f"set_{view}ticks")([])
    ax.tick_params(labelsize=5, pad=-2)
    ax.set_title(title, fontsize=9)


def draw_section(ax, cut, box, xlim, ylim, title, grid=False):
    """The zero contour of phi on the section ``cut`` (a :func:`section`)."""
    panels.draw_interface(ax, cut, box)
    if grid:
        panels.draw_cells(ax, cut)
    panels.finish_axis(ax, xlim, ylim, title)
    ax.set_xlabel("x", fontsize=7)
    ax.set_ylabel("y", fontsize=7)


def draw_u_section(ax, cut, box, vmin, vmax, xlim, ylim, title, grid=False):
    """The pressure in the tissue on the section ``cut``, with its zero contour;
    returns the image for a colour bar."""
    image = panels.draw_u(ax, cut, box, vmin, vmax, grid)
    panels.finish_axis(ax, xlim, ylim, title)
    return image
