"""Morton (Z-order) keys for cell indices in two or three dimensions, and the set
operations on sorted integer keys that building and moving between trees needs."""

import numpy as np

# (shift, mask) steps that insert one zero bit (2D) or two (3D) between the low bits
_SPREAD = {
    2: (32, ((16, 0x0000FFFF0000FFFF), (8, 0x00FF00FF00FF00FF), (4, 0x0F0F0F0F0F0F0F0F),
             (2, 0x3333333333333333), (1, 0x5555555555555555)), 0xFFFFFFFF),
    3: (21, ((32, 0x001F00000000FFFF), (16, 0x001F0000FF0000FF), (8, 0x100F00F00F00F00F),
             (4, 0x10C30C30C30C30C3), (2, 0x1249249249249249)), 0x1FFFFF),
}


def _spread_bits(v, dim):
    """The low bits of ``v`` with ``dim - 1`` zero bits inserted after each."""
    _, steps, low = _SPREAD[dim]
    v = np.asarray(v, dtype=np.uint64) & np.uint64(low)
    for shift, mask in steps:
        v = (v | (v << np.uint64(shift))) & np.uint64(mask)
    return v


def morton_key(*position):
    """Z-order key of integer cell indices ``(i, j)`` or ``(i, j, k)`` (``i`` along x in
    the lowest bit)."""
    dim = len(position)
    key = _spread_bits(position[0], dim)
    for axis in range(1, dim):
        key = key | (_spread_bits(position[axis], dim) << np.uint64(axis))
    return key.astype(np.int64)



def _distinct(s):
    keep = np.empty(s.size, dtype=bool)
    keep[:1] = True
    np.not_equal(s[1:], s[:-1], out=keep[1:])
    return s[keep]


def sorted_unique(keys):
    """The distinct values of an integer array, sorted: ``np.unique`` by a sort.

    numpy 2's ``np.unique`` hashes, then sorts what it found; on the regrid of a
    2-million-leaf octree that was 3.8 s of 20. On 14 million keys with 2 million
    distinct: 12.0 s against 1.3 s for this sort.
    """
    return _distinct(np.sort(np.asarray(keys)))


def sorted_union(a, b):
    """The union of two sorted arrays of distinct integers, sorted (``np.union1d``):
    a stable sort of the two runs is a merge."""
    return _distinct(np.sort(np.concatenate([a, b]), kind="stable"))
