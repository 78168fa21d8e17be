"""The command line's say over the kernels' threads: ``--threads N`` and the
``NUMBA_NUM_THREADS`` variable, checked before numba is imported
(:mod:`phasetumour.core.parallel` holds the threads themselves)."""

import argparse
import os

from ..core.errors import UserError


def check_environment():
    """Refuse, in one line, a ``NUMBA_NUM_THREADS`` that is not a positive integer:
    numba stops with a traceback on 0 or -3, and on text (``two``) only warns, in
    several lines, and takes its default. An empty value is no value, as for numba."""
    value = os.environ.get("NUMBA_NUM_THREADS")
    if value is None or not value.strip():
        return
    try:
        ok = int(value) >= 1
    except ValueError:
        ok = False
    if not ok:
        raise UserError(f"NUMBA_NUM_THREADS: must be a positive integer, got {value!r}")


def thread_count(value):
    """``--threads N``: an integer from 1 to numba's pool."""
    from ..core.parallel import check_thread_count

    try:
        count = int(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer, got {value!r}") from None
    try:
        check_thread_count(count)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return count


def add_threads_option(parser):
    parser.add_argument("--threads", type=thread_count, metavar="N",
                        help="run the compiled kernels on N threads (default: all cores, "
                             "one while another process holds a core)")


def apply_threads(args):
    """Fix the count a command was given (the tuner then leaves it alone), or release
    one an earlier command of this process fixed."""
    from ..core import parallel

    if getattr(args, "threads", None) is not None:
        parallel.fix_threads(args.threads)
    elif parallel.fixed is not None:
        parallel.release_threads()
