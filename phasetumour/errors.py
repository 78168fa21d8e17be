"""The error a solver raises when a run cannot go on."""


class SimulationError(RuntimeError):
    """The run cannot go on: the tissue reached the box or vanished, a front would cross
    itself, or a solver did not converge. The time loop ends the run cleanly on it."""
