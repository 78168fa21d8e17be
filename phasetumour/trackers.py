"""Trackers: what the time loop reports to. Output and progress live here, not in the loop."""

import sys
import time

import numpy as np
from tqdm import tqdm


class _History:
    r"""Rows of the stepper's diagnostics, one per step, with the mass-balance residual

    .. math::
        r^{n+1} = \frac{|\Omega|^{n+1} - |\Omega|^n}{\Delta t}
        - \tfrac12\left(F^n + F^{n+1}\right), \qquad
        F = Q|\Gamma| - |\Omega| + \gamma\oint\kappa\,ds,

    (``eq_mass_conserv_other_prop``; NaN on the first row). Subclasses decide where rows go.
    """

    def __init__(self, stepper):
        self.stepper = stepper
        self._previous = None

    def _row(self, state):
        row = self.stepper.diagnostics(state)
        residual = float("nan")
        if self._previous is not None and row["t"] > self._previous["t"]:
            rate = (row["area"] - self._previous["area"]) / (row["t"] - self._previous["t"])
            residual = rate - 0.5 * (row["mass_rhs"] + self._previous["mass_rhs"])
        row["mass_residual"] = residual
        self._previous = row
        return row

    def start(self, state, n_steps):
        self._emit(self._row(state))

    def step(self, state):
        self._emit(self._row(state))

    def finish(self, state, reason):
        pass


class HistoryTracker(_History):
    """Append the history row to the run file every step."""

    def __init__(self, writer, stepper):
        super().__init__(stepper)
        self.writer = writer

    def _emit(self, row):
        self.writer.append_history(row)


class SnapshotTracker:
    """Write snapshots at ``t = 0, every, 2 every, ...`` and of the final state."""

    def __init__(self, writer, stepper, every):
        self.writer, self.stepper, self.every = writer, stepper, every
        self.next_index = 0
        self.last_step = -1

    def _write(self, state):
        self.writer.write_snapshot(state.t, self.stepper.snapshot(state))
        self.last_step = state.step

    def start(self, state, n_steps):
        self._write(state)
        self.next_index = 1

    def step(self, state):
        # Half a step of slack, so round-off never skips a snapshot time.
        if state.t >= self.next_index * self.every - 0.5 * self.stepper.dt:
            self._write(state)
            while self.next_index * self.every - 0.5 * self.stepper.dt <= state.t:
                self.next_index += 1

    def finish(self, state, reason):
        try:
            if state.step != self.last_step:
                self._write(state)
        finally:
            self.writer.close(ended=reason)


class ProgressTracker:
    """A tqdm bar on stderr: steps done, model time t, steps/s and the ETA."""

    def __init__(self, t_end, dt, enabled=True, stream=None):
        self.t_end, self.dt, self.enabled = t_end, dt, enabled
        self.stream = stream or sys.stderr
        self.bar = None

    def start(self, state, n_steps):
        if not self.enabled:
            return
        self.bar = tqdm(total=n_steps, file=self.stream, unit="step", dynamic_ncols=True,
                        bar_format="{l_bar}{bar}| t={postfix[0]:.4g}/{postfix[1]:g} "
                                   "[{elapsed}<{remaining}, {rate_fmt}]",
                        postfix=[0.0, self.t_end], mininterval=0.25)

    def step(self, state):
        if self.bar is not None:
            self.bar.postfix[0] = state.t
            self.bar.update(1)

    def finish(self, state, reason):
        if self.bar is not None:
            self.bar.close()


class MemoryTracker(_History):
    """Keep the history rows in memory (for tests and studies)."""

    def __init__(self, stepper):
        super().__init__(stepper)
        self.rows = []

    def _emit(self, row):
        self.rows.append(row)

    def finish(self, state, reason):
        self.reason = reason

    def column(self, key):
        return np.array([row[key] for row in self.rows])


class StepClockTracker:
    """Wall time of every step and, per step, the sizes ``sizes(state)`` returns (a dict),
    so that a benchmark can quote medians over the steps of one run."""

    def __init__(self, sizes):
        self.sizes = sizes
        self.seconds, self.records = [], []
        self.reason = None

    def start(self, state, n_steps):
        self._last = time.perf_counter()

    def step(self, state):
        now = time.perf_counter()
        self.seconds.append(now - self._last)
        self.records.append(self.sizes(state))
        self._last = now

    def finish(self, state, reason):
        self.reason = reason

    def median(self, key):
        """Median of one size over the steps (``"seconds"`` for the wall time)."""
        if key == "seconds":
            return float(np.median(self.seconds))
        return float(np.median([r[key] for r in self.records]))
