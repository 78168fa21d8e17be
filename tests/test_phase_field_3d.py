"""The phase-field numerics in three dimensions on the octree (issue 13, first steps):
the diffuse measures of a sphere's profile, the Allen-Cahn VI under pure curvature flow,
the diffuse-domain pressure of a sphere, and the coupled step, against the exact 3D facts
of docs/design.md §2.6 (kappa = -2/R on a sphere). Scenario files, shapes and pictures in
3D are still to come; these tests drive the stepper with a sphere made here."""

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
from phasetumour.grid.refinement import Levels, grid_for_shape

from shipped import shipped


class Sphere:
    """The sphere of radius ``R`` about the origin: signed distance (positive inside)
    and the curvature of the closest point, kappa = -2/R."""

    dim = 3

    def __init__(self, R):
        self.R = R

    def signed_distance(self, x, y, z):
        return self.R - np.sqrt(x * x + y * y + z * z)

    def closest_curvature(self, x, y, z):
        return np.full(np.shape(x), -2.0 / self.R)


def _stepper(epsilon, h_fine, model, R0=1.0):
    scenario = shipped("radial-a1-b0.1", [
        f"phase_field.epsilon={epsilon}", f"phase_field.h_fine={h_fine}",
        f"phase_field.h_interior={2 * h_fine}", "phase_field.h_coarse=0.5",
        "phase_field.box=2.0", "phase_field.dt=auto", "phase_field.coupling=consistent"])
    return PhaseFieldStepper(model, Sphere(R0), scenario.settings["phase_field"])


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
