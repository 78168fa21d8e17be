"""``compare`` of two 3D runs (phasetumour/graphics/compare3d.py): the Hausdorff distance
of two triangulations from dense samples, within its sampling bound, and the command on a
tiny phase-field and a tiny parametric run of one small sphere."""

import numpy as np
import pytest

from parametric.surface_shapes import icosphere
from phasetumour.commands.cli import main
from phasetumour.core.runfile import read_run
from phasetumour.graphics.compare3d import hausdorff_3d, sample_triangles, sampling_bound

SPACING = 0.02

SCENARIO = """
name = "sphere-3d"
description = "a small growing sphere, both solvers"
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
box = 2.0
h_fine = 0.125
h_interior = 0.25
h_coarse = 0.5
buffer = 0.1
coupling = "consistent"
[parametric]
dt = 0.025
vertices = 162
h_bulk = 0.2
[output]
t_end = 0.05
snapshot_every = 0.05
"""


def test_samples_lie_on_the_triangles_and_cover_them():
    X, F = icosphere(1)
    points = sample_triangles(X, F, SPACING)
    # on the planes of the triangles: inside the sphere, no deeper than the faces
    r = np.linalg.norm(points, axis=1)
    assert r.max() <= 1 + 1e-12 and r.min() > 0.79
    # every vertex is a sample; the centroids lie within the bound's half
    centroids = X[F].mean(axis=1)
    from scipy.spatial import cKDTree

    tree = cKDTree(points)
    assert tree.query(X)[0].max() < 1e-12
    assert tree.query(centroids)[0].max() <= SPACING / np.sqrt(3)


def test_concentric_spheres_are_a_tenth_apart():
    X, F = icosphere(3)
    Y, G = icosphere(3, radius=1.1)
    d, spacing = hausdorff_3d(X, F, Y, G, SPACING)
    assert spacing == SPACING
    assert abs(d - 0.1) <= sampling_bound(SPACING)


def test_a_shifted_sphere_is_its_shift_away():
    X, F = icosphere(2)
    shift = np.array([0.3, -0.2, 0.1])
    d, _ = hausdorff_3d(X, F, X + shift, F, SPACING)
    assert abs(d - np.linalg.norm(shift)) <= sampling_bound(SPACING)
    d, spacing = hausdorff_3d(X, F, X, F)  # the default spacing
    assert 0.0 <= d <= sampling_bound(spacing)


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory):
    out = tmp_path_factory.mktemp("cmp3d")
    scenario = out / "sphere-3d.toml"
    scenario.write_text(SCENARIO)
    assert main(["run", str(scenario), "--out", str(out / "pf"), "--quiet"]) == 0
    assert main(["run", str(scenario), "--solver", "parametric", "--out", str(out / "para"),
                 "--quiet"]) == 0
    return out, out / "pf" / "sphere-3d.h5", out / "para" / "sphere-3d.h5"


def test_compare_of_a_phase_field_and_a_parametric_run(two_runs, capsys):
    out, a, b = two_runs
    assert main(["compare", str(a), str(b), "--out", str(out)]) == 0
    printed = capsys.readouterr().out.splitlines()
    assert (out / "sphere-3d-vs-sphere-3d.png").stat().st_size > 10_000
    assert "volume A" in printed[0] and "Hausdorff" in printed[0]
    rows = [line.split() for line in printed[1:] if not line.startswith("wrote")]
    ra, rb = read_run(a), read_run(b)
    assert len(rows) == 2  # t = 0, 0.05
    for row in rows:
        t, va, vb, d = float(row[0]), float(row[1]), float(row[2]), float(row[4])
        for run, v in ((ra, va), (rb, vb)):
            k = int(np.argmin(np.abs(run.history["t"] - t)))
            assert v == pytest.approx(run.history["area"][k], rel=1e-5)  # printed to 6
        # the sphere of radius 0.5 in both, the phase field's on cells of 0.125
        assert 0.0 < d < 0.1

