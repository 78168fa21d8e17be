"""Wire a scenario to its solver's stepper, the time loop, the run file and the progress bar."""

from dataclasses import dataclass

import numpy as np

from .io import RunWriter
from .model import Model
from .shapes import make_shape
from .stepper import PhaseFieldStepper
from .timeloop import run
from .trackers import HistoryTracker, ProgressTracker, SnapshotTracker



@dataclass
class Job:
    """A validated scenario, the stepper built for it and the initial state."""

    scenario: object
    stepper: PhaseFieldStepper
    state: object


def prepare(scenario):
    """Build the stepper and initial state for ``scenario``.

    Everything that can refuse a scenario happens here, before any file is opened;
    ``ValueError`` (or :class:`~phasetumour.stepper.SimulationError`) names the problem.
    """
    model = Model(**scenario.model)
    shape = make_shape(scenario.initial)
    if scenario.solver == "parametric":
        from parametric.simulation import ParametricStepper

        stepper = ParametricStepper(model, shape, scenario.parametric)
    else:
        stepper = PhaseFieldStepper(model, shape, scenario.phase_field)
    return Job(scenario, stepper, stepper.initial_state())


def execute(job, path, quiet=False):
    """Run ``job`` to its end time writing ``path``; returns the final state and why it ended."""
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
    return run(stepper, out.t_end, trackers, state=job.state, stops=stops)

