r"""The stability threshold :math:`3\alpha\beta = 2Q^3` of the steady circle, parametric solver,
and the linear rate of a decaying and of a growing mode, phase field.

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

import tomllib

import numpy as np
import pytest

from parametric.settings import ParametricConfig
from parametric.simulation import ParametricStepper
from phasetumour.core.model import Model, mode_growth_rate, steady_circle_stable
from phasetumour.core.timeloop import run
from phasetumour.grid.raster import zero_level_set
from phasetumour.scenario import dumps, loads_scenario
from phasetumour.shapes import Polar

from shipped import run_in_memory, shipped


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


class _PhaseFieldAmplitude:
    """Tracker: the cosine amplitude of mode ``n`` of the zero level set at every step."""

    def __init__(self, n):
        self.n, self.t, self.b = n, [], []

    def start(self, state, n_steps):
        self.step(state)

    def step(self, state):
        g = state.grid
        line = max(zero_level_set(g.x, g.y, g.h, state.phi, g.box), key=len)[:-1]
        self.t.append(state.t)
        self.b.append(mode_amplitude(line, self.n))

    def finish(self, state, reason):
        pass


@pytest.mark.parametrize("n, beta", [(4, 1.0), (3, 0.05)])
def test_phase_field_mode_decays_or_grows_at_the_linear_rate(n, beta):
    """r = 2 + 0.04 cos n theta, Q = alpha = 1, gamma = 0 (s = 2Q steady), consistent
    coupling, epsilon = 0.1, h = epsilon / 4, dt = "auto", to t = 0.4. stab:N2 gives
    lambda_4 = -2.00 at beta = 1 and lambda_3 = +0.340 at beta = 0.05. Measured:
    -2.117 and +0.341; at epsilon = 0.05 the first is -2.085, so the gap closes with
    epsilon. The sign is the exact fact; the 10 % band is a regression guard."""
    doc = tomllib.loads(shipped("radial-a1-b1-consistent").text)
    doc.update(name="mode")
    doc["model"].update(Q=1.0, alpha=1.0, beta=beta, gamma=0.0)
    doc["initial"] = {"shape": "polar", "radius": 2.0, "center": [0.0, 0.0],
                      "modes": [[n, 0.04, 0.0]]}
    doc["phase_field"].update(epsilon=0.1, h_fine=0.025, box=3.0, dt="auto")
    doc["phase_field"].pop("buffer", None)
    doc["output"].update(t_end=0.4, snapshot_every=0.1)
    result = run_in_memory(loads_scenario(dumps(doc)), trackers=[lambda _: _PhaseFieldAmplitude(n)])
    assert result.reason == "done"
    amplitude = result.trackers[0]
    t, b = np.array(amplitude.t), np.array(amplitude.b)
    late = t >= 0.05
    rate = np.polyfit(t[late], np.log(b[late]), 1)[0]
    s = float(np.sqrt(result.column("area") / np.pi).mean())
    predicted = mode_growth_rate(n, s, Model(Q=1.0, alpha=1.0, beta=beta, gamma=0.0))
    print(f"n = {n}, beta = {beta}: fitted {rate:+.3f}, predicted {predicted:+.3f} (s = {s:.3f})")
    assert np.sign(rate) == np.sign(predicted)
    assert rate == pytest.approx(predicted, rel=0.1)
