"""Pictures of 3D runs (issue 13, item 5): the octree on the finest lattice and at a
plane, the zero surface by marching cubes against the exact sphere, and plot / movie
of a small 3D run file. Grids are coarse so that the file takes seconds."""

import shutil

import numpy as np
import pytest
from PIL import Image
from scipy.integrate import solve_ivp

from phasetumour.commands.cli import main
from phasetumour.core.model import Model, sphere_radius
from phasetumour.core.runfile import read_run
from phasetumour.diffuse.phasefield import initial_phi
from phasetumour.grid.raster3d import band_window_3d, finest_raster_3d, plane_section
from phasetumour.grid.refinement import Levels, grid_for_shape
from phasetumour.grid.surface import enclosed_volume, surface_area, zero_surface

from test_phase_field_3d import Sphere


class OffCentreSphere(Sphere):
    """A sphere about ``centre``: the window's origin must come out right."""

    def __init__(self, R, centre):
        super().__init__(R)
        self.centre = np.asarray(centre, dtype=float)

    def signed_distance(self, x, y, z):
        cx, cy, cz = self.centre
        return super().signed_distance(x - cx, y - cy, z - cz)


def _sphere_snapshot(R, centre, h_fine, epsilon, box=2.0):
    """Leaves (x, y, z, h) and phi = the initial profile of a sphere on an octree."""
    shape = OffCentreSphere(R, centre)
    levels = Levels.from_sizes(box, h_fine, 2 * h_fine, 0.5, dim=3)
    grid = grid_for_shape(levels, shape.signed_distance, 0.3)
    phi = initial_phi(shape.signed_distance(*grid.centre), epsilon)
    return (*grid.centre, grid.h, phi)


CENTRE = (0.25, -0.125, 0.0625)


@pytest.fixture(scope="module")
def sphere16():
    """R = 1 on finest cells of 1/16 (R/h = 16), off the centre of the box."""
    return _sphere_snapshot(1.0, CENTRE, 0.0625, 0.15)


def test_the_raster_holds_every_leaf_on_its_block():
    """Each leaf of size r h fills its r x r x r block of the finest lattice with its
    value, a window is that part of the whole raster, and the integral is kept."""
    x, y, z, h, phi = _sphere_snapshot(0.9, (0.0, 0.0, 0.0), 0.125, 0.3)
    values = np.random.default_rng(3).normal(size=h.size)
    box, fine = 2.0, h.min()
    assert np.unique(h).size >= 3  # several levels, so blocks of 1, 8, 64 ... cells
    full = finest_raster_3d(x, y, z, h, values, box)
    assert full.shape == (32, 32, 32) and not np.isnan(full).any()
    lo = np.rint((np.stack([x, y, z]) - h / 2 + box) / fine).astype(int)
    r = np.rint(h / fine).astype(int)
    for k in range(h.size):
        block = full[lo[0, k]:lo[0, k] + r[k], lo[1, k]:lo[1, k] + r[k],
                     lo[2, k]:lo[2, k] + r[k]]
        assert block.shape == (r[k],) * 3 and np.all(block == values[k])
    assert full.sum() * fine**3 == pytest.approx(np.sum(values * h**3), rel=1e-12)
    window = (3, 17, 5, 30, 0, 9)
    part = finest_raster_3d(x, y, z, h, values, box, window)
    assert np.array_equal(part, full[3:17, 5:30, 0:9])


def test_the_band_window_holds_the_band_with_its_pad(sphere16):
    x, y, z, h, phi = sphere16
    window = band_window_3d(x, y, z, h, phi, 2.0, pad=2)
    raster = finest_raster_3d(x, y, z, h, phi, 2.0, window)
    band = np.abs(raster) < 1
    # the pad: two layers of phi = +-1 on every face of the window
    for axis in range(3):
        assert not band.take([0, 1, -2, -1], axis=axis).any()
    # and nothing of the band outside it: the band's cells all count
    fine = 0.0625
    inside = np.abs(phi) < 1
    assert np.isclose(band.sum() * fine**3, np.sum(h[inside] ** 3))
    assert band_window_3d(x, y, z, h, np.ones_like(phi), 2.0) is None


def test_the_section_of_a_known_octree():
    """[-1, 1]^3 in eight octants of size 1, the octant x, y, z > 0 in eight of size 1/2;
    the value of a leaf is 100 x + 10 y + z at its centre."""
    big = np.array([(sx, sy, sz) for sx in (-0.5, 0.5) for sy in (-0.5, 0.5)
                    for sz in (-0.5, 0.5) if (sx, sy, sz) != (0.5, 0.5, 0.5)])
    small = np.array([(sx, sy, sz) for sx in (0.25, 0.75) for sy in (0.25, 0.75)
                      for sz in (0.25, 0.75)])
    centres = np.vstack([big, small])
    h = np.r_[np.ones(len(big)), np.full(len(small), 0.5)]
    x, y, z = centres.T
    values = 100 * x + 10 * y + z

    def cut(z0):
        xs, ys, hs, vs = plane_section(x, y, z, h, values, z0)
        assert np.sum(hs**2) == pytest.approx(4.0)  # the crossed leaves tile the square
        return sorted(vs.tolist())

    upper_big = [100 * sx + 10 * sy + 0.5 for sx, sy in [(-0.5, -0.5), (-0.5, 0.5), (0.5, -0.5)]]
    low_small = [100 * sx + 10 * sy + 0.25 for sx in (0.25, 0.75) for sy in (0.25, 0.75)]
    top_small = [v + 0.5 for v in low_small]
    assert cut(0.25) == pytest.approx(sorted(upper_big + low_small))
    # on the face z = 0 the layer above; on the top face of the box the layer below
    assert cut(0.0) == pytest.approx(sorted(upper_big + low_small))
    assert cut(0.5) == pytest.approx(sorted(upper_big + top_small))
    assert cut(1.0) == pytest.approx(sorted(upper_big + top_small))
    assert cut(-0.5) == pytest.approx(sorted(100 * sx + 10 * sy - 0.5 for sx in (-0.5, 0.5)
                                             for sy in (-0.5, 0.5)))
    xs, ys, hs, _ = plane_section(x, y, z, h, values, 0.25)
    assert set(zip(xs[hs == 0.5], ys[hs == 0.5])) == {(0.25, 0.25), (0.25, 0.75),
                                                      (0.75, 0.25), (0.75, 0.75)}


def test_marching_cubes_encloses_the_sphere(sphere16):
    """R/h = 16, epsilon = 0.15: measured volume -0.23 %, area -0.12 % and every vertex
    within 0.008 h of the sphere; the triangles face outwards (a positive volume)."""
    surf = zero_surface(*sphere16, 2.0)
    R, h = 1.0, 0.0625
    assert enclosed_volume(surf) == pytest.approx(4 / 3 * np.pi * R**3, rel=5e-3)
    assert surface_area(surf) == pytest.approx(4 * np.pi * R**2, rel=5e-3)
    r = np.linalg.norm(surf.vertices - np.array(CENTRE), axis=1)
    assert np.abs(r - R).max() < 0.05 * h
    # the shading normals are the sphere's, outward, to within 3 degrees (measured 2.5)
    radial = (surf.vertices - np.array(CENTRE)) / r[:, None]
    assert np.min(np.sum(surf.normals * radial, axis=1)) > np.cos(np.radians(3))
    # the drawing's coarser steps keep the shape: step 2 within 3 %
    coarse = zero_surface(*sphere16, 2.0, step_size=2)
    assert len(coarse.triangles) < 0.3 * len(surf.triangles)
    assert enclosed_volume(coarse) == pytest.approx(4 / 3 * np.pi, rel=0.03)


def test_the_section_contour_of_the_sphere_is_its_great_circle(sphere16):
    from phasetumour.core.runfile import Snapshot
    from phasetumour.graphics import panels, surfaces

    x, y, z, h, phi = sphere16
    snap = Snapshot(0.0, {"x": x, "y": y, "z": z, "h": h, "phi": phi, "u": phi})
    cut = surfaces.section(snap, 0.0)
    lines = panels.interface_lines(cut, 2.0)
    assert len(lines) == 1
    # the section takes the layer of cells just above z = 0, centres z = h/2
    rho = np.sqrt(1.0 - (0.5 * 0.0625 - CENTRE[2]) ** 2)
    r = np.hypot(lines[0][:, 0] - CENTRE[0], lines[0][:, 1] - CENTRE[1])
    assert np.abs(r - rho).max() < 0.05 * 0.0625


def test_the_exact_radius_of_a_sphere():
    t = np.linspace(0.0, 2.0, 5)
    m0 = Model(Q=1.0, alpha=1.0, beta=0.0, gamma=0.0)
    assert sphere_radius(t, 1.0, m0) == pytest.approx(3.0 - 2.0 * np.exp(-t / 3))
    m = Model(Q=1.25, alpha=1.0, beta=0.0, gamma=0.1)
    reference = solve_ivp(lambda _, R: m.Q - R / 3 - 2 * m.gamma / R, (0, 2), [1.0],
                          t_eval=t, rtol=1e-11, atol=1e-12).y[0]
    assert sphere_radius(t, 1.0, m) == pytest.approx(reference, rel=1e-7)
    # a small sphere that curvature shrinks to a point
    assert np.isnan(sphere_radius(5.0, 0.1, Model(Q=0.1, alpha=1.0, beta=0.0, gamma=1.0)))


SPHERE_SCENARIO = """
name = "sphere-3d"
description = "a growing sphere in 3D, coarse (tests/test_graphics_3d.py)"
solver = "phase-field"
dimension = 3
figure = "fig_phase_3d"
figure_times = [0.0, 0.1, 0.2]
paper_solvers = ["phase-field"]

[model]
Q = 1.0
alpha = 1.0
beta = 0.0
gamma = 0.1

[initial]
shape = "sphere"
radius = 1.0
center = [0.0, 0.0, 0.0]

[phase_field]
epsilon = 0.3
dt = "auto"
box = 2.0
h_fine = 0.15
h_interior = 0.3
h_coarse = 0.5
coupling = "consistent"

[output]
t_end = 0.2
snapshot_every = 0.1
"""


@pytest.fixture(scope="module")
def scenario_dir(tmp_path_factory):
    """A directory holding the scenario of a sphere of radius 1 in 3D, epsilon = 0.3 on
    cells of 0.125 in [-2, 2]^3, to t = 0.2 with snapshots 0.1 apart."""
    folder = tmp_path_factory.mktemp("runs3d")
    (folder / "sphere-3d.toml").write_text(SPHERE_SCENARIO)
    return folder


@pytest.fixture(scope="module")
def run_3d(scenario_dir):
    """The run file of that scenario, made by ``python -m phasetumour run``."""
    assert main(["run", str(scenario_dir / "sphere-3d.toml"), "--out", str(scenario_dir),
                 "--quiet"]) == 0
    return scenario_dir / "sphere-3d.h5"


def test_plot_draws_the_3d_panels(run_3d, tmp_path, capsys):
    from phasetumour.graphics.figures import history_figure, is_3d_run
    from phasetumour.graphics.figures3d import solid_figure

    run_file = read_run(run_3d)
    assert is_3d_run(run_file)
    fig = solid_figure(run_file, [0.0, 0.2])
    # a column per time: two 3D views, the section and u, and the colour bar
    assert sum(ax.name == "3d" for ax in fig.axes) == 4 and len(fig.axes) == 9
    ax_r, ax_a = history_figure(run_file).axes
    assert [t.get_text() for t in ax_a.get_legend().get_texts()] == ["volume", "surface area"]
    # the sphere's exact radius, from R(0) = 1
    exact = ax_r.get_lines()[1]
    assert exact.get_label() == "exact R(t)" and exact.get_ydata()[0] == pytest.approx(1.0)
    assert main(["plot", str(run_3d), "--out", str(tmp_path), "--times", "0", "0.2"]) == 0
    for name in ("sphere-3d-snapshots.png", "sphere-3d-history.png"):
        with Image.open(tmp_path / name) as image:
            assert image.size[0] > 500
    assert main(["plot", str(run_3d), "--out", str(tmp_path), "--times", "7"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "--times 7" in err
    capsys.readouterr()
    # a 3D run against itself (tests/test_compare_3d.py has the two solvers): no distance
    # beyond the sampling bound
    assert main(["compare", str(run_3d), str(run_3d), "--out", str(tmp_path)]) == 0
    rows = [row.split() for row in capsys.readouterr().out.splitlines()[1:-1]]
    assert rows and all(0.0 <= float(r[4]) <= 1.01 * float(r[5]) for r in rows)


def test_movie_of_a_3d_run_has_a_frame_per_snapshot(run_3d, tmp_path, capsys):
    assert main(["movie", str(run_3d), "--format", "gif", "--out", str(tmp_path),
                 "--quiet"]) == 0
    with Image.open(tmp_path / "sphere-3d.gif") as gif:
        assert gif.n_frames == len(read_run(run_3d).snapshots) == 3


def test_paper_draws_the_3d_figure_at_its_times(scenario_dir, run_3d, tmp_path, capsys):
    """``paper --draw-only`` on the 3D scenario: the figure has a column per figure
    time (two 3D views each) and the index names it."""
    from phasetumour.core.runfile import read_run
    from phasetumour.graphics.figures3d import paper_figure, solid_figure

    run_file = read_run(run_3d)
    fig = paper_figure([run_file])
    titles = [ax.get_title() for ax in fig.axes if ax.name == "3d"]
    assert titles == [f"down {v}, t = {t:g}" for t in (0, 0.1, 0.2) for v in "xy"]
    # a time after a stopped run's end: a column that says so
    late = solid_figure(run_file, [0.0], missing=[0.7])
    texts = [t.get_text() for ax in late.axes for t in ax.texts]
    assert texts == ["t = 0.7: not reached\n(the run ends at t = 0.2)"]
    out = tmp_path / "gallery"
    (out / "runs").mkdir(parents=True)
    shutil.copyfile(run_3d, out / "runs" / "sphere-3d-phase-field.h5")
    assert main(["paper", "--runs", str(scenario_dir), "--out", str(out), "--draw-only"]) == 0
    assert (out / "fig_phase_3d.png").is_file()
    assert "fig_phase_3d" in (out / "index.html").read_text()
