r"""How the pressure and the curvature enter the diffuse interface: one object per
coupling (``[phase_field] coupling``; docs/design.md §3.6).

A coupling gives

- the forcing :math:`f` of the Allen-Cahn step (``equation_phase_FEM_v``),
  :math:`\frac{\varepsilon}{\Delta t}(\varphi - \varphi^n) - b\varepsilon\Delta\varphi
  - \frac{b}{\varepsilon}\varphi - f = 0` in the band;
- the weight :math:`w` of the curvature extension in the Robin data of the pressure,
  :math:`\delta Q - \beta w\tilde\kappa - \zeta` (``equation_phase_FEM_u``);
- the extension :math:`\tilde\kappa^0` at t = 0 from the curvature of :math:`\Gamma(0)`;
- the least pressure where :math:`\varphi = 1` stays 1 (the bulk bound), and the largest
  automatic time step (:mod:`.timestep`).

The kernels take the weights these give, never the coupling's name.
"""

import numpy as np

from ..core.jit import jit

__all__ = ["Coupling", "PaperCoupling", "ConsistentCoupling", "COUPLINGS", "coupling"]

#: The paper coupling's automatic step, as a fraction of alpha epsilon: the radius
#: oscillates from step to step from 0.5 alpha epsilon at alpha = beta = 0.1, epsilon =
#: 0.05 (at three h), from 0.6 to 1.3 on the other cases measured and not below 1.7 at
#: alpha = 0.2 (docs/design.md §3.8).
EXPLICIT_FRACTION = 0.3


def _root(phi):
    return np.sqrt(np.clip(1.0 - phi * phi, 0.0, None))


@jit
def _scaled_root(phi, scale, u, divisor, out):
    # one pass where numpy took five (0.27 against 0.05 ms at 82k cells), in numpy's
    # order of operations, so the values are the same to the bit
    times_u = u.size == phi.size
    for i in range(phi.size):
        r = scale * np.sqrt(max(1.0 - phi[i] * phi[i], 0.0))
        out[i] = r * u[i] / divisor if times_u else r


@jit
def _scaled_gap(phi, scale, out):
    # scale (1 - phi^2) in one pass, in numpy's order of operations
    for i in range(phi.size):
        out[i] = scale * (1.0 - phi[i] * phi[i])


def scaled_root(phi, scale, u=None, divisor=1.0):
    r""":math:`\mathrm{scale}\,\sqrt{1-\varphi^2}`, or
    :math:`\sqrt{1-\varphi^2}\,u/\mathrm{divisor}` given ``u`` (with scale 1; an array
    of ``phi``'s shape or a number), in ``phi``'s shape."""
    phi = np.asarray(phi, dtype=np.float64)
    flat = np.ascontiguousarray(phi.ravel())
    if u is None:
        u = np.empty(0)
    else:
        u = np.ascontiguousarray(np.broadcast_to(np.asarray(u, dtype=np.float64),
                                                 phi.shape).ravel())
    out = np.empty(flat.size)
    _scaled_root(flat, float(scale), u, float(divisor), out)
    return out.reshape(phi.shape)


class Coupling:
    """The interface of a coupling (see the module notes)."""

    name = ""

    def forcing(self, u, phi_old, alpha):
        raise NotImplementedError

    def curvature_weight(self, phi, epsilon):
        raise NotImplementedError

    def initial_curvature(self, kappa, phi):
        raise NotImplementedError

    def bulk_bound(self, alpha, b, epsilon):
        """The least :math:`u` where :math:`\\varphi = 1` is kept (``-inf``: no bound)."""
        return -np.inf

    def explicit_step_bound(self, alpha, epsilon):
        """The largest step the explicit pressure-velocity coupling stands (``inf``)."""
        return np.inf

    def __repr__(self):
        return f"{type(self).__name__}()"


class PaperCoupling(Coupling):
    r"""The paper's scheme: :math:`f = \frac{\pi}{4\alpha}u^n`, :math:`w = \delta(\varphi)`.

    Its forcing acts in the bulk too: at a cell with :math:`\varphi = 1` all round the
    VI keeps :math:`\varphi = 1` only while :math:`u \ge -4\alpha b/(\pi\varepsilon)`.
    The pressure-velocity coupling is explicit: above about :math:`0.5\,\alpha\varepsilon`
    (:math:`\alpha = \beta = 0.1`, :math:`\varepsilon = 0.05`) the radius oscillates from
    step to step (tests/test_timestep.py); the automatic step stays below
    :math:`0.3\,\alpha\varepsilon`.
    """

    name = "paper"

    def forcing(self, u, phi_old, alpha):
        return np.pi / (4.0 * alpha) * u

    def curvature_weight(self, phi, epsilon):
        phi = np.ascontiguousarray(phi, dtype=np.float64)
        out = np.empty(phi.shape)
        _scaled_gap(phi.ravel(), 2.0 / (np.pi * epsilon), out.ravel())
        return out

    def initial_curvature(self, kappa, phi):
        return kappa

    def bulk_bound(self, alpha, b, epsilon):
        return -4.0 * alpha * b / (np.pi * epsilon)

    def explicit_step_bound(self, alpha, epsilon):
        return EXPLICIT_FRACTION * alpha * epsilon


class ConsistentCoupling(Coupling):
    r""":math:`f = \sqrt{1-(\varphi^n)^2}\,u^n/\alpha`,
    :math:`w = \frac{2}{\pi\varepsilon}\sqrt{1-\varphi^2}`.

    The profile :math:`\sin(d/\varepsilon)` is then an exact travelling wave of the
    velocity law, the extension is :math:`\tilde\kappa = \kappa\sqrt{1-\varphi^2}` on it
    and :math:`w` integrates it across the interface to exactly :math:`\kappa`. The
    forcing vanishes where :math:`\varphi = \pm 1`: no bulk bound, and no oscillation was
    seen up to :math:`4\alpha\varepsilon`.
    """

    name = "consistent"

    def forcing(self, u, phi_old, alpha):
        return scaled_root(phi_old, 1.0, u, alpha)

    def curvature_weight(self, phi, epsilon):
        return scaled_root(phi, 2.0 / (np.pi * epsilon))

    def initial_curvature(self, kappa, phi):
        return kappa * _root(phi)


COUPLINGS = {c.name: c for c in (ConsistentCoupling(), PaperCoupling())}


def coupling(name_or_coupling):
    """The :class:`Coupling` of a name (``"paper"``, ``"consistent"``), or the object."""
    if isinstance(name_or_coupling, Coupling):
        return name_or_coupling
    if name_or_coupling not in COUPLINGS:
        raise ValueError(f"coupling must be one of {', '.join(map(repr, COUPLINGS))}, "
                         f"got {name_or_coupling!r}")
    return COUPLINGS[name_or_coupling]
