"""Morton (Z-order) keys for cell indices."""

import numpy as np


def _spread_bits(v):
    """Insert a zero bit between each of the low 32 bits of ``v``."""
    v = np.asarray(v, dtype=np.uint64) & np.uint64(0xFFFFFFFF)
    for shift, mask in ((16, 0x0000FFFF0000FFFF), (8, 0x00FF00FF00FF00FF),
                        (4, 0x0F0F0F0F0F0F0F0F), (2, 0x3333333333333333),
                        (1, 0x5555555555555555)):
        v = (v | (v << np.uint64(shift))) & np.uint64(mask)
    return v


def morton_key(i, j):
    """Z-order key of integer cell indices ``(i, j)`` (``i`` along x in the low bit)."""
    return (_spread_bits(i) | (_spread_bits(j) << np.uint64(1))).astype(np.int64)
