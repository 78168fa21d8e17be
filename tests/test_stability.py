r"""The stability threshold :math:`3\alpha\beta = 2Q^3` of the steady circle, parametric solver.

The paper's initial curve (runs/stability-a*.toml) has no n = 2 content, so this starts
from :math:`r = 2 + 0.05\cos 2\theta` with Q = beta = 1, gamma = 0, where ``stab:N2``
predicts :math:`\lambda_2 = +0.00758` for alpha = 0.65 and :math:`-0.00595` for 0.68.

Coarse settings, measured (fitted rate over t in [6, 30] unless said; the test fits
over [4, 20]):

=====  ========  =======  ===============  ===============
dt     vertices  h_bulk   alpha = 0.65     alpha = 0.68
=====  ========  =======  ===============  ===============
0.1    64        0.2      +0.00850         -0.00474
0.05   64        0.2      +0.00887         -0.00498
0.025  64        0.2      +0.00906         -0.00512
0.05   128       0.1      +0.00766         -0.00466
0.1    128       0.1      +0.00742 (t<20)  -0.00456 (t<20)
0.05   256       0.05     +0.00788         -0.00522
=====  ========  =======  ===============  ===============

so dt = 0.1 changes the rate by under 5e-4 against dt = 0.05 (the step is implicit in
the curvature), and the remaining error at alpha = 0.68 is spatial: 1.3e-3 with 128
vertices and h_bulk = 0.1, 7e-4 with 256 and 0.05.
"""

import numpy as np
import pytest

from parametric.simulation import ParametricStepper
from phasetumour.core.model import Model, mode_growth_rate, steady_circle_stable
from phasetumour.core.timeloop import run
from parametric.settings import ParametricConfig
from phasetumour.shapes import Polar


def mode_amplitude(X, n=2, samples=512):
    r"""Cosine amplitude :math:`B_n` of :math:`r(\theta)` about the centroid of the vertices."""
    c = X.mean(axis=0)
    theta = np.arctan2(X[:, 1] - c[1], X[:, 0] - c[0])
    r = np.hypot(X[:, 0] - c[0], X[:, 1] - c[1])
    order = np.argsort(theta)
    grid = np.linspace(-np.pi, np.pi, samples, endpoint=False)
    return 2.0 * np.mean(np.interp(grid, theta[order], r[order], period=2 * np.pi)
                         * np.cos(n * grid))


class _Amplitude:
    def __init__(self):
        self.t, self.b = [], []

    def start(self, state, n_steps):
        self.step(state)

    def step(self, state):
        self.t.append(state.t)
        self.b.append(mode_amplitude(state.X))

    def finish(self, state, reason):
        self.reason = reason


def test_mode_amplitude_of_a_sampled_curve():
    X = Polar(2.0, modes=[[2, 0.05, 0.0], [3, 0.02, 0.0]]).polygon(200)
    assert mode_amplitude(X) == pytest.approx(0.05, rel=1e-2)


@pytest.mark.parametrize("alpha", [0.65, 0.68])
def test_n2_mode_grows_below_and_decays_above_the_threshold(alpha):
    model = Model(Q=1.0, alpha=alpha, beta=1.0, gamma=0.0)
    predicted = mode_growth_rate(2, 2.0, model)
    assert (predicted < 0) == steady_circle_stable(model)
    stepper = ParametricStepper(model, Polar(2.0, modes=[[2, 0.05, 0.0]]),
                                ParametricConfig(dt=0.1, vertices=128, h_bulk=0.1))
    amplitude = _Amplitude()
    run(stepper, 20.0, [amplitude], state=stepper.initial_state())
    assert amplitude.reason == "done"
    t, b = np.array(amplitude.t), np.array(amplitude.b)
    late = t >= 4.0
    rate = np.polyfit(t[late], np.log(b[late]), 1)[0]
    print(f"alpha = {alpha}: fitted rate {rate:+.5f}, predicted {predicted:+.5f}")
    # The sign is the exact fact (stab:N2). The band is a regression guard: measured
    # +0.00742 against +0.00758 (alpha = 0.65) and -0.00456 against -0.00595 (0.68) at
    # dt = 0.1, h_bulk = 0.1, 128 vertices and amplitude 0.05, where the nonlinear terms
    # and the grid both show.
    assert np.sign(rate) == np.sign(predicted)
    assert (b[-1] > b[0]) == (predicted > 0)
    assert abs(rate - predicted) < 2e-3
