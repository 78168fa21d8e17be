"""The triangulated front in 3D (docs/design.md §6.9): geometry, the mass-lumped step of
``equation_ParametricFEM_v_f2``, remeshing and self-intersection, against exact facts."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from parametric import intersect, remesh, surface, surface_evolve, surface_front, surface_shapes
from phasetumour.core.errors import SimulationError


def euler_characteristic(X, F):
    return len(X) - len(surface.edges(F)) + len(F)


# --------------------------------------------------------------------------- geometry


def test_sphere_area_volume_converge_at_order_two():
    h, err_a, err_v = [], [], []
    for level in (2, 3, 4):
        X, F = surface_shapes.icosphere(level, radius=1.5, center=(0.3, -0.2, 0.1))
        h.append(surface.edge_lengths(X, F).mean())
        err_a.append(abs(surface.area(X, F) / (4 * np.pi * 1.5**2) - 1))
        err_v.append(abs(surface.volume(X, F) / (4 * np.pi * 1.5**3 / 3) - 1))
        assert euler_characteristic(X, F) == 2
        assert surface.lumped_mass(X, F).sum() == pytest.approx(surface.area(X, F), rel=1e-13)
    rate_a = np.log(np.array(err_a[:-1]) / err_a[1:]) / np.log(np.array(h[:-1]) / h[1:])
    rate_v = np.log(np.array(err_v[:-1]) / err_v[1:]) / np.log(np.array(h[:-1]) / h[1:])
    assert np.all(rate_a > 1.9) and np.all(rate_v > 1.9)
    assert err_v[-1] < 3e-3 and err_a[-1] < 2e-3


def test_sphere_curvature_converges_to_minus_two_over_r():
    R = 2.0
    errors = []
    for level in (2, 3, 4):
        X, F = surface_shapes.icosphere(level, radius=R)
        k = surface.curvature(X, F)
        errors.append(np.abs(k + 2 / R).max() * R / 2)
        # the curvature vector points inward (kappa < 0 with nu outward)
        kn = surface.curvature_vector(X, F)
        assert np.all(np.einsum("ij,ij->i", kn, X) < 0)
    assert errors[-1] < 1e-5
    assert np.all(np.log2(np.array(errors[:-1]) / errors[1:]) > 1.9)
    # the lumped total curvature: -8 pi R
    assert surface.curvature_integral(X, F) == pytest.approx(-8 * np.pi * R, rel=3e-3)


def test_ellipsoid_curvature_against_the_exact_one():
    # kappa = -div(grad phi / |grad phi|) for phi = x^2/a^2 + y^2/b^2 + z^2/c^2 - 1;
    # on the relaxed (irregular) meshes the mean error is of order 2, the worst vertex's
    # is not (it stays near 0.15 of a largest |kappa| of 5)
    ax = np.array([1.0, 0.5, 1.0])
    errors = []
    for level in (2, 3, 4):
        X, F = surface_shapes.ellipsoid(level, tuple(ax))
        g, H = X / ax**2, 1 / ax**2
        ng = np.linalg.norm(g, axis=1)
        exact = -(H.sum() * ng**2 - np.sum(g * g * H, axis=1)) / ng**3
        errors.append(np.abs(surface.curvature(X, F) - exact).mean())
    assert errors[-1] < 0.01
    assert np.all(np.log2(np.array(errors[:-1]) / errors[1:]) > 1.9)


def test_weighted_normals_are_the_papers():
    X, F = surface_shapes.ellipsoid(2)
    w = surface.vertex_normals(X, F)
    # M_j omega_j = (1/3) sum of the area vectors of the triangles at j
    Mw = surface.lumped_mass(X, F)[:, None] * w
    ref = np.zeros_like(X)
    for tri, c in zip(F, surface.face_vectors(X, F)):
        ref[tri] += c / 6.0
    assert np.allclose(Mw, ref, atol=1e-14)
    assert np.all(np.linalg.norm(w, axis=1) < 1.0)
    # outward: the normals point away from the centre on a convex surface
    assert np.all(np.einsum("ij,ij->i", w, X) > 0)


def test_cotangent_matrix_is_symmetric_semidefinite_with_constants_in_kernel():
    X, F = surface_shapes.ellipsoid(2)
    A = surface.cotangent_matrix(X, F)
    assert abs(A - A.T).max() < 1e-13
    assert np.abs(A @ np.ones(len(X))).max() < 1e-12
    v = np.random.default_rng(1).normal(size=len(X))
    assert v @ (A @ v) > 0
    # the Dirichlet energy of a linear function is its gradient squared times the area
    x = X[:, 0]
    assert x @ (A @ x) == pytest.approx(
        np.sum(surface.face_areas(X, F) * (1 - surface.face_normals(X, F)[:, 0] ** 2)),
        rel=1e-12)


# --------------------------------------------------------------------------- the step


def test_curvature_flow_of_a_sphere():
    # u = 0: R^2 = R0^2 - 4 b t, to half the extinction time (0.6 % measured; first order
    # in dt, 0.7 % per 1e-3, plus 0.2 % from the mesh)
    b, dt = 1.0, 1e-3
    X, F = surface_shapes.icosphere(4)
    R0sq = (3 * surface.volume(X, F) / (4 * np.pi)) ** (2 / 3)
    t, worst = 0.0, 0.0
    while t < 0.5 * R0sq / (4 * b):
        X = surface_front.surface_step(X, F, 0.0, 1.0, b, dt, method="cg", rtol=1e-10)
        t += dt
        Rsq = (3 * surface.volume(X, F) / (4 * np.pi)) ** (2 / 3)
        worst = max(worst, abs(Rsq / (R0sq - 4 * b * t) - 1))
    assert worst < 0.01


def test_splu_and_cg_agree():
    X, F = surface_shapes.ellipsoid(2)
    u = 1.0 + X[:, 0]
    a = surface_front.surface_step(X, F, u, 0.7, 0.3, 1e-2, method="splu")
    c = surface_front.surface_step(X, F, u, 0.7, 0.3, 1e-2, method="cg", rtol=1e-13)
    assert np.abs(a - c).max() < 1e-10
    # the step's curvature data recover b kappa = V - u / alpha
    k = surface_front.step_curvature(X, a, F, u, 0.7, 0.3, 1e-2)
    assert np.median(k) < 0


def test_radial_growth_law():
    # beta = 0, b = gamma, u = alpha (Q - R/3): a sphere obeys R' = Q - R/3 - 2 gamma / R
    Q, alpha, gamma, dt = 1.25, 1.0, 0.1, 1e-2
    X, F = surface_shapes.icosphere(4)
    front = surface_evolve.SurfaceFront(X, F, alpha, gamma, dt, check_every=10)
    R0 = front.radius()
    while front.t < 0.5 - 1e-12:
        front.advance(alpha * (Q - front.radius() / 3))
    ode = solve_ivp(lambda t, R: Q - R / 3 - 2 * gamma / R, (0, 0.5), [R0], rtol=1e-12,
                    atol=1e-12)
    assert front.radius() == pytest.approx(ode.y[0, -1], rel=2e-3)
    assert front.radius() > 1.3
    # the step's curvature data: -2/R on average (the lumped mass is not the Voronoi area)
    assert np.mean(front.kappa) == pytest.approx(-2 / front.radius(), rel=2e-2)
    assert len(front.kappa) == len(front.X)


def test_oblate_spheroid_curvature_flow_keeps_quality_and_balances_volume():
    # the paper's Gamma(0), b = 1, dt = 2.5e-4, to t = 0.09 (about 60 % of its life)
    b, dt, T = 1.0, 2.5e-4, 0.09
    X, F = surface_shapes.ellipsoid(3, (1.0, 0.5, 1.0))
    front = surface_evolve.SurfaceFront(X, F, 1.0, b, dt, check_every=10)

    def flux():
        # oint V dA with V = b kappa (the history's curvature_integral)
        return b * surface.curvature_integral(front.X, front.F)

    v0, f_old, law = front.volume(), flux(), 0.0
    min_angle, ratio = 90.0, 1.0
    while front.t < T - 1e-12:
        front.advance(0.0)
        f_new = flux()
        law += 0.5 * (f_old + f_new) * dt
        f_old = f_new
        q = surface.quality(front.X, front.F)
        min_angle, ratio = min(min_angle, q["min_angle"]), max(ratio, q["edge_ratio"])
    dv = front.volume() - v0
    assert front.radius() < 0.55  # from 0.79: R^2 has lost more than half
    assert min_angle > 35.0 and ratio < 2.5
    assert abs(dv / law - 1) < 5e-3
    assert abs(front.remesh_volume_change()) < 1e-4 * v0
    row = front.diagnostics()
    assert {"collapse", "split", "flip", "smooth", "dV_smooth", "flux"} <= set(row)
    assert row["area"] == front.volume() and row["vertices"] == len(front.X)


def test_lopsided_growth_remeshes_and_keeps_quality():
    # the paper's parameters (Q = 1.25, alpha = 1, gamma = 0.1, dt = 5e-3, h ~ 0.12) with a
    # prescribed u growing the +x side three times faster than the -x side: edges
    # stretch there (splits) and crowd on the other side (collapses)
    Q, alpha, gamma, dt = 1.25, 1.0, 0.1, 5e-3
    X, F = surface_shapes.ellipsoid(3)
    front = surface_evolve.SurfaceFront(X, F, alpha, gamma, dt, check_every=10)
    v0, min_angle, ratio = front.volume(), 90.0, 1.0
    while front.t < 0.6 - 1e-12:
        R, c = front.radius(), front.X[:, 0].mean()
        front.advance(alpha * (Q - R / 3) * (1 + 0.5 * (front.X[:, 0] - c) / R))
        q = surface.quality(front.X, front.F)
        min_angle, ratio = min(min_angle, q["min_angle"]), max(ratio, q["edge_ratio"])
    c = front.counters
    dv = front.volume() - v0
    assert dv > 2 * v0
    assert c["split"] > 20 and c["collapse"] > 5
    assert min_angle > 30.0 and ratio < 3.0
    # what remeshing cost the volume, every operation counted with its absolute value
    assert sum(v for k, v in c.items() if k.startswith("absdV_")) < 2e-3 * dv
    # the rest is the steps' own flux sum_j M_j V_j dt (first order in dt: 0.4 % here)
    assert (dv - front.remesh_volume_change()) / c["flux"] == pytest.approx(1, abs=1e-2)


# --------------------------------------------------------------------------- remeshing


def test_splits_lift_the_midpoints_onto_the_sphere():
    X, F = surface_shapes.icosphere(2)
    X2, F2, (lab,), k = remesh.split_edges(X, F, 0.0, values=(np.arange(len(X), dtype=float),))
    assert k > 0 and len(X2) == len(X) + k and euler_characteristic(X2, F2) == 2
    remesh.edge_faces(F2)  # still a closed oriented manifold
    sagitta = 1 - np.cos(0.5 * surface.edge_lengths(X, F).max())
    assert np.abs(np.linalg.norm(X2, axis=1) - 1).max() < 0.2 * sagitta
    assert surface.volume(X2, F2) > surface.volume(X, F)  # closer to 4 pi / 3
    assert surface.volume(X2, F2) < 4 * np.pi / 3


def test_collapses_keep_a_manifold():
    X, F = surface_shapes.icosphere(3)
    X2, F2, _, k = remesh.collapse_edges(X, F, 0.2, 1.0)
    assert k > 20 and len(X2) == len(X) - k and len(F2) == len(F) - 2 * k
    assert euler_characteristic(X2, F2) == 2
    remesh.edge_faces(F2)
    assert surface.volume(X2, F2) == pytest.approx(surface.volume(X, F), rel=2e-2)


def test_flips_repair_a_non_delaunay_mesh():
    X, F = surface_shapes.icosphere(3)
    E = remesh.edge_faces(F)
    # turn 40 disjoint edges the wrong way
    F_bad = F.copy()
    used = np.zeros(len(F), dtype=bool)
    turned = 0
    for e in range(len(E["a"])):
        f0, f1 = E["f0"][e], E["f1"][e]
        if used[f0] or used[f1] or turned == 40:
            continue
        used[[f0, f1]] = True
        a, b, c, d = E["a"][e], E["b"][e], E["c"][e], E["d"][e]
        F_bad[f0], F_bad[f1] = (a, d, c), (b, c, d)
        turned += 1
    worse = surface.quality(X, F_bad)["min_angle"]
    F_good, k = remesh.flip_edges(X, F_bad)
    assert k == 40
    assert surface.quality(X, F_good)["min_angle"] > worse + 10
    assert surface.volume(X, F_good) == pytest.approx(surface.volume(X, F), rel=1e-12)


def test_smoothing_stays_on_the_surface():
    X, F = surface_shapes.ellipsoid(3, relax=0)
    Y = remesh.smooth(X, F)
    level = np.sum((Y / np.array([1.0, 0.5, 1.0])) ** 2, axis=1)
    moved = np.linalg.norm(Y - X, axis=1).max()
    assert moved > 1e-3
    assert np.abs(level - 1).max() < 0.05 * moved
    assert surface.volume(Y, F) == pytest.approx(surface.volume(X, F), rel=1e-3)


# ----------------------------------------------------------------------- intersection


def test_self_intersection_of_a_folded_surface():
    X, F = surface_shapes.icosphere(3)
    assert len(intersect.self_intersections(X, F)) == 0
    intersect.check_surface(X, F, 0.0, X_old=X)
    Y = X.copy()
    cap = Y[:, 2] > 0.8
    Y[cap, 2] -= 1.9  # the cap pushed through the bottom of the sphere
    assert len(intersect.self_intersections(Y, F)) > 0
    with pytest.raises(SimulationError, match="t = 0.25"):
        intersect.check_surface(Y, F, 0.25)
    with pytest.raises(SimulationError, match="folds"):
        intersect.check_surface(Y, F, 0.25, X_old=X)


def test_a_front_pushed_through_itself_stops_keeping_the_last_state():
    X, F = surface_shapes.icosphere(2)
    front = surface_evolve.SurfaceFront(X, F, 1.0, 0.0, 1.0, remesh_every=0)
    u = np.where(X[:, 2] > 0.5, -2.5, 0.0)  # the top sinks through the bottom in one step
    before = front.X.copy()
    with pytest.raises(SimulationError):
        front.advance(u)
    assert front.t == 0.0 and np.array_equal(front.X, before)


def test_broad_phase_finds_every_crossing_pair():
    # against all pairs, on a fold with a few long triangles
    X, F = surface_shapes.icosphere(2)
    Y = X.copy()
    cap = Y[:, 2] > 0.3
    Y[cap] -= (0.05, 0.03, 1.8)
    pairs = {tuple(p) for p in intersect.self_intersections(Y, F).tolist()}
    f, g = np.triu_indices(len(F), 1)
    share = (F[f][:, :, None] == F[g][:, None, :]).any(axis=(1, 2))
    f, g = f[~share], g[~share]
    hit = np.zeros(f.size, dtype=bool)
    for s, t in ((f, g), (g, f)):
        for k in range(3):
            hit |= intersect._segment_hits(Y[F[s, k]], Y[F[s, (k + 1) % 3]], Y[F[t, 0]],
                                           Y[F[t, 1]], Y[F[t, 2]])
    assert len(pairs) > 10
    assert pairs == set(zip(f[hit].tolist(), g[hit].tolist()))
