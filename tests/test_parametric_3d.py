"""The 3D front-tracking solver end to end (issue 14, items 3 and 5): the growing sphere
against the radial law, the volume balance of the paper's oblate spheroid, a run from a
scenario file that ``show``, meshio and ``plot`` read, the refusal of a union of spheres,
resume.

Settings, measured (docs/design.md §6.10): the sphere on the level-3 icosphere (642
vertices, edges of 0.14), cut cells of 0.1 and dt = 0.01 to t = 0.5 is within 0.13 % of
the radial law in both cases, 4 s a run; the balance is checked on the level-5 surface
(10242 vertices): the paper's weighted normals (|omega_j|^2 = 0.997 on average at
level 4) leave 0.44 % of the pressure's share of the flux out at level 4, 1.2 % at
level 3.
"""

import subprocess
import sys
import xml.etree.ElementTree as ET

import h5py
import meshio
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from parametric.settings import ParametricConfig, surface_level
from parametric.simulation3d import SurfaceStepper
from phasetumour.commands.cli import main
from phasetumour.core.model import Model
from phasetumour.core.runfile import read_run
from phasetumour.core.show import summary
from phasetumour.core.timeloop import run
from phasetumour.core.trackers import MemoryTracker
from phasetumour.core.xdmf import xdmf_path
from phasetumour.graphics.panels import interface_lines
from phasetumour.graphics.surfaces import section
from phasetumour.shapes import Ellipsoid, Sphere

from test_resume import assert_identical
from test_xdmf import _one_collection

TINY = """\
name = "tiny-3d"
description = "a small sphere grows, 3D parametric"
solver = "parametric"
dimension = 3

[model]
Q = 1.0
alpha = 1.0
beta = 0.1
gamma = 0.0

[initial]
shape = "{shape}"
{initial}

[parametric]
dt = 0.02
vertices = 162
h_bulk = 0.2

[output]
t_end = 0.08
snapshot_every = 0.04
"""


def _tiny(tmp_path, shape="sphere", initial="radius = 1.0"):
    path = tmp_path / f"tiny-{shape}.toml"
    path.write_text(TINY.format(shape=shape, initial=initial))
    return path


def test_vertices_choose_the_nearest_icosphere_level():
    assert [surface_level(n) for n in (8, 42, 100, 162, 642, 1000, 2562, 10**6)] == [
        0, 1, 2, 2, 3, 3, 4, 8]


@pytest.mark.parametrize("beta, gamma", [(0.1, 0.0), (0.0, 0.1)])
def test_a_growing_sphere_follows_the_radial_law(beta, gamma):
    """R' = Q - R/3 - 2 gamma/R in 3D, Q = alpha = R0 = 1, to t = 0.5: the radius of the
    sphere of equal volume within 0.2 % (measured +0.13 % and -0.10 %)."""
    model = Model(Q=1.0, alpha=1.0, beta=beta, gamma=gamma)
    stepper = SurfaceStepper(model, Sphere(1.0), ParametricConfig(0.01, 642, 0.1))
    memory = MemoryTracker(stepper)
    state, reason = run(stepper, 0.5, [memory])
    assert reason == "done" and state.step == 50
    exact = solve_ivp(lambda t, R: model.Q - R / 3 - 2 * gamma / R, (0.0, state.t), [1.0],
                      rtol=1e-11, atol=1e-12).y[0, -1]
    radius = memory.column("radius")
    assert radius[0] == pytest.approx(1.0, rel=1e-12)  # scaled to the sphere's volume
    assert radius[-1] == pytest.approx(exact, rel=2e-3)
    assert state.X.shape == (642, 3) and np.all(np.isfinite(state.u))


def test_volume_balance_of_the_oblate_spheroid():
    r"""The paper's 3D model (Q = 1.25, alpha = 1, beta = 0, gamma = 0.1) from the oblate
    spheroid (1, 0.5, 1): the volume gained over t in [0, 0.1] against the integral of
    :math:`Q|\Gamma| - |\Omega| + \gamma\oint\kappa\,dA`, within 0.5 % on the level-5
    surface at dt = 0.005 (measured -0.30 %, -0.21 % at dt = 0.0025; on the level-4
    surface -0.60 % and -0.52 %, the 0.44 % of the paper's weighted normals left as dt
    goes to 0, a quarter of that per level; -2.0 % on the level-3 surface)."""
    model = Model(Q=1.25, alpha=1.0, beta=0.0, gamma=0.1)
    stepper = SurfaceStepper(model, Ellipsoid((1.0, 0.5, 1.0)),
                             ParametricConfig(0.005, 10242, 0.1))
    memory = MemoryTracker(stepper)
    state, reason = run(stepper, 0.1, [memory])
    assert reason == "done"
    t, volume, rhs = memory.column("t"), memory.column("area"), memory.column("mass_rhs")
    gained = volume[-1] - volume[0]
    integral = np.sum(0.5 * (rhs[1:] + rhs[:-1]) * np.diff(t))
    assert gained == pytest.approx(integral, rel=5e-3)
    assert volume[0] == pytest.approx(4 / 3 * np.pi * 0.5, rel=1e-12)


def test_a_3d_run_writes_a_file_show_and_meshio_read(tmp_path, capsys):
    assert main(["run", str(_tiny(tmp_path)), "--out", str(tmp_path), "--quiet"]) == 0
    capsys.readouterr()
    path = tmp_path / "tiny-3d.h5"
    text = summary(path)
    assert "solver parametric" in text and "surface of 162 vertices and 320 triangles" in text
    assert "radius (sphere of equal volume)" in text
    with h5py.File(path, "r") as f:
        last = f["snapshots"][sorted(f["snapshots"])[-1]]
        assert last["X"].shape == (162, 3) and last["triangles"].shape == (320, 3)
        for key in ("u_vertices", "kappa", "x", "y", "z", "h", "u", "fraction"):
            assert key in last, key
        assert "edges" not in last  # the polygon's mesh does not apply in 3D
        assert f["history/t"][-1] == pytest.approx(0.08)
    # meshio's TimeSeriesReader reads the last collection: each one alone
    copy, _ = _one_collection(xdmf_path(path), "surface", tmp_path)
    with h5py.File(path, "r") as f:
        first = f["snapshots"][sorted(f["snapshots"])[0]]
        X, F, kappa = first["X"][()], first["triangles"][()], first["kappa"][()]
    with meshio.xdmf.TimeSeriesReader(copy) as reader:
        points, cells = reader.read_points_cells()
        assert reader.num_steps == 3 and np.array_equal(points, X)
        assert cells[0].type == "triangle" and np.array_equal(cells[0].data, F)
        _, point_data, _ = reader.read_data(0)
        assert set(point_data) == {"u_vertices", "kappa"}
        assert np.array_equal(point_data["kappa"], kappa)
    copy, _ = _one_collection(xdmf_path(path), "bulk", tmp_path)
    with meshio.xdmf.TimeSeriesReader(copy) as reader:
        _, cells = reader.read_points_cells()
        assert cells[0].type == "hexahedron"
        assert set(reader.read_data(2)[2]) == {"u", "fraction"}
    collections = {c.get("Name"): len(c) for c in ET.parse(xdmf_path(path)).find("Domain")}
    assert collections == {"surface": 3, "bulk": 3}  # no polygon in 3D
    # plot draws it as the paper's 3D figure: the front, its z = 0 section, u there
    run_file = read_run(path)
    cut = section(run_file.snapshots[-1])
    (loop,) = interface_lines(cut, None)
    assert np.array_equal(loop[0], loop[-1])
    assert np.hypot(*loop.T).min() > 0.97 and np.hypot(*loop.T).max() < 1.1
    assert main(["plot", str(path), "--out", str(tmp_path)]) == 0
    assert (tmp_path / "tiny-3d-snapshots.png").is_file()


def test_a_union_of_spheres_is_refused(tmp_path):
    path = _tiny(tmp_path, "spheres", "centers = [[0, 0, 0], [1, 0, 0]]\nradii = [0.6, 0.6]")
    result = subprocess.run([sys.executable, "-m", "phasetumour", "run", str(path),
                             "--out", str(tmp_path)], capture_output=True, text=True)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "initial.shape: 'spheres'" in lines[0]
    assert not list(tmp_path.glob("*.h5"))


def test_an_absurd_3d_grid_is_refused(tmp_path, capsys):
    status = main(["run", str(_tiny(tmp_path)), "--set", "parametric.h_bulk=0.001",
                   "--out", str(tmp_path), "--quiet"])
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1 and "parametric.h_bulk: " in err, err


def test_stopped_and_resumed_is_the_run_in_one_go(tmp_path, capsys):
    scenario = _tiny(tmp_path)
    for out, t_end in (("one", "0.08"), ("two", "0.04")):
        assert main(["run", str(scenario), "--t-end", t_end, "--out", str(tmp_path / out),
                     "--quiet"]) == 0
    two = tmp_path / "two" / "tiny-3d.h5"
    assert main(["run", "--resume", str(two), "--t-end", "0.08", "--quiet"]) == 0
    capsys.readouterr()
    assert_identical(tmp_path / "one" / "tiny-3d.h5", two)
