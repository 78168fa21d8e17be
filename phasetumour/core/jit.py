"""The one place that sets numba's flags for the whole package."""

import numba
import numpy as np

#: An index cast to unsigned inside a kernel. numba tests every subscript of a signed
#: integer for a negative (wrap-around) value; in a CSR loop that costs half the speed
#: (measured: a matrix-vector product with 98k entries took 146 us with int32 indices,
#: 79 us with the loop bounds and the gathered index cast, against 78 us for scipy).
#: Cast the loop bounds, so the loop variable is unsigned, and any index computed from
#: signed values; never mix an unsigned value with a signed one in arithmetic (numba
#: makes that a float).
unsigned = np.uint64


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
