"""Scenario files in three dimensions (``dimension = 3``) and the 3D initial shapes: the
shapes against brute force and closed forms, bad combinations refused naming the key."""

import subprocess
import sys

import numpy as np
import pytest
from scipy.spatial import cKDTree

from phasetumour.scenario import dumps
from phasetumour.shapes import Ellipsoid, Sphere, Spheres, make_shape

from test_scenario import doc_with, refused

SPHERE_3D = {"top": {"dimension": 3},
             "initial": {"shape": "sphere", "radius": 1.5, "center": None}}


def _surface_samples(a, b, c, n=600):
    theta, lam = np.meshgrid(np.linspace(0, np.pi, n), np.linspace(0, 2 * np.pi, 2 * n))
    return np.stack([a * np.sin(theta) * np.cos(lam), b * np.cos(theta),
                     c * np.sin(theta) * np.sin(lam)], -1).reshape(-1, 3)


def test_ellipsoid_distance_is_the_distance_to_the_surface():
    # the paper's oblate spheroid, off centre; 2000 points inside and out
    shape = Ellipsoid((1.0, 0.5, 1.0), (0.2, -0.1, 0.3))
    points = np.random.default_rng(1).uniform(-1.6, 1.6, (2000, 3)) + shape.center
    d = shape.signed_distance(*points.T)
    nearest, _ = cKDTree(_surface_samples(1.0, 0.5, 1.0) + shape.center).query(points)
    # the samples are 2.6e-3 apart on the equator: brute force is that good
    assert np.max(np.abs(np.abs(d) - nearest)) < 1e-3
    inside = np.sum(((points - shape.center) / (1.0, 0.5, 1.0)) ** 2, axis=1) < 1
    assert np.array_equal(d > 0, inside)


def test_ellipsoid_curvature_is_the_sum_of_the_principal_curvatures():
    shape = Ellipsoid((1.0, 0.5, 1.0))
    # pole (0, +-b, 0): both curvatures b / a^2; rim (a, 0, 0): a / b^2 and 1 / a
    d, kappa = shape.distance_and_curvature(np.array([0.0, 0.0, 1.3]),
                                            np.array([0.7, -0.6, 0.0]), 0.0)
    assert d == pytest.approx([-0.2, -0.1, -0.3], abs=1e-12)
    assert kappa == pytest.approx([-1.0, -1.0, -5.0], rel=1e-10)
    # on the medial disc y = 0 inside, the foot is on the pole nearer in y
    d, kappa = shape.distance_and_curvature(0.3, 0.0, 0.2)
    assert d == pytest.approx(0.5 * np.sqrt(1 - 0.3**2 - 0.2**2) / 1.0, rel=0.1)


def test_ellipsoid_measures_have_their_closed_forms():
    assert Ellipsoid((1.0, 0.5, 1.0)).volume() == pytest.approx(2 * np.pi / 3)
    # prolate (2, 1, 1): 2 pi b^2 (1 + a / (b e) arcsin e)
    e = np.sqrt(1 - 1 / 4)
    assert Ellipsoid((2.0, 1.0, 1.0)).surface_area() == pytest.approx(
        2 * np.pi * (1 + 2 / e * np.arcsin(e)), rel=1e-12)
    # oblate (1, 0.5, 1): 2 pi a^2 (1 + (1 - e^2) / e artanh e)
    e = np.sqrt(1 - 0.25)
    assert Ellipsoid((1.0, 0.5, 1.0)).surface_area() == pytest.approx(
        2 * np.pi * (1 + 0.25 / e * np.arctanh(e)), rel=1e-12)
    assert Sphere(1.5).surface_area() == pytest.approx(4 * np.pi * 1.5**2)


def test_union_of_spheres_takes_the_nearer_ball():
    shape = Spheres([[0, 0, 0], [2.5, 0, 0]], [1.0, 0.5])
    d, kappa = shape.distance_and_curvature(np.array([0.0, 2.5, 1.25]), 0.0, 0.0)
    assert d == pytest.approx([1.0, 0.5, -0.25])  # the gap: 0.25 from the first
    assert kappa == pytest.approx([-2.0, -4.0, -2.0])


def test_a_3d_scenario_builds_its_shape():
    from phasetumour.scenario import loads_scenario

    s = loads_scenario(dumps(doc_with(**SPHERE_3D)))
    assert s.dimension == 3
    shape = make_shape(s.initial)
    assert shape.dim == 3
    assert shape.signed_distance(0.0, 0.0, 0.0) == pytest.approx(1.5)


@pytest.mark.parametrize("sections, key, words", [
    ({"top": {"dimension": 3}}, "initial.shape", "'circle' is a 2D shape"),
    ({"initial": {"shape": "sphere", "radius": 1.0}}, "initial.shape",
     "'sphere' is a 3D shape but dimension = 2 (the default)"),
    # found by fuzzing: the shape is what is wrong, not its three semi-axes
    ({"top": {"dimension": 3}, "initial": {"shape": "ellipse", "semi_axes": [1.0, 0.5, 1.0],
                                           "radius": None}},
     "initial.shape", "'ellipse' is a 2D shape but dimension = 3"),
    ({"top": {"dimension": 4}}, "dimension", "be 2 or 3"),
    ({"top": {"dimension": 3.0}}, "dimension", "must be an integer"),
    ({"top": {"dimension": 3},
      "initial": {"shape": "ellipsoid", "semi_axes": [1.0, 0.5], "radius": None}},
     "initial.semi_axes", "[a, b, c] of three positive numbers"),
    ({"top": {"dimension": 3},
      "initial": {"shape": "sphere", "radius": 1.0, "center": [0, 0]}},
     "initial.center", "[x, y, z] of three numbers"),
    ({"top": {"dimension": 3},
      "initial": {"shape": "spheres", "centers": [[0, 0, 0]], "radii": [1, 1],
                  "radius": None}},
     "initial.radii", "as many entries"),
    ({**SPHERE_3D, "initial": {"shape": "sphere", "radius": 2.9}}, "initial.radius",
     "reaches 2.9 from the origin"),
])
def test_bad_3d_combinations_are_refused_naming_the_key(sections, key, words):
    message = refused(doc_with(**sections))
    assert message.startswith(f"{key}: ")
    assert words in message


def test_the_parametric_solver_refuses_a_union_of_spheres(tmp_path):
    """The parametric solver runs in 3D (tests/test_parametric_3d.py) from one closed
    surface: a union of spheres is refused before the run, naming the key."""
    doc = doc_with(top={"dimension": 3, "solver": "parametric"},
                   parametric={"dt": 0.001, "vertices": 100, "h_bulk": 0.1})
    doc["initial"] = {"shape": "spheres", "centers": [[0, 0, 0], [1, 0, 0]],
                      "radii": [0.6, 0.6]}
    path = tmp_path / "p.toml"
    path.write_text(dumps(doc))
    result = subprocess.run([sys.executable, "-m", "phasetumour", "run", str(path),
                             "--out", str(tmp_path)], capture_output=True, text=True)
    assert result.returncode == 2
    assert result.stderr.strip().splitlines()[-1].startswith(
        "phasetumour: error: initial.shape: 'spheres': the 3D parametric solver starts "
        "from one closed surface")
    assert not list(tmp_path.glob("*.h5"))
