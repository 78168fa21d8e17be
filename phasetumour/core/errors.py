"""The errors the package reports: a run that cannot go on, and input a user can fix."""


class SimulationError(RuntimeError):
    """The run cannot go on: the tissue reached the box or vanished, a front would cross
    itself, or a solver did not converge. The time loop ends the run cleanly on it."""


class OutputError(RuntimeError):
    """A run file could not be written (a full disk): the time loop ends the run on it
    as on a :class:`SimulationError`, with the reason ``"write failed: ..."``, and the
    file keeps what was written before."""


class UserError(Exception):
    """Something the user can fix (a file, a key, a value); the command line reports it
    as one line and exits with status 2."""
