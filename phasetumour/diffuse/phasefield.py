r"""The diffuse interface: profile functions and the measures of :math:`\Omega` and :math:`\Gamma`.

.. math::
    \zeta(\varphi) = \frac{1+\varphi}{2}, \qquad
    \delta(\varphi) = \frac{2}{\pi\varepsilon}\,(1-\varphi^2),

and the initial profile (``phiid``) :math:`\varphi_0 = \sin(d/\varepsilon)` for
:math:`|d| < \varepsilon\pi/2`, :math:`\pm 1` beyond, with :math:`d` the signed distance
to :math:`\Gamma(0)`, positive inside.
"""

import numpy as np


def zeta(phi):
    """Diffuse indicator of the tissue, :math:`(1+\\varphi)/2`."""
    return 0.5 * (1.0 + phi)


def delta(phi, epsilon):
    """Diffuse surface measure, :math:`2(1-\\varphi^2)/(\\pi\\varepsilon)`."""
    return 2.0 * (1.0 - phi * phi) / (np.pi * epsilon)


def initial_phi(distance, epsilon):
    """The profile ``phiid`` of the paper for a signed distance (positive inside)."""
    z = np.clip(distance / epsilon, -np.pi / 2, np.pi / 2)
    return np.sin(z)


def measures(phi, area, epsilon):
    """Area :math:`\\int\\zeta(\\varphi)`, perimeter :math:`\\int\\delta(\\varphi)` and
    equivalent radius :math:`\\sqrt{\\mathrm{area}/\\pi}`."""
    omega = float(np.dot(zeta(phi), area))
    gamma = float(np.dot(delta(phi, epsilon), area))
    return omega, gamma, float(np.sqrt(max(omega, 0.0) / np.pi))
