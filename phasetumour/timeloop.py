"""The time loop: steps a stepper to ``t_end`` and tells its trackers what happened.

The loop owns no numerics and writes nothing itself. Trackers (:mod:`phasetumour.trackers`)
implement ``start(state)``, ``step(state)`` and ``finish(state, reason)``; ``finish`` runs
whatever ended the loop: the end time, Ctrl-C or a solver error.
"""

import math


def step_count(t_end, dt):
    """Number of fixed steps of size ``dt`` that reach ``t_end`` (rounding to the nearest
    step when ``t_end`` is a multiple of ``dt`` up to round-off)."""
    n = t_end / dt
    return max(1, round(n) if abs(n - round(n)) < 1e-9 * max(n, 1.0) else math.ceil(n))


def run(stepper, t_end, trackers=(), state=None):
    """Advance ``state`` (by default the stepper's initial state) to ``t_end``.

    Returns
    -------
    state : the final state
    reason : str
        ``"done"``, ``"interrupted"`` (Ctrl-C) or ``"error: <message>"`` (a
        ``RuntimeError``, such as :class:`~phasetumour.errors.SimulationError`).

    Any other exception is a bug: the trackers still finish (with the reason
    ``"crashed: <type>: <message>"``, so a run file says so) and the exception propagates.
    """
    if state is None:
        state = stepper.initial_state()
    n_steps = step_count(t_end, stepper.dt)
    reason = "done"
    try:
        for tracker in trackers:
            tracker.start(state, n_steps)
        while state.step < n_steps:
            stepper.step(state)
            for tracker in trackers:
                tracker.step(state)
    except KeyboardInterrupt:
        reason = "interrupted"
    except RuntimeError as exc:
        reason = f"error: {exc}"
    except Exception as exc:
        reason = f"crashed: {type(exc).__name__}: {exc}"
        raise
    finally:
        for tracker in trackers:
            tracker.finish(state, reason)
    return state, reason
