"""The XDMF beside every run file, read back by readers that share no code with the
writer: the XML parsed with xml.etree and its HDF5 references resolved with h5py, and
meshio's XDMF readers.

* one time step per snapshot, at the snapshot's time, for each solver's meshes;
* phase field: the quadrilaterals tile the box, each around its cell centre with side h,
  and the cell data are the snapshot's arrays, through regrids;
* parametric: the edges close the snapshot's polygon, whose shoelace area is the
  history's, and the bulk cells' fractions add up to that area;
* a run killed while writing a snapshot leaves an XDMF listing the snapshots before it,
  and a resumed run the XDMF of the run made in one go;
* ``xdmf FILE.h5`` writes the same file for a run file that has no meshes stored.
"""

import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

import h5py
import meshio
import numpy as np
import pytest
from meshio.xdmf import TimeSeriesReader

from phasetumour.commands.cli import main
from phasetumour.core.runfile import read_history
from phasetumour.core.xdmf import cell_corners, xdmf_path
from phasetumour.simulation import execute, prepare

from shipped import RUNS, shipped

NAME = "radial-a1-b0.1"
T_END = 0.2
# A small buffer, so the quadtree is rebuilt between snapshots (at t = 0.1-0.15)
PHASE = ["output.snapshot_every=0.05", "phase_field.h_fine=0.05", "phase_field.epsilon=0.15",
         "phase_field.h_interior=0.1", "phase_field.h_coarse=0.4", "phase_field.dt=0.005",
         "phase_field.buffer=0.05"]
FRONT = ["solver=parametric", "output.snapshot_every=0.05", "parametric.dt=0.005",
         "parametric.h_bulk=0.1"]


def _run(tmp_path_factory, overrides):
    path = tmp_path_factory.mktemp("run") / f"{NAME}.h5"
    scenario = shipped(NAME, overrides, T_END)
    assert execute(prepare(scenario), path, quiet=True)[1] == "done"
    return path, scenario


@pytest.fixture(scope="module")
def phase_run(tmp_path_factory):
    return _run(tmp_path_factory, PHASE)


@pytest.fixture(scope="module")
def front_run(tmp_path_factory):
    return _run(tmp_path_factory, FRONT)


def snapshots(path):
    """(t, arrays) of every whole snapshot, from the run file (its checkpoint left out)."""
    with h5py.File(path, "r") as f:
        return [(float(g.attrs["t"]),
                 {k: v[()] for k, v in g.items() if isinstance(v, h5py.Dataset)})
                for _, g in sorted(f["snapshots"].items()) if g.attrs.get("complete")]


def _data(item, directory):
    assert item.get("Format") == "HDF"
    name, _, dataset = item.text.strip().partition(":")
    with h5py.File(directory / name, "r") as f:
        value = f[dataset][()]
    assert value.shape == tuple(int(n) for n in item.get("Dimensions").split())
    assert value.dtype.kind == {"Float": "f", "Int": "i"}[item.get("NumberType")]
    assert value.dtype.itemsize == int(item.get("Precision"))
    return value


def read_xdmf(path):
    """{mesh: [step, ...]} with each step a dict of its time, topology type, nodes per
    element, connectivity, points and {name: (centre, values)}."""
    root = ET.parse(path).getroot()
    assert root.tag == "Xdmf" and root.get("Version").split(".")[0] == "3"
    (domain,) = root
    meshes = {}
    for collection in domain:
        assert collection.tag == "Grid"
        assert collection.get("GridType") == "Collection"
        assert collection.get("CollectionType") == "Temporal"
        steps = meshes[collection.get("Name")] = []
        for grid in collection:
            assert grid.get("GridType") == "Uniform"
            topology, geometry = grid.find("Topology"), grid.find("Geometry")
            assert geometry.get("GeometryType") == "XY"
            connectivity = _data(topology.find("DataItem"), path.parent)
            assert int(topology.get("NumberOfElements")) == len(connectivity)
            steps.append({
                "t": float(grid.find("Time").get("Value")),
                "type": topology.get("TopologyType"),
                "per_element": topology.get("NodesPerElement"),
                "connectivity": connectivity,
                "points": _data(geometry.find("DataItem"), path.parent),
                "data": {a.get("Name"): (a.get("Center"), _data(a.find("DataItem"), path.parent))
                         for a in grid.findall("Attribute")}})
    return meshes


def shoelace(points):
    x, y = points[..., 0], points[..., 1]
    return 0.5 * np.sum(x * np.roll(y, -1, axis=-1) - np.roll(x, -1, axis=-1) * y, axis=-1)


def test_phase_field_quadrilaterals_tile_the_box_around_the_cells(phase_run):
    path, scenario = phase_run
    box = scenario.settings["phase_field"].box
    stored = snapshots(path)
    (steps,) = read_xdmf(xdmf_path(path)).values()
    assert [s["t"] for s in steps] == [t for t, _ in stored]
    assert len({len(a["x"]) for _, a in stored}) > 1  # the run regridded: meshes differ
    with h5py.File(path, "r") as f:  # without a regrid, the mesh is stored once
        groups = [g for _, g in sorted(f["snapshots"].items())]
        for a, b in zip(groups, groups[1:]):
            same = np.array_equal(a["x"], b["x"]) and np.array_equal(a["h"], b["h"])
            assert (a["quads"].id == b["quads"].id) == same
            assert (a["points"].id == b["points"].id) == same
    for (t, arrays), step in zip(stored, steps):
        assert step["type"] == "Quadrilateral"
        points, quads = step["points"], step["connectivity"]
        assert quads.shape == (len(arrays["x"]), 4)
        assert np.unique(points, axis=0).shape == points.shape  # each corner once
        assert np.array_equal(np.unique(quads), np.arange(len(points)))
        corners = points[quads]
        area = shoelace(corners)  # positive: counter-clockwise
        np.testing.assert_allclose(area, arrays["h"] ** 2, rtol=1e-12)
        assert area.sum() == pytest.approx((2 * box) ** 2, rel=1e-13)
        centres = np.column_stack((arrays["x"], arrays["y"]))
        np.testing.assert_allclose(corners.mean(axis=1), centres, rtol=0, atol=1e-14 * box)
        assert set(step["data"]) == {"phi", "u", "kappa", "h"}
        for name, (centre, values) in step["data"].items():
            assert centre == "Cell" and np.array_equal(values, arrays[name]), (t, name)


def test_parametric_edges_close_the_polygon_of_the_history_area(front_run):
    path, scenario = front_run
    history = read_history(path)
    stored = snapshots(path)
    meshes = read_xdmf(xdmf_path(path))
    assert list(meshes) == ["front", "bulk"]
    h = scenario.settings["parametric"].h_bulk
    for mesh in meshes.values():
        assert [s["t"] for s in mesh] == [t for t, _ in stored]
    assert len({len(a["x"]) for _, a in stored}) > 1  # the bulk grid follows the front
    for (t, arrays), front, bulk in zip(stored, meshes["front"], meshes["bulk"]):
        area = history["area"][history["t"] == t]
        assert area.shape == (1,)
        assert front["type"] == "Polyline" and front["per_element"] == "2"
        assert np.array_equal(front["points"], arrays["X"])
        # walk the edges from vertex 0: every vertex once, and back to 0
        following = dict(front["connectivity"].tolist())
        order = [0]
        while following[order[-1]] != 0:
            order.append(following[order[-1]])
        assert sorted(order) == list(range(len(arrays["X"])))
        assert shoelace(front["points"][order]) == pytest.approx(area[0], rel=1e-12)
        for name, (centre, values) in front["data"].items():
            assert centre == "Node" and np.array_equal(values, arrays[name]), (t, name)
        assert set(front["data"]) == {"u_vertices", "kappa"}

        cells = shoelace(bulk["points"][bulk["connectivity"]])
        np.testing.assert_allclose(cells, h * h, rtol=1e-12)
        centre, fraction = bulk["data"]["fraction"]
        assert centre == "Cell" and np.array_equal(bulk["data"]["u"][1], arrays["u"])
        assert np.sum(fraction * cells) == pytest.approx(area[0], rel=1e-10)


def _one_collection(path, name, directory):
    """A copy of the XDMF with only the collection ``name``, beside the run file: meshio's
    TimeSeriesReader reads the last collection of a file."""
    root = ET.parse(path).getroot()
    domain = root.find("Domain")
    for collection in list(domain):
        if collection.get("Name") != name:
            domain.remove(collection)
    copy = directory / f"meshio-{name}.xdmf"
    ET.ElementTree(root).write(copy)
    return copy, domain.find("Grid")


@pytest.mark.parametrize("which", ["phase_run", "front_run"])
def test_meshio_reads_every_step(which, request, tmp_path):
    path, _ = request.getfixturevalue(which)
    stored = snapshots(path)
    kinds = {"Quadrilateral": "quad", "Polyline": "line"}
    for name in read_xdmf(xdmf_path(path)):
        copy, collection = _one_collection(xdmf_path(path), name, path.parent)
        with TimeSeriesReader(copy) as reader:
            assert reader.num_steps == len(stored)
            reader.read_points_cells()
            for k, (t, arrays) in enumerate(stored):
                t_read, point_data, cell_data = reader.read_data(k)
                assert t_read == t
                for key, value in [*point_data.items(),
                                   *((key, v[0]) for key, v in cell_data.items())]:
                    assert np.array_equal(value, arrays[key]), (name, t, key)
        # each step's mesh, by meshio.read of its grid alone (which knows no Time)
        for k, grid in enumerate(collection):
            grid.remove(grid.find("Time"))
            single = path.parent / f"meshio-{name}-{k}.xdmf"
            alone = ET.Element("Xdmf", Version="3.0")
            ET.SubElement(alone, "Domain").append(grid)
            ET.ElementTree(alone).write(single)
            mesh = meshio.read(single)
            t, arrays = stored[k]
            (block,) = mesh.cells
            corners = mesh.points[block.data]
            if block.type == "quad":
                np.testing.assert_allclose(corners.mean(axis=1),
                                           np.column_stack((arrays["x"], arrays["y"])), atol=1e-12)
            else:
                assert np.array_equal(mesh.points, arrays["X"])
            assert block.type == kinds[grid.find("Topology").get("TopologyType")]
            assert mesh.point_data or mesh.cell_data
            for key, value in [*mesh.point_data.items(),
                               *((key, v[0]) for key, v in mesh.cell_data.items())]:
                assert np.array_equal(value, arrays[key]), (name, t, key)


KILL = """
import os, sys
import h5py
original = h5py.Group.create_dataset

def create_dataset(self, name, *args, **kwargs):
    # killed while writing snapshot {k}, after two of its datasets
    if self.name == "/snapshots/{k:06d}" and len(self) == 2:
        os._exit(9)
    return original(self, name, *args, **kwargs)

h5py.Group.create_dataset = create_dataset
from phasetumour.commands.cli import main
main(sys.argv[1:])
"""


def test_a_killed_run_leaves_an_xdmf_of_its_whole_snapshots(tmp_path):
    k = 3
    (tmp_path / f"{NAME}.xdmf").write_text("stale, from an earlier run")
    argv = ["run", str(RUNS / f"{NAME}.toml"), "--t-end", str(T_END), "--out", str(tmp_path),
            "--quiet", *(a for o in PHASE for a in ("--set", o))]
    done = subprocess.run([sys.executable, "-c", KILL.format(k=k), *argv],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 9, done.stderr
    path = tmp_path / f"{NAME}.h5"
    with h5py.File(path, "r") as f:  # as of its last flush, after snapshot k - 1
        assert "ended" not in f.attrs and len(f["snapshots"]) >= k
    stored = snapshots(path)[:k]
    meshes = read_xdmf(xdmf_path(path))
    for steps in meshes.values():
        assert [s["t"] for s in steps] == [t for t, _ in stored] == pytest.approx(
            [0.0, 0.05, 0.1])
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"{NAME}.h5", f"{NAME}.xdmf"]
    copy, _ = _one_collection(xdmf_path(path), next(iter(meshes)), tmp_path)
    with TimeSeriesReader(copy) as reader:
        assert reader.num_steps == k


def test_a_resumed_run_has_the_xdmf_of_the_run_in_one_go(front_run, tmp_path, capsys):
    argv = ["run", NAME, "--out", str(tmp_path), "--quiet",
            *(a for o in FRONT for a in ("--set", o))]
    assert main([*argv, "--t-end", str(T_END / 2)]) == 0
    path = tmp_path / f"{NAME}.h5"
    assert len(read_xdmf(xdmf_path(path))["front"]) == 3
    assert main(["run", "--resume", str(path), "--t-end", str(T_END), "--quiet"]) == 0
    capsys.readouterr()
    assert xdmf_path(path).read_text() == xdmf_path(front_run[0]).read_text()


def test_xdmf_command_writes_the_same_file_for_an_older_run(phase_run, tmp_path, capsys):
    path = tmp_path / phase_run[0].name
    shutil.copyfile(phase_run[0], path)
    with h5py.File(path, "a") as f:  # as a run file from before the XDMF files
        for group in f["snapshots"].values():
            del group["points"], group["quads"]
    assert main(["xdmf", str(path)]) == 0
    assert capsys.readouterr().out == f"wrote {xdmf_path(path)}: 5 snapshots\n"
    assert xdmf_path(path).read_text() == xdmf_path(phase_run[0]).read_text()
    with h5py.File(path, "r") as f, h5py.File(phase_run[0], "r") as g:
        for name in ("points", "quads"):
            assert np.array_equal(f["snapshots/000004"][name], g["snapshots/000004"][name])
    (tmp_path / "not.h5").write_text("not HDF5")
    for bad, needle in [("missing.h5", "no such file"), ("not.h5", "not an HDF5 file")]:
        assert main(["xdmf", str(tmp_path / bad)]) == 2
        assert needle in capsys.readouterr().err


def test_corners_of_a_small_quadtree():
    # [-1, 1]^2: three cells of size 1, the upper right quarter split in four
    x = np.array([-0.5, 0.5, -0.5, 0.25, 0.75, 0.25, 0.75])
    y = np.array([-0.5, -0.5, 0.5, 0.25, 0.25, 0.75, 0.75])
    h = np.array([1, 1, 1, 0.5, 0.5, 0.5, 0.5])
    points, quads = cell_corners(x, y, h)
    assert len(points) == 9 + 5  # the 3 x 3 corners of the big cells, 5 in the quarter
    assert [0.5, 0.0] in points.tolist()  # hanging on the lower right cell's top edge
    np.testing.assert_array_equal(points[quads].mean(axis=1), np.column_stack((x, y)))
    np.testing.assert_array_equal(shoelace(points[quads]), h * h)
    with pytest.raises(ValueError, match="lattice"):
        cell_corners(x + np.array([0, 0, 0, 0.1, 0, 0, 0]), y, h)
