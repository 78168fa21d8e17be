r"""Model parameters and exact solutions of the Eyles-King-Styles tissue-growth model.

The tissue :math:`\Omega(t) \subset \mathbb{R}^2` with boundary :math:`\Gamma(t)` carries a
pressure :math:`u` solving

.. math::

    \Delta u = 1 \ \text{in } \Omega(t), \qquad
    \frac{\partial u}{\partial \nu} + \frac{u}{\alpha} + \beta\kappa = Q, \qquad
    V = \frac{u}{\alpha} + (\beta + \gamma)\kappa \ \text{on } \Gamma(t),

with :math:`\nu` the outward normal, :math:`V` the outward normal velocity and the
curvature convention :math:`\kappa = -1/R` on a circle of radius :math:`R`. ``gamma = 0``
is the paper's original model.

This module is a leaf: it depends on numpy and scipy only, so the front-tracking solver
can import it without pulling in the phase-field machinery.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

__all__ = [
    "Model",
    "radial_radius",
    "sphere_radius",
    "radial_pressure",
    "mode_growth_rate",
    "steady_radius",
    "steady_circle_stable",
    "mass_balance_rhs",
    "planar_front",
]


@dataclass(frozen=True)
class Model:
    r"""Parameters of the generalised model.

    Parameters
    ----------
    Q : float
        Surface source strength, :math:`Q > 0`.
    alpha : float
        Robin coefficient, :math:`\alpha > 0`.
    beta : float
        Curvature weight in the Robin condition, :math:`\beta \ge 0`.
    gamma : float, optional
        Extra curvature weight in the velocity law only, :math:`\gamma \ge 0`
        (default 0, the original model).
    """

    Q: float
    alpha: float
    beta: float
    gamma: float = 0.0

    def __post_init__(self):
        if not self.Q > 0:
            raise ValueError(f"Q must be positive, got {self.Q}")
        if not self.alpha > 0:
            raise ValueError(f"alpha must be positive, got {self.alpha}")
        if not self.beta >= 0:
            raise ValueError(f"beta must be non-negative, got {self.beta}")
        if not self.gamma >= 0:
            raise ValueError(f"gamma must be non-negative, got {self.gamma}")

    @property
    def b(self) -> float:
        r"""Total curvature weight of the velocity law, :math:`b = \beta + \gamma`."""
        return self.beta + self.gamma


def radial_radius(t, R0: float, model: Model):
    r"""Radius :math:`R(t)` of a circular tissue.

    For a circle the model reduces to

    .. math::

        R'(t) = Q - \frac{R}{2} - \frac{\gamma}{R}, \qquad R(0) = R_0,

    which for :math:`\gamma = 0` has the closed form (``reqn``)

    .. math::

        R(t) = 2Q + (R_0 - 2Q) e^{-t/2}.

    For :math:`\gamma > 0` the ODE is integrated with ``solve_ivp`` (``rtol=1e-10``,
    ``atol=1e-12``).

    Parameters
    ----------
    t : float or array_like
        Times :math:`t \ge 0`, in any order.
    R0 : float
        Initial radius, :math:`R_0 > 0`.
    model : Model
        Model parameters.

    Returns
    -------
    float or ndarray
        :math:`R(t)`, same shape as `t`. When :math:`\gamma > 0` the circle can shrink to
        a point in finite time; the radius is ``nan`` from then on.
    """
    return _ball_radius(t, R0, model, 2, "radial_radius")


def sphere_radius(t, R0: float, model: Model):
    r"""Radius :math:`R(t)` of a spherical tissue (docs/design.md §2.6).

    .. math::

        R'(t) = Q - \frac{R}{3} - \frac{2\gamma}{R}, \qquad R(0) = R_0,

    :math:`R = 3Q + (R_0 - 3Q)e^{-t/3}` for :math:`\gamma = 0`; otherwise integrated as
    :math:`w = R^2`, :math:`w' = 2QR - 2w/3 - 4\gamma`, with ``solve_ivp`` (``rtol=1e-10``,
    ``atol=1e-12``), finite as the sphere shrinks to a point.

    Parameters
    ----------
    t : float or array_like
        Times :math:`t \ge 0`.
    R0 : float
        Initial radius, :math:`R_0 > 0`.
    model : Model
        Model parameters.

    Returns
    -------
    float or ndarray
        :math:`R(t)`, same shape as `t`; ``nan`` once the sphere has vanished.
    """
    return _ball_radius(t, R0, model, 3, "sphere_radius")


def _ball_radius(t, R0, model, d, name):
    r"""The radius of a disc (``d = 2``) or ball (``d = 3``) of tissue:
    :math:`R' = Q - R/d - (d - 1)\gamma/R`, closed form :math:`dQ + (R_0 - dQ)e^{-t/d}` at
    :math:`\gamma = 0`, else integrated as :math:`w = R^2`,
    :math:`w' = 2QR - 2w/d - 2(d - 1)\gamma`, which stays finite as :math:`R \to 0` (where
    :math:`R' \sim -\gamma/R` blows up), so the extinction is caught by an event. ``name``
    names the public function in the messages."""
    t_arr = np.asarray(t, dtype=float)
    if np.any(t_arr < 0):
        raise ValueError(f"{name} needs t >= 0")
    if not R0 > 0:
        raise ValueError(f"R0 must be positive, got {R0}")
    Q, gamma = model.Q, model.gamma
    if gamma == 0.0:
        R = d * Q + (R0 - d * Q) * np.exp(-t_arr / d)
        return R if R.ndim else float(R)

    def rhs(_, w):
        return 2.0 * Q * np.sqrt(np.maximum(w, 0.0)) - 2.0 * w / d - 2.0 * (d - 1) * gamma

    def extinct(_, w):
        return w[0]

    extinct.terminal = True
    extinct.direction = -1
    R = np.full(t_arr.shape, np.nan)
    t_end = float(t_arr.max(initial=0.0))
    if t_end == 0.0:
        R[...] = R0
        return R if R.ndim else float(R)
    sol = solve_ivp(rhs, (0.0, t_end), [R0 * R0], rtol=1e-10, atol=1e-12,
                    dense_output=True, events=extinct)
    # an extinction event fired: the tissue is gone at t_ext itself
    alive = t_arr < sol.t[-1] if sol.status == 1 else t_arr <= sol.t[-1]
    if np.any(alive):
        R[alive] = np.sqrt(np.maximum(sol.sol(t_arr[alive])[0], 0.0))
    return R if R.ndim else float(R)


def radial_pressure(r, R, model: Model):
    r"""Pressure of a circular tissue of radius :math:`R` (``ueqn``).

    .. math::

        u(r) = \frac{r^2}{4} + \alpha\left(Q + \frac{\beta}{R}\right)
               - \frac{\alpha R}{2} - \frac{R^2}{4}.

    It solves :math:`\Delta u = 1` with the Robin condition
    :math:`u'(R) + u(R)/\alpha - \beta/R = Q`. :math:`\gamma` enters only the velocity law,
    so the formula holds for any :math:`\gamma`.

    Parameters
    ----------
    r : float or array_like
        Distance from the centre, :math:`0 \le r \le R`.
    R : float or array_like
        Radius of the circle (broadcast against `r`).
    model : Model
        Model parameters.

    Returns
    -------
    float or ndarray
        :math:`u(r)`.
    """
    r = np.asarray(r, dtype=float)
    R = np.asarray(R, dtype=float)
    a = model.alpha
    u = 0.25 * r**2 + a * (model.Q + model.beta / R) - 0.5 * a * R - 0.25 * R**2
    return u if u.ndim else float(u)


def mode_growth_rate(n, s, model: Model):
    r"""Linear growth rate :math:`\lambda_n` of a boundary mode of a circle of radius `s`.

    For :math:`R = s + B_n \cos n\theta` the paper's analysis (``stab:N2``) gives
    :math:`\mathrm{d}B_n/\mathrm{d}t = \lambda_n B_n` with

    .. math::

        \lambda_n = \frac{n-1}{2 s^2}\,\frac{s^3 - 2\alpha\beta n(n+1)}{s + n\alpha}
                    - \gamma\,\frac{n^2 - 1}{s^2}.

    The :math:`\gamma` term is not in the paper: it is the same linearisation with the
    velocity law's extra :math:`\gamma\kappa`, using
    :math:`\kappa \approx -1/s - (n^2-1) B_n \cos(n\theta)/s^2`. It vanishes for
    :math:`\gamma = 0`, keeps :math:`\lambda_1 = 0` (translation) and gives
    :math:`\lambda_0 = -1/2 + \gamma/s^2 = \partial R'/\partial R`.

    Parameters
    ----------
    n : int or array_like
        Mode number(s), :math:`n \ge 0`.
    s : float or array_like
        Radius of the unperturbed circle.
    model : Model
        Model parameters.

    Returns
    -------
    float or ndarray
        :math:`\lambda_n`.
    """
    n = np.asarray(n, dtype=float)
    s = np.asarray(s, dtype=float)
    a, beta, gamma = model.alpha, model.beta, model.gamma
    lam = ((n - 1.0) / (2.0 * s**2) * (s**3 - 2.0 * a * beta * n * (n + 1.0)) / (s + n * a)
           - gamma * (n**2 - 1.0) / s**2)
    return lam if lam.ndim else float(lam)


def steady_radius(model: Model) -> float:
    r"""Radius of the stable steady circle.

    The steady states of :math:`R' = Q - R/2 - \gamma/R` are
    :math:`s_\pm = Q \pm \sqrt{Q^2 - 2\gamma}`; this returns :math:`s_+` (:math:`2Q` for
    :math:`\gamma = 0`), the one that is stable to changes of radius.

    Returns
    -------
    float
        :math:`s_+`, or ``nan`` when :math:`Q^2 < 2\gamma` (every circle shrinks away).
    """
    disc = model.Q**2 - 2.0 * model.gamma
    return model.Q + np.sqrt(disc) if disc >= 0 else float("nan")


def steady_circle_stable(model: Model) -> bool:
    r"""Whether the steady circle is linearly stable to every shape mode.

    For :math:`\gamma = 0` the steady radius is :math:`s = 2Q` and the criterion from
    ``stab:N2`` is

    .. math::

        3\alpha\beta > 2 Q^3 .

    For :math:`\gamma > 0` the same linearisation (see :func:`mode_growth_rate`) at
    :math:`s = s_+` (:func:`steady_radius`) gives
    :math:`\lambda_n < 0 \iff s^3 < 2(n+1)(\alpha b n + \gamma s)` for :math:`n \ge 2`; the
    right-hand side grows with :math:`n`, so :math:`n = 2` decides:
    :math:`s^3 < 12\alpha b + 6\gamma s`, which reduces to the criterion above at
    :math:`\gamma = 0`. Mode 1 is a translation (neutral) and mode 0 is stable at
    :math:`s_+`.

    Returns
    -------
    bool
        ``False`` also when there is no steady circle (:math:`Q^2 < 2\gamma`).
    """
    if model.gamma == 0.0:
        return 3.0 * model.alpha * model.beta > 2.0 * model.Q**3
    s = steady_radius(model)
    if not np.isfinite(s):
        return False
    return bool(s**3 < 12.0 * model.alpha * model.b + 6.0 * model.gamma * s)


def mass_balance_rhs(area, perimeter, model: Model, curvature_integral=-2.0 * np.pi):
    r"""Right-hand side of the mass balance (``eq_mass_conserv_other_prop``).

    .. math::

        \frac{\mathrm{d}|\Omega|}{\mathrm{d}t} = Q|\Gamma| - |\Omega|
            + \gamma \oint_\Gamma \kappa \,\mathrm{d}s,

    where :math:`\oint \kappa\,\mathrm{d}s = -2\pi` for a simple closed curve with the
    sign convention :math:`\kappa = -1/R`. The paper's form has :math:`\gamma = 0`.

    Parameters
    ----------
    area, perimeter : float or array_like
        :math:`|\Omega|` and :math:`|\Gamma|`.
    model : Model
        Model parameters.
    curvature_integral : float or array_like, optional
        :math:`\oint_\Gamma \kappa\,\mathrm{d}s`, default :math:`-2\pi`.

    Returns
    -------
    float or ndarray
        :math:`\mathrm{d}|\Omega|/\mathrm{d}t`.
    """
    return model.Q * np.asarray(perimeter) - np.asarray(area) + model.gamma * np.asarray(
        curvature_integral)


def planar_front(t, s0: float, Q: float):
    r"""Position of a planar front :math:`x = s(t)`, symmetric about :math:`x = 0`.

    In 1D the model gives :math:`s' = Q - s`, so

    .. math::

        s(t) = Q + (s_0 - Q) e^{-t}.

    Parameters
    ----------
    t : float or array_like
        Times.
    s0 : float
        Initial half-width.
    Q : float
        Surface source strength.

    Returns
    -------
    float or ndarray
        :math:`s(t)`.
    """
    s = Q + (s0 - Q) * np.exp(-np.asarray(t, dtype=float))
    return s if s.ndim else float(s)
