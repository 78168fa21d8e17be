"""The XDMF file beside a run file, through which ParaView (or VisIt) opens ``NAME.h5``.

``NAME.xdmf`` is XML naming datasets of the run file by relative path
(``NAME.h5:/snapshots/000003/phi``), so the fields are not copied. What a viewer needs
and the solvers do not keep is the meshes: corners and connectivity rather than cell
centres and sizes. The run file stores them in every snapshot, because the quadtree
(octree) changes at regrids and the polygon at every step (a snapshot on the quadtree of the
one before links to its mesh: :class:`~phasetumour.core.runfile.RunWriter`).

A solver declares how its snapshots are shown through :attr:`Solver.meshes
<phasetumour.core.solvers.Solver>`, a tuple of

- :class:`Cells`: square (in 3D cubic) cells given by centres and sizes, shown as
  quadrilaterals (hexahedra) with cell data; the snapshot gains ``points`` (the
  corners, each once) and ``quads`` (``hexahedra``);
- :class:`Polygon`: a closed polygon given by its vertices, shown as its edges with node
  data; the snapshot gains ``edges``;
- :class:`Triangles`: a closed triangulated surface given by its vertices and triangles,
  shown as triangles with node data; the snapshot gains ``faces``.

A mesh that does not apply to a snapshot (the polygon to a 3D one, the surface to a 2D
one) derives nothing from it and is left out of that snapshot's XDMF, and a mesh that
applies to none of the listed snapshots is left out of the file, so one solver can list
the meshes of both dimensions.

Each mesh is one temporal collection of uniform grids, one per snapshot, each with its
``Time``. :class:`XdmfWriter` rewrites the whole file after every snapshot, through a
temporary file and a rename, so that a run stopped at any moment leaves an XDMF listing
exactly the snapshots that the run file holds in full.
"""

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .corners import cell_corners

__all__ = ["Cells", "Polygon", "Triangles", "XdmfWriter", "cell_corners", "xdmf_path"]

#: numpy kind -> XDMF NumberType
_NUMBER = {"f": "Float", "i": "Int", "u": "UInt"}


def xdmf_path(run_path):
    """``NAME.xdmf`` beside the run file ``NAME.h5``."""
    return Path(run_path).with_suffix(".xdmf")


def _item(ref, dataset):
    """A DataItem naming one HDF5 dataset (an h5py Dataset: shape, dtype, name)."""
    dims = " ".join(str(n) for n in dataset.shape)
    return (f'<DataItem Dimensions="{dims}" NumberType="{_NUMBER[dataset.dtype.kind]}" '
            f'Precision="{dataset.dtype.itemsize}" Format="HDF">{ref}:{dataset.name}'
            "</DataItem>")


def _attributes(ref, group, names, center):
    return "".join(f'<Attribute Name="{name}" AttributeType="Scalar" Center="{center}">'
                   f"{_item(ref, group[name])}</Attribute>\n"
                   for name in names if name in group)


#: Per dimension: the connectivity dataset of :class:`Cells`, and its XDMF topology and
#: geometry types.
_CELL_MESH = {2: ("quads", "Quadrilateral", "XY"), 3: ("hexahedra", "Hexahedron", "XYZ")}


@dataclass(frozen=True)
class Cells:
    """Square cells shown as quadrilaterals, or in 3D cubes shown as hexahedra.

    A snapshot is 3D when it holds the dataset ``z``: the stepper's snapshots name the
    centres of a quadtree x, y and of an octree x, y, z, so one mesh serves both.

    Attributes
    ----------
    name : str
        The mesh's name in the viewer.
    data : tuple of str
        Snapshot datasets with one value per cell, shown as cell data.
    x, y, z, h : str
        The datasets of the cell centres and sizes (``z`` only in 3D).
    """

    name: str
    data: tuple
    x: str = "x"
    y: str = "y"
    h: str = "h"
    z: str = "z"

    def dimension(self, arrays):
        """2, or 3 when ``arrays`` (a mapping of names to arrays) holds ``z``."""
        return 3 if self.z in arrays else 2

    def derived(self, arrays):
        """The datasets a snapshot of ``arrays`` gains: ``points`` and ``quads`` in 2D,
        ``points`` and ``hexahedra`` in 3D."""
        return ("points", _CELL_MESH[self.dimension(arrays)][0])

    def inputs(self, arrays):
        """The datasets the derived ones are made of."""
        if self.dimension(arrays) == 3:
            return (self.x, self.y, self.z, self.h)
        return (self.x, self.y, self.h)

    def arrays(self, arrays):
        """The datasets :meth:`derived` from a snapshot's ``arrays`` (a mapping of names
        to arrays: a dict, or an h5py group)."""
        points, corners = cell_corners(*(arrays[key] for key in self.inputs(arrays)))
        return dict(zip(self.derived(arrays), (points, corners)))

    def grid(self, ref, group):
        """The body of one uniform grid: topology, geometry and attributes naming the
        datasets of ``group`` in the file ``ref``."""
        name, topology, geometry = _CELL_MESH[self.dimension(group)]
        corners = group[name]
        return (f'<Topology TopologyType="{topology}" '
                f'NumberOfElements="{corners.shape[0]}">'
                f"{_item(ref, corners)}</Topology>\n"
                f'<Geometry GeometryType="{geometry}">{_item(ref, group["points"])}'
                "</Geometry>\n" + _attributes(ref, group, self.data, "Cell"))


@dataclass(frozen=True)
class Polygon:
    """A closed polygon shown as its edges (segments from each vertex to the next).

    Attributes
    ----------
    name : str
        The mesh's name in the viewer.
    data : tuple of str
        Snapshot datasets with one value per vertex, shown as node data.
    vertices : str
        The dataset of the vertices, shape (N, 2), in order around the polygon.
    """

    name: str
    data: tuple
    vertices: str = "X"
    #: the dataset whose presence makes a snapshot a surface's, not a polygon's
    triangles: str = "triangles"

    def derived(self, arrays):
        """The dataset a snapshot gains: ``edges``, none for a surface's snapshot."""
        return () if self.triangles in arrays else ("edges",)

    def inputs(self, arrays):
        """The dataset the derived one is made of."""
        return () if self.triangles in arrays else (self.vertices,)

    def arrays(self, arrays):
        """The datasets :meth:`derived` from a snapshot's ``arrays``."""
        if self.triangles in arrays:
            return {}
        n = len(arrays[self.vertices])
        start = np.arange(n, dtype=np.int32)
        return {"edges": np.column_stack((start, np.roll(start, -1)))}

    def grid(self, ref, group):
        """The body of one uniform grid (see :meth:`Cells.grid`)."""
        edges = group["edges"]
        return (f'<Topology TopologyType="Polyline" NodesPerElement="2" '
                f'NumberOfElements="{edges.shape[0]}">{_item(ref, edges)}</Topology>\n'
                f'<Geometry GeometryType="XY">{_item(ref, group[self.vertices])}</Geometry>\n'
                + _attributes(ref, group, self.data, "Node"))


@dataclass(frozen=True)
class Triangles:
    """A closed triangulated surface shown as its triangles (the 3D front).

    Attributes
    ----------
    name : str
        The mesh's name in the viewer.
    data : tuple of str
        Snapshot datasets with one value per vertex, shown as node data.
    vertices, triangles : str
        The datasets of the vertices, shape (n, 3), and of the triangles, shape (m, 3),
        indices into the vertices; a snapshot without ``triangles`` (a 2D one) is not
        shown by this mesh.
    """

    name: str
    data: tuple
    vertices: str = "X"
    triangles: str = "triangles"

    def derived(self, arrays):
        """The dataset a snapshot gains: ``faces``, the triangles as 32-bit integers
        (what XDMF readers take for a topology), none for a snapshot without triangles."""
        return ("faces",) if self.triangles in arrays else ()

    def inputs(self, arrays):
        """The dataset the derived one is made of."""
        return (self.triangles,) if self.triangles in arrays else ()

    def arrays(self, arrays):
        """The datasets :meth:`derived` from a snapshot's ``arrays``."""
        if self.triangles not in arrays:
            return {}
        return {"faces": np.asarray(arrays[self.triangles][()], dtype=np.int32)}

    def grid(self, ref, group):
        """The body of one uniform grid (see :meth:`Cells.grid`)."""
        faces = group["faces"]
        return (f'<Topology TopologyType="Triangle" NumberOfElements="{faces.shape[0]}">'
                f"{_item(ref, faces)}</Topology>\n"
                f'<Geometry GeometryType="XYZ">{_item(ref, group[self.vertices])}'
                "</Geometry>\n" + _attributes(ref, group, self.data, "Node"))


class XdmfWriter:
    """The XDMF of one run file, listing the snapshot groups it is given.

    Parameters
    ----------
    run_path : str or Path
        The run file; the XDMF is :func:`xdmf_path` of it and refers to it by its bare
        name, so the two can be moved together.
    meshes : tuple
        :class:`Cells`, :class:`Polygon` and :class:`Triangles` entries.
    """

    def __init__(self, run_path, meshes):
        self.path = xdmf_path(run_path)
        self.ref = Path(run_path).name
        self.meshes = tuple(meshes)
        # One XML fragment per snapshot and mesh, kept so that a rewrite only joins text.
        self._grids = [[] for _ in self.meshes]

    def add(self, group):
        """List one snapshot group (h5py, holding its arrays and the meshes' datasets).
        A mesh whose datasets the group lacks is left out of that snapshot."""
        t = float(group.attrs["t"])
        snapshot = group.name.rsplit("/", 1)[-1]
        for grids, mesh in zip(self._grids, self.meshes):
            derived = mesh.derived(group)  # none: the mesh does not apply to it
            if derived and all(name in group for name in derived):
                grids.append(f'<Grid Name="{mesh.name} {snapshot}" GridType="Uniform">\n'
                             f'<Time Value="{t!r}"/>\n{mesh.grid(self.ref, group)}</Grid>\n')

    def text(self):
        """The whole XDMF document."""
        # a mesh that applies to none of the snapshots listed (the polygon in 3D, the
        # surface in 2D) is left out; before the first snapshot all are listed, empty
        listed = any(self._grids)
        collections = "".join(
            f'<Grid Name="{mesh.name}" GridType="Collection" CollectionType="Temporal">\n'
            + "".join(grids) + "</Grid>\n"
            for mesh, grids in zip(self.meshes, self._grids) if grids or not listed)
        return ('<?xml version="1.0" encoding="utf-8"?>\n<Xdmf Version="3.0">\n<Domain>\n'
                f"{collections}</Domain>\n</Xdmf>\n")

    def write(self):
        """Replace the file at once: a reader never sees it half written."""
        temporary = self.path.with_name(self.path.name + ".tmp")
        try:
            temporary.write_text(self.text(), encoding="utf-8")
            os.replace(temporary, self.path)
        except BaseException:
            temporary.unlink(missing_ok=True)
            raise
