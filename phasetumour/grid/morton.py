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


def _compact_bits(v, dim):
    """The inverse of :func:`_spread_bits`: every ``dim``-th bit of ``v`` from the lowest."""
    _, steps, low = _SPREAD[dim]
    masks = [mask for _, mask in steps]
    v = np.asarray(v, dtype=np.uint64) & np.uint64(masks[-1])
    for (shift, _), mask in zip(reversed(steps), list(reversed(masks))[1:] + [low]):
        v = (v | (v >> np.uint64(shift))) & np.uint64(mask)
    return v


def morton_position(keys, dim):
    """Integer position ``(i, j)`` or ``(i, j, k)`` of Z-order keys (:func:`morton_key`
    inverted)."""
    keys = np.asarray(keys, dtype=np.int64).view(np.uint64)
    return tuple(_compact_bits(keys >> np.uint64(axis), dim).astype(np.int64)
                 for axis in range(dim))


def morton_children(keys, dim):
    """Z-order keys of the 2^d children of every node ``keys``: a node's key followed by
    ``d`` bits of its child's offsets. Sorted keys give sorted children, with no sort."""
    offsets = np.arange(1 << dim, dtype=np.int64)
    return ((np.asarray(keys, dtype=np.int64) << dim)[:, None] | offsets).ravel()


def morton_step(keys, level, dim, axis, sign):
    """Keys of the nodes of ``level`` one step along ``axis`` (``sign`` +1 or -1) from
    ``keys``, and the mask of those inside the box.

    The step is done on the axis's bits in place: setting the other axes' bits makes a
    carry (or borrow) run through them, as in an add on the axis's own bits.
    """
    mask = sum(1 << (dim * t + axis) for t in range(level))
    own = keys & mask
    if sign == 1:
        inside = own != mask
        moved = ((own | ~mask) + 1) & mask
    else:
        inside = own != 0
        moved = (own - 1) & mask
    return moved | (keys & ~mask), inside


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
