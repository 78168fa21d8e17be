"""``python -m phasetumour bench``: what a phase-field step costs, in matrix-vector products.

Three measurements, in one invocation so that their timings compare:

1. the alpha = 1, beta = 0.1 radial scenario to t = 0.5, on its quadtree and on a
   uniform grid of the quadtree's finest size: cells, steps, median seconds per step,
   the split of a step, the radius error against the exact solution;
2. the cost of a step in work units, on that quadtree run and on the merging settings
   (at dt = 0.002), the epsilon = 0.01 radial case and the 3D oblate spheroid on its
   octree (a short stretch of each, with the microseconds per cell per step): a work
   unit is one product of the step's own pressure matrix (all the grid's cells) with a
   vector, by scipy, timed every few steps in the same run, so the figure depends far
   less on the machine and its load than a time does;
3. the radial scenario for a few steps at h_fine = 0.024, 0.012, 0.006, 0.003 (epsilon
   and the buffer of fine cells kept): cells, milliseconds per step and the fitted
   exponent p of time ~ cells^p.

A step's time includes its diagnostics (the history row every run writes). The steps run
as a run's do, with the thread tuner (:class:`~phasetumour.core.parallel.ThreadTuner`;
``thread_choices`` in the JSON says where it switched, and ``--threads N`` fixes the
count). Timings are only comparable within one invocation; set OPENBLAS_NUM_THREADS=1.
"""

import json
import time

import numpy as np

from ..core.errors import SimulationError
from ..core.model import Model, radial_radius
from ..core.parallel import ThreadTuner
from ..core.paths import SHIPPED_RUNS
from ..core.timeloop import run
from ..core.trackers import ProgressTracker
from ..scenario import load_scenario
from ..simulation import prepare

RUNS = SHIPPED_RUNS
SCENARIO = RUNS / "radial-a1-b0.1.toml"
PARTS = ("pressure_setup", "pressure_solve", "allen_cahn", "regrid", "diagnostics")
# (scenario, time the stretch starts, time it ends, overrides): the work units on the
# merging settings at the fixed step of earlier versions, and on the epsilon = 0.01
# radial case
WORK_CASES = (("merging", 0.5, 0.6, ["phase_field.dt=0.002"]),
              ("radial-a0.1-b0.1-consistent", 0.0, 0.025, []),
              ("oblate-spheroid-3d", 0.0, 0.05, []))
SCALING_H = (0.024, 0.012, 0.006, 0.003)
GOAL_UNITS = 40  # issue 11's goal for a step, drawn on the plot
SCALING_STEPS = 30


class WorkClock:
    """Tracker: the wall time of every step with its diagnostics and, every ``every``
    steps, the median time of ``repeats`` products of the step's pressure matrix with a
    vector (left out of the steps' times). Each step's work units are its time over the
    product timed next after it, so every step counts, paired with a product taken
    within ``every`` steps of it while the machine's speed drifts: with a sample every
    tenth step, the medians of a 50-step stretch rested on five pairs."""

    def __init__(self, stepper, every=2, repeats=9):
        self.stepper, self.every, self.repeats = stepper, every, repeats
        self.seconds, self.cells, self.units, self.products = [], [], [], []
        self.diagnostics = 0.0

    def start(self, state, n_steps):
        self._last = time.perf_counter()

    def step(self, state):
        before = time.perf_counter()
        self.stepper.diagnostics(state)
        now = time.perf_counter()
        self.diagnostics += now - before
        self.seconds.append(now - self._last)
        self.cells.append(state.grid.n_cells)
        if len(self.seconds) % self.every == 0:
            self._pair(self.product_seconds())
        self._last = time.perf_counter()

    def _pair(self, product):
        self.products.append(product)
        self.units.extend(s / product for s in self.seconds[len(self.units):])

    def product_seconds(self):
        matrix = self.stepper.pressure.matrix
        x = np.ones(matrix.shape[0])
        times = []
        for _ in range(self.repeats):
            start = time.perf_counter()
            matrix @ x
            times.append(time.perf_counter() - start)
        return float(np.median(times))

    def finish(self, state, reason):
        if len(self.units) < len(self.seconds):  # the last steps, since the last product
            self._pair(self.product_seconds())


def measure(scenario, t_start=0.0, quiet=False):
    """Run ``scenario`` to its end, timing the steps after ``t_start``; a dict of figures."""
    job = prepare(scenario)
    stepper = job.stepper
    state = job.state
    if t_start > 0:
        state, reason = run(stepper, t_start, [], state=state)
        if reason != "done":
            raise SimulationError(f"{scenario.name}: ended before t = {t_start:g}: {reason}")
    start_step = state.step
    stepper.timings = dict.fromkeys(stepper.timings, 0.0)
    clock = WorkClock(stepper)
    bar = ProgressTracker(scenario.output.t_end, stepper.dt, enabled=not quiet)
    tuner = ThreadTuner()
    state, reason = run(stepper, scenario.output.t_end, [tuner, clock, bar], state=state)
    if reason != "done":
        raise SimulationError(f"{scenario.name}: the benchmark run ended early at "
                              f"t = {state.t:g}: {reason}")
    steps = state.step - start_step
    if steps == 0:
        raise SimulationError(f"{scenario.name}: no step between t = {t_start:g} and "
                              f"t = {scenario.output.t_end:g}")
    timings = {**stepper.timings, "diagnostics": clock.diagnostics}
    product = float(np.median(clock.products)) if clock.products else clock.product_seconds()
    result = {"cells": int(np.median(clock.cells)), "steps": steps,
              "seconds_per_step": float(np.median(clock.seconds)),
              # the split is a mean over the steps (regrids included), so it adds up to
              # at most the mean step, not the median
              "mean_seconds_per_step": float(np.mean(clock.seconds)),
              "split": {k: timings[k] / steps for k in PARTS},
              "split_work_units": {k: timings[k] / steps / product for k in PARTS},
              "product_seconds": product,
              "work_units_per_step": float(np.median(clock.units)),
              "regrids": stepper.regrids,
              # (step, threads) at each switch of the kernels' thread count
              "thread_choices": tuner.choices}
    if scenario.initial["shape"] == "circle":
        model = Model(**scenario.model)
        exact = radial_radius(state.t, scenario.initial["radius"], model)
        radius = stepper.diagnostics(state)["radius"]
        result["radius_error"] = float(abs(radius - exact) / exact)
    return result


def _table(title, rows, label):
    print(title)
    print(f"{label:<28} {'cells':>7} {'steps':>5} {'ms/step':>8} {'us/cell':>7} {'units':>6} "
          + " ".join(f"{k[:13]:>13}" for k in PARTS))
    for name, r in rows.items():
        split = " ".join(f"{r['split_work_units'][k]:>13.1f}" for k in PARTS)
        print(f"{name:<28} {r['cells']:>7d} {r['steps']:>5d} {1e3 * r['seconds_per_step']:>8.2f} "
              f"{1e6 * r['seconds_per_step'] / r['cells']:>7.2f} "
              f"{r['work_units_per_step']:>6.1f} {split}")


def scaling(quiet=False):
    """Cost per step against cells on the radial scenario; (rows, fitted exponent)."""
    rows = {}
    for h in SCALING_H:
        base = load_scenario(SCENARIO)
        # The buffer stays the base file's, so the grid is rebuilt as often at every h:
        # with the default 4 h_fine the regrids would come 1/h times as often.
        scenario = load_scenario(SCENARIO, t_end=SCALING_STEPS * base.phase_field.dt,
                                 overrides=[f"phase_field.h_fine={h!r}",
                                            f"phase_field.buffer={base.phase_field.buffer!r}"])
        rows[f"h_fine = {h:g}"] = measure(scenario, quiet=quiet)
    cells = np.array([r["cells"] for r in rows.values()], dtype=float)
    seconds = np.array([r["seconds_per_step"] for r in rows.values()])
    return rows, float(np.polyfit(np.log(cells), np.log(seconds), 1)[0])


def plot(path, rows, exponent, work):
    """Cost per step against cells (log-log, with the fit) and the split in work units."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cells = np.array([r["cells"] for r in rows.values()], dtype=float)
    ms = 1e3 * np.array([r["seconds_per_step"] for r in rows.values()])
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.2))
    left.loglog(cells, ms, "o-", label="measured")
    fit = np.exp(np.polyval(np.polyfit(np.log(cells), np.log(ms), 1), np.log(cells)))
    left.loglog(cells, fit, "--", label=f"fit: time ~ cells^{exponent:.2f}")
    left.set_xlabel("cells")
    left.set_ylabel("ms per step")
    left.set_title("radial-a1-b0.1, cost of a step")
    left.legend()
    names = list(work)
    bottom = np.zeros(len(names))
    # the scenario names are long: break them at their dashes
    labels = [n.replace(" (", "\n(").replace("-consistent", "-\nconsistent") for n in names]
    for part in PARTS:
        values = np.array([work[n]["split_work_units"][part] for n in names])
        right.bar(labels, values, bottom=bottom, label=part)
        bottom += values
    right.axhline(GOAL_UNITS, color="k", linestyle=":", linewidth=1,
                  label=f"goal: {GOAL_UNITS} units")
    right.set_ylabel("work units per step (products with the pressure matrix)")
    right.set_title("mean split of a step")
    right.legend(fontsize=8)
    right.tick_params(axis="x", labelsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(json_output=False, t_end=None, quiet=False, plot_path=None):
    """Print the tables (and a JSON line, and the plot); returns the exit status."""
    t_end = 0.5 if t_end is None else t_end
    quadtree = load_scenario(SCENARIO, t_end=t_end)
    h = quadtree.phase_field.h_fine
    uniform = load_scenario(SCENARIO, t_end=t_end, overrides=[
        f"phase_field.h_interior={h!r}", f"phase_field.h_coarse={h!r}"])
    grids = {"quadtree": measure(quadtree, quiet=quiet),
             "uniform": measure(uniform, quiet=quiet)}
    _table(f"{quadtree.name}, t_end = {t_end:g}; split in work units per step", grids, "grid")
    q, u = grids["quadtree"], grids["uniform"]
    print(f"uniform/quadtree: cells {u['cells'] / q['cells']:.1f}x, "
          f"time per step {u['seconds_per_step'] / q['seconds_per_step']:.1f}x; radius error "
          f"{q['radius_error']:.2e} (quadtree), {u['radius_error']:.2e} (uniform)")
    work = {"radial-a1-b0.1 (quadtree)": q}
    for name, t0, t1, overrides in WORK_CASES:
        scenario = load_scenario(RUNS / f"{name}.toml", t_end=t1, overrides=overrides)
        work[name] = measure(scenario, t0, quiet)
    print()
    _table("work units per step", work, "scenario")
    rows, exponent = scaling(quiet)
    print()
    _table(f"{SCENARIO.stem}, {SCALING_STEPS} steps per h_fine", rows, "h_fine")
    print(f"time per step ~ cells^{exponent:.2f}")
    if plot_path is not None:
        plot(plot_path, rows, exponent, work)
        print(f"wrote {plot_path}")
    if json_output:
        keys = ("cells", "steps", "seconds_per_step", "mean_seconds_per_step",
                "work_units_per_step", "split", "split_work_units", "radius_error")
        print(json.dumps({
            **{k: {key: r[key] for key in keys if key in r} for k, r in grids.items()},
            "work_units": {k: {key: r[key] for key in keys if key in r}
                           for k, r in work.items()},
            "scaling": {"h_fine": list(SCALING_H),
                        "cells": [r["cells"] for r in rows.values()],
                        "seconds_per_step": [r["seconds_per_step"] for r in rows.values()],
                        "exponent": exponent}}))
    return 0
