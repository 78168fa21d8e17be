r"""What the linear stability of the circle (docs/design.md §2.4) predicts for a sweep's
runs, and the runs that disagree with it.

The prediction is the sign of the mode-2 growth rate :math:`\lambda_2(R)`
(:func:`phasetumour.core.model.mode_growth_rate`): §2.4 shows that the factor which
decides the sign of :math:`\lambda_n` decreases with :math:`n`, so when mode 2 decays
every mode :math:`n \ge 2` does (mode 1 is a translation, mode 0 the radius). ``R`` is

- ``"steady"`` (the default): the steady radius :math:`s_+`
  (:func:`~phasetumour.core.model.steady_radius`; :math:`2Q` for :math:`\gamma = 0`), where
  the sign change is the paper's criterion :math:`3\alpha\beta = 2Q^3` (``stab:N4``): what a
  run grows into;
- ``"initial"``: the radius of the disc of the run's initial area, what a perturbation
  meets at the start.

A *finding* is a run whose end disagrees: ``elongating`` or ``tip-splitting`` where
:math:`\lambda_2 < 0` (theory: the circle is stable), or ``round`` where
:math:`\lambda_2 > 0` (theory: mode 2 grows). ``merged`` and ``shrinking`` runs are
about topology and size, not the modes of a circle, and are not compared; nor is a
run that starts from an unperturbed circle (initial aspect ratio below 1.001 and no
lobes), which has no mode to grow.
"""

import math

import numpy as np

from ..core.model import Model, mode_growth_rate, steady_radius

__all__ = ["MODE", "RADII", "model_of", "growth_rate", "findings", "rate_on_grid"]

#: The mode whose growth rate decides (§2.4).
MODE = 2
RADII = ("steady", "initial")
MODEL_KEYS = ("Q", "alpha", "beta", "gamma")


def model_of(row):
    """The :class:`Model` of a results row (its ``model.Q``, ... columns)."""
    return Model(**{k: float(row[f"model.{k}"]) for k in MODEL_KEYS})


def _radius(model, row, radius):
    if radius == "steady":
        return steady_radius(model)
    value = row.get("radius_initial")
    return float(value) if value is not None else float("nan")


def growth_rate(row, radius="steady"):
    r""":math:`\lambda_2` at the radius ``radius`` (``"steady"`` or ``"initial"``) of the
    run of ``row``; ``nan`` where there is no such circle."""
    model = model_of(row)
    s = _radius(model, row, radius)
    return float(mode_growth_rate(MODE, s, model)) if math.isfinite(s) and s > 0 else math.nan


def findings(rows, radius="steady"):
    """The rows that disagree with the linear theory, each as ``(row, rate, why)``."""
    found = []
    for row in rows:
        shape = row.get("label")
        if shape not in ("round", "elongating", "tip-splitting"):
            continue
        rate = growth_rate(row, radius)
        if not math.isfinite(rate) or _unperturbed(row):
            continue
        if rate < 0 and shape != "round":
            found.append((row, rate, f"{shape} where the circle is linearly stable"))
        elif rate > 0 and shape == "round":
            found.append((row, rate, f"round where mode {MODE} grows"))
    return found


def _unperturbed(row):
    aspect, lobes = row.get("aspect_initial"), row.get("lobes_initial")
    return isinstance(aspect, float) and aspect < 1.001 and lobes == 0


def rate_on_grid(x_key, xs, y_key, ys, fixed, radius_initial=math.nan, radius="steady"):
    r""":math:`\lambda_2` on the grid ``xs`` x ``ys`` of two model keys (``model.alpha``,
    ...), the other parameters from ``fixed`` (a row); shape ``(len(ys), len(xs))``.
    ``radius_initial`` is the radius used with ``radius = "initial"``."""
    out = np.full((len(ys), len(xs)), np.nan)
    for j, y in enumerate(ys):
        for i, x in enumerate(xs):
            row = dict(fixed) | {x_key: x, y_key: y, "radius_initial": radius_initial}
            try:
                out[j, i] = growth_rate(row, radius)
            except ValueError:  # a parameter out of the model's range
                pass
    return out
