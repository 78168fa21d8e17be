"""The XDMF file beside a run file, through which ParaView (or VisIt) opens ``NAME.h5``.

``NAME.xdmf`` is XML naming datasets of the run file by relative path
(``NAME.h5:/snapshots/000003/phi``), so the fields are not copied. What a viewer needs
and the solvers do not keep is the meshes: corners and connectivity rather than cell
centres and sizes. The run file stores them in every snapshot, because the quadtree
changes at regrids and the polygon at every step (a snapshot on the quadtree of the
one before links to its mesh: :class:`~phasetumour.core.runfile.RunWriter`).

A solver declares how its snapshots are shown through :attr:`Solver.meshes
<phasetumour.core.solvers.Solver>`, a tuple of

- :class:`Cells`: square cells given by centres and sizes, shown as quadrilaterals with
  cell data; the snapshot gains ``points`` (the corners, each once) and ``quads``;
- :class:`Polygon`: a closed polygon given by its vertices, shown as its edges with node
  data; the snapshot gains ``edges``.

Each mesh is one temporal collection of uniform grids, one per snapshot, each with its
``Time``. :class:`XdmfWriter` rewrites the whole file after every snapshot, through a
temporary file and a rename, so that a run stopped at any moment leaves an XDMF listing
exactly the snapshots that the run file holds in full.
"""

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["Cells", "Polygon", "XdmfWriter", "cell_corners", "xdmf_path"]

#: numpy kind -> XDMF NumberType
_NUMBER = {"f": "Float", "i": "Int", "u": "UInt"}


def xdmf_path(run_path):
    """``NAME.xdmf`` beside the run file ``NAME.h5``."""
    return Path(run_path).with_suffix(".xdmf")


def cell_corners(x, y, h):
    """Corners and connectivity of square cells on a dyadic lattice.

    Parameters
    ----------
    x, y, h : ndarray, shape (n,)
        Centres and sizes of cells whose sizes are the smallest one times powers of two
        and whose corners lie on the lattice of the smallest size (a quadtree's leaves,
        or cells of a uniform grid).

    Returns
    -------
    points : ndarray of float64, shape (m, 2)
        Each corner once.
    quads : ndarray of int32, shape (n, 4)
        Indices into ``points`` of each cell's corners, counter-clockwise from lower left.

    Raises
    ------
    ValueError
        When a corner is off the lattice.
    """
    x, y, h = (np.asarray(a, dtype=float) for a in (x, y, h))
    if x.size == 0:
        return np.empty((0, 2)), np.empty((0, 4), dtype=np.int32)
    half = 0.5 * h
    unit = h.min()
    x0, y0 = (x - half).min(), (y - half).min()
    # Corners as integers on the lattice, so that a corner shared by cells of different
    # sizes is one point whatever the round-off in the centres.
    sx, sy = np.array([-1, 1, 1, -1]), np.array([-1, -1, 1, 1])
    ix = (x[:, None] + sx * half[:, None] - x0) / unit
    iy = (y[:, None] + sy * half[:, None] - y0) / unit
    kx, ky = np.rint(ix), np.rint(iy)
    if max(np.abs(ix - kx).max(), np.abs(iy - ky).max()) > 1e-6:
        raise ValueError("cell corners are not on the lattice of the smallest cell")
    kx, ky = kx.astype(np.int64), ky.astype(np.int64)
    span = ky.max() + 1
    keys, first, quads = np.unique((kx * span + ky).ravel(), return_index=True,
                                   return_inverse=True)
    # Numbered in the order the cells first reach them, so that neighbouring cells name
    # nearby points: quads then compress to two thirds of the size they have in key order.
    order = np.argsort(first)
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    keys = keys[order]
    points = np.column_stack((x0 + unit * (keys // span), y0 + unit * (keys % span)))
    return points, rank[quads].reshape(-1, 4).astype(np.int32)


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


@dataclass(frozen=True)
class Cells:
    """Square cells shown as quadrilaterals.

    Attributes
    ----------
    name : str
        The mesh's name in the viewer.
    data : tuple of str
        Snapshot datasets with one value per cell, shown as cell data.
    x, y, h : str
        The datasets of the cell centres and sizes.
    """

    name: str
    data: tuple
    x: str = "x"
    y: str = "y"
    h: str = "h"

    #: The datasets a snapshot gains.
    derived = ("points", "quads")

    @property
    def inputs(self):
        """The datasets the derived ones are made of."""
        return (self.x, self.y, self.h)

    def arrays(self, arrays):
        """The datasets ``derived`` from a snapshot's ``arrays`` (a mapping of names to
        arrays: a dict, or an h5py group)."""
        points, quads = cell_corners(arrays[self.x], arrays[self.y], arrays[self.h])
        return {"points": points, "quads": quads}

    def grid(self, ref, group):
        """The body of one uniform grid: topology, geometry and attributes naming the
        datasets of ``group`` in the file ``ref``."""
        quads = group["quads"]
        return (f'<Topology TopologyType="Quadrilateral" NumberOfElements="{quads.shape[0]}">'
                f"{_item(ref, quads)}</Topology>\n"
                f'<Geometry GeometryType="XY">{_item(ref, group["points"])}</Geometry>\n'
                + _attributes(ref, group, self.data, "Cell"))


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

    #: The datasets a snapshot gains.
    derived = ("edges",)

    @property
    def inputs(self):
        """The dataset the derived one is made of."""
        return (self.vertices,)

    def arrays(self, arrays):
        """The datasets ``derived`` from a snapshot's ``arrays``."""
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


class XdmfWriter:
    """The XDMF of one run file, listing the snapshot groups it is given.

    Parameters
    ----------
    run_path : str or Path
        The run file; the XDMF is :func:`xdmf_path` of it and refers to it by its bare
        name, so the two can be moved together.
    meshes : tuple
        :class:`Cells` and :class:`Polygon` entries.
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
            if all(name in group for name in mesh.derived):
                grids.append(f'<Grid Name="{mesh.name} {snapshot}" GridType="Uniform">\n'
                             f'<Time Value="{t!r}"/>\n{mesh.grid(self.ref, group)}</Grid>\n')

    def text(self):
        """The whole XDMF document."""
        collections = "".join(
            f'<Grid Name="{mesh.name}" GridType="Collection" CollectionType="Temporal">\n'
            + "".join(grids) + "</Grid>\n"
            for mesh, grids in zip(self.meshes, self._grids))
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
