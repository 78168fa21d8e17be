"""The blow-up guard: a step whose fields hold a NaN or an Inf is refused.

A stepper calls :func:`require_finite` on the fields of the step it is about to accept;
the :class:`~phasetumour.core.errors.SimulationError` stops the run in the time loop,
which names the step and time, with the last good state kept (and written, marked as
such, by the snapshot tracker).
"""

import numpy as np

from .errors import SimulationError


def require_finite(**fields):
    """Raise :class:`SimulationError` naming the first of ``fields`` (name=array) that
    holds a NaN or an Inf, with how many of its values do."""
    # one summing pass per field over the common, finite case; a NaN or Inf makes the
    # sum non-finite (finite values only overflow it beyond 1e308, then the count
    # decides, so that overflow is no news to print)
    with np.errstate(over="ignore", invalid="ignore"):
        totals = [np.add.reduce(np.asarray(values), axis=None) for values in fields.values()]
    for (name, values), total in zip(fields.items(), totals):
        if np.isfinite(total):
            continue
        a = np.asarray(values)
        nan, inf = int(np.isnan(a).sum()), int(np.isinf(a).sum())
        if nan or inf:
            raise SimulationError(f"{name} is not finite: {nan} NaN and {inf} Inf of "
                                  f"{a.size} values")
