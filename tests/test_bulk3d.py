"""3D cut-cell pressure (``parametric.cutcell3d``, ``parametric.bulk3d``): the geometry's
divergence theorem and volume, the compiled kernels against their numpy references, a
manufactured solution on a non-convex lobed body and the radial solution in a sphere."""

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve

from parametric import bulk3d, clip3d, cutcell3d, multigrid3d
from phasetumour.core.errors import SimulationError
from parametric.reconstruct3d import reconstruct, reconstruct_reference, vertex_normals

ALPHA = 0.5
SHIFT = np.array([0.013, -0.021, 0.007])


def icosphere(level):
    """The unit icosahedron's faces split ``level`` times into four, pushed onto the
    sphere; counter-clockwise seen from outside."""
    t = (1.0 + 5.0**0.5) / 2.0
    v = np.array([[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
                  [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]])
    f = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9],
                  [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2],
                  [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10],
                  [8, 6, 7], [9, 8, 1]])
    v = v / np.linalg.norm(v, axis=1)[:, None]
    for _ in range(level):
        e = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
        edges, inv = np.unique(e, axis=0, return_inverse=True)
        inv = inv.ravel() + len(v)
        mid = v[edges[:, 0]] + v[edges[:, 1]]
        v = np.vstack([v, mid / np.linalg.norm(mid, axis=1)[:, None]])
        m = len(f)
        a, b, c = inv[:m], inv[m:2 * m], inv[2 * m:]
        f = np.concatenate([np.column_stack([f[:, 0], a, c]), np.column_stack([f[:, 1], b, a]),
                            np.column_stack([f[:, 2], c, b]), np.column_stack([a, b, c])])
    return v, f


def lobed(level, amplitude=0.2):
    """r = 1 + 0.2 Y with Y = 3(x^4 + y^4 + z^4) - 2 on the unit sphere: six lobes along
    the axes (r = 1.2), dimples on the diagonals (r = 0.8); not convex (the hull is 11 %
    larger)."""
    w, f = icosphere(level)
    y = 3.0 * (w**4).sum(axis=1) - 2.0
    return w * (1.0 + amplitude * y)[:, None] + SHIFT, f


def cube(lo, hi):
    """A box of 12 triangles, outward."""
    v = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                  for z in (lo[2], hi[2])], dtype=float)
    f = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                  [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])
    return v, f


def closure(geom):
    """Per cell, sum over faces of aperture x area x normal plus over pieces of area x
    normal, in units of h^2."""
    h, ap = geom.h, geom.apertures
    out = np.column_stack([ap[:, 2 * a + 1] - ap[:, 2 * a] for a in range(3)]) * h * h
    for a in range(3):
        out[:, a] += np.bincount(geom.piece_cell, geom.piece_area * geom.piece_normal[:, a],
                                 geom.n_cells)
    return out / h**2


def polyhedron_centroid(v, f):
    x = v[f]
    six = np.einsum("ij,ij->i", x[:, 0], np.cross(x[:, 1], x[:, 2]))
    return (six[:, None] * x.sum(axis=1) / 4.0).sum(axis=0) / six.sum()


@pytest.mark.parametrize("h", [0.2, 0.093, 0.05])
def test_divergence_theorem_and_volume(h):
    v, f = lobed(4)
    geom = cutcell3d.cut_cells(v, f, h)
    assert np.abs(closure(geom)).max() < 1e-13
    volume = cutcell3d.signed_volume(v, f)
    assert abs(geom.fraction.sum() * h**3 - volume) < 1e-13 * volume
    first = (geom.centroid * geom.fraction[:, None]).sum(axis=0) / geom.fraction.sum()
    assert np.allclose(first, polyhedron_centroid(v, f), rtol=0, atol=1e-12)
    assert abs(geom.piece_area.sum() - 0.5 * np.linalg.norm(
        np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1).sum()) < 1e-12
    assert np.all((geom.fraction > 0) & (geom.fraction <= 1))
    # the pieces' centroids and the data weights place them on their triangles
    x = v[f[geom.piece_triangle]]
    assert np.allclose(np.einsum("ij,ijk->ik", geom.piece_weights, x), geom.piece_centroid,
                       atol=1e-12)


@pytest.mark.parametrize("h", [0.1, 0.05, 0.07])
def test_box_on_grid_planes(h):
    """Faces in grid planes (h = 0.1, 0.05): the pieces there go to the cells inside and
    the faces they cover are closed; every cell is whole."""
    v, f = cube((0.0, 0.0, 0.0), (1.0, 0.7, 0.5))
    geom = cutcell3d.cut_cells(v, f, h)
    assert np.abs(closure(geom)).max() < 1e-13
    assert abs(geom.fraction.sum() * h**3 - 0.35) < 1e-14
    assert abs(geom.piece_area.sum() - 3.1) < 1e-13
    if h != 0.07:
        assert np.allclose(geom.fraction, 1.0, rtol=0, atol=1e-14)
        assert geom.n_cells == round(0.35 / h**3)


def test_clip_kernel_against_reference():
    v, f = lobed(3)
    q = (v - v.min(axis=0)) / 0.08 + 1.0
    a, b = clip3d.clip_triangles(q, f), clip3d.clip_triangles_reference(q, f)
    for key in ("triangle", "cell", "count", "area", "centroid", "second"):
        assert np.array_equal(a[key], b[key]), key  # bit for bit
    valid = np.arange(9)[None, :] < a["count"][:, None]  # the reference pads with junk
    assert np.array_equal(a["vertices"][valid], b["vertices"][valid])


def test_reconstruct_kernel_against_reference():
    v, f = lobed(3)
    geom = cutcell3d.cut_cells(v, f, 0.1)
    rng = np.random.default_rng(1)
    u = np.sin(geom.centre).sum(axis=1) + 1e-3 * rng.standard_normal(geom.n_cells)
    omega = vertex_normals(v, f)
    g = rng.standard_normal(len(v))
    a = reconstruct(geom, u, v, ALPHA, v, omega, g)
    b = reconstruct_reference(geom, u, v, ALPHA, v, omega, g, chunk=97)
    assert np.allclose(a, b, rtol=0, atol=1e-10)


def u_exact(x, y, z):
    return np.sin(x) * np.cos(0.7 * y) * np.exp(0.3 * z) + x**2


def grad_exact(x, y, z):
    e = np.exp(0.3 * z)
    return np.stack([np.cos(x) * np.cos(0.7 * y) * e + 2.0 * x,
                     -0.7 * np.sin(x) * np.sin(0.7 * y) * e,
                     0.3 * np.sin(x) * np.cos(0.7 * y) * e], axis=-1)


def lap_exact(x, y, z):
    return -1.4 * np.sin(x) * np.cos(0.7 * y) * np.exp(0.3 * z) + 2.0


def robin(points, normals):
    return np.einsum("ij,ij->i", grad_exact(*points.T), normals) + u_exact(*points.T) / ALPHA


def test_manufactured_solution_converges():
    """Non-convex lobed body of 20480 triangles (surface error below the grid error at
    these h), g at the vertices with the area-weighted vertex normals."""
    v, f = lobed(5)
    g = robin(v, vertex_normals(v, f))
    hs = np.array([0.2, 0.1, 0.05])
    cells, vertices = [], []
    for h in hs:
        s = bulk3d.solve(v, f, ALPHA, g, lap_exact, h=h)
        cells.append(np.abs(s.u - u_exact(*s.centre.T)).max())
        vertices.append(np.abs(s.vertex_u - u_exact(*v.T)).max())
        assert s.iterations <= 16
    slope_cells = np.polyfit(np.log(hs), np.log(cells), 1)[0]
    slope_vertices = np.polyfit(np.log(hs), np.log(vertices), 1)[0]
    assert slope_cells >= 1.5 and slope_vertices >= 1.5, (cells, vertices)
    assert cells[-1] < 2e-3 and vertices[-1] < 2e-3


def test_facet_data_and_the_three_hierarchies():
    """g as a callable of the pieces' centroids and normals poses data exact on the
    facets; Ruge-Stueben and smoothed aggregation give the geometric solve's solution,
    which agrees with a direct solve."""
    v, f = lobed(4)
    a = bulk3d.solve(v, f, ALPHA, robin, lap_exact, h=0.1)
    A, b = bulk3d.assemble(a.geometry, ALPHA, robin, lap_exact)
    direct = spsolve(A.tocsc(), b)
    assert np.abs(a.u_fv - direct).max() < 1e-8
    for amg in ("rs", "sa"):
        other = bulk3d.solve(v, f, ALPHA, robin, lap_exact, h=0.1, amg=amg)
        assert np.abs(other.u_fv - direct).max() < 1e-8
    assert np.abs(a.u - u_exact(*a.centre.T)).max() < 8e-3
    assert (A - A.T).count_nonzero() == 0 and A.diagonal().min() > 0
    off = A - sp.diags(A.diagonal())
    assert off.max() <= 0  # an M-matrix
    with pytest.raises(ValueError, match="amg"):
        bulk3d.solve(v, f, ALPHA, robin, lap_exact, h=0.1, amg="jacobi")


@pytest.mark.parametrize("h", [0.1, 0.05])
def test_sphere_radial_solution(h):
    """u(r) = r^2/6 + alpha (Q + 2 beta/R) - alpha R/3 - R^2/6 for f = 1, g = Q - beta kappa."""
    R, Q, beta = 1.0, 1.0, 0.1
    w, f = icosphere(5)
    v = R * w + SHIFT
    g = Q - beta * (-2.0 / R)
    s = bulk3d.solve(v, f, ALPHA, g, 1.0, h=h)

    def exact(x):
        return ((x - SHIFT)**2).sum(axis=1) / 6.0 + ALPHA * (Q + 2 * beta / R) \
            - ALPHA * R / 3.0 - R**2 / 6.0

    assert np.abs(s.vertex_u - exact(v)).max() < 2e-3
    assert np.abs(s.u - exact(s.centre)).max() < 2e-3


def test_invalid_surfaces():
    v, f = cube((0, 0, 0), (1, 1, 1))
    with pytest.raises(ValueError, match="inward"):
        cutcell3d.cut_cells(v, f[:, ::-1], 0.2)
    with pytest.raises(ValueError, match="closed"):
        cutcell3d.cut_cells(v, f[:-1], 0.2)
    with pytest.raises(ValueError, match="positive"):
        cutcell3d.cut_cells(v, f, 0.0)
    with pytest.raises(ValueError, match="alpha"):
        bulk3d.solve(v, f, 0.0, 1.0, h=0.2)
    with pytest.raises(SimulationError, match="did not reach"):
        bulk3d.solve(v, f, ALPHA, 1.0, h=0.1, maxiter=2)


def test_geometric_interpolation_is_trilinear():
    """P reproduces linear functions: coarse cell I is centred on fine cell 3(I - 1) + 1."""
    geom = cutcell3d.cut_cells(*lobed(3), 0.1)
    P, coarse, shape = multigrid3d.prolongation(geom.ijk, geom.shape)
    assert shape == tuple((n - 2) // 3 + 4 for n in geom.shape)
    fine_centre = geom.ijk + 0.5
    coarse_centre = 3.0 * (coarse - 1) + 1.5
    for linear in (np.ones(3), np.array([1.0, -2.0, 0.5])):
        assert np.allclose(P @ (coarse_centre @ linear + 1.0), fine_centre @ linear + 1.0,
                           rtol=0, atol=1e-12)
    assert P.shape[1] == np.unique(P.indices).size  # only coarse cells reached


@pytest.mark.parametrize("h", [0.5, 0.25, 1.0 / 3.0, 0.2, 0.125])
def test_octahedron_through_grid_corners(h):
    """Vertices on grid corners, edges through them and along cell diagonals."""
    v = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]],
                 dtype=float)
    f = np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5],
                  [3, 1, 5], [0, 3, 5]])
    geom = cutcell3d.cut_cells(v, f, h)
    assert np.abs(closure(geom)).max() < 1e-14
    assert abs(geom.fraction.sum() * h**3 - 4.0 / 3.0) < 1e-14
    assert abs(geom.piece_area.sum() - 4.0 * np.sqrt(3.0)) < 1e-13


@pytest.mark.parametrize("seed", range(3))
def test_rotated_bodies_close(seed):
    rng = np.random.default_rng(seed)
    q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    v, f = lobed(3)
    v = v @ (q * np.sign(np.linalg.det(q))).T  # a rotation, orientation kept
    h = rng.uniform(0.05, 0.2)
    geom = cutcell3d.cut_cells(v, f, h)
    assert np.abs(closure(geom)).max() < 1e-13
    volume = cutcell3d.signed_volume(v, f)
    assert abs(geom.fraction.sum() * h**3 - volume) < 1e-13 * volume


def test_apertures_against_shapely():
    """The column rule of section3d against shapely: the section's segments polygonised,
    intersected with the squares of the plane's grid, on every third plane of each axis."""
    shapely = pytest.importorskip("shapely")
    from parametric import section3d
    v, f = lobed(3)
    h = 0.13
    _, f, h, origin, shape = cutcell3d.validated(v, f, h)
    q = (v - origin) / h
    raw = section3d.apertures(q, f, shape)
    for axis in range(3):
        b, c = (axis + 1) % 3, (axis + 2) % 3
        plane, p0, p1 = section3d.sections(q, f, axis)
        for k in np.unique(plane)[::3]:
            on = plane == k
            lines = [shapely.LineString([a, e]) for a, e in zip(p0[on], p1[on])]
            region = shapely.unary_union(list(shapely.get_parts(shapely.polygonize(lines))))
            ib, ic = np.meshgrid(np.arange(shape[b]), np.arange(shape[c]), indexing="ij")
            boxes = shapely.box(ib, ic, ib + 1, ic + 1)
            area = shapely.area(shapely.intersection(region, boxes))
            assert np.allclose(raw[axis][k], area, rtol=0, atol=1e-12)
