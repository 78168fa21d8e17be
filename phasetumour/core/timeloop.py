"""The time loop: steps a stepper to ``t_end`` and tells its trackers what happened.

The loop owns no numerics and writes nothing itself. Trackers (:mod:`phasetumour.core.trackers`)
implement ``start(state)``, ``step(state)`` and ``finish(state, reason)``; ``finish`` runs
whatever ended the loop: the end time, Ctrl-C or a solver error.
"""

import bisect
import math

from .errors import OutputError


def step_count(t_end, dt):
    """Number of fixed steps of size ``dt`` that reach ``t_end`` (rounding to the nearest
    step when ``t_end`` is a multiple of ``dt`` up to round-off)."""
    n = t_end / dt
    return max(1, round(n) if abs(n - round(n)) < 1e-9 * max(n, 1.0) else math.ceil(n))


def run(stepper, t_end, trackers=(), state=None, stops=()):
    """Advance ``state`` (by default the stepper's initial state) to ``t_end``.

    A stepper with fixed steps (``stepper.dt``) takes :func:`step_count` of them. One
    whose ``adaptive`` attribute is true chooses each step; it is asked to end a step
    exactly at each time of ``stops`` (the snapshot times) and at ``t_end``, and its
    trackers are started with ``n_steps = None``.

    Returns
    -------
    state : the final state
    reason : str
        ``"done"``, ``"interrupted"`` (Ctrl-C), ``"write failed: <message>"`` (an
        :class:`~phasetumour.core.errors.OutputError` of a tracker: a full disk) or
        ``"error: <message> [step N, from t = T]"`` (another ``RuntimeError``, such as
        :class:`~phasetumour.core.errors.SimulationError`, in step N, which started at T;
        ``state`` is then the last good state, after step N - 1).

    Any other exception is a bug: the trackers still finish (with the reason
    ``"crashed: <type>: <message>"``, so a run file says so) and the exception propagates.
    """
    if state is None:
        state = stepper.initial_state()
    adaptive = getattr(stepper, "adaptive", False)
    n_steps = None if adaptive else step_count(t_end, stepper.dt)
    targets = sorted({float(t) for t in stops if 0.0 < t < t_end} | {float(t_end)})
    reason = "done"
    try:
        for tracker in trackers:
            tracker.start(state, n_steps)
        while (t_end - state.t > 1e-12 * t_end) if adaptive else state.step < n_steps:
            if adaptive:
                stepper.step(state, targets[bisect.bisect_right(targets, state.t)])
            else:
                stepper.step(state)
            for tracker in trackers:
                tracker.step(state)
    except KeyboardInterrupt:
        reason = "interrupted"
    except OutputError as exc:  # not "error:", which says the solver stopped the run
        reason = f"write failed: {exc}"
    except RuntimeError as exc:
        # the state is still the last good one: the step that failed is the next
        reason = f"error: {exc} [step {state.step + 1}, from t = {state.t:.10g}]"
    except Exception as exc:
        reason = f"crashed: {type(exc).__name__}: {exc}"
        raise
    finally:
        for tracker in trackers:
            tracker.finish(state, reason)
    return state, reason
