"""The one place that sets numba's flags for the whole package."""

import numba


def jit(func=None, **kwargs):
    """Compile ``func`` in nopython mode with the package's flags.

    ``cache=True`` keeps compiled kernels on disk between runs, so only the first run
    after an install pays for compilation.
    """
    options = {"nopython": True, "cache": True, "nogil": True, "fastmath": False}
    options.update(kwargs)
    if func is None:
        return lambda f: numba.jit(f, **options)
    return numba.jit(func, **options)
