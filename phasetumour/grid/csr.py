"""In-place helpers for compressed sparse rows, shared by the compiled builders."""

from ..core.jit import jit, unsigned


@jit
def sort_row(indices, values, start, stop):
    """Sort ``indices[start:stop]`` (distinct columns) by insertion, moving ``values``
    along: the rows of a face graph hold a few entries, where this beats any sort call."""
    for k in range(start + 1, stop):
        col, value = indices[unsigned(k)], values[unsigned(k)]
        m = k
        while m > start and indices[unsigned(m - 1)] > col:
            indices[unsigned(m)] = indices[unsigned(m - 1)]
            values[unsigned(m)] = values[unsigned(m - 1)]
            m -= 1
        indices[unsigned(m)] = col
        values[unsigned(m)] = value
