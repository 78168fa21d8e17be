"""The thread count: reductions that do not depend on it, and the tuner that picks it."""

import numba
import numpy as np
import pytest

from phasetumour.core.parallel import BLOCK, ThreadTuner, dot, threads


def test_dot_adds_blocks_in_order_whatever_the_threads():
    rng = np.random.default_rng(5)
    a, b = rng.normal(size=(2, 10 * BLOCK + 17))
    with threads(1):
        one = dot(a, b, a.size)
    with threads(2):
        two = dot(a, b, a.size)
    assert one == two
    assert abs(one - a @ b) <= 1e-13 * (abs(a) @ abs(b))
    # one block: the sum in order, term by term
    s = 0.0
    for x, y in zip(a[:100], b[:100]):
        s += x * y
    assert dot(a, b, 100) == s


class _State:
    step = 0


def _tune(cost, steps=400):
    """Run a tuner on a clock where a step costs ``cost[threads]`` seconds."""
    now = [0.0]

    def clock():
        now[0] += cost[numba.get_num_threads()]
        return now[0]

    tuner = ThreadTuner(trial=4, first=20, longest=160, clock=clock)
    state = _State()
    tuner.start(state, None)
    used = []
    for k in range(steps):
        state.step = k + 1
        used.append(numba.get_num_threads())
        tuner.step(state)
    tuner.finish(state, "done")
    return tuner, np.array(used)


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="one core: nothing to tune")
def test_the_tuner_keeps_the_faster_thread_count_and_tries_the_other_less_often():
    with threads(2):
        # two threads twice as slow (a busy machine): one thread from the first trial on
        tuner, used = _tune({1: 1.0, 2: 2.0})
        assert tuner.choices == [(24, 1)]
        assert numba.get_num_threads() == 2  # set back at the end
        later = used[24:]
        assert (later == 2).sum() == 4 * np.count_nonzero(np.diff(later) == 1)
        # the trials back on two threads come after 20, 40, 80, 160, 160 ... steps
        assert 0.8 < (later == 1).mean() < 0.99
        # two threads faster: never left but for the trials
        tuner, used = _tune({1: 2.0, 2: 1.0})
        assert tuner.choices == [] and (used == 2).mean() > 0.9
        # a tie keeps what it has
        tuner, used = _tune({1: 1.0, 2: 1.05})
        assert tuner.choices == []


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="one core: nothing to tune")
def test_a_fixed_count_is_not_tuned(monkeypatch):
    from phasetumour.core import parallel

    monkeypatch.setattr(parallel, "fixed", 2)  # as --threads 2 leaves it
    with threads(2):
        tuner, used = _tune({1: 1.0, 2: 2.0})  # one thread would win
        assert tuner.choices == [] and np.all(used == 2)
