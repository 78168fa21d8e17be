"""Wire a scenario to its solver's stepper, the time loop, the run file and the progress bar."""

from dataclasses import dataclass

from .core.model import Model
from .core.runfile import RunWriter
from .core.solvers import Stepper, get
from .core.timeloop import run
from .core.parallel import ThreadTuner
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
    stepper = make_stepper(scenario)
    return Job(scenario, stepper, stepper.initial_state())


def make_stepper(scenario):
    """The stepper of ``scenario``'s solver, before any state."""
    solver = get(scenario.solver)
    return solver.make_stepper(Model(**scenario.model), make_shape(scenario.initial),
                               scenario.settings[solver.table])


def execute(job, path, quiet=False, checkpoint=None):
    """Run ``job`` to its end time writing ``path``; returns the final state and why it
    ended. With ``checkpoint`` (:func:`resume`) the run continues in its file."""
    scenario, stepper = job.scenario, job.stepper
    meshes = get(scenario.solver).meshes
    if checkpoint is None:
        writer = RunWriter(path, scenario.text, scenario.solver, meshes=meshes)
    else:
        writer = RunWriter.reopen(path, checkpoint.index + 1, checkpoint.step + 1,
                                  scenario.text, meshes=meshes)
    previous = None if checkpoint is None else checkpoint.previous_row
    # the tuner first: it times the steps from one of its calls to the next
    trackers = [ThreadTuner(), HistoryTracker(writer, stepper, previous),
                ProgressTracker(scenario.output.t_end, stepper.dt, enabled=not quiet),
                SnapshotTracker(writer, stepper, scenario.output.snapshot_every,
                                resumed=checkpoint is not None)]
    out = scenario.output
    stops = ()
    if getattr(stepper, "adaptive", False):
        # an adaptive stepper ends a step at each snapshot time
        # at k * every rounded to 12 digits, so that 3 * 0.1 is the t_end = 0.3 of a run
        # stopped there to be resumed: both then take the same steps
        every = out.snapshot_every
        stops = [float(f"{k * every:.12g}")
                 for k in range(1, int(out.t_end / every * (1 + 1e-12)) + 1)]
    state, reason = run(stepper, out.t_end, trackers, state=job.state, stops=stops)
    if writer.error is not None and not reason.startswith("write failed"):
        reason = f"write failed: {writer.error}"  # at the last snapshot or on closing
    return state, reason



def resume(path, t_end=None):
    """The job that continues the run file ``path`` (to ``t_end``, by default its
    scenario's) and its :class:`~phasetumour.core.resume.Checkpoint`, for :func:`execute`.
    Everything that can refuse happens here, before the file is opened for writing:
    :class:`~phasetumour.core.errors.UserError` says why."""
    from .core.errors import UserError
    from .core.resume import read_checkpoint
    from .scenario import ScenarioError, loads_scenario

    checkpoint = read_checkpoint(path)
    try:
        scenario = loads_scenario(checkpoint.text, t_end=t_end)
    except ScenarioError as exc:
        raise UserError(f"{path}: cannot resume: its scenario does not load: {exc}") from None
    if not scenario.output.t_end > checkpoint.t * (1 + 1e-12):
        raise UserError(f"{path}: cannot resume: the run is at t = {checkpoint.t:g}, not "
                        f"before t_end = {scenario.output.t_end:g}; give a later --t-end")
    stepper = make_stepper(scenario)
    if not hasattr(stepper, "restore"):
        raise UserError(f"{path}: cannot resume: solver {scenario.solver} cannot resume")
    try:
        state = stepper.restore(checkpoint.t, checkpoint.step, checkpoint.arrays,
                                checkpoint.resume_arrays, checkpoint.resume_attrs)
    except (KeyError, ValueError) as exc:
        raise UserError(f"{path}: cannot resume: its checkpoint does not fit its "
                        f"scenario ({exc})") from None
    return Job(scenario, stepper, state), checkpoint
