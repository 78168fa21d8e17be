"""The output of a 3D run (issue 13, item 6; issue 15 in 3D), read back by readers that
share no code with the writer:

* the XDMF describes hexahedra (xml.etree and h5py, and meshio): they tile the box,
  each is the cube of its cell in VTK's corner order, the cell data are the snapshot's
  arrays, the times the snapshots', through a regrid;
* a run stopped half way and resumed is the run made in one go, to the bit;
* ``show`` says the run is 3D and names the history columns as what they are in 3D;
* ``xdmf FILE.h5`` adds the hexahedra to a 3D run file that lacks them.

One small run (a sphere of radius 0.5 growing fast, Q = 3, on cells of 0.125 in the
box [-2, 2]^3, 5 snapshots), whose octree is rebuilt between the last two snapshots.
"""

import shutil
import xml.etree.ElementTree as ET

import h5py
import meshio
import numpy as np
import pytest
from meshio.xdmf import TimeSeriesReader

from phasetumour.commands.cli import main
from phasetumour.core.runfile import read_history
from phasetumour.core.xdmf import cell_corners, xdmf_path

from test_resume import assert_identical
from test_xdmf import _data, snapshots

BOX = 2.0
T_END = 0.2
SCENARIO = f"""
name = "sphere-3d"
description = "a growing sphere, coarse"
dimension = 3
[model]
Q = 3.0
alpha = 1.0
beta = 0.1
[initial]
shape = "sphere"
radius = 0.5
[phase_field]
epsilon = 0.3
dt = "auto"
box = {BOX}
h_fine = 0.125
h_interior = 0.25
h_coarse = 0.5
buffer = 0.1
coupling = "consistent"
[output]
t_end = {T_END}
snapshot_every = 0.05
"""

# The six tetrahedra about the diagonal 0-6 of a hexahedron in VTK's order: each has a
# positive volume exactly when the corners are in that order.
TETRAHEDRA = [(0, 1, 2, 6), (0, 2, 3, 6), (0, 3, 7, 6), (0, 7, 4, 6), (0, 4, 5, 6),
              (0, 5, 1, 6)]


def _run(argv):
    assert main(argv) == 0


@pytest.fixture(scope="module")
def scenario_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("scenario") / "sphere-3d.toml"
    path.write_text(SCENARIO)
    return path


@pytest.fixture(scope="module")
def sphere_run(scenario_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("one")
    _run(["run", str(scenario_file), "--out", str(out), "--quiet"])
    return out / "sphere-3d.h5"


def hexahedron_volumes(corners):
    """Signed volumes of hexahedra given by their corners, shape (n, 8, 3), and the
    least signed volume of their tetrahedra (positive: VTK order)."""
    tets = corners[:, TETRAHEDRA]  # (n, 6, 4, 3)
    edges = tets[:, :, 1:] - tets[:, :, :1]
    signed = np.linalg.det(edges) / 6.0
    return signed.sum(axis=1), signed.min()


def read_grids(path):
    """[(t, topology, geometry, connectivity, points, {name: (centre, values)})] of the
    one temporal collection of the XDMF ``path``."""
    root = ET.parse(path).getroot()
    (collection,) = root.find("Domain")
    assert collection.get("CollectionType") == "Temporal"
    grids = []
    for grid in collection:
        topology, geometry = grid.find("Topology"), grid.find("Geometry")
        connectivity = _data(topology.find("DataItem"), path.parent)
        assert int(topology.get("NumberOfElements")) == len(connectivity)
        grids.append((float(grid.find("Time").get("Value")), topology.get("TopologyType"),
                      geometry.get("GeometryType"), connectivity,
                      _data(geometry.find("DataItem"), path.parent),
                      {a.get("Name"): (a.get("Center"), _data(a.find("DataItem"), path.parent))
                       for a in grid.findall("Attribute")}))
    return grids


def test_hexahedra_tile_the_box_around_the_cells(sphere_run):
    stored = snapshots(sphere_run)
    grids = read_grids(xdmf_path(sphere_run))
    assert [g[0] for g in grids] == [t for t, _ in stored] == pytest.approx(
        [0.0, 0.05, 0.1, 0.15, 0.2])
    assert len({len(a["x"]) for _, a in stored}) > 1  # the run regridded: meshes differ
    with h5py.File(sphere_run, "r") as f:  # without a regrid, the mesh is stored once
        groups = [g for _, g in sorted(f["snapshots"].items())]
        for a, b in zip(groups, groups[1:]):
            same = all(np.array_equal(a[k], b[k]) for k in "xyzh")
            assert (a["hexahedra"].id == b["hexahedra"].id) == same
            assert (a["points"].id == b["points"].id) == same
            assert "quads" not in a
    for (t, arrays), (_, topology, geometry, hexahedra, points, data) in zip(stored, grids):
        assert (topology, geometry) == ("Hexahedron", "XYZ")
        n = len(arrays["x"])
        assert hexahedra.shape == (n, 8) and points.shape[1] == 3
        assert np.unique(points, axis=0).shape == points.shape  # each corner once
        assert np.array_equal(np.unique(hexahedra), np.arange(len(points)))
        corners = points[hexahedra]
        volumes, least = hexahedron_volumes(corners)
        assert least > 0  # every tetrahedron positive: VTK's corner order
        np.testing.assert_allclose(volumes, arrays["h"] ** 3, rtol=1e-12)
        assert volumes.sum() == pytest.approx((2 * BOX) ** 3, rel=1e-13)
        centres = np.column_stack((arrays["x"], arrays["y"], arrays["z"]))
        np.testing.assert_allclose(corners.mean(axis=1), centres, rtol=0, atol=1e-14 * BOX)
        # the cube of side h about the centre, not just a hexahedron of its volume
        half = 0.5 * arrays["h"][:, None]
        np.testing.assert_allclose(corners.min(axis=1), centres - half, atol=1e-14 * BOX)
        np.testing.assert_allclose(corners.max(axis=1), centres + half, atol=1e-14 * BOX)
        assert set(data) == {"phi", "u", "kappa", "h"}
        for name, (centre, values) in data.items():
            assert centre == "Cell" and np.array_equal(values, arrays[name]), (t, name)


def test_meshio_reads_every_step(sphere_run, tmp_path):
    stored = snapshots(sphere_run)
    with TimeSeriesReader(xdmf_path(sphere_run)) as reader:
        assert reader.num_steps == len(stored)
        reader.read_points_cells()
        for k, (t, arrays) in enumerate(stored):
            t_read, _, cell_data = reader.read_data(k)
            assert t_read == t
            assert np.array_equal(cell_data["phi"][0], arrays["phi"])
    # each step's mesh, by meshio.read of its grid alone (TimeSeriesReader reads one)
    root = ET.parse(xdmf_path(sphere_run)).getroot()
    for k, grid in enumerate(root.find("Domain").find("Grid")):
        grid.remove(grid.find("Time"))
        alone = ET.Element("Xdmf", Version="3.0")
        ET.SubElement(alone, "Domain").append(grid)
        single = sphere_run.parent / f"meshio-{k}.xdmf"
        ET.ElementTree(alone).write(single)
        mesh = meshio.read(single)
        _, arrays = stored[k]
        (block,) = mesh.cells
        assert block.type == "hexahedron"
        np.testing.assert_allclose(mesh.points[block.data].mean(axis=1),
                                   np.column_stack([arrays[c] for c in "xyz"]), atol=1e-12)
        for key in ("phi", "u", "kappa", "h"):
            assert np.array_equal(mesh.cell_data[key][0], arrays[key]), (k, key)


def test_corners_of_a_small_octree():
    # [-1, 1]^3: seven cells of size 1, the octant x, y, z > 0 split in eight
    unit = np.array([-0.5, 0.5])
    big = np.array(np.meshgrid(unit, unit, unit, indexing="ij")).reshape(3, -1).T[:-1]
    small = 0.5 + 0.5 * np.array(np.meshgrid(unit, unit, unit, indexing="ij")).reshape(3, -1).T
    x, y, z = np.vstack((big, small)).T
    h = np.r_[np.ones(7), np.full(8, 0.5)]
    points, hexahedra = cell_corners(x, y, z, h)
    assert hexahedra.shape == (15, 8) and hexahedra.dtype == np.int32
    assert len(points) == 27 + 19  # 3^3 corners of the big cells, 19 more in the octant
    assert [0.5, 0.5, 0.0] in points.tolist()  # hanging on a big cell's face
    assert [0.5, 0.0, 0.0] in points.tolist()  # hanging on a big cell's edge
    np.testing.assert_array_equal(points[hexahedra].mean(axis=1), np.column_stack((x, y, z)))
    volumes, least = hexahedron_volumes(points[hexahedra])
    assert least > 0
    np.testing.assert_allclose(volumes, h ** 3, rtol=1e-14)
    with pytest.raises(ValueError, match="lattice"):
        cell_corners(x, y, z + 0.1 * (h < 1), h)
    empty_points, empty = cell_corners(x[:0], y[:0], z[:0], h[:0])
    assert empty_points.shape == (0, 3) and empty.shape == (0, 8)


def test_stopped_and_resumed_is_the_run_in_one_go(sphere_run, scenario_file, tmp_path, capsys):
    _run(["run", str(scenario_file), "--out", str(tmp_path), "--quiet",
          "--t-end", str(T_END / 2)])
    path = tmp_path / "sphere-3d.h5"
    with h5py.File(path, "r") as f:
        assert len(np.unique(f["history/cells"][()])) == 1  # no regrid before the stop
    _run(["run", "--resume", str(path), "--t-end", str(T_END), "--quiet"])
    capsys.readouterr()
    assert_identical(sphere_run, path)
    assert len(np.unique(read_history(path)["cells"])) > 1  # the octree rebuilt after it
    assert xdmf_path(path).read_text() == xdmf_path(sphere_run).read_text()


def test_show_says_the_run_is_3d(sphere_run, capsys):
    assert main(["show", str(sphere_run)]) == 0
    shown = capsys.readouterr().out
    history = read_history(sphere_run)
    with h5py.File(sphere_run, "r") as f:
        cells = len(f["snapshots/000004/h"])
    assert f"dimension: 3, octree of {cells} cells, finest cell 0.125" in shown
    for column, meaning in [("area", "volume"), ("perimeter", "surface area"),
                            ("radius", "sphere of equal volume")]:
        (line,) = [s for s in shown.splitlines() if s.startswith(f"  {column} ({meaning})")]
        assert f"last {history[column][-1]:.6g}" in line
    assert "|d volume/dt - (Q surface - volume + gamma int kappa dA)|" in shown
    assert "exact circle" not in shown  # the 2D solution is not the sphere's



def test_xdmf_command_writes_the_same_file_for_an_older_3d_run(sphere_run, tmp_path, capsys):
    path = tmp_path / sphere_run.name
    shutil.copyfile(sphere_run, path)
    with h5py.File(path, "a") as f:  # as a 3D run file from before its hexahedra
        for group in f["snapshots"].values():
            del group["points"], group["hexahedra"]
    assert main(["xdmf", str(path)]) == 0
    assert capsys.readouterr().out == f"wrote {xdmf_path(path)}: 5 snapshots\n"
    assert xdmf_path(path).read_text() == xdmf_path(sphere_run).read_text()
    with h5py.File(path, "r") as f, h5py.File(sphere_run, "r") as g:
        for name in ("points", "hexahedra"):
            assert np.array_equal(f["snapshots/000004"][name], g["snapshots/000004"][name])
