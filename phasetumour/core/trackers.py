"""Trackers: what the time loop reports to. Output and progress live here, not in the loop."""

import math
import sys
import time

import numpy as np
from tqdm import tqdm

from .errors import OutputError


class _History:
    r"""Rows of the stepper's diagnostics, one per step, with the mass-balance residual

    .. math::
        r^{n+1} = \frac{|\Omega|^{n+1} - |\Omega|^n}{\Delta t}
        - \tfrac12\left(F^n + F^{n+1}\right), \qquad
        F = Q|\Gamma| - |\Omega| + \gamma\oint\kappa\,ds,

    (``eq_mass_conserv_other_prop``; NaN on the first row). Subclasses decide where rows go.
    """

    def __init__(self, stepper, previous=None):
        # a resumed run passes the file's last row: it is not written again, and the
        # next residual is taken against it
        self.stepper = stepper
        self._previous = previous
        self._resumed = previous is not None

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
        if not self._resumed:
            self._emit(self._row(state))

    def step(self, state):
        self._emit(self._row(state))

    def finish(self, state, reason):
        pass


class HistoryTracker(_History):
    """Append the history row to the run file every step."""

    def __init__(self, writer, stepper, previous=None):
        super().__init__(stepper, previous)
        self.writer = writer

    def _emit(self, row):
        self.writer.append_history(row)


class SnapshotTracker:
    """Write snapshots at ``t = 0, every, 2 every, ...`` and of the final state, each
    with the stepper's checkpoint (``stepper.checkpoint(state)``, if it has one; the
    file keeps the last one), so a run can be resumed from the last snapshot.
    ``resumed``: the run continues from a snapshot already in the file, which is not
    written again."""

    def __init__(self, writer, stepper, every, resumed=False):
        self.writer, self.stepper, self.every = writer, stepper, every
        self.resumed = resumed
        self.next_index = 0
        self.last_step = -1

    def _write(self, state):
        checkpoint = getattr(self.stepper, "checkpoint", None)
        self.writer.write_snapshot(state.t, self.stepper.snapshot(state), step=state.step,
                                   resume=checkpoint(state) if checkpoint else None)
        self.last_step = state.step

    def start(self, state, n_steps):
        self.next_index = 1
        if self.resumed:
            self.last_step = state.step
            self._advance(state)
        else:
            self._write(state)

    def _slack(self):
        # Fixed steps: half a step of slack, so round-off never skips a snapshot time.
        # A stepper that chooses its steps ends one exactly at each snapshot time.
        if getattr(self.stepper, "adaptive", False):
            return 1e-12 * max(1.0, self.next_index * self.every)
        return 0.5 * self.stepper.dt

    def _advance(self, state):
        # The next snapshot time after t, by division: counting up to it hung when one
        # step went far past t_end (dt = 1e8 for t_end = 0.004, allowed for a tiny
        # beta). Round-off moves the quotient by one at most.
        # A step of 1e308 past a period of 1e-3 overflows the quotient: no snapshot
        # time is left before the end then.
        quotient = (state.t + self._slack()) / self.every
        self.next_index = max(self.next_index,
                              math.floor(quotient) if math.isfinite(quotient) else 2**63)
        for _ in range(3):
            if self.next_index * self.every - self._slack() > state.t:
                return
            self.next_index += 1

    def step(self, state):
        if state.t >= self.next_index * self.every - self._slack():
            self._write(state)
            self._advance(state)

    def finish(self, state, reason):
        marks = {}
        try:
            if state.step != self.last_step and self.writer.error is None:
                self._write(state)
            if reason.startswith("error"):
                # the loop keeps the state before the failed step: the last snapshot
                # is that state, the last good one
                marks = self.writer.mark_last_good()
        except OutputError:
            pass  # the writer keeps the message, and close records it
        finally:
            self.writer.close(ended=reason, **marks)


class ProgressTracker:
    """A tqdm bar on stderr: steps done, model time t, steps/s and the ETA; for a
    stepper that chooses its steps (``n_steps = None``) the bar counts model time."""

    def __init__(self, t_end, dt, enabled=True, stream=None):
        self.t_end, self.dt, self.enabled = t_end, dt, enabled
        self.stream = stream or sys.stderr
        self.bar = None

    def start(self, state, n_steps):
        if not self.enabled:
            return
        self.by_time = n_steps is None
        self._t = state.t
        self.bar = tqdm(total=self.t_end if self.by_time else n_steps, file=self.stream,
                        unit="t" if self.by_time else "step", dynamic_ncols=True,
                        bar_format="{l_bar}{bar}| t={postfix[0]:.4g}/{postfix[1]:g} "
                                   "[{elapsed}<{remaining}" +
                                   ("]" if self.by_time else ", {rate_fmt}]"),
                        postfix=[state.t, self.t_end], mininterval=0.25,
                        initial=state.t if self.by_time else state.step)

    def step(self, state):
        if self.bar is not None:
            self.bar.postfix[0] = state.t
            self.bar.update(state.t - self._t if self.by_time else 1)
            self._t = state.t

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
