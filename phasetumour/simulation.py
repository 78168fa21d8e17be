"""Wire a scenario to its solver's stepper, the time loop, the run file and the progress bar."""

from dataclasses import dataclass

import numpy as np

from .core.model import Model
from .core.runfile import RunWriter
from .core.solvers import Stepper, get
from .core.timeloop import run
from .core.trackers import HistoryTracker, ProgressTracker, SnapshotTracker
from .shapes import make_shape


@dataclass
class Job:
    """A validated scenario, the stepper built for it and the initial state."""

    scenario: object
    stepper: Stepper
    state: object


def prepare(scenario):
    """Build the stepper and initial state for ``scenario``.

    Everything that can refuse a scenario happens here, before any file is opened;
    ``ValueError`` (or :class:`~phasetumour.core.errors.SimulationError`) names the problem.
    """
    model = Model(**scenario.model)
    shape = make_shape(scenario.initial)
    solver = get(scenario.solver)
    stepper = solver.make_stepper(model, shape, scenario.settings[solver.table])
    return Job(scenario, stepper, stepper.initial_state())


def execute(job, path, quiet=False):
    """Run ``job`` to its end time writing ``path``; returns the final state and why it
    ended (:func:`phasetumour.core.timeloop.run`)."""
    scenario, stepper = job.scenario, job.stepper
    writer = RunWriter(path, scenario.text, scenario.solver)
    trackers = [HistoryTracker(writer, stepper),
                ProgressTracker(scenario.output.t_end, stepper.dt, enabled=not quiet),
                SnapshotTracker(writer, stepper, scenario.output.snapshot_every)]
    out = scenario.output
    stops = ()
    if getattr(stepper, "adaptive", False):
        # an adaptive stepper ends a step at each snapshot time
        stops = out.snapshot_every * np.arange(1, int(out.t_end / out.snapshot_every) + 1)
    state, reason = run(stepper, out.t_end, trackers, state=job.state, stops=stops)
    if writer.error is not None and not reason.startswith("write failed"):
        reason = f"write failed: {writer.error}"  # at the last snapshot or on closing
    return state, reason

