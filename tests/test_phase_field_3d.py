"""The phase-field numerics in three dimensions on the octree (issue 13, first steps):
the diffuse measures of a sphere's profile, the Allen-Cahn VI under pure curvature flow,
the diffuse-domain pressure of a sphere, and the coupled step, against the exact 3D facts
of docs/design.md §2.6 (kappa = -2/R on a sphere). Scenario files, shapes and pictures in
3D run from scenario files too (tests/test_scenario_3d.py); these drive the stepper with
the shapes directly."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from phasetumour.core.model import Model
from phasetumour.core.timeloop import run
from phasetumour.core.trackers import MemoryTracker
from phasetumour.diffuse.allen_cahn import AllenCahn
from phasetumour.diffuse.kernels import diffuse_measures
from phasetumour.diffuse.phasefield import initial_phi
from phasetumour.diffuse.stepper import PhaseFieldStepper
from phasetumour.diffuse.mean_curvature import level_set_curvature, mean_curvature_integral
from phasetumour.grid.refinement import Levels, grid_for_shape
from phasetumour.grid.tree import uniform_tree
from phasetumour.shapes import Ellipsoid, Sphere

from shipped import shipped


def _stepper(epsilon, h_fine, model, R0=1.0, shape=None):
    scenario = shipped("radial-a1-b0.1", [
        f"phase_field.epsilon={epsilon}", f"phase_field.h_fine={h_fine}",
        f"phase_field.h_interior={2 * h_fine}", "phase_field.h_coarse=0.5",
        "phase_field.box=2.0", "phase_field.dt=auto", "phase_field.coupling=consistent"])
    return PhaseFieldStepper(model, shape or Sphere(R0), scenario.settings["phase_field"])


@pytest.fixture(scope="module")
def sphere_state():
    model = Model(Q=1.0, alpha=1.0, beta=0.1, gamma=0.0)
    stepper = _stepper(0.15, 0.075, model)
    return stepper, stepper.initial_state()


def test_diffuse_volume_and_surface_of_the_sphere_profile(sphere_state):
    r"""For :math:`\varphi = \sin((R - r)/\varepsilon)` the integrals are, exactly,
    :math:`\int\zeta = \frac43\pi R^3 + 8\pi R\varepsilon^2(\pi^2/8 - 1)` and
    :math:`\int\delta = 4\pi(R^2 + c\,\varepsilon^2)`,
    :math:`c = \frac{2}{\pi}(\pi^3/24 - \pi/4)`: the odd part of the profile meets the
    growth of the area element with r."""
    stepper, state = sphere_state
    assert state.grid.dim == 3
    eps, R = stepper.epsilon, 1.0
    volume, surface, _ = diffuse_measures(state.phi, state.grid.area, eps, state.u)
    c = 2 / np.pi * (np.pi**3 / 24 - np.pi / 4)
    assert volume == pytest.approx(4 / 3 * np.pi * R**3 + 8 * np.pi * R * eps**2
                                   * (np.pi**2 / 8 - 1), rel=1e-3)
    assert surface == pytest.approx(4 * np.pi * (R**2 + c * eps**2), rel=1e-3)
    row = stepper.diagnostics(state)
    assert row["radius"] == pytest.approx(np.cbrt(3 * volume / (4 * np.pi)), rel=1e-12)


def test_pressure_of_the_sphere(sphere_state):
    """u(r) = r^2/6 + alpha (Q + 2 beta/R) - alpha R/3 - R^2/6 in 3D (0.78 at the centre,
    where the 2D formula would give 0.35), inside the tissue away from the band."""
    stepper, state = sphere_state
    g = state.grid
    r = np.sqrt(g.x**2 + g.y**2 + g.z**2)
    m, R = stepper.model, 1.0
    exact = r**2 / 6 + m.alpha * (m.Q + 2 * m.beta / R) - m.alpha * R / 3 - R**2 / 6
    inside = r < 0.7
    assert np.abs(state.u[inside] - exact[inside]).max() < 0.02


@pytest.mark.parametrize("epsilon", [0.15, 0.1])
def test_a_sphere_under_pure_curvature_flow(epsilon):
    """u = 0: the VI alone moves the sphere by V = b kappa = -2b/R, so R^2 = R0^2 - 4bt
    (R from the diffuse volume, whose O(eps^2) offset cancels in the difference)."""
    b, R0 = 1.0, 1.0
    levels = Levels.from_sizes(1.25, 0.04, 0.25, 0.5, dim=3)
    sphere = Sphere(R0)
    grid = grid_for_shape(levels, sphere.signed_distance, 0.3)
    phi = initial_phi(sphere.signed_distance(*grid.centre), epsilon)
    dt = 0.4 * epsilon**2 / b
    solver = AllenCahn(epsilon, b, 1.0, dt, coupling="consistent")
    u = np.zeros(grid.n_cells)

    def radius_squared(phi):
        volume = diffuse_measures(phi, grid.area, epsilon, u)[0]
        return np.cbrt(3 * volume / (4 * np.pi)) ** 2

    start, steps = radius_squared(phi), round(0.08 / dt)
    for _ in range(steps):
        phi = solver.step(grid, phi, u, dt)
    assert start - radius_squared(phi) == pytest.approx(4 * b * steps * dt, rel=0.015)


@pytest.mark.parametrize("beta, gamma", [(0.1, 0.0), (0.0, 0.1)])
def test_a_growing_sphere_follows_the_radial_solution(beta, gamma):
    """The coupled step (consistent coupling), alpha = 1, Q = R0 = 1, epsilon = 0.15 on
    cells of 0.0625: R' = Q - R/3 - 2 gamma/R in 3D (R(t) = 3Q + (R0 - 3Q) e^{-t/3} for
    gamma = 0), within 1 % at t = 0.5 (measured +0.06 % and +0.35 %)."""
    model = Model(Q=1.0, alpha=1.0, beta=beta, gamma=gamma)
    stepper = _stepper(0.15, 0.0625, model)
    memory = MemoryTracker(stepper)
    state, reason = run(stepper, 0.5, [memory])
    assert reason == "done" and stepper.regrids > 0
    exact = solve_ivp(lambda t, R: model.Q - R / 3 - 2 * gamma / R, (0.0, state.t), [1.0],
                      rtol=1e-10).y[0, -1]
    if gamma == 0:
        assert exact == pytest.approx(3.0 - 2.0 * np.exp(-state.t / 3), rel=1e-8)
    assert memory.column("radius")[-1] == pytest.approx(exact, rel=0.01)


def _profile(shape, epsilon, h_fine):
    levels = Levels.from_sizes(2.0, h_fine, 2 * h_fine, 0.5, dim=3)
    grid = grid_for_shape(levels, shape.signed_distance, np.pi * epsilon / 2 + 2 * h_fine)
    phi = initial_phi(shape.signed_distance(*grid.centre), epsilon)
    return grid, phi, diffuse_measures(phi, grid.area, epsilon, phi)[1]


def _spheroid_curvature_integral():
    r""":math:`\oint\kappa\,dA` of the oblate spheroid (1, 0.5, 1) by quadrature."""
    theta = np.linspace(0, np.pi, 401)[:, None]
    lam = np.linspace(0, 2 * np.pi, 801)[None, :]
    a, b = 1.0, 0.5
    point = (a * np.sin(theta) * np.cos(lam), b * np.cos(theta) + 0 * lam,
             a * np.sin(theta) * np.sin(lam))
    # |X_theta x X_lambda| of (a sin cos, b cos, a sin sin)
    dA = a * np.sin(theta) * np.sqrt(a * a * np.cos(theta) ** 2 + b * b * np.sin(theta) ** 2)
    _, kappa = Ellipsoid((a, b, a)).distance_and_curvature(*point)
    return np.trapezoid(np.trapezoid(kappa * dA, lam[0], axis=1), theta[:, 0])


@pytest.mark.parametrize("shape, exact", [
    (Sphere(1.0), -8 * np.pi), (Ellipsoid((1.0, 0.5, 1.0)), None)])
def test_mean_curvature_integral_of_the_profile(shape, exact):
    r"""The diffuse measure of :math:`\oint\kappa\,dA` (kappa the sum of the principal
    curvatures): measured +0.20 % on both at epsilon = 0.15, cells of 0.075, and
    +0.03 % / +0.001 % on cells of 0.0375."""
    exact = _spheroid_curvature_integral() if exact is None else exact
    grid, phi, perimeter = _profile(shape, 0.15, 0.075)
    assert mean_curvature_integral(grid, phi, 0.15, perimeter) == pytest.approx(exact, rel=3e-3)


def test_mean_curvature_kernel_against_its_numpy_reference():
    """On a uniform octree every cell of the band with its stencil in the band is
    counted: the kernel's weighted sum equals that of :func:`level_set_curvature`."""
    grid = uniform_tree(2.0, 5, dim=3)
    epsilon, n = 0.4, 32
    phi = initial_phi(Ellipsoid((1.2, 0.7, 1.0)).signed_distance(*grid.centre), epsilon)
    perimeter = diffuse_measures(phi, grid.area, epsilon, phi)[1]
    # the tree's cells in (x, y, z) lattice order
    cube = np.empty((n, n, n))
    cube[grid.position] = phi
    d = epsilon * np.arcsin(cube)
    kappa = level_set_curvature(d, 4.0 / n)
    band = np.abs(cube) < 1
    full = band[1:-1, 1:-1, 1:-1].copy()
    for axis in range(3):  # the 19-point stencil in the band
        for shift in (-1, 1):
            full &= np.roll(band, shift, axis)[1:-1, 1:-1, 1:-1]
    for a, b in ((0, 1), (0, 2), (1, 2)):
        for sa in (-1, 1):
            for sb in (-1, 1):
                full &= np.roll(np.roll(band, sa, a), sb, b)[1:-1, 1:-1, 1:-1]
    w = (1 - cube[1:-1, 1:-1, 1:-1] ** 2)[full]
    expected = perimeter * np.sum(kappa[full] * w) / np.sum(w)
    assert mean_curvature_integral(grid, phi, epsilon, perimeter) == pytest.approx(
        expected, rel=1e-12)


def test_mass_balance_of_the_oblate_spheroid():
    r"""A non-spherical start with gamma > 0, the paper's 3D model (Q = 1.25, alpha = 1,
    beta = 0, gamma = 0.1): the volume gained over t in [0, 0.3] against the integral of
    :math:`Q|\Gamma| - |\Omega| + \gamma\oint\kappa\,dA`, within 2 % (measured
    +0.3 %)."""
    model = Model(Q=1.25, alpha=1.0, beta=0.0, gamma=0.1)
    stepper = _stepper(0.15, 0.075, model, shape=Ellipsoid((1.0, 0.5, 1.0)))
    memory = MemoryTracker(stepper)
    state, reason = run(stepper, 0.3, [memory])
    assert reason == "done"
    t, volume, rhs = (np.asarray(memory.column(k)) for k in ("t", "area", "mass_rhs"))
    gained = volume[-1] - volume[0]
    assert gained > 2.0
    assert np.trapezoid(rhs, t) == pytest.approx(gained, rel=0.02)


@pytest.mark.skipif(__import__("numba").config.NUMBA_NUM_THREADS < 2,
                    reason="one core: nothing to share")
def test_octree_steps_are_the_same_to_the_bit_on_one_thread_and_two():
    """The octree's colours (greedy on its stencil) let the sweeps run in parallel as in
    the plane: three coupled steps on one thread and on two give the same fields."""
    from phasetumour.core.parallel import PARALLEL_MIN, threads

    model = Model(Q=1.0, alpha=1.0, beta=0.1, gamma=0.0)
    results = []
    for count in (1, 2):
        with threads(count):
            stepper = _stepper(0.15, 0.05, model)
            state = stepper.initial_state()
            band = np.abs(state.phi) < 1
            assert np.bincount(state.grid.colour[band]).max() >= PARALLEL_MIN
            for _ in range(3):
                stepper.step(state)
            results.append((state.phi.copy(), state.u.copy(), state.kappa_tilde.copy()))
    for one, two in zip(*results):
        assert np.array_equal(one, two)
