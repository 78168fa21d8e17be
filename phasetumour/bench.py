"""``python -m phasetumour bench``: the adaptive quadtree against a uniform grid.

Runs the alpha = 1, beta = 0.1 radial scenario to t = 0.5 twice, on its quadtree and on
a uniform grid of the quadtree's finest size, and reports cells, steps, seconds per step
(median over the steps of one run), the split of the time, and the radius error.
Timings are only comparable within one invocation; set OPENBLAS_NUM_THREADS=1.
"""

import json
from pathlib import Path

from .errors import SimulationError
from .model import Model, radial_radius
from .scenario import load_scenario
from .simulation import prepare
from .timeloop import run
from .trackers import ProgressTracker, StepClockTracker

SCENARIO = Path(__file__).resolve().parent.parent / "runs" / "radial-a1-b0.1.toml"
PARTS = ("pressure_setup", "pressure_solve", "allen_cahn", "regrid")


def measure(scenario, quiet=False):
    """Run ``scenario`` and return its figures as a dict."""
    job = prepare(scenario)
    clock = StepClockTracker(lambda state: {"cells": state.grid.n_cells})
    bar = ProgressTracker(scenario.output.t_end, job.stepper.dt, enabled=not quiet)
    state, reason = run(job.stepper, scenario.output.t_end, [clock, bar], state=job.state)
    if reason != "done":
        raise SimulationError(f"{scenario.name}: the benchmark run ended early at "
                              f"t = {state.t:g}: {reason}")
    model = Model(**scenario.model)
    exact = radial_radius(state.t, scenario.initial["radius"], model)
    radius = job.stepper.diagnostics(state)["radius"]
    return {"cells": int(clock.median("cells")), "steps": state.step,
            "seconds_per_step": clock.median("seconds"),
            "split": {k: job.stepper.timings[k] / state.step for k in PARTS},
            "radius_error": float(abs(radius - exact) / exact),
            "regrids": job.stepper.regrids, "amg_rebuilds": job.stepper.pressure.rebuilds}


def main(json_output=False, t_end=None, quiet=False, scenario_path=SCENARIO):
    """Print the comparison table (and a JSON line); returns the exit status."""
    t_end = 0.5 if t_end is None else t_end
    quadtree = load_scenario(scenario_path, t_end=t_end)
    h = quadtree.phase_field.h_fine
    uniform = load_scenario(scenario_path, t_end=t_end, overrides=[
        f"phase_field.h_interior={h!r}", f"phase_field.h_coarse={h!r}"])
    results = {"quadtree": measure(quadtree, quiet), "uniform": measure(uniform, quiet)}
    header = (f"{'grid':<9} {'cells':>7} {'steps':>6} {'s/step':>8} "
              + " ".join(f"{k:>14}" for k in PARTS) + f" {'radius err':>11}")
    print(f"{quadtree.name}, t_end = {t_end:g} (per-step split in ms)")
    print(header)
    for name, r in results.items():
        split = " ".join(f"{1e3 * r['split'][k]:>14.2f}" for k in PARTS)
        print(f"{name:<9} {r['cells']:>7d} {r['steps']:>6d} {r['seconds_per_step']:>8.4f} "
              f"{split} {r['radius_error']:>11.2e}")
    q, u = results["quadtree"], results["uniform"]
    print(f"uniform/quadtree: cells {u['cells'] / q['cells']:.1f}x, "
          f"time per step {u['seconds_per_step'] / q['seconds_per_step']:.1f}x, "
          f"radius error difference {abs(u['radius_error'] - q['radius_error']):.1e}")
    if json_output:
        print(json.dumps({k: {key: r[key] for key in ("cells", "seconds_per_step",
                                                      "radius_error")}
                          for k, r in results.items()}))
    return 0
