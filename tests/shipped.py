"""What many tests share: the shipped scenario files, and a run of one in memory.

``from shipped import RUNS, run_in_memory`` (pytest puts ``tests/`` on the path).
"""

from dataclasses import dataclass, field

from phasetumour.core.paths import SHIPPED_RUNS
from phasetumour.core.timeloop import run
from phasetumour.core.trackers import MemoryTracker
from phasetumour.scenario import load_scenario
from phasetumour.simulation import prepare

RUNS = SHIPPED_RUNS


@dataclass
class Result:
    """A finished run: its scenario, stepper, final state, history and how it ended."""

    scenario: object
    stepper: object
    state: object
    memory: MemoryTracker
    reason: str
    trackers: list = field(default_factory=list)  # the extra ones asked for

    def column(self, key):
        return self.memory.column(key)


def shipped(name, overrides=(), t_end=None):
    """The scenario ``runs/<name>.toml`` with overrides."""
    return load_scenario(RUNS / f"{name}.toml", overrides=list(overrides), t_end=t_end)


def run_in_memory(name, overrides=(), t_end=None, trackers=()):
    """Run a shipped scenario (or a given one) to its end, the history kept in memory."""
    scenario = shipped(name, overrides, t_end) if isinstance(name, str) else name
    job = prepare(scenario)
    memory = MemoryTracker(job.stepper)
    built = [make(job.stepper) for make in trackers]
    state, reason = run(job.stepper, scenario.output.t_end, [memory, *built], state=job.state)
    return Result(scenario, job.stepper, state, memory, reason, built)
