"""The command line's say over the kernels' threads: ``--threads N`` and the
``NUMBA_NUM_THREADS`` variable, checked before numba is imported
(:mod:`phasetumour.core.parallel` holds the threads themselves)."""

import argparse
import os

from ..core.errors import UserError


def check_environment():
    """Refuse a ``NUMBA_NUM_THREADS`` numba would crash on (0, -3, ``two``) in one line."""
    value = os.environ.get("NUMBA_NUM_THREADS")
    if value is None:
        return
    try:
        ok = int(value) >= 1
    except ValueError:
        ok = False
    if not ok:
        raise UserError(f"NUMBA_NUM_THREADS: must be a positive integer, got {value!r}")


def thread_count(value):
    """``--threads N``: an integer from 1 to numba's pool."""
    import numba

    most = numba.config.NUMBA_NUM_THREADS
    try:
        count = int(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer, got {value!r}") from None
    if not 1 <= count <= most:
        raise argparse.ArgumentTypeError(
            f"must lie in 1..{most} (NUMBA_NUM_THREADS = {most}), got {count}")
    return count


def add_threads_option(parser):
    parser.add_argument("--threads", type=thread_count, metavar="N",
                        help="run the compiled kernels on N threads (default: all cores, "
                             "one while another process holds a core)")


def apply_threads(args):
    """Fix the count a command was given (the tuner then leaves it alone)."""
    if getattr(args, "threads", None) is not None:
        from ..core.parallel import fix_threads

        fix_threads(args.threads)
