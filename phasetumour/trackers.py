"""Trackers: what the time loop reports to. Output and progress live here, not in the loop."""

import sys

import numpy as np
from tqdm import tqdm


class HistoryTracker:
    """Append the stepper's diagnostics to the run file every step."""

    def __init__(self, writer, stepper):
        self.writer, self.stepper = writer, stepper

    def start(self, state, n_steps):
        self.writer.append_history(self.stepper.diagnostics(state))

    def step(self, state):
        self.writer.append_history(self.stepper.diagnostics(state))

    def finish(self, state, reason):
        pass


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
        if state.step != self.last_step:
            self._write(state)
        self.writer.close(ended=reason)


class ProgressTracker:
    """A tqdm bar on stderr in model time, with steps/s and the radius."""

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


class MemoryTracker:
    """Keep the history rows in memory (for tests and benchmarks)."""

    def __init__(self, stepper):
        self.stepper = stepper
        self.rows = []

    def start(self, state, n_steps):
        self.rows.append(self.stepper.diagnostics(state))

    def step(self, state):
        self.rows.append(self.stepper.diagnostics(state))

    def finish(self, state, reason):
        self.reason = reason

    def column(self, key):
        return np.array([row[key] for row in self.rows])
