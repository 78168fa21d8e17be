r"""The phase-field time step: fixed, or chosen every step (``dt = "auto"``).

An automatic step is bounded by

- the monotonicity bound: :math:`\Delta t \le \tfrac12\varepsilon^2/b`, half the step
  beyond which the Allen-Cahn problem is no longer strictly monotone
  (:func:`phasetumour.diffuse.allen_cahn.check_time_step`);
- with the paper's coupling, the explicit pressure-velocity limit
  :math:`\Delta t \le 0.3\,\alpha\varepsilon`. Measured on the radial case
  (:math:`\beta = 0.1`, :math:`h = \varepsilon/3.2`, the radius oscillating from step to
  step above the limit): the oscillation sets in between :math:`0.3` and
  :math:`0.4\,\alpha\varepsilon` at :math:`\alpha = 0.1, \varepsilon = 0.05`, between
  :math:`0.4` and :math:`0.6` at :math:`\varepsilon = 0.025` and at :math:`\alpha = 0.2`.
  The consistent coupling showed none up to :math:`4\alpha\varepsilon = 0.8\,\varepsilon^2/b`:
  its forcing vanishes where :math:`\varphi = \pm 1`, so it has no such bound;

and by accuracy: the largest change of :math:`\varphi` in a step stays near
``dt_tol``, so the front moves about ``dt_tol`` times :math:`\varepsilon` per step at
most. After each step the next one is the step just taken times
:math:`0.9\,\mathrm{dt\_tol}/\max|\Delta\varphi|`, within 1/2 and 3/2 of the planned one. A step is never rejected: any step below the
bounds is stable; the tolerance is what it costs in accuracy.
"""

from dataclasses import dataclass

from .couplings import coupling as get_coupling

MONOTONE_FRACTION = 0.5
GROWTH, SHRINK, SAFETY = 1.5, 0.5, 0.9


def step_bound(epsilon, b, alpha, coupling):
    """The largest automatic step for these parameters and a coupling (or its name)."""
    return min(MONOTONE_FRACTION * epsilon**2 / b,
               get_coupling(coupling).explicit_step_bound(alpha, epsilon))


@dataclass
class StepControl:
    """The size of the next step: ``dt`` fixed, or adapted when ``adaptive``."""

    dt: float
    adaptive: bool = False
    bound: float = float("inf")
    tol: float = 0.05

    @classmethod
    def for_config(cls, config, model):
        """From a :class:`~phasetumour.diffuse.settings.PhaseFieldConfig` and the model."""
        if config.dt != "auto":
            return cls(float(config.dt))
        bound = step_bound(config.epsilon, model.b, model.alpha, config.coupling)
        # start small: the first steps tell how fast the front moves
        return cls(0.1 * bound, adaptive=True, bound=bound, tol=config.dt_tol)

    def size(self, t, t_stop=None):
        """The next step from ``t``: up to ``t_stop`` if that is within a step and a fifth
        (and the bound), half the way there if within two steps, else ``dt``."""
        if t_stop is None:
            return self.dt
        remaining = t_stop - t
        if remaining <= min(1.2 * self.dt, self.bound):
            return remaining
        if remaining < 2.0 * self.dt:
            return 0.5 * remaining
        return self.dt

    def update(self, change, taken):
        """Adapt the next step to the largest change of phi in the last one, of size
        ``taken`` (shorter or longer than planned when it ended at an output time)."""
        if not self.adaptive:
            return
        ideal = GROWTH * self.dt if change <= 0.0 else SAFETY * self.tol / change * taken
        self.dt = min(self.bound, min(GROWTH * self.dt, max(SHRINK * self.dt, ideal)))
