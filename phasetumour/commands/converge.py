r"""``python -m phasetumour converge``: how the diffuse-interface error falls with epsilon.

For each :math:`\varepsilon` the scenario is rerun with ``h_fine = epsilon / h_per_epsilon``,
``buffer = 4 h_fine`` and ``dt`` kept at most half of :math:`\varepsilon^2/b`, once per
coupling. The error is the relative radius error at ``t_end`` against the exact circle
(radial scenarios) or, for any other shape, the mean relative mass-balance residual
:math:`\overline{|r|}/\overline{|F|}` over the run (see :mod:`phasetumour.core.trackers`). The
order is the slope of a least-squares line through :math:`(\log\varepsilon, \log e)`.
"""

import numpy as np

from ..core.errors import SimulationError
from ..core.model import Model, radial_radius
from ..core.timeloop import run
from ..core.trackers import MemoryTracker, ProgressTracker
from ..scenario import load_scenario
from ..simulation import prepare


def settings(scenario, epsilon, h_per_epsilon):
    """The ``--set`` overrides that rerun ``scenario`` at ``epsilon``."""
    pf = scenario.phase_field
    h = epsilon / h_per_epsilon
    if pf.dt == "auto":
        dt = "auto"
    else:
        # epsilon**2 raises OverflowError for a huge epsilon, the product is inf: the
        # loader then refuses the scenario with a message naming the key
        dt = repr(min(pf.dt, 0.5 * epsilon * epsilon / Model(**scenario.model).b))
    return [f"phase_field.epsilon={epsilon!r}", f"phase_field.h_fine={h!r}",
            f"phase_field.h_interior={max(pf.h_interior, h)!r}",
            f"phase_field.h_coarse={max(pf.h_coarse, h)!r}",
            f"phase_field.buffer={4 * h!r}", f"phase_field.dt={dt}"]


def error_of(scenario, memory):
    """(error, what it is) of one finished run."""
    if scenario.initial["shape"] == "circle":
        t = memory.column("t")[-1]
        exact = radial_radius(t, scenario.initial["radius"], Model(**scenario.model))
        return abs(memory.column("radius")[-1] - exact) / exact, "radius error"
    residual = np.abs(memory.column("mass_residual")[1:])
    rhs = np.abs(memory.column("mass_rhs")[1:])
    return residual.mean() / rhs.mean(), "mass residual"


def fitted_order(epsilons, errors):
    """Slope of log(error) against log(epsilon)."""
    return float(np.polyfit(np.log(epsilons), np.log(errors), 1)[0])


def study(path, epsilons, h_per_epsilon=4.0, couplings=("paper", "consistent"),
          t_end=None, quiet=False):
    """Run the study; returns ``{coupling: [(epsilon, h_fine, dt, cells, error), ...]}``
    and the name of the error."""
    # a study of the phase field, whatever the file's own solver (the loader refuses a
    # file without a [phase_field] table)
    base = load_scenario(path, overrides=["solver=phase-field"], t_end=t_end)
    table, label = {}, None
    for coupling in couplings:
        rows = []
        for eps in epsilons:
            overrides = (settings(base, eps, h_per_epsilon)
                         + [f'phase_field.coupling="{coupling}"', "solver=phase-field"])
            scenario = load_scenario(path, overrides=overrides, t_end=t_end)
            job = prepare(scenario)
            memory = MemoryTracker(job.stepper)
            bar = ProgressTracker(scenario.output.t_end, job.stepper.dt, enabled=not quiet)
            state, reason = run(job.stepper, scenario.output.t_end, [memory, bar],
                                state=job.state)
            if reason != "done":
                raise SimulationError(
                    f"epsilon = {eps:g}, {coupling}: run ended early ({reason})")
            error, label = error_of(scenario, memory)
            pf = scenario.phase_field
            # with dt = "auto", the median step the run took
            dt = pf.dt if pf.dt != "auto" else float(np.median(memory.column("dt")[1:]))
            rows.append((eps, job.stepper.levels.h_fine, dt, state.grid.n_cells, error))
        table[coupling] = rows
    return base, table, label


def format_table(name, table, label):
    """The study as text: one block per coupling, with the fitted order."""
    lines = []
    for coupling, rows in table.items():
        lines.append(f"{name}, coupling = {coupling}")
        lines.append(f"  {'epsilon':>8} {'h_fine':>9} {'dt':>9} {'cells':>7} {label:>14}")
        for eps, h, dt, cells, error in rows:
            lines.append(f"  {eps:>8.4g} {h:>9.4g} {dt:>9.3g} {cells:>7d} {error:>14.3e}")
        if len(rows) > 1:
            eps = [r[0] for r in rows]
            err = [r[4] for r in rows]
            lines.append(f"  fitted order in epsilon: {fitted_order(eps, err):.2f}")
    return "\n".join(lines)
